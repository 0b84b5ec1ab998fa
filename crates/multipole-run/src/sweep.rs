//! Sweeps of transients: one whole transient per point of a dynamic process's sweeps, each from
//! its own initial state, run on as many threads as `--jobs` gives and written in point order
//! as the points finish, so the output is the same whatever the number of threads.
//!
//! The CSV is one long table: the sweep values as leading columns (as a static sweep's), then
//! time and the recorded variables, the points one after the other. A point that fails keeps
//! the rows it computed, is marked by a row of its sweep values, the time of the failure (where
//! there is one) and NaN for every variable, and does not stop the others.

use std::path::Path;

use multipole_model::VarId;
use multipole_model::process::Odometer;
use multipole_solve::Recorder;

use crate::dynamic::{Point, Ran, Rows};
use crate::error::RunError;
use crate::{
    PointFailure, RunSummary, conversions, header, in_order, initial_values, merge_counts,
    point_at, shown,
};

/// Runs every point of `run`'s sweeps (the first sweep varies fastest) and writes `csv`.
pub(crate) fn run_sweep(
    run: &Point<'_>,
    recs: &[VarId],
    csv: &Path,
) -> Result<RunSummary, RunError> {
    let (model, process) = (run.model, run.process);
    let sweeps = &process.sweeps;
    let odometer = Odometer::new(sweeps);
    let total = odometer.points();
    let swept: Vec<VarId> = sweeps.iter().map(|s| s.var).collect();
    let io = |e| RunError::Io {
        path: csv.display().to_string(),
        source: e,
    };
    let mut head: Vec<String> = swept
        .iter()
        .map(|v| crate::sweep_header(model, &process.display, *v))
        .collect();
    head.push("time [s]".to_string());
    head.extend(recs.iter().map(|v| header(model, &process.display, *v)));
    let mut rec = Recorder::create(csv, &head).map_err(io)?;
    let shown_sweep = conversions(&process.display, &swept);
    let shown_recs = conversions(&process.display, recs);
    let base = initial_values(model);
    // The sweep values of point k.
    let point = |k: usize| -> Vec<f64> {
        let index = odometer.index(k);
        sweeps.iter().zip(index).map(|(s, i)| s.values[i]).collect()
    };
    let quiet = crate::DynamicOptions {
        progress: None,
        ..run.opts.clone()
    };
    let worker = run.with_opts(&quiet);
    // A point's transient: its rows as computed, and how it ended.
    let transient = |k: usize| -> (Vec<Vec<f64>>, Result<Ran, RunError>) {
        let mut values = base.clone();
        for (s, x) in sweeps.iter().zip(point(k)) {
            values[s.var.index()] = x;
        }
        let mut rows = Rows {
            row: vec![0.0; 1 + recs.len()],
            dy: Vec::new(),
            recs: recs.to_vec(),
            conv: vec![None; recs.len()],
            rec: None,
            data: Some(Vec::new()),
            csv,
        };
        let result = worker.run(&values, &mut rows);
        (rows.data.take().unwrap_or_default(), result)
    };

    let keep_data = !process.plots.is_empty() || !process.surfaces.is_empty();
    // Each point's sweep values, summaries and whether it failed.
    let mut summaries: Vec<(Vec<f64>, Vec<f64>, bool)> = Vec::new();
    let mut data: Vec<Vec<f64>> = Vec::new();
    let mut failed: Vec<PointFailure> = Vec::new();
    let (mut steps, mut evaluations) = (0u64, 0u64);
    let mut iterations = Vec::new();
    let mut written = 0u64;
    let mut out = Vec::new();
    let mut write_error = None;
    in_order(total, run.opts.jobs, transient, |k, (rows, result)| {
        let x = point(k);
        let mut lead: Vec<f64> = x
            .iter()
            .zip(&shown_sweep)
            .map(|(v, c)| shown(*v, *c))
            .collect();
        for r in &rows {
            out.clear();
            out.extend_from_slice(&lead);
            out.push(r[0]);
            out.extend(r[1..].iter().zip(&shown_recs).map(|(v, c)| shown(*v, *c)));
            if write_error.is_none()
                && let Err(e) = rec.row(&out)
            {
                write_error = Some(e);
            }
            written += 1;
            if keep_data {
                let mut raw = x.clone();
                raw.extend_from_slice(r);
                data.push(raw);
            }
        }
        let stats = if result.is_ok() {
            crate::summary::of_rows(process, recs, &rows)
        } else {
            vec![f64::NAN; process.summaries.len()]
        };
        summaries.push((x, stats, result.is_err()));
        match result {
            Ok((s, e, its)) => {
                steps += s;
                evaluations += e;
                merge_counts(&mut iterations, its);
            }
            Err(e) => {
                // The failure's row: the point's values, when it failed, no values.
                lead.push(e.time().unwrap_or(f64::NAN));
                lead.resize(head.len(), f64::NAN);
                if write_error.is_none()
                    && let Err(e) = rec.row(&lead)
                {
                    write_error = Some(e);
                }
                written += 1;
                failed.push(PointFailure {
                    at: point_at(model, sweeps, &odometer.index(k), k, total),
                    error: std::sync::Arc::new(e),
                });
            }
        }
        crate::report(&run.opts.progress, (k + 1) as f64 / total as f64);
    });
    rec.finish().map_err(io)?;
    if let Some(e) = write_error {
        return Err(io(e));
    }
    let mut columns: Vec<Option<VarId>> = swept.iter().map(|v| Some(*v)).collect();
    columns.push(None);
    columns.extend(recs.iter().map(|v| Some(*v)));
    let families: Vec<usize> = (0..swept.len()).collect();
    let figs = crate::figures(model, &process.plots, &columns, &families, &data);
    let mut plots = crate::write_figures(csv, "dynamic", &figs)?;
    plots.extend(surfaces(run, recs, &data, csv)?);
    let summary = crate::summary::write(model, process, csv, &summaries)?;
    // A sample's statistics of each summary over the points, as `summary.csv` shows them.
    if process.sweeps.iter().any(|s| s.joint.is_some()) && !process.summaries.is_empty() {
        let names = crate::summary::columns(model, process);
        let values: Vec<Vec<f64>> = (0..process.summaries.len())
            .map(|i| {
                summaries
                    .iter()
                    .map(|(_, stats, _)| crate::summary::shown_stat(process, i, stats[i]))
                    .collect()
            })
            .collect();
        crate::summary::write_sample(csv, &names, &values)?;
    }
    let summary = summary.map(|(path, figs)| {
        plots.extend(figs);
        path
    });
    Ok(RunSummary {
        rows: written,
        iterations,
        plots,
        integrator: Some((steps, evaluations)),
        failed,
        summary,
    })
}

