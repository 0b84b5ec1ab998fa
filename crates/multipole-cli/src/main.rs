//! The `multipole` command: the only part of the project that reads files, renders diagnostics
//! and prints.
//!
//! Exit codes: 0 success; 1 an error in the input or a run that failed (every diagnostic of
//! severity error, a numerical failure); 2 a command-line usage error (clap's); 70 an internal
//! error (a bug of multipole: please report it), as sysexits' EX_SOFTWARE.

#[cfg(target_os = "linux")]
mod heap;
/// Elsewhere mimalloc is as it is: no region of the binary's own, no helper.
#[cfg(not(target_os = "linux"))]
mod heap {
    pub fn pretouch() {}
    pub fn running() {}
    pub fn progress() -> Option<(usize, usize)> {
        None
    }
}
mod load;
mod mapped;
mod render;
mod run;
mod timings;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use multipole_model::{FlatModel, Library, flat_text, flatten, flatten_taking};
use multipole_plan::{
    Goal, PlanOptions, PlanProcess, synthesize, synthesize_without_texts, verify,
};
use multipole_syntax::{Code, Diagnostic, Span};

/// mimalloc instead of the system's allocator: a large scheme is millions of small allocations
/// (names, expressions, paths), where it is markedly faster (`docs/performance.md`); its memory
/// faulted in ahead of use by a second thread (`heap.rs`).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// What every help screen ends with: where classes come from, and the exit codes.
const AFTER_HELP: &str = "\
Library: classes are found in the files given, in `--lib DIR` folders, in the folders listed in
MULTIPOLE_LIB (separated like PATH), in the first `lib` or `specs/lib` folder above the first file,
or else in the standard library built into multipole (`--no-default-lib` turns off the last two).

Memory: on Linux a second thread faults fresh memory in ahead of the command once it has grown
past 64 MB (MULTIPOLE_PRETOUCH=0 turns it off).

Exit codes: 0 success; 1 an error in the input or a run that failed; 2 a command-line usage
error; 70 an internal error (a bug: please report it with the input).";

/// The exit code of an internal error.
const INTERNAL: u8 = 70;

#[derive(Parser)]
#[command(
    name = "multipole",
    version,
    about = "A declarative model compiler for multi-pole models",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Print the wall time of each phase (reading and parsing, classes, flattening, planning
    /// and verifying, running) and the peak memory to standard error, and on a second line
    /// the peak memory when each phase ended.
    #[arg(long, global = true)]
    timings: bool,
    /// Treat every warning as an error (a unit mismatch W0136, an unknown unit W0117, ...): the
    /// command fails where it would have warned.
    #[arg(long, global = true)]
    deny_warnings: bool,
}

