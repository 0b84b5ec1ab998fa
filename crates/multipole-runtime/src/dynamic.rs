//! The dynamic Process manager: the clock, the states in a vector, their derivatives from the
//! plan, inputs from sources, hard stops and discrete switches (each located inside the step
//! where its condition comes to hold), integrated by RK4, BDF or dopri5.

use std::path::Path;

use crate::ops::BinaryOp;
use crate::process::{DynamicProcess, InitMode, Method, RecordRate, Source};
use crate::{Expr, Model, VarId, eval};
use multipole_solve::{
    LoopMethod, LoopSettings, LoopSystem, LoopWork, OdeSystem, Recorder, Rk4, Stop, solve_loop,
};

use crate::error::{At, RunError};
use crate::machine::Machine;
use crate::program::Program;
use crate::shard::ShardFile;
use crate::{
    Integrated, RunSummary, columns, first_not_finite, header, initial_values, loop_error,
};

/// What the command line may change of a dynamic process.
#[derive(Clone, Debug, Default)]
pub struct DynamicOptions {
    pub method: Option<Method>,
    pub step: Option<f64>,
    pub until: Option<f64>,
    /// Where the run reports how far it is, as the bits of an `f64` fraction in [0, 1], for a
    /// progress bar drawn by the caller.
    pub progress: Option<crate::Progress>,
    /// Generated code for the plan's steps (see [`crate::Native`]).
    pub native: Option<crate::Native>,
    /// Relative and absolute tolerances of the adaptive methods (`bdf`, `dopri5`), instead of
    /// 1e-9 and 1e-12.
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    /// How BDF's Jacobian is held: `None` chooses (sparse but for small dense systems).
    pub jacobian: Option<Jacobian>,
    /// How many sweep points run at once (`--jobs`); `None` for every core.
    pub jobs: Option<usize>,
    /// Run only this shard's sweep points, into its shard file (see [`crate::merge_dynamic`]);
    /// a transient without sweeps runs whole in shard 0.
    pub shard: Option<crate::Shard>,
    /// The interpreter, or machine code compiled when the run starts (`--engine`).
    pub engine: crate::Engine,
}

/// How BDF's Jacobian is held and factored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Jacobian {
    /// nalgebra's dense LU, one column of differences per evaluation.
    Dense,
    /// A sparse LU over the plan's pattern (in its band where the pattern is banded, else
    /// faer's), the columns that share no row grouped.
    Sparse,
}

/// The states, derivatives, inputs, stops and switches of a transient over a machine.
struct Transient<'p> {
    m: Machine<'p>,
    model: &'p Model,
    states: Vec<u32>,
    inputs: Vec<(u32, Source)>,
    /// The first failure since the last accepted point ([`Transient::accept`]): an
    /// integrator's trial (a BDF Newton iterate, a difference probe, a line-search step) may
    /// fail and be rejected, so a failure counts only at a point the method accepts, or when
    /// the method cannot go on.
    failure: Option<RunError>,
    /// Evaluations of the derivatives since the integration started.
    evaluations: u64,
}

impl Transient<'_> {
    /// Forgets the failures of the trials before an accepted point.
    fn accept(&mut self) {
        self.failure = None;
    }
}

impl Transient<'_> {
    /// The name of the `i`-th state.
    fn state_name(&self, i: usize) -> &str {
        self.m
            .prog
            .var_of(self.states[i])
            .map_or("?", |v| self.model.var(v).name.as_str())
    }
}

impl OdeSystem for Transient<'_> {
    fn dim(&self) -> usize {
        self.states.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.evaluations += 1;
        for (slot, s) in &self.inputs {
            self.m.slots[*slot as usize] = s.value(t);
        }
        self.m.set_states(y);
        if let Err(f) = self.m.run_with_derivatives() {
            if self.failure.is_none() {
                self.failure = Some(loop_error(self.model, self.m.prog, f, At::Time(t)));
            }
            dy.fill(f64::NAN);
            return;
        }
        self.m.get_derivatives(dy);
        // The computed variables are scanned (for the first one not finite, to name it) only
        // when a derivative is not finite; record rows scan them all.
        if self.failure.is_none() && dy.iter().any(|d| !d.is_finite()) {
            // What only the records read is computed too, so that the scan sees this state.
            let _ = self.m.run_extra();
            self.failure = first_not_finite(self.model, self.m.prog, &self.m.slots, &At::Time(t));
            if self.failure.is_none()
                && let Some(i) = dy.iter().position(|d| !d.is_finite())
            {
                self.failure = Some(RunError::NotFinite {
                    var: format!("der {}", self.state_name(i)),
                    value: dy[i],
                    at: At::Time(t),
                });
            }
        }
    }
}

/// Solves der = 0 for the states, by Newton from the given values.
struct Equilibrium<'a, 'p>(&'a mut Transient<'p>);

impl LoopSystem for Equilibrium<'_, '_> {
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        self.0.rhs(0.0, x, r);
    }

    /// The residuals are derivatives, not the states' units.
    fn is_update(&self, _i: usize) -> bool {
        false
    }
}

/// The largest number of fixed steps a run may take (beyond it, a step is surely mistyped).
const MAX_STEPS: f64 = 1e10;

/// The time grid of a fixed-step run: `steps` steps of `h`, the last one shortened so that the
/// run ends exactly at `until`.
#[derive(Clone, Copy, Debug)]
struct Grid {
    h: f64,
    until: f64,
    steps: u64,
}

impl Grid {
    fn new(h: f64, until: f64) -> Grid {
        // A last step shorter than a millionth of `h` is round-off of `until / h`.
        let steps = (until / h - 1e-6).ceil().max(1.0) as u64;
        Grid { h, until, steps }
    }

    /// The time after `k` steps: `k h` (so that the times stay on the grid), `until` at the end.
    fn time(&self, k: u64) -> f64 {
        if k >= self.steps {
            self.until
        } else {
            k as f64 * self.h
        }
    }

    /// The step from the time after `k` steps: `h`, but the last one, which ends at `until`.
    fn step(&self, k: u64) -> f64 {
        if k + 1 >= self.steps {
            self.until - self.time(k)
        } else {
            self.h
        }
    }
}

/// What a transient's driver follows besides the system and its rows: the stops, the modes'
/// switches, the time grid and every how many steps a row is written.
struct Course<'a> {
    stops: &'a [Stop],
    modes: &'a [(u32, Expr, Expr)],
    grid: Grid,
    every: u64,
}

/// Checks the time settings of a run (as the process's own are checked, E0132).
fn check_times(until: f64, h: f64, opts: &DynamicOptions) -> Result<(), RunError> {
    for (name, value) in [
        ("rtol", opts.rtol),
        ("atol", opts.atol),
        ("until", Some(until)),
        ("step", Some(h)),
    ] {
        if let Some(v) = value
            && !(v.is_finite() && v > 0.0)
        {
            return Err(RunError::Setup(format!(
                "{name} must be a positive number, not {}",
                short(v)
            )));
        }
    }
    let steps = until / h;
    if steps > MAX_STEPS {
        let steps = match steps.is_finite() {
            true => format!("{steps:.1e} steps"),
            false => "more steps than a number holds".to_string(),
        };
        return Err(RunError::Setup(format!(
            "a step of {} s until {} s is {steps}, more than {MAX_STEPS:e}: give a longer step",
            short(h),
            short(until)
        )));
    }
    Ok(())
}

/// `v` as a message shows a setting: in plain digits for the usual ones (`0.001`, `2.5`), with
/// an exponent where they would be many (`1e-300`, not three hundred digits).
fn short(v: f64) -> String {
    let plain = v.to_string();
    match plain.len() > 12 {
        true => format!("{v:e}"),
        false => plain,
    }
}

/// Who is handed a transient's rows one by one; `false` back stops the run.
pub type RowSink<'a> = dyn FnMut(&[f64]) -> bool + 'a;

/// Writes the rows of a transient: evaluates the plan at an accepted point and writes it.
pub(crate) struct Rows<'a> {
    pub(crate) recs: Vec<VarId>,
    /// How each recorded variable is shown.
    pub(crate) conv: Vec<Option<(f64, f64)>>,
    pub(crate) row: Vec<f64>,
    pub(crate) dy: Vec<f64>,
    /// Where the rows are written as they come; `None` for a sweep's point, whose rows are
    /// kept in `data` and written in point order.
    pub(crate) rec: Option<Recorder<std::fs::File>>,
    /// The rows as computed, kept for the plots (and a sweep's CSV).
    pub(crate) data: Option<Vec<Vec<f64>>>,
    /// Who is handed each row as the CSV shows it (a library's caller); `false` back ends
    /// the run there.
    pub(crate) sink: Option<&'a mut RowSink<'a>>,
    pub(crate) csv: &'a Path,
}

