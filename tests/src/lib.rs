//! Helpers of the data-driven tests: finding case files, running the front end on them, and
//! reading the expectations written in them.

pub mod eval;
pub mod generate;

use std::path::{Path, PathBuf};

use multipole_model::{FlatModel, Library, ParsedFile, flatten};
use multipole_plan::{Goal, Plan, PlanOptions, PlanProcess, synthesize, verify};
use multipole_syntax::{Diagnostic, FileId, parse_file};

/// The repository's root folder.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Every `.spec` file under `dir`, sorted.
pub fn spec_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    collect(dir, &mut out);
    out.sort();
    out
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "spec") {
            out.push(p);
        }
    }
}

/// The component library's files, as (path, text).
pub fn library() -> Vec<(String, String)> {
    spec_files(&repo_root().join("specs").join("lib"))
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            (p.display().to_string(), text)
        })
        .collect()
}

/// The `.spec` texts a solver of a scheme's file embeds: the file (`spec`, under the root)
/// and the library files it imports, each by its path under the root.
pub fn scheme_files(spec: &str) -> Vec<(String, String)> {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join(spec)).unwrap();
    let lib: Vec<(String, String)> = spec_files(&root.join("specs").join("lib"))
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&root).unwrap_or(&p).display().to_string();
            (rel, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    let mut own = vec![(spec.to_string(), text.clone())];
    own.extend(multipole_codegen::imported(&text, &lib));
    own
}

/// The bundle (what a standalone solver holds) of `scheme` in the file `spec`.
pub fn bundle_of(spec: &str, scheme: &str) -> multipole_runtime::Bundle {
    multipole_codegen::bundle(&scheme_files(spec), scheme).unwrap()
}

/// What the front end made of some files.
#[derive(Debug)]
pub struct Checked {
    pub diags: Vec<Diagnostic>,
    pub models: Vec<FlatModel>,
    /// The plans of every process of every model (compute-all for a model without a process),
    /// each checked by `verify`.
    pub plans: Vec<Plan>,
}

/// Plans every process of `model`, as `multipole check` does; panics when a plan fails
/// `verify`, which is a planner bug.
pub fn plan_all(model: &FlatModel, diags: &mut Vec<Diagnostic>) -> Vec<Plan> {
    let mut plans = Vec::new();
    for process in PlanProcess::of(model) {
        let goal = if process == PlanProcess::None {
            Goal::All
        } else {
            Goal::Process
        };
        let (plan, d) = synthesize(model, &PlanOptions { process, goal });
        diags.extend(d);
        if let Some(plan) = plan {
            if let Err(problems) = verify(&plan) {
                panic!(
                    "invalid plan for {}:\n{}\n{}",
                    model.name,
                    problems.join("\n"),
                    plan.text(model)
                );
            }
            plans.push(plan);
        }
    }
    plans
}

/// Parses `sources` (file ids in order), builds the class table and flattens every scheme of
/// the first `given` files, as `multipole check` does.
pub fn check(sources: &[(String, String)], given: usize) -> Checked {
    let mut parsed = Vec::new();
    let mut diags = Vec::new();
    for (i, (_, text)) in sources.iter().enumerate() {
        let (ast, d) = parse_file(FileId(i as u32), text);
        diags.extend(d);
        if let Some(ast) = ast {
            parsed.push(ParsedFile {
                file: FileId(i as u32),
                ast,
            });
        }
    }
    let (lib, d) = Library::new(parsed);
    diags.extend(d);
    let mut models = Vec::new();
    let mut plans = Vec::new();
    for i in 0..given {
        for s in lib.schemes_in(FileId(i as u32)) {
            let (m, d) = flatten(&lib, &s);
            diags.extend(d);
            if let Some(m) = m {
                plans.extend(plan_all(&m, &mut diags));
                models.push(m);
            }
        }
    }
    Checked {
        diags,
        models,
        plans,
    }
}

/// Checks one text alone (no library).
pub fn check_text(text: &str) -> Checked {
    check(&[("input.spec".to_string(), text.to_string())], 1)
}

/// Checks a file with the component library beside it.
/// The files it loads (`use "other.spec";`) are read too, as the command line reads them.
pub fn check_with_library(path: &Path) -> Checked {
    let (sources, missing) = with_library(path);
    let mut checked = check(&sources, 1);
    checked.diags.extend(missing);
    checked
}

