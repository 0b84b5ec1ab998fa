//! The runtime: what a run needs and nothing of the compiler. A slot program ([`program`], made
//! by `multipole-run` from a plan, or held as data by a standalone solver), the machine that runs
//! it, and the static Process manager (sweeps of steady states) and the dynamic one
//! (transients), over the [`Model`] a run reads of a scheme.
//!
//! Results go to CSV as they are computed; a failure names what failed, where and when, and
//! leaves the rows computed before it on disk.

pub mod builtins;
mod dynamic;
mod error;
mod expr;
pub mod fmi2;
pub mod lines;
mod machine;
pub mod memory;
mod model;
pub mod ops;
pub mod plot;
pub mod process;
pub mod program;
mod shard;
mod solver;
pub mod span;
mod static_;
pub mod summary;
mod sweep;

pub use dynamic::{
    DynamicOptions, Jacobian, RowSink, Stepper, dynamic_header, merge_dynamic, record_interval,
    run_dynamic, run_dynamic_rows,
};
pub use solver::{Bundle, Solver};

/// This runtime's version, which a generated crate outside this repository depends on.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
pub use error::{At, RunError};
pub use machine::{
    AUTO_MAX_OPS, AUTO_MIN_OPS, BlockFailure, Compiled, Compiler, Engine, Machine, Native, binary,
    powi,
};
/// The numerical kernels (loop solvers, RK4, BDF, sources, the recorder), which generated code
/// names through the runtime.
pub use multipole_solve as solve;
pub use shard::{Shard, shard_path};
pub use static_::{StaticOptions, merge_static, run_static};

use std::collections::HashMap;

pub use expr::{Expr, VarId, VarKind, eval};
pub use model::{Mode, Model, State, Unit, Var, check_set, unknown_name};

use crate::process::{Display, display_of};

use crate::program::Program;

/// How far a run is: the bits of an `f64` in [0, 1], written by the run, read by whoever draws
/// a progress bar.
pub type Progress = std::sync::Arc<std::sync::atomic::AtomicU64>;

pub(crate) fn report(p: &Option<Progress>, fraction: f64) {
    if let Some(p) = p {
        p.store(
            fraction.clamp(0.0, 1.0).to_bits(),
            std::sync::atomic::Ordering::Relaxed,
        );
    }
}

/// The state derivatives of a compiled plan as an [`multipole_solve::OdeSystem`], with no
/// inputs, stops or switches: the interpreter's cost per evaluation, for benchmarks and tools.
#[derive(Debug)]
pub struct Derivatives<'p> {
    m: Machine<'p>,
}

impl<'p> Derivatives<'p> {
    /// The derivatives of `prog`, with `values` (the variables' given values, see
    /// [`initial_values`]) in the other slots.
    pub fn new(values: &[f64], prog: &'p Program) -> Derivatives<'p> {
        Derivatives {
            m: Machine::new(prog, values),
        }
    }

    /// The same, with generated code for the program (see [`Native`]); interpreted when the
    /// code was made from another program.
    pub fn with_native(self, native: Native) -> Derivatives<'p> {
        Derivatives {
            m: self.m.with_native(Some(native)),
        }
    }

    /// Whether generated code computes the derivatives.
    pub fn is_native(&self) -> bool {
        self.m.is_native()
    }

    /// The states' initial values.
    pub fn initial(&self) -> Vec<f64> {
        self.m
            .prog
            .derivatives
            .iter()
            .map(|(s, _)| self.m.slots[*s as usize])
            .collect()
    }
}

impl multipole_solve::OdeSystem for Derivatives<'_> {
    fn dim(&self) -> usize {
        self.m.prog.derivatives.len()
    }

    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.m.set_states(y);
        if self.m.run_with_derivatives().is_err() {
            dy.fill(f64::NAN);
            return;
        }
        self.m.get_derivatives(dy);
    }
}