impl Rows<'_> {
    fn io(&self, e: std::io::Error) -> RunError {
        RunError::Io {
            path: self.csv.display().to_string(),
            source: e,
        }
    }

    /// Evaluates the plan at `(t, y)` (an accepted point: the failures of earlier trials are
    /// forgotten) and writes a row; a failure there ends the run.
    fn write(&mut self, sys: &mut Transient<'_>, t: f64, y: &[f64]) -> Result<(), RunError> {
        sys.accept();
        sys.rhs(t, y, &mut self.dy);
        if let Some(e) = sys.failure.take() {
            return Err(e);
        }
        let (model, prog) = (sys.model, sys.m.prog);
        let at = At::Time(t);
        sys.m
            .run_extra()
            .map_err(|f| loop_error(model, prog, f, at.clone()))?;
        if let Some(e) = first_not_finite(model, prog, &sys.m.slots, &at) {
            return Err(e);
        }
        self.row[0] = t;
        for (slot, v) in self.row[1..].iter_mut().zip(&self.recs) {
            *slot = sys.m.slots[prog.rep[v.index()] as usize];
        }
        // The figures convert the values as computed; the CSV shows them in its units.
        if let Some(data) = &mut self.data {
            data.push(self.row.clone());
        }
        if self.rec.is_none() && self.sink.is_none() {
            return Ok(());
        }
        if self.conv.iter().any(Option::is_some) {
            for (slot, c) in self.row[1..].iter_mut().zip(&self.conv) {
                *slot = crate::shown(*slot, *c);
            }
        }
        if let Some(sink) = &mut self.sink
            && !sink(&self.row)
        {
            return Err(RunError::Stopped(t));
        }
        let Some(rec) = &mut self.rec else {
            return Ok(());
        };
        let written = rec.row(&self.row);
        written.map_err(|e| self.io(e))
    }

    /// Flushes the rows written (also after a failure, so that they stay on disk).
    fn finish(&mut self) -> Result<(), RunError> {
        match &mut self.rec {
            Some(rec) => {
                let done = rec.finish();
                done.map_err(|e| self.io(e))
            }
            None => Ok(()),
        }
    }
}

/// What a dynamic run and its merge share: the process's settings resolved against `opts`,
/// the compiled program, the recorded variables and the run's fingerprint (taken when asked:
/// only shards and merges need it), given to `then`.
fn prepared(
    model: &Model,
    prog: &Program,
    opts: &DynamicOptions,
    then: impl FnOnce(&Point<'_>, &[VarId], &dyn Fn() -> u64) -> Result<RunSummary, RunError>,
) -> Result<RunSummary, RunError> {
    let Some(process) = &model.dynamic_process else {
        return Err(RunError::Setup(format!(
            "`{}` has no dynamic process",
            model.name
        )));
    };
    // The command line's settings over the process's own.
    let opts = &DynamicOptions {
        step: opts.step.or(process.step),
        rtol: opts.rtol.or(process.rtol),
        atol: opts.atol.or(process.atol),
        ..opts.clone()
    };
    let method = opts.method.unwrap_or(process.method);
    let until = opts.until.unwrap_or(process.until);
    let h = opts.step.unwrap_or(until / 10_000.0);
    check_times(until, h, opts)?;
    let grid = Grid::new(h, until);
    let available = crate::memory::available_bytes();
    crate::memory::check(prog, None, available)?;
    if opts.native.is_some() && opts.native.map(|n| n.fingerprint) != Some(prog.fingerprint()) {
        return Err(RunError::Setup(
            "the generated code was made from another plan: generate it again".to_string(),
        ));
    }
    let recs = recorded_vars(model, process);
    // A transient without sweeps is one thread of work: its code may be compiled on another.
    let code = crate::Code::new(prog, opts.engine, process.sweeps.is_empty());
    let run = Point {
        model,
        process,
        prog,
        compiled: code.ready(),
        pending: code.pending(),
        opts,
        method,
        grid,
        every: record_every(process.records.iter().filter_map(|r| r.rate), h, grid.steps),
    };
    // What shards of this run must share with each other and with their merge.
    let fingerprint = || {
        crate::shard::fingerprint(
            prog,
            &initial_values(model),
            &[
                process,
                &(method, until, h, opts.rtol, opts.atol, opts.jacobian),
                &"dynamic",
            ],
        )
    };
    let mut summary = then(&run, &recs, &fingerprint)?;
    summary.engine = code.engine();
    Ok(summary)
}

/// Runs the dynamic process of `model` with its plan, writing `csv`: time, then the recorded
/// variables, at the recording rate (by default 1,000 rows over the run); with sweeps, their
/// values first and one whole transient per point. Or, with a shard in the
/// options, only the shard's points, into its file (see [`crate::shard_path`]).
pub fn run_dynamic(
    model: &Model,
    prog: &Program,
    csv: &Path,
    opts: &DynamicOptions,
) -> Result<RunSummary, RunError> {
    prepared(model, prog, opts, |run, recs, fingerprint| {
        if !run.process.sweeps.is_empty() {
            return crate::sweep::run_sweep(run, recs, csv, fingerprint);
        }
        let Some(shard) = run.opts.shard else {
            return run_once(run, recs, csv);
        };
        // Nothing to split: shard 0 runs the transient whole, and merge copies its files.
        let mut file = ShardFile::<crate::shard::DynamicUnit>::new(shard, fingerprint(), 0);
        let summary = if shard.index == 0 {
            let summary = run_once(run, recs, csv)?;
            let written = std::iter::once(csv.to_path_buf())
                .chain(summary.summary.clone())
                .chain(summary.plots.iter().cloned());
            file.whole = written
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            summary
        } else {
            RunSummary::default()
        };
        file.write(&crate::shard_path(csv))?;
        Ok(summary)
    })
}

/// Joins the shards of a dynamic process (their files, one per shard, in any order) into the
/// CSV, figures, surfaces and summaries the unsharded run writes, byte for byte; `opts` are
/// the options the shards ran with.
pub fn merge_dynamic(
    model: &Model,
    prog: &Program,
    csv: &Path,
    opts: &DynamicOptions,
    shards: &[std::path::PathBuf],
) -> Result<RunSummary, RunError> {
    prepared(model, prog, opts, |run, recs, fingerprint| {
        if !run.process.sweeps.is_empty() {
            return crate::sweep::merge_sweep(run, recs, csv, fingerprint(), shards);
        }
        let files = crate::shard::read_all::<crate::shard::DynamicUnit>(shards, fingerprint(), 0)?;
        crate::shard::copy_whole(&files[0], csv)
    })
}

/// A transient without sweeps, its rows written as they come.
fn run_once(run: &Point<'_>, recs: &[VarId], csv: &Path) -> Result<RunSummary, RunError> {
    let (model, process) = (run.model, run.process);
    let mut head = vec!["time [s]".to_string()];
    head.extend(recs.iter().map(|v| header(model, &process.display, *v)));
    let rec = Recorder::create(csv, &head).map_err(|e| RunError::Io {
        path: csv.display().to_string(),
        source: e,
    })?;
    let mut rows = Rows {
        row: vec![0.0; head.len()],
        dy: Vec::new(),
        recs: recs.to_vec(),
        conv: crate::conversions(&process.display, recs),
        rec: Some(rec),
        data: (!process.plots.is_empty() || !process.summaries.is_empty()).then(Vec::new),
        sink: None,
        csv,
    };
    let values = initial_values(model);
    let ran = run.run(&values, &mut rows);
    rows.finish()?;
    let (integrated, iterations) = ran?;
    let data = rows.data.take().unwrap_or_default();
    let mut plots = dynamic_plots(model, process, recs, &data, csv)?;
    let stats = crate::summary::of_rows(process, recs, &data);
    let summary = crate::summary::write(model, process, csv, &[(Vec::new(), stats, false)])?;
    let summary = summary.map(|(path, figs)| {
        plots.extend(figs);
        path
    });
    Ok(RunSummary {
        engine: String::new(),
        rows: rows.rec.as_ref().map_or(0, Recorder::rows),
        iterations,
        plots,
        integrator: Some(integrated),
        failed: Vec::new(),
        summary,
    })
}

/// The columns of a dynamic process's CSV without sweeps, as its header names them: time,
/// then what it records (and plots, summarises or draws as a surface).
pub fn dynamic_header(model: &Model) -> Result<Vec<String>, RunError> {
    let process = model
        .dynamic_process
        .as_ref()
        .ok_or_else(|| RunError::Setup(format!("`{}` has no dynamic process", model.name)))?;
    let mut head = vec!["time [s]".to_string()];
    head.extend(
        recorded_vars(model, process)
            .iter()
            .map(|v| header(model, &process.display, *v)),
    );
    Ok(head)
}

/// What a transient records: the process's records and plots, then what it summarises or
/// draws as a surface (both are taken from the rows), but not what a sweep gives a value.
fn recorded_vars(model: &Model, process: &DynamicProcess) -> Vec<VarId> {
    // A swept parameter is a leading column of a sweep's CSV, constant over its transient; a
    // swept state's leading column is its initial value, and it is recorded as it changes.
    let skip: Vec<VarId> = process
        .sweeps
        .iter()
        .filter(|s| model.var(s.var).kind != crate::VarKind::State)
        .map(|s| s.var)
        .collect();
    let mut recs = columns(&process.records, &process.plots, &skip);
    for v in process
        .summaries
        .iter()
        .map(|s| s.var)
        .chain(process.surfaces.iter().map(|f| f.z))
    {
        if !recs.contains(&v) {
            recs.push(v);
        }
    }
    recs
}

/// Runs the dynamic process of `model` (without sweeps) with its program, handing each
/// recorded row, as the CSV would show it (the columns of [`dynamic_header`]), to `on_row`
/// instead of writing a file; `on_row` returning `false` stops the run there
/// ([`RunError::Stopped`]). No figures or summaries are made.
pub fn run_dynamic_rows(
    model: &Model,
    prog: &Program,
    opts: &DynamicOptions,
    on_row: &mut dyn FnMut(&[f64]) -> bool,
) -> Result<RunSummary, RunError> {
    prepared(model, prog, opts, |run, recs, _| {
        if !run.process.sweeps.is_empty() {
            return Err(RunError::Setup(
                "a sweep's transients are run into a CSV (`run_dynamic`), not row by row"
                    .to_string(),
            ));
        }
        let nowhere = Path::new("");
        let mut rows = Rows {
            row: vec![0.0; 1 + recs.len()],
            dy: Vec::new(),
            recs: recs.to_vec(),
            conv: crate::conversions(&run.process.display, recs),
            rec: None,
            data: None,
            sink: Some(on_row),
            csv: nowhere,
        };
        let (integrated, iterations) = run.run(&initial_values(model), &mut rows)?;
        Ok(RunSummary {
            engine: String::new(),
            rows: 0,
            iterations,
            plots: Vec::new(),
            integrator: Some(integrated),
            failed: Vec::new(),
            summary: None,
        })
    })
}

/// What every transient of a process shares: the program, the settings resolved against the
/// command line's, the time grid and the recording rate.
pub(crate) struct Point<'a> {
    pub model: &'a Model,
    pub process: &'a DynamicProcess,
    pub prog: &'a Program,
    /// Machine code for `prog`, when the run compiles it before it starts.
    pub compiled: Option<&'a dyn crate::Compiled>,
    /// Machine code for `prog` being compiled while the run goes on.
    pub pending: Option<&'a crate::machine::Pending>,
    pub opts: &'a DynamicOptions,
    method: Method,
    grid: Grid,
    every: u64,
}