/// A file, the files it loads (`use "other.spec";`, each once, as the command line reads them)
/// and the component library: the sources to check, the given file first; and the diagnostics
/// of the files not found.
pub fn with_library(path: &Path) -> (Vec<(String, String)>, Vec<multipole_syntax::Diagnostic>) {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut sources = vec![(path.display().to_string(), text)];
    let mut seen: Vec<Option<std::path::PathBuf>> = vec![path.canonicalize().ok()];
    let mut missing = Vec::new();
    let mut next = 0;
    while next < sources.len() {
        let file = Path::new(&sources[next].0).to_path_buf();
        let (ast, _) = parse_file(FileId(next as u32), &sources[next].1);
        next += 1;
        let Some(ast) = ast else { continue };
        let dir = file.parent().unwrap_or(Path::new("."));
        for u in multipole_model::file_uses(&ast) {
            let other = dir.join(&u.path);
            match std::fs::read_to_string(&other) {
                Ok(text) => {
                    let canon = other.canonicalize().ok();
                    if !seen.contains(&canon) {
                        seen.push(canon);
                        sources.push((other.display().to_string(), text));
                    }
                }
                Err(e) => missing.push(multipole_model::file_not_found(u, &other, &e)),
            }
        }
    }
    sources.extend(
        library()
            .into_iter()
            .filter(|(p, _)| !seen.contains(&Path::new(p).canonicalize().ok())),
    );
    (sources, missing)
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// An expectation written in an error case: `// error[E0101]: 4:8` or `// warning[W0117]: 4:13`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Expected {
    pub code: String,
    pub line: usize,
    pub col: usize,
}

/// The expectations at the top of a case file.
pub fn expectations(text: &str) -> Vec<Expected> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        let Some(rest) = line
            .strip_prefix("// error[")
            .or_else(|| line.strip_prefix("// warning["))
        else {
            continue;
        };
        let Some((code, pos)) = rest.split_once("]:") else {
            continue;
        };
        let Some((l, c)) = pos.trim().split_once(':') else {
            continue;
        };
        if let (Ok(l), Ok(c)) = (l.parse(), c.parse()) {
            out.push(Expected {
                code: code.to_string(),
                line: l,
                col: c,
            });
        }
    }
    out
}

/// The model and plan of `scheme` (its name or the end of it) in the file at `path`, with the
/// library; panics on any diagnostic.
pub fn load_scheme(path: &Path, scheme: &str, process: PlanProcess) -> (FlatModel, Plan) {
    let (sources, missing) = with_library(path);
    assert!(missing.is_empty(), "{missing:#?}");
    let c = check(&sources, 1);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let model = c
        .models
        .into_iter()
        .find(|m| m.name.ends_with(scheme))
        .unwrap_or_else(|| panic!("no scheme {scheme}"));
    let (plan, diags) = synthesize(
        &model,
        &PlanOptions {
            process,
            goal: Goal::Process,
        },
    );
    assert!(diags.is_empty(), "{diags:#?}");
    (model, plan.unwrap())
}

/// A path for an output file in this test process's own folder, made empty when the process
/// first asks for one.
///
/// The folders are in the build's own scratch folder (`target/tmp`, where cargo points the
/// integration tests' `CARGO_TARGET_TMPDIR`), under `run-tests`, so a clean checkout or
/// `cargo clean` starts without them, and those untouched for more than an hour are removed as
/// a new one is made: a run of the whole suite writes about 11 MB, which in the system's
/// temporary folder had grown to 4.9 GB over 439 runs.
pub fn out_path(name: &str) -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().ok();
        // The test binary is `target/<profile>/deps/<name>-<hash>`.
        let root = exe
            .as_deref()
            .and_then(|e| e.ancestors().nth(3))
            .map_or_else(std::env::temp_dir, |target| target.join("tmp"))
            .join("run-tests");
        if let Ok(entries) = std::fs::read_dir(&root) {
            let hour = std::time::Duration::from_secs(3600);
            for e in entries.flatten() {
                let old = e
                    .metadata()
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| t.elapsed().is_ok_and(|age| age > hour));
                if old {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        // A folder of this process's id is an ended process's: no file of it is this run's.
        let dir = root.join(std::process::id().to_string());
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    })
    .join(name)
}

/// A CSV as a header and rows of numbers.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// The column of the variable `name` in a CSV header (`pv.p1` for `pv.p1 [Pa]`).
pub fn column(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h.split(' ').next() == Some(name))
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// A CSV read back, its columns found by the variable's name (the header less its unit).
#[derive(Clone, Debug)]
pub struct Table {
    pub head: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: &Path) -> Table {
        let (head, rows) = read_csv(path);
        Table { head, rows }
    }

    /// The static process of `scheme` in the run case `tests/cases/run/<case>`, run and read
    /// back.
    pub fn of_static_case(case: &str, scheme: &str) -> Table {
        let path = repo_root().join("tests/cases/run").join(case);
        let (model, plan) = load_scheme(&path, scheme, PlanProcess::Static);
        let csv = out_path(&format!("{case}.csv"));
        multipole_run::run_static(&model, &plan, &csv).unwrap_or_else(|e| panic!("{case}: {e}"));
        Table::read(&csv)
    }

    /// The column of `name` (`pv.p1` for the header `pv.p1 [Pa]`).
    pub fn col(&self, name: &str) -> usize {
        column(&self.head, name)
    }

    /// `name` in the last row.
    pub fn last(&self, name: &str) -> f64 {
        self.rows.last().expect("a row")[self.col(name)]
    }

    /// `name` against the first column (the time of a transient).
    pub fn series(&self, name: &str) -> Vec<(f64, f64)> {
        let j = self.col(name);
        self.rows.iter().map(|r| (r[0], r[j])).collect()
    }

    /// `name` in the row whose first column is `t` (within 1e-9).
    pub fn at(&self, t: f64, name: &str) -> f64 {
        let j = self.col(name);
        self.rows
            .iter()
            .find(|r| (r[0] - t).abs() < 1e-9)
            .map(|r| r[j])
            .unwrap_or_else(|| panic!("no row at {t}"))
    }
}

