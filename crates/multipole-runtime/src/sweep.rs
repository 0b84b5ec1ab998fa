//! Sweeps of transients: one whole transient per point of a dynamic process's sweeps, each from
//! its own initial state, run on as many threads as `--jobs` gives and written in point order
//! as the points finish, so the output is the same whatever the number of threads.
//!
//! The CSV is one long table: the sweep values as leading columns (as a static sweep's), then
//! time and the recorded variables, the points one after the other. A point that fails keeps
//! the rows it computed, is marked by a row of its sweep values, the time of the failure (where
//! there is one) and NaN for every variable, and does not stop the others.

use std::path::Path;

use crate::process::Odometer;
use crate::{Integrated, VarId};
use multipole_solve::Recorder;

use crate::dynamic::{Point, Ran, Rows};
use crate::error::RunError;
use crate::shard::{DynamicUnit, Failure, in_unit_order, read_all};
use crate::{
    PointFailure, RunSummary, conversions, header, in_order, initial_values, merge_counts,
    point_at, shown,
};

/// A point's transient, computed: its rows (time, then `recs`) and how it ended.
type Computed = (Vec<Vec<f64>>, Result<Ran, RunError>);

/// Runs every point of `run`'s sweeps (the first sweep varies fastest) and writes `csv`; or,
/// with a shard in the options, only the shard's points, into its file.
pub(crate) fn run_sweep(
    run: &Point<'_>,
    recs: &[VarId],
    csv: &Path,
    fingerprint: &dyn Fn() -> u64,
) -> Result<RunSummary, RunError> {
    let (model, process) = (run.model, run.process);
    let sweeps = &process.sweeps;
    let odometer = Odometer::new(sweeps);
    let total = odometer.points();
    let base = initial_values(model);
    let quiet = crate::DynamicOptions {
        progress: None,
        ..run.opts.clone()
    };
    let worker = run.with_opts(&quiet);
    let transient = |k: usize| -> Computed {
        let mut values = base.clone();
        for (s, i) in sweeps.iter().zip(odometer.index(k)) {
            values[s.var.index()] = s.values[i];
        }
        let mut rows = Rows {
            row: vec![0.0; 1 + recs.len()],
            dy: Vec::new(),
            recs: recs.to_vec(),
            conv: vec![None; recs.len()],
            rec: None,
            data: Some(Vec::new()),
            sink: None,
            csv,
        };
        let result = worker.run(&values, &mut rows);
        (rows.data.take().unwrap_or_default(), result)
    };
    let Some(shard) = run.opts.shard else {
        let mut out = Writer::new(run, recs, csv)?;
        in_order(total, run.opts.jobs, transient, |k, point| {
            out.take(k, point);
            crate::report(&run.opts.progress, (k + 1) as f64 / total as f64);
        });
        return out.finish(csv);
    };
    // One shard: its points into its file, nothing else written.
    let mut summary = RunSummary::default();
    let mut integrated = Integrated::default();
    crate::shard::run(
        shard,
        fingerprint(),
        total,
        run.opts.jobs,
        &run.opts.progress,
        &crate::shard_path(csv),
        transient,
        |k, (rows, result)| {
            summary.rows += rows.len() as u64;
            let (outcome, counts) = match result {
                Ok((i, counts)) => {
                    integrated += i;
                    merge_counts(&mut summary.iterations, counts.clone());
                    (Ok(i), counts)
                }
                Err(e) => {
                    let f = Failure::of(&e);
                    summary.failed.push(PointFailure {
                        at: point_at(model, sweeps, &odometer.index(k), k, total),
                        error: std::sync::Arc::new(e),
                    });
                    (Err(f), Vec::new())
                }
            };
            DynamicUnit {
                rows,
                outcome,
                counts,
            }
        },
    )?;
    summary.integrator = Some(integrated);
    Ok(summary)
}

/// Joins the shards of a sweep of transients into what the unsharded run writes.
pub(crate) fn merge_sweep(
    run: &Point<'_>,
    recs: &[VarId],
    csv: &Path,
    fingerprint: u64,
    shards: &[std::path::PathBuf],
) -> Result<RunSummary, RunError> {
    let total = Odometer::new(&run.process.sweeps).points();
    let files = read_all::<DynamicUnit>(shards, fingerprint, total)?;
    let mut out = Writer::new(run, recs, csv)?;
    for (k, unit) in in_unit_order(files) {
        let result = match unit.outcome {
            Ok(integrated) => Ok((integrated, unit.counts)),
            Err(f) => Err(f.into_error()),
        };
        out.take(k, (unit.rows, result));
    }
    out.finish(csv)
}

/// What writes a sweep of transients from its points, given in order: the CSV as they come,
/// then the figures, surfaces, summaries and a sample's statistics.
struct Writer<'r, 'a> {
    run: &'r Point<'a>,
    recs: &'r [VarId],
    odometer: Odometer,
    total: usize,
    width: usize,
    rec: Recorder<std::fs::File>,
    shown_sweep: Vec<Option<(f64, f64)>>,
    shown_recs: Vec<Option<(f64, f64)>>,
    /// Whether the rows are kept, for figures and surfaces: the sweep values, then the row.
    keep_data: bool,
    data: Vec<Vec<f64>>,
    /// Each point's sweep values, summaries and whether it failed.
    summaries: Vec<(Vec<f64>, Vec<f64>, bool)>,
    failed: Vec<PointFailure>,
    integrated: Integrated,
    iterations: crate::Counts,
    written: u64,
    out: Vec<f64>,
    write_error: Option<std::io::Error>,
}

