//! The static Process manager: the plan's steady state at every sweep point. The points run in
//! lines, one turn of the first (fastest) sweep each: a line starts from the given values and
//! warm-starts each point from the one before; the lines run on every core and are written in
//! order; nested sweeps give families of curves.

use std::path::Path;

use multipole_model::process::Odometer;
use multipole_model::{FlatModel, VarId};
use multipole_plan::Plan;
use multipole_solve::Recorder;

use crate::error::RunError;
use crate::machine::Machine;
use crate::program::compile;
use crate::{
    Counts, PointFailure, RunSummary, columns, figures, first_not_finite, header, in_order,
    initial_values, loop_error, merge_counts, point_at, write_figures,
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
    run_static_jobs(model, plan, csv, progress, native, None)
}

/// [`run_static_native`] on `jobs` threads (`None`: every core); the output is the same for
/// any number. A point that fails is reported in the summary's `failed`, its row NaN after
/// its sweep values, and the points after it run on.
pub fn run_static_jobs(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    progress: Option<crate::Progress>,
    native: Option<crate::Native>,
    jobs: Option<usize>,
) -> Result<RunSummary, RunError> {
    let Some(process) = &model.static_process else {
        return Err(RunError::Setup(format!(
            "`{}` has no static process",
            model.name
        )));
    };
    let prog = compile(model, plan);
    crate::memory::check(&prog, None, crate::memory::available_bytes())?;
    if native.is_some_and(|n| n.fingerprint != prog.fingerprint()) {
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
    let odometer = Odometer::new(&process.sweeps);
    let total = odometer.points();
    // A sample's statistics (`sample.csv`) are taken from the rows as the CSV shows them.
    let sampled = process.sweeps.iter().any(|s| s.joint.is_some());
    let mut shown_rows: Vec<Vec<f64>> = Vec::new();
    // A line is computed the same on any thread: from the given values, point after point.
    let line_len = odometer.first().1;
    let lines = total.div_ceil(line_len);
    let values = initial_values(model);
    let line = |l: usize| -> (Vec<Result<Vec<f64>, PointFailure>>, Counts) {
        let mut out = Vec::with_capacity(line_len);
        let mut m = Machine::new(&prog, &values).with_native(native);
        let mut counts = Vec::new();
        for point in l * line_len..((l + 1) * line_len).min(total) {
            let index = odometer.index(point);
            for (s, &i) in process.sweeps.iter().zip(&index) {
                m.slots[s.var.index()] = s.values[i];
            }
            m.invalidate();
            let at = || point_at(model, &process.sweeps, &index, point, total);
            // The inputs' sources at time 0, their arguments from this point's parameters.
            for input in &process.inputs {
                let source = crate::source_at(model, &prog, &m.slots, &swept, input);
                m.slots[prog.rep[input.var.index()] as usize] = source.value(0.0);
            }
            let failed = match m.run_main() {
                Err(f) => Some(loop_error(plan, &prog, f, at())),
                Ok(()) => first_not_finite(plan, &prog, &m.slots, &at()),
            };
            match failed {
                Some(e) => {
                    out.push(Err(PointFailure {
                        at: at(),
                        error: std::sync::Arc::new(e),
                    }));
                    // The next point starts afresh, not from a failed one.
                    merge_counts(&mut counts, m.iteration_counts());
                    m = Machine::new(&prog, &values).with_native(native);
                }
                None => out.push(Ok(cols
                    .iter()
                    .map(|v| m.slots[prog.rep[v.index()] as usize])
                    .collect())),
            }
        }
        merge_counts(&mut counts, m.iteration_counts());
        (out, counts)
    };
    let mut failed: Vec<PointFailure> = Vec::new();
    let mut counts: Counts = Vec::new();
    let mut write_error = None;
    let mut row = vec![0.0; cols.len()];
    in_order(lines, jobs, line, |l, (points, c)| {
        merge_counts(&mut counts, c);
        for (k, p) in points.into_iter().enumerate() {
            let raw = match p {
                Ok(raw) => raw,
                Err(f) => {
                    // The failed point's row: its sweep values, then NaN.
                    let index = odometer.index(l * line_len + k);
                    let mut raw: Vec<f64> = process
                        .sweeps
                        .iter()
                        .zip(&index)
                        .map(|(s, &i)| s.values[i])
                        .collect();
                    raw.resize(cols.len(), f64::NAN);
                    failed.push(f);
                    raw
                }
            };
            for ((slot, x), c) in row.iter_mut().zip(&raw).zip(&conv) {
                *slot = crate::shown(*x, *c);
            }
            if write_error.is_none()
                && let Err(e) = rec.row(&row)
            {
                write_error = Some(e);
            }
            if !process.plots.is_empty() {
                data.push(raw);
            }
            if sampled {
                shown_rows.push(row.clone());
            }
        }
        let done = ((l + 1) * line_len).min(total);
        crate::report(&progress, done as f64 / total as f64);
    });
    if let Some(e) = write_error {
        return Err(io(e));
    }
    rec.finish().map_err(io)?;
    let columns: Vec<Option<VarId>> = cols.iter().map(|v| Some(*v)).collect();
    // The curves' families: the sweeps outside the first wheel (the x axis's).
    let first = odometer.first().0;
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
        failed,
        summary,
        rows: rec.rows(),
        iterations: counts,
        plots,
        integrator: None,
    })
}
