//! The static Process manager: the plan's steady state at every sweep point. The points run in
//! lines, one turn of the first (fastest) sweep each: a line starts from the given values and
//! warm-starts each point from the one before; the lines run on every core and are written in
//! order; nested sweeps give families of curves.

use std::path::Path;
use std::sync::Arc;

use crate::process::{Odometer, StaticProcess};
use crate::{Model, VarId};
use multipole_solve::Recorder;

use crate::error::RunError;
use crate::machine::Machine;
use crate::program::Program;
use crate::shard::{StaticUnit, in_unit_order, read_all};
use crate::{
    Counts, PointFailure, RunSummary, columns, figures, first_not_finite, header, in_order,
    initial_values, loop_error, merge_counts, point_at, write_figures,
};

/// How a static process is run.
#[derive(Clone, Debug, Default)]
pub struct StaticOptions {
    /// Where the run reports how far it is (see [`crate::Progress`]).
    pub progress: Option<crate::Progress>,
    /// Generated code for the plan's steps (see [`crate::Native`]).
    pub native: Option<crate::Native>,
    /// How many lines run at once (`--jobs`); `None` for every core.
    pub jobs: Option<usize>,
    /// Run only this shard's lines, into its shard file (see [`crate::merge_static`]).
    pub shard: Option<crate::Shard>,
    /// The interpreter, or machine code compiled when the run starts (`--engine`).
    pub engine: crate::Engine,
}

/// A static process's sweep: what its lines need and what its CSV holds.
struct Sweep<'a> {
    model: &'a Model,
    process: &'a StaticProcess,
    odometer: Odometer,
    total: usize,
    /// Points per line: one turn of the first (fastest) sweep.
    line_len: usize,
    lines: usize,
    swept: Vec<VarId>,
    /// The CSV's columns: the swept variables, then the recorded ones.
    cols: Vec<VarId>,
}