/// A sweep point whose transient failed: where (its index and values), and why. The other
/// points ran on.
#[derive(Clone, Debug)]
pub struct PointFailure {
    pub at: At,
    pub error: std::sync::Arc<RunError>,
}

/// What a run wrote and how its loops went (`Default`: nothing, as a shard with no points).
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    pub rows: u64,
    /// Per block: id, mean and largest iterations, solves.
    pub iterations: Vec<(u32, f64, u32, u64)>,
    /// The plot files written.
    pub plots: Vec<std::path::PathBuf>,
    /// What a transient's integrator did (a sweep's: summed over its points); `None` for a
    /// static process.
    pub integrator: Option<Integrated>,
    /// The sweep points that failed, in point order (a sweep of transients runs every point).
    pub failed: Vec<PointFailure>,
    /// A dynamic process's `summary.csv`, when it has summaries.
    pub summary: Option<std::path::PathBuf>,
    /// What ran the program: the interpreter, or compiled code (and how long compiling took),
    /// or the interpreter after the compiler failed, and why.
    pub engine: String,
}

/// The code `engine` makes for `prog`: compiled before the run, or, where `background` (a run
/// of one thread of work, under [`Engine::Auto`], on a machine of more than one core),
/// compiled on another thread while the run begins interpreted, so that compiling never
/// delays a run.
pub(crate) struct Code {
    ready: Option<Box<dyn Compiled>>,
    pending: Option<std::sync::Arc<machine::Pending>>,
    /// What the run says of the engine, where it is known before the run.
    what: String,
}

impl Code {
    pub(crate) fn new(prog: &Program, engine: Engine, background: bool) -> Code {
        if let Engine::Auto(compiler) = engine
            && background
            && engine.compiles(prog)
            && std::thread::available_parallelism().is_ok_and(|n| n.get() > 1)
        {
            let pending = std::sync::Arc::new(machine::Pending::new());
            let (done, prog) = (pending.clone(), prog.clone());
            let spawned = std::thread::Builder::new()
                .name("jit".to_string())
                .spawn(move || {
                    let started = std::time::Instant::now();
                    let code = compiler(&prog);
                    let _ = done.set((code, started.elapsed()));
                });
            if spawned.is_ok() {
                return Code {
                    ready: None,
                    pending: Some(pending),
                    what: String::new(),
                };
            }
        }
        let started = std::time::Instant::now();
        let (ready, what) = match engine.compile(prog) {
            Ok(None) => (None, "interpreter".to_string()),
            Ok(Some(code)) => {
                let what = compiled_in(&*code, started.elapsed());
                (Some(code), what)
            }
            Err(why) => (None, jit_failed(&why)),
        };
        Code {
            ready,
            pending: None,
            what,
        }
    }

    /// The code compiled before the run.
    pub(crate) fn ready(&self) -> Option<&dyn Compiled> {
        self.ready.as_deref()
    }

    /// The code being compiled while the run goes on.
    pub(crate) fn pending(&self) -> Option<&machine::Pending> {
        self.pending.as_deref()
    }

    /// What ran the program, said after the run: for code compiled on another thread, how
    /// long that took (the interpreter ran the start of the run meanwhile), or that the run
    /// ended first.
    pub(crate) fn engine(&self) -> String {
        let Some(pending) = &self.pending else {
            return self.what.clone();
        };
        match pending.get() {
            Some((Ok(code), took)) => format!(
                "{} on another thread, the interpreter running meanwhile",
                compiled_in(&**code, *took)
            ),
            Some((Err(why), _)) => jit_failed(why),
            None => "interpreter (the run ended before the jit's compile)".to_string(),
        }
    }
}

/// What a transient's integrator did: its steps, its evaluations of the derivatives (those of
/// the Jacobian's finite differences included) and its factorisations of the Newton matrix
/// (BDF's; none for the explicit methods).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Integrated {
    pub steps: u64,
    pub evaluations: u64,
    pub factorisations: u64,
}

