//! `multipole run` and `multipole merge`: a scheme's processes run whole, or one shard of a
//! study (`--shard K/N`), and the shards joined into what the whole run writes.
//!
//! A shard's folder holds `shard.ron`, the run's command (the file, the scheme, the options,
//! every `--set`), so that `merge` rebuilds the same model without being told again, and a
//! `.shard.ron` file per process with what its points computed (`multipole_run::shard_path`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use multipole_model::FlatModel;
use multipole_plan::{Goal, Plan, PlanOptions, PlanProcess, synthesize_without_texts, verify};
use serde::{Deserialize, Serialize};

use crate::{JacobianArg, LibArgs, MethodArg, RunProcessArg, emit, render, timings};

/// What a run is of: the command line's file, scheme and settings (not where it writes, nor
/// on how many threads).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct RunSpec {
    pub file: PathBuf,
    pub scheme: Option<String>,
    pub process: Option<RunProcessArg>,
    pub method: Option<MethodArg>,
    pub step: Option<f64>,
    pub until: Option<f64>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub jacobian: Option<JacobianArg>,
    pub set: Vec<String>,
    pub lib: Vec<PathBuf>,
    pub no_default_lib: bool,
}

impl RunSpec {
    fn options(&self, jobs: Option<usize>, shard: Option<multipole_run::Shard>) -> Options {
        Options {
            method: self.method.map(|m| match m {
                MethodArg::Rk4 => multipole_model::process::Method::Rk4,
                MethodArg::Dopri5 => multipole_model::process::Method::Dopri5,
                MethodArg::Bdf => multipole_model::process::Method::Bdf,
            }),
            step: self.step,
            until: self.until,
            rtol: self.rtol,
            atol: self.atol,
            jacobian: self.jacobian.map(|j| match j {
                JacobianArg::Dense => multipole_run::Jacobian::Dense,
                JacobianArg::Sparse => multipole_run::Jacobian::Sparse,
            }),
            jobs,
            shard,
            ..Options::default()
        }
    }

    /// The same run with its paths absolute: what a shard keeps, so that merge finds the files
    /// from any folder.
    fn absolute(&self) -> RunSpec {
        let abs = |p: &PathBuf| std::path::absolute(p).unwrap_or_else(|_| p.clone());
        RunSpec {
            file: abs(&self.file),
            lib: self.lib.iter().map(abs).collect(),
            ..self.clone()
        }
    }
}

type Options = multipole_run::DynamicOptions;

/// What a shard's folder says of it.
#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    /// What shard, of how many.
    shard: multipole_run::Shard,
    /// What was run.
    run: RunSpec,
}

/// The name of a shard's manifest in its folder.
const MANIFEST: &str = "shard.ron";

/// The model of a run, its `--set`s applied, and the processes it runs.
fn model_of(
    spec: &RunSpec,
) -> Result<(crate::load::Sources, FlatModel, Vec<PlanProcess>), ExitCode> {
    let lib = LibArgs {
        lib: spec.lib.clone(),
        no_default_lib: spec.no_default_lib,
    };
    let (sources, mut model) = crate::load_model(&spec.file, spec.scheme.as_deref(), &lib)?;
    for item in &spec.set {
        let parsed = item
            .split_once('=')
            .map(|(n, v)| (n.trim(), v.trim().parse::<f64>()));
        let result = match &parsed {
            Some((name, Ok(value))) => model.set(name, *value),
            Some((_, Err(_))) | None => Err(format!(
                "`--set {item}` is not `name=number` (for example `--set cv.check=0`)"
            )),
        };
        if let Err(msg) = result {
            eprintln!("error: {msg}");
            return Err(ExitCode::from(1));
        }
        if let Some((name, _)) = parsed {
            for by in model.overridden(name) {
                eprintln!("warning: `--set {item}` does not reach where {by}");
            }
        }
    }
    let processes: Vec<PlanProcess> = match spec.process {
        Some(RunProcessArg::Static) => vec![PlanProcess::Static],
        Some(RunProcessArg::Dynamic) => vec![PlanProcess::Dynamic],
        None => PlanProcess::of(&model)
            .into_iter()
            .filter(|p| *p != PlanProcess::None)
            .collect(),
    };
    if processes.is_empty() {
        eprintln!(
            "error: `{}` has no process to run; add a `static` or `dynamic` block",
            model.name
        );
        return Err(ExitCode::from(1));
    }
    Ok((sources, model, processes))
}

/// The plan of one process, verified.
fn plan_of(
    sources: &crate::load::Sources,
    model: &FlatModel,
    process: PlanProcess,
) -> Result<Plan, ExitCode> {
    // Run, never printed: the steps need no texts.
    let (plan, diags) = timings::phase("plan", || {
        synthesize_without_texts(
            model,
            &PlanOptions {
                process,
                goal: Goal::Process,
            },
        )
    });
    render::emit(sources, &diags);
    let Some(plan) = plan else {
        return Err(ExitCode::from(1));
    };
    if let Err(problems) = timings::phase("verify", || verify(&plan)) {
        return Err(crate::internal_error(&problems.join("\n")));
    }
    Ok(plan)
}