impl<'a> Sweep<'a> {
    fn new(model: &'a Model) -> Result<Sweep<'a>, RunError> {
        let Some(process) = &model.static_process else {
            return Err(RunError::Setup(format!(
                "`{}` has no static process",
                model.name
            )));
        };
        let swept: Vec<VarId> = process.sweeps.iter().map(|s| s.var).collect();
        let mut cols: Vec<VarId> = swept.clone();
        cols.extend(columns(&process.records, &process.plots, &swept));
        let odometer = Odometer::new(&process.sweeps);
        let total = odometer.points();
        let line_len = odometer.first().1;
        Ok(Sweep {
            model,
            process,
            lines: total.div_ceil(line_len),
            odometer,
            total,
            line_len,
            swept,
            cols,
        })
    }

    /// What shards of this run must share with each other and with their merge.
    fn fingerprint(&self, prog: &Program) -> u64 {
        crate::shard::fingerprint(
            prog,
            &initial_values(self.model),
            &[self.process, &"static"],
        )
    }

    /// Where point `k` is.
    fn at(&self, k: usize) -> crate::At {
        point_at(
            self.model,
            &self.process.sweeps,
            &self.odometer.index(k),
            k,
            self.total,
        )
    }
}

/// A line's points, computed: each one's columns, or its failure; the loop counts.
type Line = (Vec<Result<Vec<f64>, Arc<RunError>>>, Counts);

/// Runs the static process of `model` with its program, writing `csv`: the swept variables
/// (the first, fastest, first), then the recorded ones; on `jobs` threads (the output is the
/// same for any number), or one shard of it. A point that fails is reported in the summary's
/// `failed`, its row NaN after its sweep values, and the points after it run on.
pub fn run_static(
    model: &Model,
    prog: &Program,
    csv: &Path,
    opts: &StaticOptions,
) -> Result<RunSummary, RunError> {
    let sweep = Sweep::new(model)?;
    crate::memory::check(prog, None, crate::memory::available_bytes())?;
    let native = opts.native;
    if native.is_some_and(|n| n.fingerprint != prog.fingerprint()) {
        return Err(RunError::Setup(
            "the generated code was made from another plan: generate it again".to_string(),
        ));
    }
    let (process, total, line_len) = (sweep.process, sweep.total, sweep.line_len);
    // One line is one thread of work: its code may be compiled on another.
    let code = crate::Code::new(prog, opts.engine, sweep.lines <= 1);
    // A line is computed the same on any thread: from the given values, point after point.
    // Every line starts from a copy of one machine, made (and its code checked) once.
    let fresh = Machine::new(prog, &initial_values(model))
        .with_native(native)
        .with_compiled(code.ready())
        .with_pending(code.pending());
    let line = |l: usize| -> Line {
        let mut out = Vec::with_capacity(line_len);
        let mut m = fresh.clone();
        let mut counts = Vec::new();
        for point in l * line_len..((l + 1) * line_len).min(total) {
            let index = sweep.odometer.index(point);
            for (s, &i) in process.sweeps.iter().zip(&index) {
                m.slots[prog.rep[s.var.index()] as usize] = s.values[i];
            }
            m.invalidate();
            // The inputs' sources at time 0, their arguments from this point's parameters.
            for input in &process.inputs {
                let source = crate::source_at(model, prog, &m.slots, &sweep.swept, input);
                m.slots[prog.rep[input.var.index()] as usize] = source.value(0.0);
            }
            let failed = match m.run_main() {
                Err(f) => Some(loop_error(model, prog, f, sweep.at(point))),
                Ok(()) => first_not_finite(model, prog, &m.slots, &sweep.at(point)),
            };
            match failed {
                Some(e) => {
                    out.push(Err(Arc::new(e)));
                    // The next point starts afresh, not from a failed one.
                    merge_counts(&mut counts, m.iteration_counts());
                    m = fresh.clone();
                }
                None => out.push(Ok(sweep
                    .cols
                    .iter()
                    .map(|v| m.slots[prog.rep[v.index()] as usize])
                    .collect())),
            }
        }
        merge_counts(&mut counts, m.iteration_counts());
        (out, counts)
    };
    let done = |l: usize| ((l + 1) * line_len).min(total) as f64 / total as f64;
    let Some(shard) = opts.shard else {
        let mut out = Writer::new(&sweep, csv)?;
        in_order(sweep.lines, opts.jobs, line, |l, line| {
            out.take(l, line);
            crate::report(&opts.progress, done(l));
        });
        let mut summary = out.finish(csv)?;
        summary.engine = code.engine();
        return Ok(summary);
    };
    // One shard: its lines into its file, nothing else written.
    let (mut failed, mut iterations, mut rows) = (Vec::new(), Vec::new(), 0);
    crate::shard::run(
        shard,
        sweep.fingerprint(prog),
        sweep.lines,
        opts.jobs,
        &opts.progress,
        &crate::shard_path(csv),
        line,
        |l, (points, counts): Line| {
            let points = points
                .into_iter()
                .enumerate()
                .map(|(k, p)| {
                    p.map_err(|e| {
                        let f = crate::shard::Failure::of(&e);
                        failed.push(PointFailure {
                            at: sweep.at(l * line_len + k),
                            error: e,
                        });
                        f
                    })
                })
                .collect::<Vec<_>>();
            rows += points.len() as u64;
            merge_counts(&mut iterations, counts.clone());
            StaticUnit { points, counts }
        },
    )?;
    Ok(RunSummary {
        engine: code.engine(),
        rows,
        iterations,
        plots: Vec::new(),
        integrator: None,
        failed,
        summary: None,
    })
}

/// Joins the shards of a static process (their files, one per shard, in any order) into the
/// CSV, figures and sample statistics the unsharded run writes, byte for byte.
pub fn merge_static(
    model: &Model,
    prog: &Program,
    csv: &Path,
    shards: &[std::path::PathBuf],
) -> Result<RunSummary, RunError> {
    let sweep = Sweep::new(model)?;
    let files = read_all::<StaticUnit>(shards, sweep.fingerprint(prog), sweep.lines)?;
    let mut out = Writer::new(&sweep, csv)?;
    for (l, unit) in in_unit_order(files) {
        let points = unit
            .points
            .into_iter()
            .map(|p| p.map_err(|f| Arc::new(f.into_error())))
            .collect();
        out.take(l, (points, unit.counts));
    }
    out.finish(csv)
}

/// What writes a static sweep's output from its lines, given in order: the CSV as they come,
/// then the figures and the sample's statistics.
struct Writer<'s, 'a> {
    sweep: &'s Sweep<'a>,
    rec: Recorder<std::fs::File>,
    head: Vec<String>,
    conv: Vec<Option<(f64, f64)>>,
    row: Vec<f64>,
    /// The rows as computed, for the figures.
    data: Vec<Vec<f64>>,
    /// A sample's statistics (`sample.csv`) are taken from the rows as the CSV shows them.
    sampled: bool,
    shown_rows: Vec<Vec<f64>>,
    failed: Vec<PointFailure>,
    counts: Counts,
    write_error: Option<std::io::Error>,
}

impl<'s, 'a> Writer<'s, 'a> {
    fn new(sweep: &'s Sweep<'a>, csv: &Path) -> Result<Writer<'s, 'a>, RunError> {
        let (model, process) = (sweep.model, sweep.process);
        let head: Vec<String> = sweep
            .cols
            .iter()
            .map(|v| header(model, &process.display, *v))
            .collect();
        let rec = Recorder::create(csv, &head).map_err(|e| io(csv, e))?;
        Ok(Writer {
            sweep,
            rec,
            conv: crate::conversions(&process.display, &sweep.cols),
            row: vec![0.0; sweep.cols.len()],
            head,
            data: Vec::new(),
            sampled: process.sweeps.iter().any(|s| s.joint.is_some()),
            shown_rows: Vec::new(),
            failed: Vec::new(),
            counts: Vec::new(),
            write_error: None,
        })
    }