impl std::ops::AddAssign for Integrated {
    fn add_assign(&mut self, other: Integrated) {
        self.steps += other.steps;
        self.evaluations += other.evaluations;
        self.factorisations += other.factorisations;
    }
}

/// What a run says when the compiler failed and the interpreter ran instead.
fn jit_failed(why: &str) -> String {
    format!("interpreter (the jit failed: {why})")
}

/// What a run says of code compiled for it.
fn compiled_in(code: &dyn Compiled, took: std::time::Duration) -> String {
    format!(
        "jit, {} operations compiled in {:.1} ms",
        code.operations(),
        took.as_secs_f64() * 1e3
    )
}

/// The figures of a process's `plot` items from its rows (as computed: each figure converts to
/// the units it shows): `columns` name the rows' values
/// (`None` for time); `families` are the columns whose values tell curves apart (the outer
/// sweeps).
pub(crate) fn figures(
    model: &Model,
    plots: &[crate::process::Plot],
    columns: &[Option<VarId>],
    families: &[usize],
    rows: &[Vec<f64>],
) -> Vec<plot::Figure> {
    use crate::process::PlotAxis;
    // The last column of a variable: a swept state's leading column is its initial value, the
    // one recorded after it changes with time.
    let col = |v: Option<VarId>| columns.iter().rposition(|c| *c == v);
    let mut out = Vec::new();
    // Figures of summaries against a sweep are drawn from the summaries (`summary.rs`).
    for p in plots.iter().filter(|p| p.stats.is_empty()) {
        let x = match p.x {
            PlotAxis::Time => None,
            PlotAxis::Var(v) => Some(v),
        };
        let Some(xi) = col(x) else { continue };
        let shown_x = x.and_then(|v| display_of(&p.display, v).map(|d| (d.factor, d.offset)));
        let mut curves = Vec::new();
        for &y in &p.ys {
            let Some(yi) = col(Some(y)) else { continue };
            let shown_y = display_of(&p.display, y).map(|d| (d.factor, d.offset));
            // One curve per combination of the family columns, in order of appearance: the
            // rows are grouped in one pass (a sweep of transients has many families of many
            // rows each).
            let mut keys: Vec<Vec<u64>> = Vec::new();
            let mut points: Vec<Vec<(f64, f64)>> = Vec::new();
            let mut index: HashMap<Vec<u64>, usize> = HashMap::new();
            for r in rows {
                let key: Vec<u64> = families.iter().map(|&f| r[f].to_bits()).collect();
                let k = match index.get(&key) {
                    Some(&k) => k,
                    None => {
                        index.insert(key.clone(), keys.len());
                        keys.push(key);
                        points.push(Vec::new());
                        keys.len() - 1
                    }
                };
                points[k].push((shown(r[xi], shown_x), shown(r[yi], shown_y)));
            }
            for (key, points) in keys.into_iter().zip(points) {
                let mut label = model.var(y).name.clone();
                if !families.is_empty() {
                    let parts: Vec<String> = families
                        .iter()
                        .zip(&key)
                        .map(|(&f, bits)| {
                            let name =
                                columns[f].map_or("time".to_string(), |v| sweep_name(model, v));
                            format!("{name} = {}", f64::from_bits(*bits))
                        })
                        .collect();
                    label = format!("{label} ({})", parts.join(", "));
                }
                curves.push(plot::Curve { label, points });
            }
        }
        let x_label = x.map_or("time [s]".to_string(), |v| header(model, &p.display, v));
        let y_label: Vec<String> = p.ys.iter().map(|v| header(model, &p.display, *v)).collect();
        out.push(plot::Figure {
            title: p.title.clone(),
            x_label,
            y_label: y_label.join(", "),
            curves,
        });
    }
    out
}