/// The heat maps of `surface` items from the sweep's rows (sweep values, time, `recs`): `z`
/// over time and the values of the swept `x`, the other sweeps at their first value.
fn surfaces(
    run: &Point<'_>,
    recs: &[VarId],
    data: &[Vec<f64>],
    csv: &Path,
) -> Result<Vec<std::path::PathBuf>, RunError> {
    let (model, process) = (run.model, run.process);
    let n = process.sweeps.len();
    let dir = csv.parent().unwrap_or(Path::new("."));
    let mut files = Vec::new();
    for f in &process.surfaces {
        let (Some(xi), Some(zi)) = (
            process.sweeps.iter().position(|s| s.var == f.x),
            recs.iter().rposition(|v| *v == f.z),
        ) else {
            continue;
        };
        let conv = |v: VarId| {
            multipole_model::process::display_of(&f.display, v).map(|d| (d.factor, d.offset))
        };
        let first: Vec<u64> = process
            .sweeps
            .iter()
            .map(|s| s.values[0].to_bits())
            .collect();
        let rows: Vec<&Vec<f64>> = data
            .iter()
            .filter(|r| (0..n).all(|i| i == xi || r[i].to_bits() == first[i]))
            .filter(|r| r[n].is_finite())
            .collect();
        let mut ys: Vec<f64> = process.sweeps[xi].values.clone();
        ys.sort_by(f64::total_cmp);
        ys.dedup();
        let mut times: Vec<f64> = rows.iter().map(|r| r[n]).collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut z = vec![vec![f64::NAN; times.len()]; ys.len()];
        for r in &rows {
            let (Ok(j), Ok(i)) = (
                ys.binary_search_by(|y| y.total_cmp(&r[xi])),
                times.binary_search_by(|t| t.total_cmp(&r[n])),
            ) else {
                continue;
            };
            z[j][i] = shown(r[n + 1 + zi], conv(f.z));
        }
        let ys: Vec<f64> = ys.iter().map(|y| shown(*y, conv(f.x))).collect();
        let heat = crate::plot::Heat {
            title: f.title.clone(),
            x_label: "time [s]".to_string(),
            y_label: crate::sweep_header(model, &f.display, f.x),
            z_label: header(model, &f.display, f.z),
            times,
            ys,
            z,
        };
        let stem = format!("surface_{}", crate::plot::file_stem(&f.title));
        files.extend(
            crate::plot::write_heat(dir, &stem, &heat).map_err(|e| RunError::Io {
                path: dir.join(&stem).display().to_string(),
                source: std::io::Error::other(e),
            })?,
        );
    }
    Ok(files)
}
