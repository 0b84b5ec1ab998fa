//! What a generated solver runs on: the scheme's plans made again from the `.spec` files it
//! embeds (the same front end as `multipole run`, so the same program), and the interpreter's
//! Process managers with the generated code in place of the interpreter.

use std::path::Path;

use multipole_model::{FlatModel, Library, ParsedFile, flatten};
use multipole_plan::{Goal, Plan, PlanOptions, PlanProcess, synthesize, verify};
use multipole_run::{DynamicOptions, Native, RunError, RunSummary, run_dynamic, run_static_native};
use multipole_syntax::{Diagnostic, FileId, Severity, parse_file};

/// The errors among `diags` (warnings never stop a solver that `multipole run` runs), every
/// one, as text; `None` when there are none.
fn errors(diags: &[Diagnostic], path: Option<&str>) -> Option<String> {
    let text: Vec<String> = diags
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| match path {
            Some(p) => format!("{p}: {}", d.message),
            None => d.message.clone(),
        })
        .collect();
    (!text.is_empty()).then(|| text.join("\n"))
}

/// The flat model of `scheme` (its name, or the end of its qualified name) from `files`, and
/// the plans of its static and dynamic processes.
pub fn load<S: AsRef<str>>(
    files: &[(S, S)],
    scheme: &str,
) -> Result<(FlatModel, Option<Plan>, Option<Plan>), String> {
    let mut parsed = Vec::new();
    for (i, (path, text)) in files.iter().enumerate() {
        let (ast, diags) = parse_file(FileId(i as u32), text.as_ref());
        if let Some(e) = errors(&diags, Some(path.as_ref())) {
            return Err(e);
        }
        if let Some(ast) = ast {
            parsed.push(ParsedFile {
                file: FileId(i as u32),
                ast,
            });
        }
    }
    let (library, diags) = Library::new(parsed);
    if let Some(e) = errors(&diags, None) {
        return Err(e);
    }
    let qualified = (0..files.len())
        .flat_map(|i| library.schemes_in(FileId(i as u32)))
        .find(|q| q == scheme || q.ends_with(&format!(".{scheme}")))
        .ok_or_else(|| format!("no scheme `{scheme}`"))?;
    let (model, diags) = flatten(&library, &qualified);
    let model = match (model, errors(&diags, None)) {
        (Some(m), None) => m,
        (_, Some(e)) => return Err(e),
        (None, None) => return Err(format!("`{scheme}` cannot be flattened")),
    };
    let (statics, dynamic) = plans(&model, scheme)?;
    Ok((model, statics, dynamic))
}

/// The plans of `model`'s static and dynamic processes, each verified.
fn plans(model: &FlatModel, scheme: &str) -> Result<(Option<Plan>, Option<Plan>), String> {
    let plan = |process: PlanProcess| -> Result<Plan, String> {
        let (plan, diags) = synthesize(
            model,
            &PlanOptions {
                process,
                goal: Goal::Process,
            },
        );
        match (plan, errors(&diags, None)) {
            (Some(p), None) => match verify(&p) {
                Ok(()) => Ok(p),
                Err(problems) => Err(format!(
                    "internal error: the planner made an invalid plan: {}",
                    problems.join("; ")
                )),
            },
            (_, Some(e)) => Err(e),
            (None, None) => Err(format!("no plan for `{scheme}`")),
        }
    };
    let statics = model
        .static_process
        .is_some()
        .then(|| plan(PlanProcess::Static))
        .transpose()?;
    let dynamic = model
        .dynamic_process
        .is_some()
        .then(|| plan(PlanProcess::Dynamic))
        .transpose()?;
    Ok((statics, dynamic))
}

/// A scheme ready to run with its generated code: set parameters, run its processes.
#[derive(Debug)]
pub struct Solver {
    pub model: FlatModel,
    statics: Option<Plan>,
    dynamic: Option<Plan>,
    static_native: Option<Native>,
    dynamic_native: Option<Native>,
}

impl Solver {
    /// The solver of `scheme` in `files`, with the generated code of its plans.
    pub fn new(
        files: &[(&str, &str)],
        scheme: &str,
        static_native: Option<Native>,
        dynamic_native: Option<Native>,
    ) -> Result<Solver, String> {
        let (model, statics, dynamic) = load(files, scheme)?;
        Ok(Solver {
            model,
            statics,
            dynamic,
            static_native,
            dynamic_native,
        })
    }

    /// The value of a parameter (or an input's default, a state's initial value) by its
    /// dotted name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let v = self.model.var_by_name(name)?;
        self.model.vars[v.index()].value
    }

    /// Sets a parameter (or an input's default, a state's initial value) by its dotted name,
    /// as `multipole run --set` does: the same checks (finite values, settable kinds only) and
    /// the same effect (a derived parameter set keeps the value given, not its definition).
    /// Setting a derived parameter changes the plans (the value is given, no longer computed):
    /// they are made again, and run interpreted, since the generated code is that of the old
    /// plans.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let defined = self
            .model
            .var_by_name(name)
            .is_some_and(|v| self.model.vars[v.index()].definition.is_some());
        self.model.set(name, value)?;
        if defined {
            (self.statics, self.dynamic) = plans(&self.model, &self.model.name)?;
            self.static_native = None;
            self.dynamic_native = None;
        }
        Ok(())
    }

    /// Runs the static process, writing `csv` (and its plots beside it).
    pub fn run_static(&self, csv: &Path) -> Result<RunSummary, RunError> {
        let plan = self.statics.as_ref().ok_or_else(|| {
            RunError::Setup(format!("`{}` has no static process", self.model.name))
        })?;
        run_static_native(&self.model, plan, csv, None, self.static_native)
    }

    /// Runs the dynamic process, writing `csv` (and its plots beside it).
    pub fn run_dynamic(&self, csv: &Path, opts: DynamicOptions) -> Result<RunSummary, RunError> {
        let plan = self.dynamic.as_ref().ok_or_else(|| {
            RunError::Setup(format!("`{}` has no dynamic process", self.model.name))
        })?;
        let opts = DynamicOptions {
            native: self.dynamic_native,
            ..opts
        };
        run_dynamic(&self.model, plan, csv, &opts)
    }

    /// Runs every process into `dir` (`static.csv`, `dynamic.csv`); the files and their rows.
    /// A sweep whose points failed is an error naming the first (its CSV is written, every
    /// point in it), as `multipole run` stops there too.
    pub fn run_all(&self, dir: &Path) -> Result<Vec<(String, u64)>, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut done = Vec::new();
        if self.statics.is_some() {
            let csv = dir.join("static.csv");
            let s = self.run_static(&csv).map_err(|e| e.to_string())?;
            failed_points(&s)?;
            done.push((csv.display().to_string(), s.rows));
        }
        if self.dynamic.is_some() {
            let csv = dir.join("dynamic.csv");
            let s = self
                .run_dynamic(&csv, DynamicOptions::default())
                .map_err(|e| e.to_string())?;
            failed_points(&s)?;
            done.push((csv.display().to_string(), s.rows));
        }
        Ok(done)
    }
}

/// A run whose sweep points failed, as an error: how many, and the first with its point.
fn failed_points(s: &RunSummary) -> Result<(), String> {
    match s.failed.first() {
        None => Ok(()),
        Some(f) => Err(format!(
            "{} of the sweep's points failed; the first {}: {}",
            s.failed.len(),
            f.at,
            f.error
        )),
    }
}