/// Writes the figures beside `csv`; returns the files. Every file of every figure is one task,
/// drawn on every core; the files are listed in figure order.
pub(crate) fn write_figures(
    csv: &std::path::Path,
    prefix: &str,
    figs: &[plot::Figure],
) -> Result<Vec<std::path::PathBuf>, RunError> {
    let dir = csv.parent().unwrap_or(std::path::Path::new("."));
    let tasks: Vec<(usize, plot::Format)> = (0..figs.len())
        .flat_map(|i| [(i, plot::Format::Svg), (i, plot::Format::Png)])
        .collect();
    let mut files = Vec::with_capacity(tasks.len());
    in_order(
        tasks.len(),
        None,
        |k| {
            let (i, format) = tasks[k];
            let stem = format!("{prefix}_{}", plot::file_stem(&figs[i].title));
            plot::write_one(dir, &stem, &figs[i], format).map_err(|e| RunError::Io {
                path: dir.join(&stem).display().to_string(),
                source: std::io::Error::other(e),
            })
        },
        |_, file| files.push(file),
    );
    files.into_iter().collect()
}

/// Runs `work` for every task `0..tasks` on `jobs` threads (`None`: every core) and gives each
/// result to `each` on the calling thread in task order, as soon as the tasks before it are
/// in: what `each` writes does not depend on the number of threads.
pub(crate) fn in_order<T: Send>(
    tasks: usize,
    jobs: Option<usize>,
    work: impl Fn(usize) -> T + Sync,
    mut each: impl FnMut(usize, T),
) {
    let threads = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, tasks.max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, T)>();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let (tx, work, next) = (tx.clone(), &work, &next);
            scope.spawn(move || {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if k >= tasks || tx.send((k, work(k))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut pending = std::collections::BTreeMap::new();
        let mut done = 0;
        for (k, result) in rx {
            pending.insert(k, result);
            while let Some(result) = pending.remove(&done) {
                each(done, result);
                done += 1;
            }
        }
    });
}

/// Loop counts per block: id, mean and largest iterations, solves.
pub(crate) type Counts = Vec<(u32, f64, u32, u64)>;

/// Adds one machine's loop counts to `acc` (the blocks in the order first seen).
pub(crate) fn merge_counts(acc: &mut Counts, more: Counts) {
    for (id, mean, max, solves) in more {
        match acc.iter_mut().find(|a| a.0 == id) {
            Some(a) => {
                let total = a.3 + solves;
                if total > 0 {
                    a.1 = (a.1 * a.3 as f64 + mean * solves as f64) / total as f64;
                }
                a.2 = a.2.max(max);
                a.3 = total;
            }
            None => acc.push((id, mean, max, solves)),
        }
    }
}

/// Where point `k` (from 0) of `total` is: its index from 1, and its sweep values by name.
pub(crate) fn point_at(
    model: &Model,
    sweeps: &[crate::process::Sweep],
    index: &[usize],
    k: usize,
    total: usize,
) -> At {
    At::Point {
        index: k + 1,
        of: total,
        values: sweeps
            .iter()
            .zip(index)
            .map(|(s, &i)| (model.var(s.var).name.clone(), s.values[i]))
            .collect(),
    }
}