#[derive(clap::Args, Clone)]
struct LibArgs {
    /// A folder of library `.spec` files (searched recursively); may be repeated.
    #[arg(long = "lib", value_name = "DIR")]
    lib: Vec<PathBuf>,
    /// Do not look for `specs/lib` in the folders above the given files, nor use the standard
    /// library built into the binary.
    #[arg(long)]
    no_default_lib: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Check spec files: parse them, build the class table, flatten every scheme and plan each
    /// of its processes (every error is shown; nothing is run).
    #[command(after_help = AFTER_HELP)]
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// List the statements whose units could not be fully checked (they read a member
        /// without a unit), and the share of statements checked.
        #[arg(long)]
        units: bool,
        #[command(flatten)]
        lib: LibArgs,
    },
    /// Print the reference of library files as Markdown: their classes, doc comments, members
    /// and relations (how `docs/components.md` is made).
    #[command(after_help = AFTER_HELP)]
    Doc {
        /// The library files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print the Rust source generated for a scheme's programs, or write a standalone solver
    /// crate for it (`--crate DIR`: its one multipole dependency the runtime crate).
    #[command(after_help = AFTER_HELP)]
    Gen {
        /// The file that holds the scheme.
        file: PathBuf,
        /// The scheme, when the file has more than one.
        #[arg(long)]
        scheme: Option<String>,
        /// Write a standalone solver crate into this folder instead of printing the module.
        #[arg(long = "crate", value_name = "DIR")]
        krate: Option<PathBuf>,
        /// How the crate depends on `multipole-runtime`: the folder of its `Cargo.toml`, or a
        /// version requirement (`0.1`); by default the runtime of the sources this program was
        /// built from, where they still are.
        #[arg(long, value_name = "PATH|VERSION")]
        runtime: Option<String>,
        #[command(flatten)]
        lib: LibArgs,
    },
    /// Export a scheme's dynamic process as an FMI 2.0 FMU (Co-Simulation and Model Exchange):
    /// its standalone solver built as a shared library with cargo, and its model description.
    #[command(after_help = AFTER_HELP)]
    Fmu {
        /// The file that holds the scheme.
        file: PathBuf,
        /// The scheme, when the file has more than one.
        #[arg(long)]
        scheme: Option<String>,
        /// The FMU to write (by default the model identifier's, `volume_discharge.fmu`).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// How the FMU's crate depends on `multipole-runtime` (as for `gen --crate`).
        #[arg(long, value_name = "PATH|VERSION")]
        runtime: Option<String>,
        /// Where the FMU's crate is written and built (by default `multipole-fmu` in the
        /// system's temporary folder; its `target` is shared by every FMU built there).
        #[arg(long, value_name = "DIR")]
        build_dir: Option<PathBuf>,
        #[command(flatten)]
        lib: LibArgs,
    },
    /// Print the flattened model of a scheme.
    #[command(after_help = AFTER_HELP)]
    Flat {
        /// The file that holds the scheme.
        file: PathBuf,
        /// The scheme, when the file has more than one.
        #[arg(long)]
        scheme: Option<String>,
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        #[command(flatten)]
        lib: LibArgs,
    },
    /// Run a scheme's processes and write their results (CSV) to a folder.
    #[command(after_help = AFTER_HELP)]
    Run {
        /// The file that holds the scheme.
        file: PathBuf,
        /// The scheme, when the file has more than one.
        #[arg(long)]
        scheme: Option<String>,
        /// Run only this process (default: every process of the scheme).
        #[arg(long, value_enum)]
        process: Option<RunProcessArg>,
        /// The folder for the results (default: a folder named after the scheme).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The integration method of the dynamic process.
        #[arg(long, value_enum)]
        method: Option<MethodArg>,
        /// The time step of the dynamic process [s].
        #[arg(long, allow_hyphen_values = true)]
        step: Option<f64>,
        /// The end time of the dynamic process [s].
        #[arg(long, allow_hyphen_values = true)]
        until: Option<f64>,
        /// The relative tolerance of the adaptive methods (bdf, dopri5; default 1e-9).
        #[arg(long, allow_hyphen_values = true)]
        rtol: Option<f64>,
        /// The absolute tolerance of the adaptive methods (default 1e-12).
        #[arg(long, allow_hyphen_values = true)]
        atol: Option<f64>,
        /// How BDF holds its Jacobian: sparse (a sparse LU over the plan's pattern: a band LU
        /// where the pattern is banded, faer's otherwise) or dense (nalgebra's LU); by default
        /// sparse, but dense for small, dense systems.
        #[arg(long, value_enum)]
        jacobian: Option<JacobianArg>,
        /// How many threads run a sweep (default: every core): the transients of a dynamic
        /// sweep, the lines of a static one (one turn of its first sweep each). The output is
        /// the same whatever the number.
        #[arg(long)]
        jobs: Option<usize>,
        /// Run one shard of a study: the sweep points whose index modulo N is K (a static
        /// sweep's lines: one turn of its first sweep each), into the shard's own folder
        /// (default `SCHEME.shard-K-of-N`); `multipole merge` joins the N shards into the
        /// output of the whole run (`docs/studies.md`).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// What runs the plan: machine code compiled when the run starts (jit), the
        /// interpreter (interp), or auto: the jit but for programs too small to gain (under 64
        /// operations) or so large that their code outgrows the caches (over 50,000), and for
        /// a run without sweeps compiled on another core while the run begins interpreted. The
        /// results are the same, bit for bit.
        #[arg(long, value_enum, default_value_t = EngineArg::Auto)]
        engine: EngineArg,
        /// Give a parameter (or an input's default, a state's initial value) another value, as an
        /// instance argument would: `--set cv.check=0`, or a scheme parameter, which moves every
        /// argument that reads it: `--set temp=60`; may be repeated.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        #[command(flatten)]
        lib: LibArgs,
    },
    /// Join the shards of a study (`run --shard K/N`, each in its folder) into exactly what the
    /// whole run writes: its CSVs, summaries and figures.
    #[command(after_help = AFTER_HELP)]
    Merge {
        /// The shards' folders, every one of the N, in any order.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The folder for the results (default: a folder named after the scheme, as `run`'s).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Synthesise and print the computation plan of a scheme.
    #[command(after_help = AFTER_HELP)]
    Plan {
        /// The file that holds the scheme.
        file: PathBuf,
        /// The scheme, when the file has more than one.
        #[arg(long)]
        scheme: Option<String>,
        /// The process to plan for (default: the scheme's static process, else its dynamic one).
        #[arg(long, value_enum)]
        process: Option<ProcessArg>,
        /// Plan for these variables (dotted names, comma-separated) instead of the process's.
        #[arg(long, value_delimiter = ',')]
        goal: Vec<String>,
        /// Compute everything that can be computed.
        #[arg(long, conflicts_with = "goal")]
        all: bool,
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        #[command(flatten)]
        lib: LibArgs,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum ProcessArg {
    Static,
    Dynamic,
    None,
}

/// The processes `run` can run (a plan for no process computes everything once, with no
/// process to run it).
#[derive(Clone, Copy, Debug, PartialEq, ValueEnum, serde::Serialize, serde::Deserialize)]
enum RunProcessArg {
    Static,
    Dynamic,
}

#[derive(Clone, Copy, Debug, PartialEq, ValueEnum, serde::Serialize, serde::Deserialize)]
enum MethodArg {
    Rk4,
    Dopri5,
    Bdf,
}

#[derive(Clone, Copy, Debug, PartialEq, ValueEnum)]
enum EngineArg {
    Jit,
    Interp,
    Auto,
}

#[derive(Clone, Copy, Debug, PartialEq, ValueEnum, serde::Serialize, serde::Deserialize)]
enum JacobianArg {
    Dense,
    Sparse,
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Text,
    Ron,
}

/// Writes to standard output; a closed pipe (`multipole plan ... | head`) ends the program
/// quietly instead of failing.
macro_rules! out {
    ($($arg:tt)*) => {
        emit(&format!($($arg)*))
    };
}

macro_rules! outln {
    ($($arg:tt)*) => {
        emit(&format!("{}\n", format!($($arg)*)))
    };
}

// After the output macros, which it uses.
mod fmu;

fn emit(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write the output: {e}");
        std::process::exit(1);
    }
}

fn main() -> ExitCode {
    heap::pretouch();
    let cli = Cli::parse();
    // The compiler walks trees recursively; give it a stack that no bounded input can exhaust.
    let worker = std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(move || run(cli));
    let result = match worker {
        Ok(handle) => handle.join(),
        Err(e) => {
            eprintln!("internal error: cannot start: {e}");
            return ExitCode::from(INTERNAL);
        }
    };
    match result {
        Ok(code) => code,
        Err(_) => {
            eprintln!(
                "internal error: multipole failed; please report it with the input that caused it"
            );
            ExitCode::from(INTERNAL)
        }
    }
}

fn run(cli: Cli) -> ExitCode {
    if cli.timings {
        timings::enable();
    }
    render::DENY_WARNINGS.store(cli.deny_warnings, std::sync::atomic::Ordering::Relaxed);
    let code = run_command(cli);
    timings::report();
    code
}

fn run_command(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Check { files, units, lib } => check(&files, units, &lib),
        Command::Doc { files } => doc(&files),
        Command::Fmu {
            file,
            scheme,
            out,
            runtime,
            build_dir,
            lib,
        } => fmu::export(
            &file,
            scheme.as_deref(),
            out.as_deref(),
            runtime.as_deref(),
            build_dir.as_deref(),
            &lib,
        ),
        Command::Gen {
            file,
            scheme,
            krate,
            runtime,
            lib,
        } => match krate {
            None => gen_source(&file, scheme.as_deref(), &lib),
            Some(dir) => gen_crate(&file, scheme.as_deref(), &dir, runtime.as_deref(), &lib),
        },
        Command::Flat {
            file,
            scheme,
            format,
            lib,
        } => flat(&file, scheme.as_deref(), format, &lib),
        Command::Run {
            file,
            scheme,
            process,
            out,
            method,
            step,
            until,
            rtol,
            atol,
            jacobian,
            jobs,
            shard,
            engine,
            set,
            lib,
        } => {
            let jobs = match jobs {
                Some(0) => {
                    eprintln!("error: `--jobs 0`: give at least 1");
                    return ExitCode::from(1);
                }
                j => j,
            };
            let shard = match shard.as_deref().map(multipole_run::Shard::parse) {
                None => None,
                Some(Ok(s)) => Some(s),
                Some(Err(msg)) => {
                    eprintln!("error: {msg}");
                    return ExitCode::from(1);
                }
            };
            let spec = run::RunSpec {
                file,
                scheme,
                process,
                method,
                step,
                until,
                rtol,
                atol,
                jacobian,
                set,
                lib: lib.lib,
                no_default_lib: lib.no_default_lib,
            };
            let engine = match engine {
                EngineArg::Jit => multipole_run::Engine::Jit(multipole_jit::compile),
                EngineArg::Interp => multipole_run::Engine::Interp,
                EngineArg::Auto => multipole_run::Engine::Auto(multipole_jit::compile),
            };
            run::run_scheme(&spec, out, jobs, shard, engine)
        }
        Command::Merge { dirs, out } => run::merge(&dirs, out),
        Command::Plan {
            file,
            scheme,
            process,
            goal,
            all,
            format,
            lib,
        } => plan(&file, scheme.as_deref(), process, &goal, all, format, &lib),
    }
}

/// Loads the files and the library, builds the class table; renders what was found.
fn load(files: &[PathBuf], lib: &LibArgs) -> Result<(load::Sources, Library, bool), ExitCode> {
    let mut sources = load::Sources::default();
    let roots = load::library_roots(files, &lib.lib, lib.no_default_lib);
    let (parsed, mut diags) = match timings::phase("read and parse", || sources.load(files, &roots))
    {
        Ok(x) => x,
        Err(msg) => {
            eprintln!("error: {msg}");
            return Err(ExitCode::from(1));
        }
    };
    let (library, more) = timings::phase("classes", || Library::new(parsed));
    diags.extend(more);
    let errors = render::emit(&sources, &diags);
    Ok((sources, library, errors))
}

/// Every source's name and text, for what embeds them; the error told when a released source
/// can no longer be read as it was parsed.
fn source_texts(sources: &load::Sources) -> Result<Vec<(String, String)>, ExitCode> {
    sources.texts().map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(1)
    })
}