/// The folder named after the scheme: where a run writes by default.
fn default_dir(model: &FlatModel) -> PathBuf {
    PathBuf::from(model.name.rsplit('.').next().unwrap_or(&model.name))
}

fn create(dir: &Path) -> Result<(), ExitCode> {
    std::fs::create_dir_all(dir).map_err(|e| {
        eprintln!("error: cannot create `{}`: {e}", dir.display());
        ExitCode::from(1)
    })
}

/// The CSV of a process in `dir`.
fn csv_of(dir: &Path, process: PlanProcess) -> PathBuf {
    match process {
        PlanProcess::Static => dir.join("static.csv"),
        _ => dir.join("dynamic.csv"),
    }
}

/// `multipole run`: every process of the scheme, or one shard of each.
pub(crate) fn run_scheme(
    spec: &RunSpec,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    shard: Option<multipole_run::Shard>,
    engine: multipole_run::Engine,
) -> ExitCode {
    let (sources, model, processes) = match model_of(spec) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let mut opts = spec.options(jobs, shard);
    opts.engine = engine;
    let dir = out.unwrap_or_else(|| match shard {
        None => default_dir(&model),
        Some(s) => {
            let mut name = default_dir(&model).into_os_string();
            name.push(format!(".shard-{}-of-{}", s.index, s.count));
            PathBuf::from(name)
        }
    });
    if let Err(code) = create(&dir) {
        return code;
    }
    if let Some(shard) = shard {
        let manifest = Manifest {
            shard,
            run: spec.absolute(),
        };
        let path = dir.join(MANIFEST);
        let written = ron::ser::to_string_pretty(&manifest, ron::ser::PrettyConfig::default())
            .map_err(std::io::Error::other)
            .and_then(|text| std::fs::write(&path, text));
        if let Err(e) = written {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            return ExitCode::from(1);
        }
    }
    for process in processes {
        let plan = match plan_of(&sources, &model, process) {
            Ok(plan) => plan,
            Err(code) => return code,
        };
        crate::heap::running();
        let started = std::time::Instant::now();
        let progress = multipole_run::Progress::default();
        let bar = crate::progress_bar(progress.clone(), progress_text(&model, process, &opts));
        let csv = csv_of(&dir, process);
        // A shard's results are in its file; the CSV is merge's.
        let name = match shard {
            None => csv.clone(),
            Some(_) => multipole_run::shard_path(&csv),
        };
        let before = modified(&name);
        let result = timings::phase("run", || match process {
            PlanProcess::Static => {
                let o = multipole_run::StaticOptions {
                    progress: Some(progress),
                    native: None,
                    jobs,
                    shard,
                    engine: opts.engine,
                };
                multipole_run::run_static_opts(&model, &plan, &csv, &o)
            }
            _ => {
                let mut o = opts.clone();
                o.progress = Some(progress);
                multipole_run::run_dynamic(&model, &plan, &csv, &o)
            }
        });
        bar.finish();
        let wrote = modified(&name).is_some_and(|at| before != Some(at));
        if let Err(code) = report(&sources, &model, &plan, &name, started, result, wrote) {
            return code;
        }
    }
    ExitCode::SUCCESS
}

/// What the progress bar's fraction means: sweep points, or simulated time.
fn progress_text(
    model: &FlatModel,
    process: PlanProcess,
    opts: &Options,
) -> Box<dyn Fn(f64) -> String + Send> {
    let (points, what) = match process {
        PlanProcess::Static => (
            model
                .static_process
                .as_ref()
                .map_or(1, |s| multipole_model::process::sweep_points(&s.sweeps)),
            "point",
        ),
        _ => (
            model
                .dynamic_process
                .as_ref()
                .map_or(1, |d| multipole_model::process::sweep_points(&d.sweeps)),
            "transient",
        ),
    };
    // A shard runs about one in N.
    let points = match opts.shard {
        Some(s) => points.div_ceil(s.count),
        None => points,
    };
    if process == PlanProcess::Static || points > 1 {
        return Box::new(move |f| {
            format!(
                "{what} {} of {points}",
                ((f * points as f64) as usize).min(points)
            )
        });
    }
    let until = opts
        .until
        .or(model.dynamic_process.as_ref().map(|d| d.until))
        .unwrap_or(1.0);
    Box::new(move |f| format!("t = {:.4} s of {until} s simulated", f * until))
}

