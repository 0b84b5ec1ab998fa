//! The interpreter: a plan compiled once into a slot program ([`program`]), run by the static
//! Process manager (sweeps of steady states) and the dynamic one (a transient with RK4).
//!
//! Results go to CSV as they are computed; a failure names what failed, where and when, and
//! leaves the rows computed before it on disk.

mod dynamic;
mod error;
mod machine;
pub mod program;
mod static_;

pub use dynamic::{DynamicOptions, run_dynamic};
pub use error::{At, RunError};
pub use machine::Machine;
pub use static_::run_static;

use multipole_model::{FlatModel, VarId};
use multipole_plan::Plan;

use crate::machine::BlockFailure;
use crate::program::Program;

/// What a run wrote and how its loops went.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    pub rows: u64,
    /// Per block: id, mean and largest iterations, solves.
    pub iterations: Vec<(u32, f64, u32, u64)>,
}

/// The CSV header of a variable: its dotted name and unit.
pub(crate) fn header(model: &FlatModel, v: VarId) -> String {
    let var = model.var(v);
    match &var.unit {
        Some(u) => format!("{} [{u}]", var.name),
        None => var.name.clone(),
    }
}

/// The recorded variables of some `record` items, without repeats.
pub(crate) fn recorded(records: &[multipole_model::process::Record], skip: &[VarId]) -> Vec<VarId> {
    let mut out: Vec<VarId> = Vec::new();
    for r in records {
        for v in &r.vars {
            if !out.contains(v) && !skip.contains(v) {
                out.push(*v);
            }
        }
    }
    out
}

/// A block failure as an error of the run.
pub(crate) fn loop_error(plan: &Plan, prog: &Program, f: BlockFailure, at: At) -> RunError {
    let b = &prog.blocks[f.block];
    let names: Vec<&str> = b.tears.iter().map(|t| plan.name(VarId(*t))).collect();
    let last = match &f.error {
        multipole_solve::LoopError::NotConverged { x, r, .. }
        | multipole_solve::LoopError::NotFinite { x, r, .. } => names
            .iter()
            .zip(x.iter().zip(r))
            .map(|(n, (x, r))| format!("{n} = {x:e} (residual {r:e})"))
            .collect::<Vec<_>>()
            .join(", "),
        multipole_solve::LoopError::Singular { x, .. } => names
            .iter()
            .zip(x)
            .map(|(n, x)| format!("{n} = {x:e}"))
            .collect::<Vec<_>>()
            .join(", "),
    };
    RunError::Loop {
        block: b.id,
        tears: names.join(", "),
        at,
        error: Box::new(f.error),
        last,
    }
}

/// The first computed variable that is not finite, in plan order.
pub(crate) fn first_not_finite(
    plan: &Plan,
    prog: &Program,
    slots: &[f64],
    at: &At,
) -> Option<RunError> {
    prog.computed.iter().find_map(|&s| {
        let v = slots[s as usize];
        (!v.is_finite()).then(|| RunError::NotFinite {
            var: plan.name(VarId(s)).to_string(),
            value: v,
            at: at.clone(),
        })
    })
}

/// The given values of every variable of the model (`NaN` where none).
pub(crate) fn initial_values(model: &FlatModel) -> Vec<f64> {
    model
        .vars
        .iter()
        .map(|v| v.value.unwrap_or(f64::NAN))
        .collect()
}
