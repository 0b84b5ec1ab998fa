//! The static Process manager: for each sweep point, the plan's steady state, warm-started from
//! the point before; nested sweeps give families of curves.

use std::path::Path;

use multipole_model::process::{sweep_point, sweep_points, wheels};
use multipole_model::{FlatModel, VarId};
use multipole_plan::Plan;
use multipole_solve::Recorder;

use crate::error::{At, RunError};
use crate::machine::Machine;
use crate::program::compile;
use crate::{
    RunSummary, columns, figures, first_not_finite, header, initial_values, loop_error,
    write_figures,
};

/// Runs the static process of `model` with its plan, writing `csv`: the swept variables (the
/// first, fastest, first), then the recorded ones.
pub fn run_static(model: &FlatModel, plan: &Plan, csv: &Path) -> Result<RunSummary, RunError> {
    run_static_with(model, plan, csv, None)
}

/// [`run_static`], reporting progress (see [`crate::Progress`]).
pub fn run_static_with(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    progress: Option<crate::Progress>,
) -> Result<RunSummary, RunError> {
    run_static_native(model, plan, csv, progress, None)
}

/// [`run_static_with`], with generated code for the plan's steps (see [`crate::Native`]).
pub fn run_static_native(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    progress: Option<crate::Progress>,
    native: Option<crate::Native>,
) -> Result<RunSummary, RunError> {
    let Some(process) = &model.static_process else {
        return Err(RunError::Setup(format!(
            "`{}` has no static process",
            model.name
        )));
    };
    let prog = compile(model, plan);
    crate::memory::check(&prog, None, crate::memory::available_bytes())?;
    let mut m = Machine::new(&prog, &initial_values(model)).with_native(native);
    if native.is_some() && !m.is_native() {
        return Err(RunError::Setup(
            "the generated code was made from another plan: generate it again".to_string(),
        ));
    }
    let swept: Vec<VarId> = process.sweeps.iter().map(|s| s.var).collect();
    let recs = columns(&process.records, &process.plots, &swept);
    let mut cols: Vec<VarId> = swept.clone();
    cols.extend(&recs);
    let mut data: Vec<Vec<f64>> = Vec::new();
    let head: Vec<String> = cols
        .iter()
        .map(|v| header(model, &process.display, *v))
        .collect();
    let conv = crate::conversions(&process.display, &cols);
    let io = |e| RunError::Io {
        path: csv.display().to_string(),
        source: e,
    };
    let mut rec = Recorder::create(csv, &head).map_err(io)?;
    let total = sweep_points(&process.sweeps);
    // A sample's statistics (`sample.csv`) are taken from the rows as the CSV shows them.
    let sampled = process.sweeps.iter().any(|s| s.joint.is_some());
    let mut shown_rows: Vec<Vec<f64>> = Vec::new();
    let mut row = vec![0.0; cols.len()];
    // The values as computed (for the figures), and as the CSV shows them (`row`).
    let mut raw = vec![0.0; cols.len()];
    for point in 0..total.max(1) {
        // Odometer: the first sweep turns fastest; a sample's sweeps turn together.
        let index = sweep_point(&process.sweeps, point);
        for (s, &i) in process.sweeps.iter().zip(&index) {
            m.slots[s.var.index()] = s.values[i];
        }
        m.invalidate();
        let at = || At::Point {
            index: point + 1,
            of: total.max(1),
            values: process
                .sweeps
                .iter()
                .zip(&index)
                .map(|(s, &i)| (model.var(s.var).name.clone(), s.values[i]))
                .collect(),
        };
        // The inputs' sources at time 0, their arguments from this point's parameters.
        for input in &process.inputs {
            let source = crate::source_at(model, &prog, &m.slots, &swept, input);
            m.slots[prog.rep[input.var.index()] as usize] = source.value(0.0);
        }
        if let Err(f) = m.run_main() {
            rec.finish().map_err(io)?;
            return Err(loop_error(plan, &prog, f, at()));
        }
        if let Some(e) = first_not_finite(plan, &prog, &m.slots, &at()) {
            rec.finish().map_err(io)?;
            return Err(e);
        }
        for (slot, v) in raw.iter_mut().zip(&cols) {
            *slot = m.slots[prog.rep[v.index()] as usize];
        }
        for ((slot, x), c) in row.iter_mut().zip(&raw).zip(&conv) {
            *slot = crate::shown(*x, *c);
        }
        rec.row(&row).map_err(io)?;
        crate::report(&progress, (point + 1) as f64 / total.max(1) as f64);
        if !process.plots.is_empty() {
            data.push(raw.clone());
        }
        if sampled {
            shown_rows.push(row.clone());
        }
    }
    rec.finish().map_err(io)?;
    let columns: Vec<Option<VarId>> = cols.iter().map(|v| Some(*v)).collect();
    // The curves' families: the sweeps outside the first wheel (the x axis's).
    let first = wheels(&process.sweeps)
        .into_iter()
        .next()
        .unwrap_or_default();
    let families: Vec<usize> = (0..swept.len()).filter(|i| !first.contains(i)).collect();
    let figs = figures(model, &process.plots, &columns, &families, &data);
    let plots = write_figures(csv, "static", &figs)?;
    let summary = if sampled {
        let n = swept.len();
        let names: Vec<String> = head[n..].to_vec();
        let values: Vec<Vec<f64>> = (n..head.len())
            .map(|c| shown_rows.iter().map(|r| r[c]).collect())
            .collect();
        Some(crate::summary::write_sample(csv, &names, &values)?)
    } else {
        None
    };
    Ok(RunSummary {
        failed: Vec::new(),
        summary,
        rows: rec.rows(),
        iterations: m.iteration_counts(),
        plots,
        integrator: None,
    })
}