/// When `path` was last written, if it is there.
fn modified(path: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// Prints what a run (or a merge) wrote, and its failures; `Err` with the exit code when it
/// failed or some of its points did. `wrote`: whether the command wrote `name`, so that after a
/// failure it holds the rows computed before it (a run that started does; a run whose settings
/// were refused, or a merge that fails, wrote nothing, and a file there is an earlier run's).
fn report(
    sources: &crate::load::Sources,
    model: &FlatModel,
    plan: &Plan,
    name: &Path,
    started: std::time::Instant,
    result: Result<multipole_run::RunSummary, multipole_run::RunError>,
    wrote: bool,
) -> Result<(), ExitCode> {
    let say = |text: String| emit(&format!("{text}\n"));
    match result {
        Ok(summary) => {
            say(format!(
                "{}: {} rows in {:.3} s",
                name.display(),
                summary.rows,
                started.elapsed().as_secs_f64()
            ));
            if let Some(s) = &summary.summary {
                say(format!("    summary {}", s.display()));
            }
            for p in &summary.plots {
                say(format!("    plot {}", p.display()));
            }
            if summary.engine.contains("failed") {
                eprintln!("warning: {}", summary.engine);
            } else if !summary.engine.is_empty() {
                say(format!("    engine: {}", summary.engine));
            }
            if let Some(i) = summary.integrator {
                let factorised = match i.factorisations {
                    0 => String::new(),
                    1 => ", 1 factorisation of the Newton matrix".to_string(),
                    n => format!(", {n} factorisations of the Newton matrix"),
                };
                say(format!(
                    "    {} steps, {} evaluations of the derivatives{factorised}",
                    i.steps, i.evaluations
                ));
            }
            for (id, mean, most, solves) in &summary.iterations {
                say(format!(
                    "    block {id}: {solves} solves, {mean:.2} iterations on average, {most} at most"
                ));
            }
            if !summary.failed.is_empty() {
                for f in &summary.failed {
                    let d = render::run_failure(model, plan, &f.error)
                        .with_note(format!("{}; the other points ran", f.at));
                    render::emit(sources, &[d]);
                }
                eprintln!(
                    "error: {} of the sweep's points failed; each is marked in `{}` by a row of NaN",
                    summary.failed.len(),
                    name.display()
                );
                return Err(ExitCode::from(1));
            }
            Ok(())
        }
        Err(e) => {
            render::emit(sources, &[render::run_failure(model, plan, &e)]);
            if wrote {
                eprintln!(
                    "note: the rows computed before the failure are in `{}`",
                    name.display()
                );
            }
            Err(ExitCode::from(1))
        }
    }
}

/// `multipole merge`: the shards in `dirs` joined into what the whole run writes.
pub(crate) fn merge(dirs: &[PathBuf], out: Option<PathBuf>) -> ExitCode {
    let mut manifests: Vec<(PathBuf, Manifest)> = Vec::new();
    for dir in dirs {
        let path = dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) => {
                eprintln!(
                    "error: `{}` is not a shard's folder: cannot read `{}`: {e}",
                    dir.display(),
                    path.display()
                );
                return ExitCode::from(1);
            }
        };
        match ron::from_str::<Manifest>(&text) {
            Ok(m) => manifests.push((dir.clone(), m)),
            Err(e) => {
                eprintln!("error: `{}` is not a shard's manifest: {e}", path.display());
                return ExitCode::from(1);
            }
        }
    }
    let Some((first_dir, first)) = manifests.first() else {
        eprintln!("error: no shard to merge");
        return ExitCode::from(1);
    };
    for (dir, m) in &manifests[1..] {
        if m.run != first.run {
            eprintln!(
                "error: `{}` is a shard of another run than `{}` (another file, scheme, option or `--set`)",
                dir.display(),
                first_dir.display()
            );
            return ExitCode::from(1);
        }
    }
    let spec = &first.run;
    let (sources, model, processes) = match model_of(spec) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let dir = out.unwrap_or_else(|| default_dir(&model));
    if let Err(code) = create(&dir) {
        return code;
    }
    let opts = spec.options(None, None);
    for process in processes {
        let plan = match plan_of(&sources, &model, process) {
            Ok(plan) => plan,
            Err(code) => return code,
        };
        let started = std::time::Instant::now();
        let csv = csv_of(&dir, process);
        let shards: Vec<PathBuf> = manifests
            .iter()
            .map(|(d, _)| multipole_run::shard_path(&csv_of(d, process)))
            .collect();
        let result = timings::phase("merge", || match process {
            PlanProcess::Static => multipole_run::merge_static(&model, &plan, &csv, &shards),
            _ => multipole_run::merge_dynamic(&model, &plan, &csv, &opts, &shards),
        });
        if let Err(code) = report(&sources, &model, &plan, &csv, started, result, false) {
            return code;
        }
    }
    ExitCode::SUCCESS
}