fn gen_source(file: &PathBuf, scheme: Option<&str>, lib: &LibArgs) -> ExitCode {
    let (sources, model) = match load_model(file, scheme, lib) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let texts = match source_texts(&sources) {
        Ok(t) => t,
        Err(code) => return code,
    };
    match multipole_codegen::scheme_module(&texts, &model.name) {
        Ok(text) => match multipole_codegen::rustfmt_or_plain(&text) {
            Ok(text) => {
                out!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(INTERNAL)
            }
        },
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// How a generated crate names `multipole-runtime`: `--runtime` (a folder or a version), or
/// the runtime of the sources this program was built from while they are there, else the
/// version of the package registry's that matches this program.
fn runtime_dependency(runtime: Option<&str>) -> Result<String, ExitCode> {
    let built_from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../multipole-runtime");
    Ok(match runtime {
        Some(r) if Path::new(r).join("Cargo.toml").is_file() => {
            let abs = std::fs::canonicalize(r).unwrap_or_else(|_| PathBuf::from(r));
            multipole_codegen::runtime_path(&abs.display().to_string())
        }
        Some(r) if r.chars().next().is_some_and(|c| c.is_ascii_digit()) => format!("{r:?}"),
        Some(r) => {
            eprintln!("error: `--runtime {r}` is neither a folder with a Cargo.toml nor a version");
            return Err(ExitCode::from(2));
        }
        None => match std::fs::canonicalize(&built_from) {
            Ok(p) if p.join("Cargo.toml").is_file() => {
                multipole_codegen::runtime_path(&p.display().to_string())
            }
            _ => format!("{:?}", multipole_run::RUNTIME_VERSION),
        },
    })
}

/// Writes a standalone solver crate for the scheme into `dir` (see `multipole_codegen`).
fn gen_crate(
    file: &PathBuf,
    scheme: Option<&str>,
    dir: &Path,
    runtime: Option<&str>,
    lib: &LibArgs,
) -> ExitCode {
    let (sources, model) = match load_model(file, scheme, lib) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let runtime = match runtime_dependency(runtime) {
        Ok(r) => r,
        Err(code) => return code,
    };
    let name = dir
        .file_name()
        .and_then(|n| n.to_str())
        .map(|n| {
            n.chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() {
                        c.to_ascii_lowercase()
                    } else {
                        '-'
                    }
                })
                .collect::<String>()
        })
        .filter(|n| n.chars().next().is_some_and(|c| c.is_ascii_alphabetic()))
        .unwrap_or_else(|| "solver".to_string());
    let files = match source_texts(&sources) {
        Ok(t) => t,
        Err(code) => return code,
    };
    let paths: Vec<String> = files.iter().map(|(p, _)| p.clone()).collect();
    let input = multipole_codegen::CrateInput {
        name,
        runtime,
        files,
        schemes: vec![(model.name.clone(), paths)],
    };
    let files = match multipole_codegen::solver_crate(&input) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    match multipole_codegen::write_crate(dir, &files) {
        Ok(written) => {
            for w in written {
                outln!("wrote {w}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!(
                "error: the solver crate cannot be written into `{}`: {e}",
                dir.display()
            );
            ExitCode::from(1)
        }
    }
}

fn doc(files: &[PathBuf]) -> ExitCode {
    let mut sources = load::Sources::default();
    let (parsed, diags) = match sources.load(files, &load::Roots::default()) {
        Ok(x) => x,
        Err(msg) => {
            eprintln!("error: {msg}");
            return ExitCode::from(1);
        }
    };
    if render::emit(&sources, &diags) {
        return ExitCode::from(1);
    }
    let documented: Vec<(String, multipole_syntax::ast::SourceFile)> = parsed
        .into_iter()
        .map(|p| (sources.name(p.file).to_string(), p.ast))
        .collect();
    out!("{}", multipole_syntax::library_markdown(&documented));
    ExitCode::SUCCESS
}

fn check(files: &[PathBuf], units: bool, lib: &LibArgs) -> ExitCode {
    let (sources, library, mut errors) = match load(files, lib) {
        Ok(x) => x,
        Err(code) => return code,
    };
    if units {
        out!("{}", render::unit_coverage(&sources, &library.coverage));
    }
    let names: Vec<String> = sources
        .given()
        .flat_map(|id| library.schemes_in(id))
        .collect();
    let classes = library.classes().len();
    let mut library = Some(library);
    for (i, s) in names.iter().enumerate() {
        let (model, diags) = if i + 1 == names.len() {
            // The last scheme's declarations are freed as they are flattened, and planning it
            // needs neither the syntax trees nor the templates: a large scheme's tree is as
            // large as its flat model.
            let Some(mut lib) = library.take() else { break };
            timings::phase("flatten", || flatten_taking(&mut lib, s))
        } else {
            let Some(lib) = library.as_ref() else { break };
            timings::phase("flatten", || flatten(lib, s))
        };
        errors |= render::emit(&sources, &diags);
        let Some(model) = model else { continue };
        for process in PlanProcess::of(&model) {
            let opts = PlanOptions {
                process,
                goal: if process == PlanProcess::None {
                    Goal::All
                } else {
                    Goal::Process
                },
            };
            // Checked, never printed: the steps need no texts.
            let (plan, diags) = timings::phase("plan", || synthesize_without_texts(&model, &opts));
            errors |= render::emit(&sources, &diags);
            if let Some(Err(problems)) = timings::phase("verify", || plan.as_ref().map(verify)) {
                return internal_error(&problems.join("\n"));
            }
        }
    }
    if errors {
        return ExitCode::from(1);
    }
    outln!(
        "ok: {} file(s), {classes} class(es) in view, {} scheme(s) flattened",
        sources.given().count(),
        names.len()
    );
    ExitCode::SUCCESS
}

fn flat(file: &PathBuf, scheme: Option<&str>, format: Format, lib: &LibArgs) -> ExitCode {
    let (_, model) = match load_model(file, scheme, lib) {
        Ok(x) => x,
        Err(code) => return code,
    };
    match format {
        Format::Text => out!("{}", flat_text(&model)),
        Format::Ron => return print_ron(&model),
    }
    ExitCode::SUCCESS
}

#[allow(clippy::too_many_arguments)] // reason: one per command-line option
fn internal_error(what: &str) -> ExitCode {
    eprintln!("internal error: the planner made an invalid plan:\n{what}");
    ExitCode::from(INTERNAL)
}

#[allow(clippy::too_many_arguments)] // reason: one per command-line option
fn plan(
    file: &PathBuf,
    scheme: Option<&str>,
    process: Option<ProcessArg>,
    goal: &[String],
    all: bool,
    format: Format,
    lib: &LibArgs,
) -> ExitCode {
    let (sources, model) = match load_model(file, scheme, lib) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let process = match process {
        Some(ProcessArg::Static) => PlanProcess::Static,
        Some(ProcessArg::Dynamic) => PlanProcess::Dynamic,
        Some(ProcessArg::None) => PlanProcess::None,
        None => PlanProcess::of(&model)[0],
    };
    let goal = if all || (goal.is_empty() && process == PlanProcess::None) {
        Goal::All
    } else if goal.is_empty() {
        Goal::Process
    } else {
        let mut vars = Vec::new();
        let mut diags = Vec::new();
        for g in goal {
            match model.var_by_name(g) {
                Some(v) => vars.push(v),
                None => diags.push(
                    Diagnostic::new(
                        Code::UnknownGoal,
                        Span::NONE,
                        format!("no variable `{g}` in `{}`", model.name),
                    )
                    .with_note("name variables as `instance.member`; `multipole flat` lists them"),
                ),
            }
        }
        if render::emit(&sources, &diags) {
            return ExitCode::from(1);
        }
        Goal::Vars(vars)
    };
    let (plan, diags) = synthesize(&model, &PlanOptions { process, goal });
    render::emit(&sources, &diags);
    let Some(plan) = plan else {
        return ExitCode::from(1);
    };
    if let Err(problems) = verify(&plan) {
        return internal_error(&problems.join("\n"));
    }
    match format {
        Format::Text => out!("{}", plan.text(&model)),
        Format::Ron => return print_ron(&plan),
    }
    ExitCode::SUCCESS
}

/// A progress bar on standard error for runs longer than a second, when it is a terminal: a
/// thread polls the run's progress.
struct Bar {
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Bar {
    fn finish(mut self) {
        self.done.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A progress bar on standard error (a terminal only, after the first second): the fraction
/// done, the wall time, what the fraction means (`what`), and an estimate of the time left
/// only once it means something (5 % done and two seconds run).
fn progress_bar(progress: multipole_run::Progress, what: Box<dyn Fn(f64) -> String + Send>) -> Bar {
    use std::sync::atomic::Ordering;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return Bar { done, thread: None };
    }
    let stop = done.clone();
    let thread = std::thread::spawn(move || {
        let started = std::time::Instant::now();
        let mut bar: Option<indicatif::ProgressBar> = None;
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(std::time::Duration::from_millis(100));
            let elapsed = started.elapsed().as_secs_f64();
            if bar.is_none() && elapsed > 1.0 {
                let b = indicatif::ProgressBar::new(1000);
                if let Ok(style) = indicatif::ProgressStyle::with_template(
                    "{bar:30} {percent:>3}%  {elapsed}  {msg}",
                ) {
                    b.set_style(style);
                }
                bar = Some(b);
            }
            if let Some(b) = &bar {
                let f = f64::from_bits(progress.load(Ordering::Relaxed)).clamp(0.0, 1.0);
                b.set_position((f * 1000.0) as u64);
                b.set_message(bar_message(&what(f), f, elapsed));
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
    });
    Bar {
        done,
        thread: Some(thread),
    }
}

/// The bar's text: what the fraction `f` done means, and the time left once the estimate
/// means something (5 % done and two seconds run; before that it would be noise).
fn bar_message(what: &str, f: f64, elapsed: f64) -> String {
    if f >= 0.05 && elapsed >= 2.0 {
        let left = elapsed * (1.0 - f) / f;
        format!("{what}, about {} left", human_seconds(left))
    } else {
        what.to_string()
    }
}

/// `42 s`, `3 min 5 s`, `2 h 10 min`.
fn human_seconds(s: f64) -> String {
    let s = s.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, (s % 3600) / 60),
    }
}

/// Loads a file and the library and flattens its scheme, rendering every diagnostic.
fn load_model(
    file: &PathBuf,
    scheme: Option<&str>,
    lib: &LibArgs,
) -> Result<(load::Sources, FlatModel), ExitCode> {
    let (sources, library, errors) = load(std::slice::from_ref(file), lib)?;
    if errors {
        return Err(ExitCode::from(1));
    }
    match flatten_one(&sources, library, scheme) {
        Some(model) => Ok((sources, model)),
        None => Err(ExitCode::from(1)),
    }
}

/// Prints data as RON.
fn print_ron(value: &impl serde::Serialize) -> ExitCode {
    match ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default()) {
        Ok(text) => {
            outln!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("internal error: {e}");
            ExitCode::from(INTERNAL)
        }
    }
}

/// Flattens the scheme asked for, or the only scheme of the given file; the library is not
/// needed afterwards, and the scheme's declarations are freed as they are flattened.
fn flatten_one(
    sources: &load::Sources,
    mut library: Library,
    scheme: Option<&str>,
) -> Option<FlatModel> {
    let in_file: Vec<String> = sources
        .given()
        .flat_map(|id| library.schemes_in(id))
        .collect();
    let name = match scheme {
        Some(s) => s.to_string(),
        None => match in_file.as_slice() {
            [one] => one.clone(),
            [] => {
                eprintln!("error: the file declares no scheme");
                return None;
            }
            many => {
                eprintln!(
                    "error: the file declares {} schemes; choose one with --scheme: {}",
                    many.len(),
                    many.join(", ")
                );
                return None;
            }
        },
    };
    let (model, diags) = timings::phase("flatten", || flatten_taking(&mut library, &name));
    drop(library);
    render::emit(sources, &diags);
    model
}

#[cfg(test)]
mod tests {
    use super::{bar_message, human_seconds};

    #[test]
    fn the_progress_estimate_shows_only_once_it_means_something() {
        let what = "t = 0.1000 s of 3 s simulated";
        // Too early: under 5 % done, or under two seconds run.
        assert_eq!(bar_message(what, 0.01, 10.0), what);
        assert_eq!(bar_message(what, 0.5, 1.0), what);
        // A quarter done in 10 s: 30 s left.
        assert_eq!(
            bar_message(what, 0.25, 10.0),
            format!("{what}, about 30 s left")
        );
        assert_eq!(human_seconds(185.0), "3 min 5 s");
        assert_eq!(human_seconds(7800.0), "2 h 10 min");
    }
}