/// The columns of a process's CSV besides time and sweeps: what it records, then what it only
/// plots.
pub(crate) fn columns(
    records: &[crate::process::Record],
    plots: &[crate::process::Plot],
    skip: &[VarId],
) -> Vec<VarId> {
    let mut out = recorded(records, skip);
    for v in plotted(plots, skip) {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// The plotted variables of some `plot` items (not time), without repeats.
fn plotted(plots: &[crate::process::Plot], skip: &[VarId]) -> Vec<VarId> {
    let mut out: Vec<VarId> = Vec::new();
    for p in plots {
        let x = match p.x {
            crate::process::PlotAxis::Var(v) => Some(v),
            crate::process::PlotAxis::Time => None,
        };
        for v in p.ys.iter().copied().chain(x) {
            if !out.contains(&v) && !skip.contains(&v) {
                out.push(v);
            }
        }
    }
    out
}

/// The CSV header of a variable: its dotted name and the unit it is shown in.
pub(crate) fn header(model: &Model, display: &[Display], v: VarId) -> String {
    let var = model.var(v);
    if let Some(d) = display_of(display, v) {
        return format!("{} [{}]", var.name, d.unit);
    }
    match &var.unit {
        Some(u) => format!("{} [{u}]", var.name),
        None => var.name.clone(),
    }
}

/// The name of a swept variable: a swept state's is its initial value's, `vol.p(0)`.
pub(crate) fn sweep_name(model: &Model, v: VarId) -> String {
    let var = model.var(v);
    if var.kind == VarKind::State {
        format!("{}(0)", var.name)
    } else {
        var.name.clone()
    }
}

/// The CSV header of a swept variable: `vol.p(0) [Pa]` for a swept state.
pub(crate) fn sweep_header(model: &Model, display: &[Display], v: VarId) -> String {
    let h = header(model, display, v);
    h.replacen(model.var(v).name.as_str(), &sweep_name(model, v), 1)
}

/// How each column is shown: `None` as computed (bit for bit), or `value * factor + offset`.
pub(crate) fn conversions(display: &[Display], cols: &[VarId]) -> Vec<Option<(f64, f64)>> {
    cols.iter()
        .map(|v| display_of(display, *v).map(|d| (d.factor, d.offset)))
        .collect()
}

/// A value as its column shows it.
pub(crate) fn shown(value: f64, conversion: Option<(f64, f64)>) -> f64 {
    match conversion {
        None => value,
        Some((factor, offset)) => value * factor + offset,
    }
}

/// The recorded variables of some `record` items, without repeats.
fn recorded(records: &[crate::process::Record], skip: &[VarId]) -> Vec<VarId> {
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
pub(crate) fn loop_error(model: &Model, prog: &Program, f: BlockFailure, at: At) -> RunError {
    let b = &prog.blocks[f.block];
    let names: Vec<&str> = b
        .tears
        .iter()
        .map(|t| prog.var_of(*t).map_or("?", |v| model.var(v).name.as_str()))
        .collect();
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
    let cause = f
        .not_finite
        .map(|(v, x)| format!("; `{}` is {x}", model.var(VarId(v)).name))
        .unwrap_or_default();
    RunError::Loop {
        block: b.id,
        tears: names.join(", "),
        at,
        error: Box::new(f.error),
        last: format!("{cause}; last values: {last}"),
    }
}

/// The first computed variable that is not finite, in plan order.
pub(crate) fn first_not_finite(
    model: &Model,
    prog: &Program,
    slots: &[f64],
    at: &At,
) -> Option<RunError> {
    prog.computed.iter().find_map(|&var| {
        let v = slots[prog.rep[var as usize] as usize];
        (!v.is_finite()).then(|| RunError::NotFinite {
            var: model.var(VarId(var)).name.to_string(),
            value: v,
            at: at.clone(),
        })
    })
}

/// The given values of every variable of the model (`NaN` where none): what a `Machine`'s
/// slots start from.
pub fn initial_values(model: &Model) -> Vec<f64> {
    model
        .vars
        .iter()
        .map(|v| v.value.unwrap_or(f64::NAN))
        .collect()
}

/// An input's source with its arguments' values: a parameter an argument reads is taken from
/// its definition where it has one (a parameter derived from others) and no sweep (`swept`)
/// gives it, else from its slot (a given value, after `--set`, or a sweep value). Needs no
/// setup run: the setup of a steady plan may itself read the inputs.
pub(crate) fn source_at(
    model: &Model,
    prog: &Program,
    slots: &[f64],
    swept: &[VarId],
    input: &crate::process::InputSource,
) -> multipole_solve::Source {
    fn param(model: &Model, prog: &Program, slots: &[f64], swept: &[VarId], v: VarId) -> f64 {
        match &model.vars[v.index()].definition {
            Some(d) if !swept.contains(&v) => {
                eval(d, &|w| param(model, prog, slots, swept, w), &[])
            }
            _ => slots[prog.rep[v.index()] as usize],
        }
    }
    input.at(&|v| param(model, prog, slots, swept, v))
}
