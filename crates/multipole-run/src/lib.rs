//! The interpreter's front half: a plan compiled once into a slot program ([`program`]), and
//! what a run reads of the flat model ([`run_model`]), handed to the runtime
//! (`multipole-runtime`: the machine and the static and dynamic Process managers), whose items
//! this crate re-exports.
//!
//! Results go to CSV as they are computed; a failure names what failed, where and when, and
//! leaves the rows computed before it on disk.

pub mod program;

/// The version of the runtime this crate runs on (what a generated crate depends on).
pub use multipole_runtime::VERSION as RUNTIME_VERSION;
pub use multipole_runtime::{
    AUTO_MAX_OPS, AUTO_MIN_OPS, At, BlockFailure, Compiled, Compiler, Derivatives, DynamicOptions,
    Engine, Integrated, Jacobian, Machine, Native, PointFailure, Progress, RunError, RunSummary,
    Shard, StaticOptions, binary, memory, plot, powi, shard_path, summary,
};

use std::path::Path;

use multipole_model::FlatModel;
use multipole_plan::{Goal, Plan, PlanOptions, PlanProcess, synthesize};
use multipole_syntax::Code;

/// What a run reads of `model`: its variables, stops, modes and processes, and, for a
/// transient that starts `init steady`, the program of the same scheme's steady state.
pub fn run_model(model: &FlatModel) -> multipole_runtime::Model {
    let vars = model
        .definition_of_each()
        .enumerate()
        .map(|(i, definition)| {
            let v = model.view(multipole_model::VarId(i as u32));
            multipole_runtime::Var {
                name: v.name.into_string(),
                kind: v.kind,
                unit: v.unit,
                value: v.value.get(),
                definition: definition.map(|d| d.get().into_owned()),
            }
        })
        .collect();
    let states = model
        .states
        .iter()
        .map(|s| multipole_runtime::State {
            var: s.var,
            der: s.der.get().into_owned(),
            limit: s.limit.as_deref().cloned(),
        })
        .collect();
    let steady = model
        .dynamic_process
        .as_ref()
        .filter(|p| p.init == multipole_model::process::InitMode::Steady)
        .map(|_| steady_program(model));
    multipole_runtime::Model {
        name: model.name.clone(),
        vars,
        states,
        modes: model.modes.clone(),
        static_process: model.static_process.clone(),
        dynamic_process: model.dynamic_process.clone(),
        structural: model.structural.clone(),
        steady,
    }
}

/// The program of `model`'s steady state (its static problem, every variable computed), or why
/// it has none.
fn steady_program(model: &FlatModel) -> Result<Box<program::Program>, String> {
    let (plan, diags) = synthesize(
        model,
        &PlanOptions {
            process: PlanProcess::Static,
            goal: Goal::All,
        },
    );
    match plan {
        Some(plan) => Ok(Box::new(program::compile(model, &plan))),
        None => Err(diags
            .iter()
            .map(|d| d.message.clone())
            .collect::<Vec<_>>()
            .join("; ")),
    }
}

/// The given values of every variable of the model (`NaN` where none): what a `Machine`'s
/// slots start from.
pub fn initial_values(model: &FlatModel) -> Vec<f64> {
    model
        .vars
        .iter()
        .map(|v| v.value.get().unwrap_or(f64::NAN))
        .collect()
}

/// The front end's code of a run's failure (the runtime names codes by their text).
pub fn code(e: &RunError) -> Code {
    Code::from_code(e.code()).unwrap_or(Code::RunSetup)
}

/// Runs the static process of `model` with its plan, writing `csv`: the swept variables (the
/// first, fastest, first), then the recorded ones.
pub fn run_static(model: &FlatModel, plan: &Plan, csv: &Path) -> Result<RunSummary, RunError> {
    run_static_opts(model, plan, csv, &StaticOptions::default())
}

/// [`run_static`], reporting progress (see [`Progress`]).
pub fn run_static_with(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    progress: Option<Progress>,
) -> Result<RunSummary, RunError> {
    run_static_native(model, plan, csv, progress, None)
}

/// [`run_static_with`], with generated code for the plan's steps (see [`Native`]).
pub fn run_static_native(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    progress: Option<Progress>,
    native: Option<Native>,
) -> Result<RunSummary, RunError> {
    run_static_jobs(model, plan, csv, progress, native, None)
}

/// [`run_static_native`] on `jobs` threads (`None`: every core); the output is the same for
/// any number. A point that fails is reported in the summary's `failed`, its row NaN after
/// its sweep values, and the points after it run on.
pub fn run_static_jobs(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    progress: Option<Progress>,
    native: Option<Native>,
    jobs: Option<usize>,
) -> Result<RunSummary, RunError> {
    let opts = StaticOptions {
        progress,
        native,
        jobs,
        ..StaticOptions::default()
    };
    run_static_opts(model, plan, csv, &opts)
}

/// [`run_static`] with its options: on `jobs` threads, or one shard of it.
pub fn run_static_opts(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    opts: &StaticOptions,
) -> Result<RunSummary, RunError> {
    let prog = program::compile(model, plan);
    multipole_runtime::run_static(&run_model(model), &prog, csv, opts)
}

/// Joins the shards of a static process (their files, one per shard, in any order) into the
/// CSV, figures and sample statistics the unsharded run writes, byte for byte.
pub fn merge_static(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    shards: &[std::path::PathBuf],
) -> Result<RunSummary, RunError> {
    let prog = program::compile(model, plan);
    multipole_runtime::merge_static(&run_model(model), &prog, csv, shards)
}

/// Runs the dynamic process of `model` with its plan, writing `csv`: time, then the recorded
/// variables, at the recording rate (by default 1,000 rows over the run); with sweeps, their
/// values first and one whole transient per point. Or, with a shard in the options, only the
/// shard's points, into its file (see [`shard_path`]).
pub fn run_dynamic(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    opts: &DynamicOptions,
) -> Result<RunSummary, RunError> {
    let prog = program::compile(model, plan);
    multipole_runtime::run_dynamic(&run_model(model), &prog, csv, opts)
}

/// Joins the shards of a dynamic process (their files, one per shard, in any order) into the
/// CSV, figures, surfaces and summaries the unsharded run writes, byte for byte; `opts` are
/// the options the shards ran with.
pub fn merge_dynamic(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    opts: &DynamicOptions,
    shards: &[std::path::PathBuf],
) -> Result<RunSummary, RunError> {
    let prog = program::compile(model, plan);
    multipole_runtime::merge_dynamic(&run_model(model), &prog, csv, opts, shards)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The runtime names a failure's code by its text; each is the front end's code of the
    /// same kind of failure.
    #[test]
    fn the_runtimes_codes_are_the_front_ends() {
        let at = At::Time(1.0);
        let cases = [
            (
                RunError::NotFinite {
                    var: "x".into(),
                    value: f64::NAN,
                    at: at.clone(),
                },
                Code::NotFiniteValue,
            ),
            (RunError::Setup("no".into()), Code::RunSetup),
            (
                RunError::Io {
                    path: "p".into(),
                    source: std::io::Error::other("x"),
                },
                Code::CannotWrite,
            ),
            (
                RunError::Integrator {
                    method: "bdf",
                    at: at.clone(),
                    message: "m".into(),
                    cause: None,
                    fastest: None,
                },
                Code::IntegratorFailed,
            ),
        ];
        for (e, c) in cases {
            assert_eq!(Code::from_code(e.code()), Some(c), "{e}");
        }
    }
}