/// What a transient's integrator did, and its loop iterations per block.
pub(crate) type Ran = (Integrated, Vec<(u32, f64, u32, u64)>);

impl Point<'_> {
    /// The same transients under other options (a sweep's points report no progress of their
    /// own).
    pub(crate) fn with_opts<'b>(&'b self, opts: &'b DynamicOptions) -> Point<'b> {
        Point {
            opts,
            grid: self.grid,
            ..*self
        }
    }

    /// One transient from the variables' `values` (given, set, or a sweep point's), its rows
    /// to `rows`.
    pub(crate) fn run(&self, values: &[f64], rows: &mut Rows<'_>) -> Result<Ran, RunError> {
        let (model, prog, process, opts) = (self.model, self.prog, self.process, self.opts);
        let machine = Machine::new(prog, values)
            .with_native(opts.native)
            .with_compiled(self.compiled)
            .with_pending(self.pending);
        let (mut sys, stops, y) = begin(model, process, machine)?;
        let modes = modes(model, prog);
        rows.dy = vec![0.0; y.len()];
        let course = Course {
            stops: &stops,
            modes: &modes,
            grid: self.grid,
            every: self.every,
        };
        // The evaluations of the integration, not of finding the initial state.
        sys.evaluations = 0;
        let (steps, factorisations) = if self.method == Method::Bdf || self.method == Method::Dopri5
        {
            run_adaptive(&mut sys, rows, &course, y, self.method, opts)?
        } else {
            (run_rk4(&mut sys, rows, &course, y, opts)?, 0)
        };
        let integrated = Integrated {
            steps,
            evaluations: sys.evaluations,
            factorisations,
        };
        Ok((integrated, sys.m.iteration_counts()))
    }
}

/// A transient's start from the variables' `values` (given, set, or a sweep point's) on
/// `machine`: its system, with the inputs' sources (their arguments read parameters) and the
/// setup run (it gives every parameter its value after `--set` and the definitions, which the
/// stops' bounds read); its stops; and its initial state, put on them.
fn begin<'p>(
    model: &'p Model,
    process: &DynamicProcess,
    machine: Machine<'p>,
) -> Result<(Transient<'p>, Vec<Stop>, Vec<f64>), RunError> {
    let prog = machine.prog;
    let states: Vec<u32> = prog.derivatives.iter().map(|d| d.0).collect();
    // The states as given: the machine's slots start from the variables' values.
    let given: Vec<f64> = states.iter().map(|&s| machine.slots[s as usize]).collect();
    let inputs: Vec<(u32, Source)> = process
        .inputs
        .iter()
        .map(|i| {
            let source = crate::source_at(model, prog, &machine.slots, &[], i);
            (prog.rep[i.var.index()], source)
        })
        .collect();
    let mut sys = Transient {
        m: machine,
        model,
        states,
        inputs,
        failure: None,
        evaluations: 0,
    };
    sys.m
        .run_setup()
        .map_err(|f| loop_error(model, prog, f, At::Init))?;
    let stops = stops(model, prog, &sys.states, &sys.m.slots);
    let mut y = initial_state(model, &mut sys, process.init, given)?;
    multipole_solve::apply_stops(&stops, &mut y);
    Ok((sys, stops, y))
}

/// The initial state: as `given`, at equilibrium (der = 0 by Newton from the given values),
/// or the steady state of the same scheme.
fn initial_state(
    model: &Model,
    sys: &mut Transient<'_>,
    init: InitMode,
    given: Vec<f64>,
) -> Result<Vec<f64>, RunError> {
    let prog = sys.m.prog;
    let mut y = given;
    match init {
        InitMode::Given => {}
        InitMode::Equilibrium => {
            let settings = LoopSettings {
                method: LoopMethod::Newton,
                max_iter: 200,
                ..LoopSettings::default()
            };
            let mut w = LoopWork::default();
            let solved = solve_loop(&mut Equilibrium(sys), &mut y, &settings, &mut w);
            // The trials' failures are rejected trials; what counts is the last iterate.
            sys.accept();
            if let Err(e) = solved {
                // What was not a number there: the first computed variable, or else the
                // derivative.
                let mut dy = vec![0.0; y.len()];
                sys.rhs(0.0, &y, &mut dy);
                let why = match sys.failure.take() {
                    Some(RunError::NotFinite { var, value, .. }) => {
                        format!("; `{var}` is {value} there")
                    }
                    Some(other) => format!("; {other}"),
                    None => String::new(),
                };
                return Err(RunError::Setup(format!(
                    "no equilibrium (der = 0) found {}: {e}{why}",
                    At::Init
                )));
            }
        }
        InitMode::Steady => {
            // The transient's plan at the written initial state gives every variable a value
            // near the steady state: the steady plan's tears start from those.
            let mut dy0 = vec![0.0; y.len()];
            sys.rhs(0.0, &y, &mut dy0);
            let _ = sys.m.run_extra();
            sys.accept();
            let seed: Vec<f64> = (0..model.vars.len())
                .map(|v| sys.m.slots[prog.rep[v] as usize])
                .collect();
            let vars = sys
                .states
                .iter()
                .map(|&s| {
                    prog.var_of(s).ok_or_else(|| {
                        RunError::Setup(format!("internal error: state slot {s} holds no variable"))
                    })
                })
                .collect::<Result<Vec<VarId>, RunError>>()?;
            y = steady_states(model, &vars, &seed)?;
        }
    }
    Ok(y)
}