    /// Line `l`'s points.
    fn take(&mut self, l: usize, (points, counts): Line) {
        let sweep = self.sweep;
        merge_counts(&mut self.counts, counts);
        for (k, p) in points.into_iter().enumerate() {
            let point = l * sweep.line_len + k;
            let raw = match p {
                Ok(raw) => raw,
                Err(error) => {
                    // The failed point's row: its sweep values, then NaN.
                    let index = sweep.odometer.index(point);
                    let mut raw: Vec<f64> = sweep
                        .process
                        .sweeps
                        .iter()
                        .zip(&index)
                        .map(|(s, &i)| s.values[i])
                        .collect();
                    raw.resize(sweep.cols.len(), f64::NAN);
                    self.failed.push(PointFailure {
                        at: sweep.at(point),
                        error,
                    });
                    raw
                }
            };
            for ((slot, x), c) in self.row.iter_mut().zip(&raw).zip(&self.conv) {
                *slot = crate::shown(*x, *c);
            }
            if self.write_error.is_none()
                && let Err(e) = self.rec.row(&self.row)
            {
                self.write_error = Some(e);
            }
            if !sweep.process.plots.is_empty() {
                self.data.push(raw);
            }
            if self.sampled {
                self.shown_rows.push(self.row.clone());
            }
        }
    }

    /// Closes the CSV and draws the figures.
    fn finish(mut self, csv: &Path) -> Result<RunSummary, RunError> {
        let sweep = self.sweep;
        if let Some(e) = self.write_error.take() {
            return Err(io(csv, e));
        }
        self.rec.finish().map_err(|e| io(csv, e))?;
        let columns: Vec<Option<VarId>> = sweep.cols.iter().map(|v| Some(*v)).collect();
        // The curves' families: the sweeps outside the first wheel (the x axis's).
        let first = sweep.odometer.first().0;
        let families: Vec<usize> = (0..sweep.swept.len())
            .filter(|i| !first.contains(i))
            .collect();
        let figs = figures(
            sweep.model,
            &sweep.process.plots,
            &columns,
            &families,
            &self.data,
        );
        let plots = write_figures(csv, "static", &figs)?;
        let summary = if self.sampled {
            let n = sweep.swept.len();
            // The grid sweeps: the statistics are taken at each of their points.
            let grid: Vec<usize> = (0..n)
                .filter(|&i| sweep.process.sweeps[i].joint.is_none())
                .collect();
            let grid_names: Vec<String> = grid.iter().map(|&i| self.head[i].clone()).collect();
            let points: Vec<(Vec<f64>, Vec<f64>)> = self
                .shown_rows
                .iter()
                .map(|r| (grid.iter().map(|&i| r[i]).collect(), r[n..].to_vec()))
                .collect();
            let names = &self.head[n..];
            Some(crate::summary::write_sample(
                csv,
                &grid_names,
                names,
                &points,
            )?)
        } else {
            None
        };
        Ok(RunSummary {
            engine: String::new(),
            failed: self.failed,
            summary,
            rows: self.rec.rows(),
            iterations: self.counts,
            plots,
            integrator: None,
        })
    }
}

fn io(csv: &Path, source: std::io::Error) -> RunError {
    RunError::Io {
        path: csv.display().to_string(),
        source,
    }
}