impl<'r, 'a> Writer<'r, 'a> {
    fn new(run: &'r Point<'a>, recs: &'r [VarId], csv: &Path) -> Result<Self, RunError> {
        let (model, process) = (run.model, run.process);
        let swept: Vec<VarId> = process.sweeps.iter().map(|s| s.var).collect();
        let mut head: Vec<String> = swept
            .iter()
            .map(|v| crate::sweep_header(model, &process.display, *v))
            .collect();
        head.push("time [s]".to_string());
        head.extend(recs.iter().map(|v| header(model, &process.display, *v)));
        let rec = Recorder::create(csv, &head).map_err(|e| io(csv, e))?;
        let odometer = Odometer::new(&process.sweeps);
        Ok(Writer {
            run,
            recs,
            total: odometer.points(),
            odometer,
            width: head.len(),
            rec,
            shown_sweep: conversions(&process.display, &swept),
            shown_recs: conversions(&process.display, recs),
            keep_data: !process.plots.is_empty() || !process.surfaces.is_empty(),
            data: Vec::new(),
            summaries: Vec::new(),
            failed: Vec::new(),
            integrated: Integrated::default(),
            iterations: Vec::new(),
            written: 0,
            out: Vec::new(),
            write_error: None,
        })
    }

    fn row(&mut self, row: &[f64]) {
        if self.write_error.is_none()
            && let Err(e) = self.rec.row(row)
        {
            self.write_error = Some(e);
        }
        self.written += 1;
    }

    /// Point `k`'s transient.
    fn take(&mut self, k: usize, (rows, result): Computed) {
        let (model, process) = (self.run.model, self.run.process);
        let index = self.odometer.index(k);
        let x: Vec<f64> = process
            .sweeps
            .iter()
            .zip(&index)
            .map(|(s, &i)| s.values[i])
            .collect();
        let mut lead: Vec<f64> = x
            .iter()
            .zip(&self.shown_sweep)
            .map(|(v, c)| shown(*v, *c))
            .collect();
        let mut out = std::mem::take(&mut self.out);
        for r in &rows {
            out.clear();
            out.extend_from_slice(&lead);
            out.push(r[0]);
            out.extend(
                r[1..]
                    .iter()
                    .zip(&self.shown_recs)
                    .map(|(v, c)| shown(*v, *c)),
            );
            self.row(&out);
            if self.keep_data {
                let mut raw = x.clone();
                raw.extend_from_slice(r);
                self.data.push(raw);
            }
        }
        self.out = out;
        let stats = if result.is_ok() {
            crate::summary::of_rows(process, self.recs, &rows)
        } else {
            vec![f64::NAN; process.summaries.len()]
        };
        self.summaries.push((x, stats, result.is_err()));
        match result {
            Ok((i, its)) => {
                self.integrated += i;
                merge_counts(&mut self.iterations, its);
            }
            Err(e) => {
                // The failure's row: the point's values, when it failed, no values.
                lead.push(e.time().unwrap_or(f64::NAN));
                lead.resize(self.width, f64::NAN);
                self.row(&lead);
                self.failed.push(PointFailure {
                    at: point_at(model, &process.sweeps, &index, k, self.total),
                    error: std::sync::Arc::new(e),
                });
            }
        }
    }

    /// Closes the CSV and writes what is drawn and summarised from all the points.
    fn finish(mut self, csv: &Path) -> Result<RunSummary, RunError> {
        let (model, process) = (self.run.model, self.run.process);
        self.rec.finish().map_err(|e| io(csv, e))?;
        if let Some(e) = self.write_error.take() {
            return Err(io(csv, e));
        }
        let n = process.sweeps.len();
        let mut columns: Vec<Option<VarId>> = process.sweeps.iter().map(|s| Some(s.var)).collect();
        columns.push(None);
        columns.extend(self.recs.iter().map(|v| Some(*v)));
        let families: Vec<usize> = (0..n).collect();
        let figs = crate::figures(model, &process.plots, &columns, &families, &self.data);
        let mut plots = crate::write_figures(csv, "dynamic", &figs)?;
        plots.extend(surfaces(self.run, self.recs, &self.data, csv)?);
        let summary = crate::summary::write(model, process, csv, &self.summaries)?;
        // A sample's statistics of each summary over the points, as `summary.csv` shows them.
        if process.sweeps.iter().any(|s| s.joint.is_some()) && !process.summaries.is_empty() {
            let names = crate::summary::columns(model, process);
            // The grid sweeps: the statistics are taken at each of their points.
            let grid: Vec<usize> = (0..n)
                .filter(|&i| process.sweeps[i].joint.is_none())
                .collect();
            let grid_names: Vec<String> = grid
                .iter()
                .map(|&i| crate::sweep_header(model, &process.display, process.sweeps[i].var))
                .collect();
            let points: Vec<(Vec<f64>, Vec<f64>)> = self
                .summaries
                .iter()
                .map(|(x, stats, _)| {
                    let at = grid
                        .iter()
                        .map(|&i| shown(x[i], self.shown_sweep[i]))
                        .collect();
                    let values = (0..stats.len())
                        .map(|i| crate::summary::shown_stat(process, i, stats[i]))
                        .collect();
                    (at, values)
                })
                .collect();
            crate::summary::write_sample(csv, &grid_names, &names, &points)?;
        }
        let summary = summary.map(|(path, figs)| {
            plots.extend(figs);
            path
        });
        Ok(RunSummary {
            engine: String::new(),
            rows: self.written,
            iterations: self.iterations,
            plots,
            integrator: Some(self.integrated),
            failed: self.failed,
            summary,
        })
    }
}

fn io(csv: &Path, source: std::io::Error) -> RunError {
    RunError::Io {
        path: csv.display().to_string(),
        source,
    }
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
        let conv =
            |v: VarId| crate::process::display_of(&f.display, v).map(|d| (d.factor, d.offset));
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