/// The classical RK4 with a fixed step, the last one shortened to end at `until`; modes switch
/// between steps.
fn run_rk4(
    sys: &mut Transient<'_>,
    rows: &mut Rows<'_>,
    course: &Course<'_>,
    mut y: Vec<f64>,
    opts: &DynamicOptions,
) -> Result<u64, RunError> {
    let grid = course.grid;
    let mut rk = Rk4::new(y.len());
    let mut work = Switches::default();
    for k in 0..=grid.steps {
        let t = grid.time(k);
        // The switches read the values at the current state: the row's evaluation, or the
        // previous step's at its end.
        if k % course.every == 0 || k == grid.steps {
            crate::report(&opts.progress, k as f64 / grid.steps as f64);
            rows.write(sys, t, &y)?;
        }
        if k == grid.steps {
            break;
        }
        rk4_step(
            sys,
            course,
            &mut rk,
            &mut work,
            t,
            &mut y,
            grid.step(k),
            grid.time(k + 1),
        )?;
    }
    Ok(grid.steps)
}

/// One RK4 step from `(t, y)` of `h`, to `t_next`: what a fixed-step run and a stepped
/// transient do between two points. The machine's slots hold the values at `(t, y)`; the
/// modes whose condition holds there switch first. A mode whose condition comes to hold
/// inside the step switches where it does: the step is taken again to that time (the
/// crossing located by [`first_switch`]), the mode switched, and the rest of the step taken
/// from there. With modes, the step ends with the slots at `(t_next, y)`.
#[allow(clippy::too_many_arguments)] // reason: the step's system, course, method and buffers, each once
fn rk4_step(
    sys: &mut Transient<'_>,
    course: &Course<'_>,
    rk: &mut Rk4,
    work: &mut Switches,
    mut t: f64,
    y: &mut [f64],
    mut h: f64,
    t_next: f64,
) -> Result<(), RunError> {
    let (modes, stops) = (course.modes, course.stops);
    // RK4 has no trials: a failure in any stage ends the run.
    sys.accept();
    if modes.is_empty() {
        rk.step(sys, stops, t, y, h);
        return stepped(sys, y, t_next);
    }
    work.dy.resize(y.len(), 0.0);
    if switch_at(modes, &mut sys.m.slots, t, &mut work.last) {
        // What the switched modes wait for now reads the values in their new modes.
        evaluate(sys, t, y, &mut work.dy)?;
    }
    // Each located switch masks its mode for the rest of the step (`chattering`), so the
    // loop ends after at most one location per mode.
    let step = h;
    loop {
        mark_waiting(modes, &sys.m.slots, &mut work.g);
        work.chattering(t, step);
        work.y.clear();
        work.y.extend_from_slice(y);
        rk.step(sys, stops, t, y, h);
        stepped(sys, y, t_next)?;
        evaluate(sys, t_next, y, &mut work.dy)?;
        if !crossed(modes, &sys.m.slots, &work.g) {
            return Ok(());
        }
        let (t0, y0, dy) = (t, &work.y, &mut work.dy);
        let at = first_switch(sys, modes, &work.g, (t, t_next), |sys, x| {
            y.copy_from_slice(y0);
            rk.step(sys, stops, t0, y, x - t0);
            stepped(sys, y, x)?;
            evaluate(sys, x, y, dy)
        })?;
        switch_at(modes, &mut sys.m.slots, at, &mut work.last);
        evaluate(sys, at, y, &mut work.dy)?;
        if at >= t_next {
            return Ok(());
        }
        (t, h) = (at, t_next - at);
    }
}

/// After a step to `t`: the failure of a stage (a loop that did not converge), the cause of
/// any value that is not a number, or else the first state that is not finite.
fn stepped(sys: &mut Transient<'_>, y: &[f64], t: f64) -> Result<(), RunError> {
    if let Some(e) = sys.failure.take() {
        return Err(e);
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(RunError::NotFinite {
            var: sys.state_name(i).to_string(),
            value: y[i],
            at: At::Time(t),
        });
    }
    Ok(())
}

/// Evaluates the system at `(t, y)`, so that the slots hold its values; its failure.
fn evaluate(sys: &mut Transient<'_>, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RunError> {
    sys.rhs(t, y, dy);
    match sys.failure.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// What locating the modes' switches inside a step keeps: each mode's watched condition's
/// function at the step's start (NaN where it held there already, so that it is no crossing
/// of this step, or where the mode chatters), when each mode last switched, the states at the
/// start (RK4 takes the step again to trial times) or at a trial time (BDF's interpolant), and
/// the derivatives' scratch.
#[derive(Clone, Debug, Default)]
struct Switches {
    g: Vec<f64>,
    last: Vec<f64>,
    y: Vec<f64>,
    dy: Vec<f64>,
}

impl Switches {
    /// A mode that switched less than a step `h` before the step's start `t0` chatters (a
    /// relay without hysteresis sliding on its threshold, whose crossings come ever closer):
    /// it is not located in this step but switched at its end, as if it had held at the
    /// start, so that sliding costs what it did before and every restart makes a step's
    /// progress.
    fn chattering(&mut self, t0: f64, h: f64) {
        for (g, last) in self.g.iter_mut().zip(&self.last) {
            if t0 - last < h {
                *g = f64::NAN;
            }
        }
    }
}

/// Turns the switches whose watched condition holds, at time `t`, remembering when each
/// turned (`last`, one per mode); whether any did.
fn switch_at(modes: &[(u32, Expr, Expr)], slots: &mut [f64], t: f64, last: &mut Vec<f64>) -> bool {
    last.resize(modes.len(), f64::NEG_INFINITY);
    switch_where(modes, slots, holds, |i| last[i] = t)
}

/// Marks what each mode waits for at the slots, as a step starts (see [`Switches`]).
fn mark_waiting(modes: &[(u32, Expr, Expr)], slots: &[f64], g: &mut Vec<f64>) {
    g.clear();
    g.extend(modes.iter().map(|m| {
        let cond = watched(slots, m);
        if holds(cond, slots) {
            f64::NAN
        } else {
            zero_crossing(cond, slots)
        }
    }));
}

/// Whether a mode's watched condition that did not hold at the step's start (`g`, see
/// [`mark_waiting`]) holds at the slots.
fn crossed(modes: &[(u32, Expr, Expr)], slots: &[f64], g: &[f64]) -> bool {
    modes
        .iter()
        .zip(g)
        .any(|(m, g)| !g.is_nan() && holds(watched(slots, m), slots))
}

/// The earliest time in `(lo, hi]` at which a mode's watched condition that did not hold at
/// `lo` (`g`, see [`mark_waiting`]) holds, the slots holding the values at `hi`, where one
/// does. `at(sys, t)` evaluates the system at a time inside the step (its slots, and the
/// caller's states there); each condition's crossing is closed in on by
/// [`multipole_solve::first_holding`] on its [`zero_crossing`] function, to a ten-billionth
/// of the step. Ends with the system evaluated at the time it returns, where the condition
/// holds.
fn first_switch<'p>(
    sys: &mut Transient<'p>,
    modes: &[(u32, Expr, Expr)],
    g: &[f64],
    (lo, hi): (f64, f64),
    mut at: impl FnMut(&mut Transient<'p>, f64) -> Result<(), RunError>,
) -> Result<f64, RunError> {
    let tol = 1e-10 * (hi - lo) + 4.0 * f64::EPSILON * hi.abs();
    let mut first = hi;
    // Whether the slots hold the values at `first`.
    let mut there = true;
    for (m, &g_lo) in modes.iter().zip(g) {
        if g_lo.is_nan() {
            continue;
        }
        if !there {
            at(sys, first)?;
            there = true;
        }
        let slots = &sys.m.slots;
        let cond = watched(slots, m);
        if !holds(cond, slots) {
            continue;
        }
        let g_hi = zero_crossing(cond, slots);
        first = multipole_solve::first_holding(
            |x| {
                at(sys, x)?;
                let slots = &sys.m.slots;
                Ok((holds(cond, slots), zero_crossing(cond, slots)))
            },
            (lo, g_lo),
            (first, g_hi),
            tol,
        )?;
        there = false;
    }
    if !there {
        at(sys, first)?;
    }
    Ok(first)
}

/// The modes' switches of an adaptive run: after each accepted step, the first crossing
/// inside it, located on the method's interpolant; the method restarts there.
struct ModeEvents<'c> {
    modes: &'c [(u32, Expr, Expr)],
    work: Switches,
}