/// Writes `section` between the `<!-- table -->` and `<!-- end table -->` markers of the
/// document `doc` (relative to the repository) when `UPDATE_DOCS` is set, and otherwise
/// checks that the document already holds it; `test` names the test that refreshes it.
pub fn refresh_doc_section(doc: &str, section: &str, test: &str) {
    refresh_doc_part(doc, "table", section, test);
}

/// [`refresh_doc_section`] between the markers `<!-- {tag} -->` and `<!-- end {tag} -->`.
pub fn refresh_doc_part(doc: &str, tag: &str, section: &str, test: &str) {
    let path = repo_root().join(doc);
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let (start, end) = (format!("<!-- {tag} -->\n"), format!("<!-- end {tag} -->"));
    let (Some(a), Some(b)) = (text.find(&start), text.find(&end)) else {
        panic!("{doc} has no `{tag}` markers");
    };
    let fresh = format!("{}{start}{section}{}", &text[..a], &text[b..]);
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&path, fresh).unwrap();
    } else {
        assert!(
            text == fresh,
            "{doc} is stale: run `UPDATE_DOCS=1 cargo test -p multipole-tests --test {test}`\n{section}"
        );
    }
}

/// A plan as RON for a snapshot, every variable id written as its name (`VarId("pv.p1")`), so
/// that a change that only renumbers the variables (a parameter added to a class) does not
/// show, and one that changes what is computed from what reads by name.
pub fn plan_ron(plan: &Plan) -> String {
    let config = ron::ser::PrettyConfig::new().struct_names(true);
    let text = ron::ser::to_string_pretty(plan, config).expect("a plan serializes");
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(i) = rest.find("VarId(") {
        out.push_str(&rest[..i + 6]);
        rest = &rest[i + 6..];
        let end = rest.find(')').unwrap_or(rest.len());
        match rest[..end].parse::<u32>() {
            Ok(n) => out.push_str(&format!("{:?}", plan.name(multipole_model::VarId(n)))),
            Err(_) => out.push_str(&rest[..end]),
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// A static plan run once by the interpreter (`multipole_run`'s program and machine, with its
/// loop solvers): every variable's value, by `VarId`.
pub fn run_machine(model: &FlatModel, plan: &Plan) -> Result<Vec<f64>, String> {
    let prog = multipole_run::program::compile(model, plan);
    let mut m = multipole_run::Machine::new(&prog, &multipole_run::initial_values(model));
    m.run_setup().map_err(|e| format!("{e:?}"))?;
    m.run_main().map_err(|e| format!("{e:?}"))?;
    Ok(prog.rep.iter().map(|&s| m.slots[s as usize]).collect())
}

/// The closed form of `tests/cases/run/relief.spec`'s sawtooth at time `t`: the pressure and
/// whether the valve is open. A volume `C` is filled at `Qin` from 0 Pa (a ramp of `Qin / C`)
/// until `pon`, then drained through the open valve's `R` (an exponential towards `Qin R`
/// with time constant `R C`) until `poff`, and so on. The period is
/// `R C ln((pon - Qin R) / (poff - Qin R)) + (pon - poff) C / Qin`.
pub fn relief_sawtooth(t: f64) -> (f64, bool) {
    let (c, q, pon, poff, r): (f64, f64, f64, f64, f64) = (1e-12, 1e-4, 2e5, 1.5e5, 1e9);
    let (tau, rate, pinf) = (r * c, q / c, q * r);
    let fill = pon / rate;
    let open = tau * ((pon - pinf) / (poff - pinf)).ln();
    let period = open + (pon - poff) / rate;
    if t <= fill {
        return (t * rate, false);
    }
    let u = (t - fill) % period;
    if u <= open {
        (pinf + (pon - pinf) * (-u / tau).exp(), true)
    } else {
        (poff + (u - open) * rate, false)
    }
}
