//! A scheme ready to run without the compiler: what a standalone solver holds (a [`Bundle`]:
//! the [`Model`] a run reads and the programs of its processes) and, where it was generated, the
//! Rust code of those programs. [`Solver`] is the library interface of a generated solver crate:
//! get and set values by name, run the static sweep, run the transient into a CSV or row by row.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::program::Program;
use crate::{
    DynamicOptions, Model, Native, RunError, RunSummary, StaticOptions, Stepper, Var, VarId,
    dynamic_header, run_dynamic, run_dynamic_rows, run_static,
};

/// What a standalone solver holds of a scheme: made by the front end (`multipole-codegen`),
/// read back by the solver at start-up (postcard's binary form of serde, whose numbers read
/// back bit for bit). Every field is written, none skipped: the form names no field.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Bundle {
    pub model: Model,
    /// The static process's program.
    pub statics: Option<Program>,
    /// The dynamic process's program.
    pub dynamic: Option<Program>,
}

impl Bundle {
    /// The bundle's bytes (what a generated crate embeds).
    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        postcard::to_stdvec(self).map_err(|e| format!("cannot write the bundle: {e}"))
    }

    /// A bundle read back from [`Bundle::to_bytes`]'s bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Bundle, String> {
        postcard::from_bytes(bytes).map_err(|e| format!("the bundle cannot be read: {e}"))
    }
}

/// A scheme ready to run: its model (with the values set so far), its programs and their
/// generated code, if any (else the programs are interpreted, with the same results).
#[derive(Clone, Debug)]
pub struct Solver {
    model: Model,
    statics: Option<Program>,
    dynamic: Option<Program>,
    static_native: Option<Native>,
    dynamic_native: Option<Native>,
}

impl Solver {
    /// The solver of `bundle`, with the generated code of its programs; code made from other
    /// programs is refused.
    pub fn new(
        bundle: Bundle,
        static_native: Option<Native>,
        dynamic_native: Option<Native>,
    ) -> Result<Solver, String> {
        for (what, prog, native) in [
            ("static", &bundle.statics, static_native),
            ("dynamic", &bundle.dynamic, dynamic_native),
        ] {
            if let Some(n) = native
                && prog.as_ref().map(Program::fingerprint) != Some(n.fingerprint)
            {
                return Err(format!(
                    "the generated code of the {what} process was made from another program"
                ));
            }
        }
        Ok(Solver {
            model: bundle.model,
            statics: bundle.statics,
            dynamic: bundle.dynamic,
            static_native,
            dynamic_native,
        })
    }

    /// The scheme's qualified name.
    pub fn name(&self) -> &str {
        &self.model.name
    }

    /// What a run reads of the scheme (its variables, processes and settings).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Every variable, in model order: its name, kind, unit and given value.
    pub fn variables(&self) -> &[Var] {
        &self.model.vars
    }

    /// The given value of a variable by its dotted name: a parameter's (as given: one defined
    /// by others has its definition, computed when a run starts), an input's default, a
    /// state's initial value, a split's start. An unknown name is an error.
    pub fn get(&self, name: &str) -> Result<f64, String> {
        let var = self.model.var(self.var_id(name)?);
        var.value.ok_or_else(|| match &var.definition {
            Some(_) => {
                format!("`{name}` is defined by other parameters: it is computed when a run starts")
            }
            None => format!("`{name}` is a {} and is computed", var.kind.keyword()),
        })
    }

    /// Sets a variable by its dotted name, as `multipole run --set` does for what the programs
    /// read as given (see [`Model::set_given`]): a parameter, an input's default, a state's
    /// initial value, a split's start; those defined from a parameter follow it when a run
    /// starts.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        self.model.set_given(name, value)
    }

    /// `opts` with the dynamic program's generated code.
    fn dynamic_opts(&self, opts: DynamicOptions) -> DynamicOptions {
        DynamicOptions {
            native: self.dynamic_native,
            ..opts
        }
    }

    fn dynamic_program(&self) -> Result<&Program, RunError> {
        self.dynamic
            .as_ref()
            .ok_or_else(|| RunError::Setup(format!("`{}` has no dynamic process", self.model.name)))
    }

    /// Runs the static process, writing `csv` (and its figures beside it).
    pub fn run_static(&self, csv: &Path) -> Result<RunSummary, RunError> {
        self.run_static_opts(csv, &StaticOptions::default())
    }

    /// [`Solver::run_static`] with options (threads, progress, a shard).
    pub fn run_static_opts(
        &self,
        csv: &Path,
        opts: &StaticOptions,
    ) -> Result<RunSummary, RunError> {
        let prog = self.statics.as_ref().ok_or_else(|| {
            RunError::Setup(format!("`{}` has no static process", self.model.name))
        })?;
        let opts = StaticOptions {
            native: self.static_native,
            ..opts.clone()
        };
        run_static(&self.model, prog, csv, &opts)
    }

    /// Runs the dynamic process, writing `csv` (and its figures and summaries beside it).
    pub fn run_dynamic(&self, csv: &Path, opts: DynamicOptions) -> Result<RunSummary, RunError> {
        run_dynamic(
            &self.model,
            self.dynamic_program()?,
            csv,
            &self.dynamic_opts(opts),
        )
    }

    /// The columns of the dynamic process's rows (time, then what it records), as the CSV's
    /// header names them.
    pub fn dynamic_columns(&self) -> Result<Vec<String>, RunError> {
        dynamic_header(&self.model)
    }

    /// Runs the dynamic process (without sweeps), handing each recorded row (the columns of
    /// [`Solver::dynamic_columns`], as the CSV shows them) to `on_row`; `false` back stops the
    /// run ([`RunError::Stopped`]).
    pub fn run_dynamic_rows(
        &self,
        opts: DynamicOptions,
        on_row: &mut dyn FnMut(&[f64]) -> bool,
    ) -> Result<RunSummary, RunError> {
        let opts = self.dynamic_opts(opts);
        run_dynamic_rows(&self.model, self.dynamic_program()?, &opts, on_row)
    }

    /// The transient of the dynamic process at time 0, to be advanced interval by interval
    /// ([`Stepper::advance`]) with its values read and its inputs set in between: what a
    /// co-simulation master does.
    pub fn transient(&self, opts: DynamicOptions) -> Result<Stepper<'_>, RunError> {
        Stepper::new(
            &self.model,
            self.dynamic_program()?,
            &self.dynamic_opts(opts),
        )
    }

    /// The id of a variable by its dotted name; an unknown name is an error.
    pub fn var_id(&self, name: &str) -> Result<VarId, String> {
        self.model
            .var_by_name(name)
            .ok_or_else(|| format!("`{}` has no variable `{name}`", self.model.name))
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