impl<'c> ModeEvents<'c> {
    /// The switches of a run starting at `(t, y)`: there the modes whose condition holds
    /// switch, and what each waits for is marked.
    fn new(modes: &'c [(u32, Expr, Expr)], sys: &mut Transient<'_>, t: f64, y: &[f64]) -> Self {
        use multipole_solve::Events;
        let mut events = ModeEvents {
            modes,
            work: Switches::default(),
        };
        if !modes.is_empty() {
            events.switch(sys, t, y);
        }
        events
    }
}

impl<'p> multipole_solve::Events<Transient<'p>> for ModeEvents<'_> {
    fn after_step(
        &mut self,
        sys: &mut Transient<'p>,
        step: &multipole_solve::Step<'_>,
    ) -> Option<f64> {
        // A step the method accepted: the failures of its trials do not count.
        sys.accept();
        let modes = self.modes;
        if modes.is_empty() {
            return None;
        }
        self.work.chattering(step.t0, step.t - step.t0);
        let Switches { g, y, dy, .. } = &mut self.work;
        dy.resize(step.y.len(), 0.0);
        y.resize(step.y.len(), 0.0);
        sys.rhs(step.t, step.y, dy);
        sys.accept();
        let slots = &sys.m.slots;
        if !crossed(modes, slots, g) {
            // A condition that held at the start too (a mode that chatters) switches at the
            // step's end.
            if modes.iter().any(|m| holds(watched(slots, m), slots)) {
                return Some(step.t);
            }
            mark_waiting(modes, slots, g);
            return None;
        }
        let located = first_switch(sys, modes, g, (step.t0, step.t), |sys, x| {
            step.at(x, y);
            evaluate(sys, x, y, dy)
        });
        sys.accept();
        // Where an evaluation inside the step failed, the switch is made at its end.
        Some(located.unwrap_or(step.t))
    }

    fn switch(&mut self, sys: &mut Transient<'p>, t: f64, y: &[f64]) -> bool {
        let modes = self.modes;
        let Switches { g, dy, last, .. } = &mut self.work;
        dy.resize(y.len(), 0.0);
        sys.rhs(t, y, dy);
        let changed = switch_at(modes, &mut sys.m.slots, t, last);
        if changed {
            // What the switched modes wait for reads the values in their new modes.
            sys.rhs(t, y, dy);
        }
        sys.accept();
        mark_waiting(modes, &sys.m.slots, g);
        changed
    }
}

/// BDF, or the adaptive explicit pair (`dopri5`), with rows interpolated at the recording
/// times, landing on the inputs' corners, restarted where a mode switches: its steps and
/// factorisations of the Newton matrix.
fn run_adaptive(
    sys: &mut Transient<'_>,
    rows: &mut Rows<'_>,
    course: &Course<'_>,
    y: Vec<f64>,
    method: Method,
    opts: &DynamicOptions,
) -> Result<(u64, u64), RunError> {
    let grid = course.grid;
    let Grid { h, until, steps } = grid;
    // The rows at the fixed-step grid's recorded times, and at the end.
    let times: Vec<f64> = (0..=steps / course.every)
        .map(|k| grid.time(k * course.every))
        .chain((!steps.is_multiple_of(course.every)).then_some(until))
        .collect();
    let settings = adaptive_settings(&sys.inputs, until, course.every as f64 * h, method, opts);
    let mut failure = None;
    let pattern = jacobian_pattern(sys.m.prog, method, opts)?;
    let mut events = ModeEvents::new(course.modes, sys, 0.0, &y);
    let result = multipole_solve::bdf(
        sys,
        course.stops,
        &y,
        0.0,
        until,
        &times,
        &settings,
        pattern.as_deref(),
        |sys, t, y| match rows.write(sys, t, y) {
            Ok(()) => {
                crate::report(&opts.progress, t / until);
                true
            }
            Err(e) => {
                failure = Some(e);
                false
            }
        },
        &mut events,
    );
    if let Some(e) = failure {
        return Err(e);
    }
    match result {
        Ok(stats) => Ok((stats.steps, stats.factorisations)),
        Err(e) => Err(integrator_error(sys, method, e, &mut vec![0.0; y.len()])),
    }
}

/// The adaptive method's settings for a run to `until`: landing on the inputs' corners, a
/// step never longer than `longest` (a recorded row's interval) nor a twentieth of a sine
/// input's period.
fn adaptive_settings(
    inputs: &[(u32, Source)],
    until: f64,
    longest: f64,
    method: Method,
    opts: &DynamicOptions,
) -> multipole_solve::BdfSettings {
    let mut checkpoints: Vec<f64> = inputs
        .iter()
        .flat_map(|(_, s)| s.breakpoints())
        .filter(|&c| c > 0.0 && c < until)
        .collect();
    checkpoints.sort_by(f64::total_cmp);
    let defaults = multipole_solve::BdfSettings::default();
    multipole_solve::BdfSettings {
        h0: opts.step.unwrap_or(1e-6).min(until),
        checkpoints,
        // A mode's condition is tested at each step's end (a crossing is then located inside
        // the step): a step long enough to cross and cross back would miss both.
        max_step: inputs
            .iter()
            .map(|(_, s)| s.max_step())
            .fold(longest, f64::min),
        explicit: method == Method::Dopri5,
        rtol: opts.rtol.unwrap_or(defaults.rtol),
        atol: opts.atol.unwrap_or(defaults.atol),
    }
}

/// The Jacobian's pattern for BDF when it is held sparse (`None`: dense, or no Jacobian),
/// after checking that a dense one fits in memory.
fn jacobian_pattern(
    prog: &Program,
    method: Method,
    opts: &DynamicOptions,
) -> Result<Option<Vec<Vec<usize>>>, RunError> {
    let pattern = prog.state_pattern();
    let sparse = match opts.jacobian {
        Some(Jacobian::Dense) => false,
        Some(Jacobian::Sparse) => true,
        None => use_sparse(&pattern),
    };
    if !sparse && method == Method::Bdf {
        crate::memory::check(prog, Some(pattern.len()), crate::memory::available_bytes())?;
    }
    Ok(sparse.then_some(pattern))
}

/// What an adaptive method's failure says: where and when it stopped, the cause a
/// computation recorded, or else the state that changed fastest at its last accepted step.
fn integrator_error(
    sys: &mut Transient<'_>,
    method: Method,
    e: multipole_solve::BdfError,
    scratch: &mut [f64],
) -> RunError {
    let cause = sys.failure.take().map(Box::new);
    // Without a failure to blame, the state that changes fastest (relative to its size) at
    // the last accepted step: where the method's step had to shrink.
    let fastest = if cause.is_none() && e.y.len() == scratch.len() {
        let y = &e.y;
        sys.rhs(e.t, y, scratch);
        sys.accept();
        y.iter()
            .zip(scratch.iter())
            .enumerate()
            .filter(|(_, (_, d))| d.is_finite())
            .max_by(|(_, (ya, da)), (_, (yb, db))| {
                let rel = |y: f64, d: f64| d.abs() / y.abs().max(1e-12);
                rel(**ya, **da).total_cmp(&rel(**yb, **db))
            })
            .map(|(i, (y, d))| {
                let var = sys.state_name(i).to_string();
                Box::new((var, *y, *d))
            })
    } else {
        None
    };
    RunError::Integrator {
        fastest,
        method: if method == Method::Bdf {
            "the BDF method"
        } else {
            "the adaptive explicit method (dopri5)"
        },
        at: At::Time(e.t),
        message: e.message,
        cause,
    }
}

/// Whether the Jacobian is better sparse (a sparse LU over the plan's pattern, columns
/// grouped by colouring) than dense (nalgebra's LU, one column per evaluation): for all but
/// small systems, and for those too when the pattern leaves most entries out. (The
/// transmission's transient, a small system with a sparse pattern: sparse 0.194 s, dense
/// 0.284 s.)
fn use_sparse(pattern: &[Vec<usize>]) -> bool {
    let n = pattern.len();
    let nnz: usize = pattern.iter().map(Vec::len).sum();
    n > SMALL_SYSTEM || 4 * nnz < n * n
}

/// The number of states up to which a dense Jacobian is considered (see [`use_sparse`]).
const SMALL_SYSTEM: usize = 16;

fn dynamic_plots(
    model: &Model,
    process: &DynamicProcess,
    recs: &[VarId],
    data: &[Vec<f64>],
    csv: &Path,
) -> Result<Vec<std::path::PathBuf>, RunError> {
    let mut columns: Vec<Option<VarId>> = vec![None];
    columns.extend(recs.iter().map(|v| Some(*v)));
    let figs = crate::figures(model, &process.plots, &columns, &[], data);
    crate::write_figures(csv, "dynamic", &figs)
}

/// The interval between the rows a run of `process` with its own settings writes: its step
/// (or a ten-thousandth of its span) times every how many steps a row is written.
pub fn record_interval(process: &DynamicProcess) -> f64 {
    let h = process.step.unwrap_or(process.until / 10_000.0);
    let steps = Grid::new(h, process.until).steps;
    record_every(process.records.iter().filter_map(|r| r.rate), h, steps) as f64 * h
}

/// Every how many steps a row is written.
fn record_every(mut rates: impl Iterator<Item = RecordRate>, h: f64, steps: u64) -> u64 {
    match rates.next() {
        Some(RecordRate::Each(n)) => u64::from(n).max(1),
        Some(RecordRate::Every(dt)) => ((dt / h).round() as u64).max(1),
        None => (steps / 1000).max(1),
    }
}

/// The stops of the states with limits; their bounds read only parameters, from the slots
/// after the setup (so that `--set` and the definitions move them).
fn stops(model: &Model, prog: &Program, states: &[u32], slots: &[f64]) -> Vec<Stop> {
    let value = |e: &Expr| eval(e, &|v| slots[prog.rep[v.index()] as usize], &[]);
    model
        .states
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let (lo, hi) = s.limit.as_ref()?;
            let rate = match &s.der {
                Expr::Var(v) => states.iter().position(|st| *st == prog.rep[v.index()]),
                _ => None,
            };
            Some(Stop {
                state: i,
                lo: value(lo),
                hi: value(hi),
                rate,
            })
        })
        .collect()
}

/// Mode slots with their conditions over representative slots.
fn modes(model: &Model, prog: &Program) -> Vec<(u32, Expr, Expr)> {
    let rep = |e: &Expr| {
        let mut e = e.clone();
        e.map_vars(&|v| VarId(prog.rep[v.index()]));
        e
    };
    model
        .modes
        .iter()
        .map(|m| (prog.rep[m.var.index()], rep(&m.on), rep(&m.off)))
        .collect()
}

/// Where a stop's state stands: -1 on (or below) its lower bound, +1 on its upper one, 0
/// between them.
fn seat(s: &Stop, y: &[f64]) -> i8 {
    let x = y[s.state];
    if x <= s.lo {
        -1
    } else if x >= s.hi {
        1
    } else {
        0
    }
}

/// A function of the slots whose sign is that of `cond` holding (see
/// [`Stepper::event_indicators`]).
fn zero_crossing(cond: &Expr, slots: &[f64]) -> f64 {
    let value = |e: &Expr| eval(e, &|v| slots[v.index()], &[]);
    match cond {
        Expr::Binary(BinaryOp::Gt | BinaryOp::Ge, a, b) => value(a) - value(b),
        Expr::Binary(BinaryOp::Lt | BinaryOp::Le, a, b) => value(b) - value(a),
        c if value(c) != 0.0 => 1.0,
        _ => -1.0,
    }
}

/// The condition a mode waits for: `on` while it is off, `off` while it is on.
fn watched<'m>(slots: &[f64], (slot, on, off): &'m (u32, Expr, Expr)) -> &'m Expr {
    if slots[*slot as usize] == 0.0 {
        on
    } else {
        off
    }
}

/// Whether `cond` holds at the slots.
fn holds(cond: &Expr, slots: &[f64]) -> bool {
    eval(cond, &|v| slots[v.index()], &[]) != 0.0
}

/// Whether `cond` holds where an importer's integrator located an event: a comparison that
/// is within round-off of holding (its indicator above -1e-9 of its sides' size, where the
/// root was put just before the crossing) counts as holding.
fn holds_at_root(cond: &Expr, slots: &[f64]) -> bool {
    holds(cond, slots)
        || match cond {
            Expr::Binary(BinaryOp::Gt | BinaryOp::Ge | BinaryOp::Lt | BinaryOp::Le, a, b) => {
                let value = |e: &Expr| eval(e, &|v| slots[v.index()], &[]);
                let size = value(a).abs().max(value(b).abs());
                zero_crossing(cond, slots) >= -1e-9 * size
            }
            _ => false,
        }
}

/// Turns the switches whose watched condition holds by `test`, telling `turned` the index of
/// each; whether any changed.
fn switch_where(
    modes: &[(u32, Expr, Expr)],
    slots: &mut [f64],
    test: impl Fn(&Expr, &[f64]) -> bool,
    mut turned: impl FnMut(usize),
) -> bool {
    let mut changed = false;
    for (i, m) in modes.iter().enumerate() {
        if test(watched(slots, m), slots) {
            let s = &mut slots[m.0 as usize];
            *s = if *s == 0.0 { 1.0 } else { 0.0 };
            turned(i);
            changed = true;
        }
    }
    changed
}

/// The steady state of the same scheme (its static solution, everything computed, by the
/// program the front end made for it: [`Model::steady`]), for `init steady`.
fn steady_states(model: &Model, states: &[VarId], seed: &[f64]) -> Result<Vec<f64>, RunError> {
    let prog = match &model.steady {
        Some(Ok(prog)) => prog,
        Some(Err(why)) => {
            return Err(RunError::Setup(format!(
                "no steady state can be planned for `init steady`: {why}"
            )));
        }
        None => {
            return Err(RunError::Setup(
                "`init steady` needs the steady state's program, which this model was not given"
                    .to_string(),
            ));
        }
    };
    let mut m = Machine::new(prog, &initial_values(model));
    m.seed_guesses(seed);
    if let Some(p) = &model.dynamic_process {
        for i in &p.inputs {
            let source = crate::source_at(model, prog, &m.slots, &[], i);
            m.slots[prog.rep[i.var.index()] as usize] = source.value(0.0);
        }
    }
    m.run_main()
        .map_err(|f| loop_error(model, prog, f, At::Init))?;
    Ok(states
        .iter()
        .map(|s| m.slots[prog.rep[s.index()] as usize])
        .collect())
}

/// A transient advanced by its caller, interval by interval (what co-simulation needs): from
/// the process's initial state (`init` as the process says), each interval integrated by the
/// process's method (or `opts.method`): RK4 at the process's step (or `opts.step`) on the
/// run's grid, or BDF or dopri5 started afresh at each interval's beginning and landing on its
/// end; the modes switched between steps and the stops applied, as `multipole run` does; inputs
/// follow their sources until the caller gives them values. The values of every variable at
/// the current time are read by [`Stepper::value`].
pub struct Stepper<'p> {
    sys: Transient<'p>,
    stops: Vec<Stop>,
    modes: Vec<(u32, Expr, Expr)>,
    rk: Rk4,
    switches: Switches,
    y: Vec<f64>,
    dy: Vec<f64>,
    /// Each state's scale: the magnitude of its initial value (1 where that is zero).
    nominals: Vec<f64>,
    t: f64,
    h: f64,
    /// The run's end: its grid's last point (a shortened step ends there).
    until: f64,
    /// The adaptive method (`bdf`, `dopri5`) that integrates each interval, or `None` for RK4.
    adaptive: Option<Adaptive>,
    /// Model Exchange's view of each stop: -1 seated on its lower bound, +1 on its upper one,
    /// 0 free (see [`Stepper::derivatives`]).
    seated: Vec<i8>,
    /// What the slots hold at `(t, y)`.
    fresh: Fresh,
    /// Why the transient cannot go on (the first failure), once it has failed.
    failed: Option<String>,
}

/// What a stepper's slots hold at its current time and states: nothing yet, the values the
/// derivatives need (all Model Exchange's integrator asks at every evaluation), or every
/// value, the extras included and scanned for one that is not a number (what a read needs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fresh {
    Stale,
    Derivatives,
    All,
}

/// What a stepper integrating with an adaptive method keeps: its settings (the inputs'
/// corners, the tolerances) and the Jacobian's pattern when it is sparse.
#[derive(Clone, Debug)]
struct Adaptive {
    method: Method,
    settings: multipole_solve::BdfSettings,
    pattern: Option<Vec<Vec<usize>>>,
}

impl std::fmt::Debug for Stepper<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stepper")
            .field("t", &self.t)
            .field("h", &self.h)
            .field("states", &self.y)
            .field("failed", &self.failed)
            .finish()
    }
}

impl<'p> Stepper<'p> {
    /// The transient of `model`'s dynamic process with `prog`, at time 0 (its initial state
    /// found as the process says).
    pub fn new(
        model: &'p Model,
        prog: &'p Program,
        opts: &DynamicOptions,
    ) -> Result<Stepper<'p>, RunError> {
        let process = model
            .dynamic_process
            .as_ref()
            .ok_or_else(|| RunError::Setup(format!("`{}` has no dynamic process", model.name)))?;
        if opts
            .native
            .is_some_and(|n| n.fingerprint != prog.fingerprint())
        {
            return Err(RunError::Setup(
                "the generated code was made from another plan: generate it again".to_string(),
            ));
        }
        // The caller's settings over the process's own.
        let opts = &DynamicOptions {
            step: opts.step.or(process.step),
            rtol: opts.rtol.or(process.rtol),
            atol: opts.atol.or(process.atol),
            ..opts.clone()
        };
        let until = opts.until.unwrap_or(process.until);
        let h = opts.step.unwrap_or(until / 10_000.0);
        check_times(until, h, opts)?;
        let method = opts.method.unwrap_or(process.method);
        let values = initial_values(model);
        let machine = Machine::new(prog, &values).with_native(opts.native);
        let (sys, stops, y) = begin(model, process, machine)?;
        let adaptive = match method {
            Method::Rk4 => None,
            Method::Bdf | Method::Dopri5 => Some(Adaptive {
                method,
                // The interval bounds the step.
                settings: adaptive_settings(&sys.inputs, until, f64::INFINITY, method, opts),
                pattern: jacobian_pattern(prog, method, opts)?,
            }),
        };
        let n = y.len();
        let nominals = y
            .iter()
            .map(|x| {
                if x.is_finite() && *x != 0.0 {
                    x.abs()
                } else {
                    1.0
                }
            })
            .collect();
        let seated = stops.iter().map(|s| seat(s, &y)).collect();
        let mut stepper = Stepper {
            sys,
            stops,
            modes: modes(model, prog),
            rk: Rk4::new(n),
            switches: Switches::default(),
            nominals,
            y,
            dy: vec![0.0; n],
            t: 0.0,
            h,
            until,
            adaptive,
            seated,
            fresh: Fresh::Stale,
            failed: None,
        };
        stepper.refresh()?;
        Ok(stepper)
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The fixed step the intervals are integrated with.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// The states' current values, in the program's order of derivatives.
    pub fn states(&self) -> &[f64] {
        &self.y
    }

    /// Each state's scale, for an importer's absolute tolerances: the magnitude of its
    /// initial value, or 1 where that is zero (a flow of 1e-4 m³/s and a pressure of 1e7 Pa
    /// are then held to the same relative accuracy).
    pub fn nominals(&self) -> &[f64] {
        &self.nominals
    }

    /// Evaluates the derivatives (and what they need) at the current time and state, once
    /// per point.
    fn evaluate(&mut self) -> Result<(), RunError> {
        if self.fresh != Fresh::Stale {
            return Ok(());
        }
        self.sys.accept();
        self.sys.rhs(self.t, &self.y, &mut self.dy);
        if let Some(e) = self.sys.failure.take() {
            return Err(e);
        }
        self.fresh = Fresh::Derivatives;
        Ok(())
    }

    /// Evaluates every variable at the current time and state, once per point: the
    /// derivatives, then the extras, and checks that each is a number.
    fn refresh(&mut self) -> Result<(), RunError> {
        if self.fresh == Fresh::All {
            return Ok(());
        }
        self.evaluate()?;
        let (model, prog) = (self.sys.model, self.sys.m.prog);
        let at = At::Time(self.t);
        self.sys
            .m
            .run_extra()
            .map_err(|f| loop_error(model, prog, f, at.clone()))?;
        if let Some(e) = first_not_finite(model, prog, &self.sys.m.slots, &at) {
            return Err(e);
        }
        self.fresh = Fresh::All;
        Ok(())
    }

    /// The value of `v` at the current time (as computed, in its declared unit).
    pub fn value(&mut self, v: VarId) -> Result<f64, RunError> {
        self.usable()?;
        if let Err(e) = self.refresh() {
            return Err(self.fail(e));
        }
        let prog = self.sys.m.prog;
        Ok(self.sys.m.slots[prog.rep[v.index()] as usize])
    }

    /// Gives input `v` the value `value` from now on, in place of its source; refused for a
    /// variable that is not one of the process's inputs.
    pub fn set_input(&mut self, v: VarId, value: f64) -> Result<(), String> {
        let slot = self.sys.m.prog.rep[v.index()];
        let input = self.sys.inputs.iter_mut().find(|(s, _)| *s == slot);
        match input {
            Some((_, source)) if value.is_finite() => {
                *source = Source::Const { value };
                self.fresh = Fresh::Stale;
                Ok(())
            }
            Some(_) => Err(format!("an input cannot be set to {value}")),
            None => Err(format!(
                "`{}` is not an input of the dynamic process",
                self.sys.model.var(v).name
            )),
        }
    }

    fn usable(&self) -> Result<(), RunError> {
        match &self.failed {
            Some(why) => Err(RunError::Setup(format!(
                "the transient failed before and cannot go on: {why}"
            ))),
            None => Ok(()),
        }
    }

    fn fail(&mut self, e: RunError) -> RunError {
        self.failed = Some(e.to_string());
        e
    }

    /// Sets the time (Model Exchange: the importer's integrator holds it).
    pub fn set_time(&mut self, t: f64) {
        if t != self.t {
            self.t = t;
            self.fresh = Fresh::Stale;
        }
    }

    /// Sets the states (Model Exchange), in the program's order of derivatives.
    pub fn set_states(&mut self, y: &[f64]) -> Result<(), String> {
        if y.len() != self.y.len() {
            return Err(format!(
                "{} states given, the transient has {}",
                y.len(),
                self.y.len()
            ));
        }
        if y != self.y.as_slice() {
            self.y.copy_from_slice(y);
            self.fresh = Fresh::Stale;
        }
        Ok(())
    }

    /// The derivatives at the current time and states, for Model Exchange. A stop there is a
    /// discrete state of its own: while a state is seated on a bound its rate (and that of
    /// its velocity, if its `der` is one) is zero, and it is freed by an event when the push
    /// on it turns away from the bound; while it is free its rates are the model's, and
    /// reaching a bound is an event that seats it. (The built-in integrators instead put the
    /// states back on their stops after every step; an importer's integrator cannot, and a
    /// rate cut by the state's sign alone chatters about the bound under it.)
    pub fn derivatives(&mut self, dy: &mut [f64]) -> Result<(), RunError> {
        self.usable()?;
        if dy.len() != self.dy.len() {
            return Err(RunError::Setup(format!(
                "{} derivatives asked, the transient has {}",
                dy.len(),
                self.dy.len()
            )));
        }
        if let Err(e) = self.evaluate() {
            return Err(self.fail(e));
        }
        dy.copy_from_slice(&self.dy);
        for (s, seated) in self.stops.iter().zip(&self.seated) {
            if *seated != 0 {
                dy[s.state] = 0.0;
                if let Some(v) = s.rate {
                    dy[v] = 0.0;
                }
            }
        }
        Ok(())
    }

    /// The push of the model on stop `k`'s state: the rate of its velocity where its `der` is
    /// one, else its own rate (at the current point, uncut).
    fn push(&self, k: usize) -> f64 {
        let s = &self.stops[k];
        self.dy[s.rate.unwrap_or(s.state)]
    }

    /// Whether a discrete change is due at the current point: a mode whose condition now
    /// switches it, a free state at or beyond its stop, or a seated one pushed away from it
    /// (what an importer's integrator without event indicators cannot see between its
    /// steps; handled by [`Stepper::update_discrete`]).
    pub fn discrete_change_due(&mut self) -> Result<bool, RunError> {
        self.usable()?;
        if let Err(e) = self.evaluate() {
            return Err(self.fail(e));
        }
        let slots = &self.sys.m.slots;
        let switch = self.modes.iter().any(|m| holds(watched(slots, m), slots));
        let stop = (0..self.stops.len()).any(|k| {
            let (s, x) = (&self.stops[k], self.y[self.stops[k].state]);
            match self.seated[k] {
                0 => x < s.lo || x > s.hi,
                -1 => self.push(k) >= 0.0,
                _ => self.push(k) <= 0.0,
            }
        });
        Ok(switch || stop)
    }

    /// How many event indicators [`Stepper::event_indicators`] gives: one per mode, two per
    /// stop.
    pub fn event_indicator_count(&self) -> usize {
        self.modes.len() + 2 * self.stops.len()
    }

    /// The event indicators at the current time and states, functions whose sign changes
    /// where a discrete change is due (Model Exchange's zero crossings): for each mode, the
    /// condition it waits for (`on` while off, `off` while on) as `a - b` for `a > b` or
    /// `a >= b` and `b - a` for `a < b` or `a <= b`, and as +1 where it holds and -1 where not
    /// for any other condition; then for each stop, the state's distance above its lower
    /// bound and below its upper one (1 for a bound that is not finite).
    pub fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), RunError> {
        self.usable()?;
        if z.len() != self.event_indicator_count() {
            return Err(RunError::Setup(format!(
                "{} event indicators asked, the model has {}",
                z.len(),
                self.event_indicator_count()
            )));
        }
        if let Err(e) = self.evaluate() {
            return Err(self.fail(e));
        }
        let slots = &self.sys.m.slots;
        for (z, m) in z.iter_mut().zip(&self.modes) {
            *z = zero_crossing(watched(slots, m), slots);
        }
        let n = self.modes.len();
        for k in 0..self.stops.len() {
            let s = &self.stops[k];
            let x = self.y[s.state];
            let (lo, hi) = match self.seated[k] {
                // Positive while pressed onto the bound.
                -1 => (-self.push(k), 1.0),
                1 => (1.0, self.push(k)),
                _ => (x - s.lo, s.hi - x),
            };
            z[n + 2 * k] = if s.lo.is_finite() { lo } else { 1.0 };
            z[n + 2 * k + 1] = if s.hi.is_finite() { hi } else { 1.0 };
        }
        Ok(())
    }

    /// Switches the modes whose condition holds, seats the states that reached a stop (within
    /// round-off of it, where an importer located the crossing, moving into it) on it with
    /// their velocity into it stopped, and frees the seated ones pushed away; whether the
    /// states changed.
    pub fn update_discrete(&mut self) -> Result<bool, RunError> {
        self.usable()?;
        if let Err(e) = self.evaluate() {
            return Err(self.fail(e));
        }
        let switched = switch_where(&self.modes, &mut self.sys.m.slots, holds_at_root, |_| {});
        if switched {
            self.fresh = Fresh::Stale;
            if let Err(e) = self.evaluate() {
                return Err(self.fail(e));
            }
        }
        let before = self.y.clone();
        for k in 0..self.stops.len() {
            let s = self.stops[k];
            let x = self.y[s.state];
            let near = |b: f64| (x - b).abs() <= 1e-9 * b.abs().max(s.hi - s.lo).min(1.0);
            let into = self.dy[s.state];
            if self.seated[k] == 0 {
                if x <= s.lo || (near(s.lo) && into <= 0.0) {
                    self.y[s.state] = s.lo;
                    if let Some(v) = s.rate {
                        self.y[v] = self.y[v].max(0.0);
                    }
                    self.seated[k] = -1;
                } else if x >= s.hi || (near(s.hi) && into >= 0.0) {
                    self.y[s.state] = s.hi;
                    if let Some(v) = s.rate {
                        self.y[v] = self.y[v].min(0.0);
                    }
                    self.seated[k] = 1;
                }
            }
        }
        let moved = before != self.y;
        if moved {
            self.fresh = Fresh::Stale;
            if let Err(e) = self.evaluate() {
                return Err(self.fail(e));
            }
        }
        for k in 0..self.stops.len() {
            // Seated only while pressed onto the bound: a push of zero frees it too (the
            // crossing of an indicator from zero is not seen by every importer).
            let away = match self.seated[k] {
                -1 => self.push(k) >= 0.0,
                1 => self.push(k) <= 0.0,
                _ => false,
            };
            if away {
                self.seated[k] = 0;
            }
        }
        Ok(moved)
    }

    /// Integrates from the current time over `dt` (positive): RK4 steps on the run's grid
    /// (`k h` from time 0), so that intervals of whole steps give the run's values bit for
    /// bit; an interval that ends between grid points ends with a part of a step (an end
    /// within a millionth of a step of a grid point is that point). With an adaptive method,
    /// the interval is integrated by it from the current time and states, as a run of its
    /// own (the method's history does not span intervals: the importer may change inputs or
    /// states between them). A failure is returned and ends the transient.
    pub fn advance(&mut self, dt: f64) -> Result<(), RunError> {
        self.usable()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RunError::Setup(format!(
                "a step must be a positive number of seconds, not {dt}"
            )));
        }
        if self.adaptive.is_some() {
            return self.advance_adaptive(dt);
        }
        let (h, until) = (self.h, self.until);
        let course = Course {
            stops: &self.stops,
            modes: &self.modes,
            grid: Grid::new(h, h),
            every: u64::MAX,
        };
        // The steps lie on the run's own grid, `k h` from time 0 and `until` at its end,
        // whatever the intervals: intervals of whole steps give the run's steps bit for bit,
        // and one that is not ends with a part of a step, the next interval beginning with the
        // rest. An end within a millionth of a step of a grid point is that point.
        let run = Grid::new(h, until);
        let mut end = self.t + dt;
        let m = (end / h).round();
        if (end - until).abs() <= 1e-6 * h {
            end = until;
        } else if (end - m * h).abs() <= 1e-6 * h {
            end = m * h;
        }
        let mut first = true;
        while self.t < end {
            let t = self.t;
            let n = (t / h).round();
            let on_grid = n * h == t;
            let mut next = if on_grid {
                n + 1.0
            } else {
                (t / h).floor() + 1.0
            };
            if next * h <= t {
                next += 1.0;
            }
            let (point, full) = if t < until && next >= run.steps as f64 {
                // The run's last step, shortened to end at `until`.
                (until, until - t)
            } else {
                (next * h, if on_grid { h } else { next * h - t })
            };
            let (t_next, step) = if point <= end {
                (point, full)
            } else {
                (end, end - t)
            };
            // The switches read the values at the current state: evaluated already, or by
            // the previous step at its end.
            if !course.modes.is_empty() && first && self.fresh == Fresh::Stale {
                self.sys.accept();
                if let Err(e) = evaluate(&mut self.sys, t, &self.y, &mut self.dy) {
                    return Err(self.fail(e));
                }
            }
            self.fresh = Fresh::Stale;
            first = false;
            if let Err(e) = rk4_step(
                &mut self.sys,
                &course,
                &mut self.rk,
                &mut self.switches,
                t,
                &mut self.y,
                step,
                t_next,
            ) {
                return Err(self.fail(e));
            }
            self.t = t_next;
        }
        Ok(())
    }

    /// One interval with the adaptive method: started afresh from the current time and
    /// states (the importer may have set inputs or states in between), landing on the
    /// inputs' corners inside the interval and on its end, restarted where a mode switches.
    fn advance_adaptive(&mut self, dt: f64) -> Result<(), RunError> {
        let Some(a) = &self.adaptive else {
            return Err(RunError::Setup("not an adaptive method".to_string()));
        };
        let (t0, end) = (self.t, self.t + dt);
        let settings = multipole_solve::BdfSettings {
            h0: a.settings.h0.min(dt),
            checkpoints: a
                .settings
                .checkpoints
                .iter()
                .copied()
                .filter(|&c| c > t0 && c < end)
                .collect(),
            ..a.settings.clone()
        };
        let mut events = ModeEvents::new(&self.modes, &mut self.sys, t0, &self.y);
        let mut reached: Option<Vec<f64>> = None;
        let result = multipole_solve::bdf(
            &mut self.sys,
            &self.stops,
            &self.y,
            t0,
            end,
            &[end],
            &settings,
            a.pattern.as_deref(),
            |_, _, y| {
                reached = Some(y.to_vec());
                true
            },
            &mut events,
        );
        let method = a.method;
        self.fresh = Fresh::Stale;
        if let Err(e) = result {
            let mut scratch = vec![0.0; self.y.len()];
            let e = integrator_error(&mut self.sys, method, e, &mut scratch);
            return Err(self.fail(e));
        }
        self.sys.accept();
        let Some(y) = reached else {
            let e = RunError::Setup(format!("the method did not reach t = {end}"));
            return Err(self.fail(e));
        };
        self.y = y;
        self.t = end;
        Ok(())
    }
}
