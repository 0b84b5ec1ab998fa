//! The adaptive implicit method for stiff systems: BDF from the `diffsol` crate.
//!
//! The Jacobian is found by forward differences of the system. Given the plan's pattern (which
//! states each derivative depends on), it is sparse: diffsol's probe is answered from the
//! pattern, diffsol groups the columns that share no row, one evaluation gives a whole group, and
//! faer's sparse LU solves. Without a pattern it is dense (nalgebra's LU), one column per
//! evaluation.
//!
//! Hard stops: every evaluation sees the stopped states put back into their stops and cuts the
//! rates that push into them, and every output is put back too; the method's own history may
//! overshoot a stop by what one step's rate cut lets through, but nothing the caller sees does.
//! A discrete switch restarts the method where it happened.

use std::cell::RefCell;

use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::{
    ConstantOp, FaerSparseMat, JacobianColoring, Matrix, NalgebraLU, NalgebraMat, NonLinearOp,
    NonLinearOpJacobian, OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverConfig,
    OdeSolverMethod, OdeSolverOptions, OdeSolverProblem, OdeSolverState, OdeSolverStopReason, Op,
    ParameterisedOp, Tableau, UnitCallable, Vector,
};

use crate::ode::{OdeSystem, Stop, apply_stops, cut_rates};
use crate::sparse_lu::{self, PatternLu};

/// Tolerances and first step of the BDF method.
#[derive(Clone, Debug, PartialEq)]
pub struct BdfSettings {
    pub rtol: f64,
    /// Absolute tolerance of every state.
    pub atol: f64,
    pub h0: f64,
    /// Times the method lands on (the corners of the inputs), sorted.
    pub checkpoints: Vec<f64>,
    /// The longest step.
    pub max_step: f64,
    /// Use the adaptive explicit Runge-Kutta pair of Tsitouras, 5(4), instead of BDF (for
    /// systems that are not stiff: no Jacobian, no linear solves).
    pub explicit: bool,
}

impl Default for BdfSettings {
    fn default() -> BdfSettings {
        BdfSettings {
            rtol: 1e-9,
            atol: 1e-12,
            h0: 1e-6,
            checkpoints: Vec::new(),
            max_step: f64::INFINITY,
            explicit: false,
        }
    }
}

/// Counts of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BdfStats {
    pub steps: u64,
    pub evaluations: u64,
    /// Restarts after discrete switches.
    pub restarts: u64,
    /// Factorisations of the Newton matrix (BDF; none for the explicit method).
    pub factorisations: u64,
}

struct Cell<'s, S> {
    sys: &'s mut S,
    x: Vec<f64>,
    t: f64,
    /// The base point's derivatives without and with the stops' cuts.
    fx: Vec<f64>,
    fx_cut: Vec<f64>,
    fy: Vec<f64>,
    xp: Vec<f64>,
    h: Vec<f64>,
    /// A state put back into its stops, for one evaluation; the base point's, for a Jacobian.
    xc: Vec<f64>,
    xc_base: Vec<f64>,
    evaluations: u64,
}

impl<S: OdeSystem> Cell<'_, S> {
    /// The system at `x` with every stopped state put back into its stop, and the rates that
    /// push into a stop cut.
    fn eval(&mut self, stops: &[Stop], t: f64, x: &[f64], y: &mut [f64]) {
        if stops.is_empty() {
            self.sys.rhs(t, x, y);
        } else {
            self.xc.copy_from_slice(x);
            apply_stops(stops, &mut self.xc);
            self.sys.rhs(t, &self.xc, y);
            cut_rates(stops, &self.xc, y);
        }
        self.evaluations += 1;
    }

    /// The perturbed evaluation of a Jacobian column at `x`: the stops active at the base point
    /// (`self.x`, put back into its stops as `self.xc_base`) stay active, with their states at
    /// the base's values and the same rates cut, so that a difference never straddles a stop.
    fn eval_frozen(&mut self, stops: &[Stop], t: f64, x: &[f64], y: &mut [f64]) {
        if stops.is_empty() {
            self.sys.rhs(t, x, y);
            self.evaluations += 1;
            return;
        }
        self.xc.copy_from_slice(x);
        for s in stops {
            let (base, held) = (self.x[s.state], self.xc_base[s.state]);
            if held != base || base <= s.lo || base >= s.hi {
                self.xc[s.state] = held;
                if let Some(v) = s.rate
                    && self.xc_base[v] != self.x[v]
                {
                    self.xc[v] = self.xc_base[v];
                }
            }
        }
        self.sys.rhs(t, &self.xc, y);
        // The rates cut at the base are cut here too.
        for ((yi, cut), raw) in y.iter_mut().zip(&self.fx_cut).zip(&self.fx) {
            if cut != raw {
                *yi = *cut;
            }
        }
        self.evaluations += 1;
    }

    /// `J(x) v` by forward differences. With a pattern, a group of columns (a 0/1 vector, one
    /// colour of diffsol's colouring) gets a step scaled to each column's own state.
    fn jac(
        &mut self,
        stops: &[Stop],
        pattern: Option<&[Vec<usize>]>,
        t: f64,
        x: &[f64],
        v: &[f64],
        y: &mut [f64],
    ) {
        if self.t != t || self.x != x {
            self.x.copy_from_slice(x);
            self.t = t;
            // The base without the cuts (`eval_frozen` applies them as they fall here).
            self.xc_base.copy_from_slice(x);
            apply_stops(stops, &mut self.xc_base);
            self.sys.rhs(t, &self.xc_base, &mut self.fx);
            self.evaluations += 1;
            self.fx_cut.clone_from(&self.fx);
            cut_rates(stops, &self.xc_base, &mut self.fx_cut);
        }
        let unit = v.iter().all(|a| *a == 0.0 || *a == 1.0);
        let (mut xp, mut h, mut fy) = (
            std::mem::take(&mut self.xp),
            std::mem::take(&mut self.h),
            std::mem::take(&mut self.fy),
        );
        match pattern {
            Some(p) if unit => {
                for j in 0..x.len() {
                    h[j] = 1.5e-8 * x[j].abs().max(1e-6);
                    xp[j] = x[j] + h[j] * v[j];
                }
                self.eval_frozen(stops, t, &xp, &mut fy);
                for (i, row) in p.iter().enumerate() {
                    // The one column of the group in this row (the grouping shares no row).
                    y[i] = match row.iter().find(|&&j| v[j] != 0.0) {
                        Some(&j) => (fy[i] - self.fx_cut[i]) / h[j],
                        None => 0.0,
                    };
                }
            }
            _ => {
                let vmax = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
                if vmax == 0.0 {
                    y.fill(0.0);
                } else {
                    let xscale = (0..v.len())
                        .filter(|&i| v[i] != 0.0)
                        .fold(0.0f64, |m, i| m.max(x[i].abs()))
                        .max(1e-8);
                    let eps = 1.5e-8 * xscale / vmax;
                    for j in 0..x.len() {
                        xp[j] = x[j] + eps * v[j];
                    }
                    self.eval_frozen(stops, t, &xp, &mut fy);
                    for i in 0..y.len() {
                        y[i] = (fy[i] - self.fx_cut[i]) / eps;
                    }
                }
            }
        }
        (self.xp, self.h, self.fy) = (xp, h, fy);
    }
}

/// Why the method stopped before the end: what diffsol said, the time it had reached, and,
/// where a step failed, the states it stood at (its last accepted point; empty otherwise).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct BdfError {
    pub t: f64,
    pub message: String,
    pub y: Vec<f64>,
}

/// The next time the method must land on after `t`: a checkpoint, `t + max_step`, or the end.
fn next_stop(settings: &BdfSettings, t: f64, t_end: f64) -> f64 {
    // Candidates closer than round-off count as reached.
    let near = 1e-12 * t.abs().max(1.0);
    let after = settings
        .checkpoints
        .iter()
        .copied()
        .find(|&c| c > t + near)
        .unwrap_or(f64::INFINITY);
    after.min(t + settings.max_step.max(near)).min(t_end)
}

/// The discrete switches of an integration: found after each step the method accepts, and
/// made where they are due, which restarts the method there.
pub trait Events<S> {
    /// After a step the method accepted: the earliest time in the step (`step.t0` to
    /// `step.t`) at which a switch is due, if any. `step.at` gives the states inside the step
    /// from the method's interpolant.
    fn after_step(&mut self, sys: &mut S, step: &Step<'_>) -> Option<f64>;
    /// Makes the switches due at `t`, the states being `y`; whether anything changed.
    fn switch(&mut self, sys: &mut S, t: f64, y: &[f64]) -> bool;
}

/// No discrete switches.
impl<S> Events<S> for () {
    fn after_step(&mut self, _: &mut S, _: &Step<'_>) -> Option<f64> {
        None
    }
    fn switch(&mut self, _: &mut S, _: f64, _: &[f64]) -> bool {
        false
    }
}

/// The states at a time, written into the slice given: the method's interpolant inside its
/// last step, or the last state.
type States<'a> = dyn Fn(f64, &mut [f64]) -> Result<(), BdfError> + 'a;

/// A step the method accepted: from `t0` to `t`, where the states are `y` (in their stops).
pub struct Step<'a> {
    pub t0: f64,
    pub t: f64,
    pub y: &'a [f64],
    interpolant: &'a States<'a>,
}

impl std::fmt::Debug for Step<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Step")
            .field("t0", &self.t0)
            .field("t", &self.t)
            .field("y", &self.y)
            .finish_non_exhaustive()
    }
}

impl Step<'_> {
    /// The states at `t` inside the step, from the method's interpolant, put back into their
    /// stops (NaN where the interpolant fails).
    pub fn at(&self, t: f64, y: &mut [f64]) {
        if (self.interpolant)(t, y).is_err() {
            y.fill(f64::NAN);
        }
    }
}

/// Integrates from `t0` with states `y0` to `t_end`, calling `output(sys, t, y)` at each of
/// `times` (interpolated; it returns false to stop early), and `events` after every step: a
/// switch due inside the step is made where it is due (the outputs before it are the old
/// segment's), and the method restarts there.
/// `pattern[i]` lists the states derivative `i` depends on; with it the Jacobian is sparse.
#[allow(clippy::too_many_arguments)] // reason: the problem, its tolerances and its output, each once
pub fn bdf<S: OdeSystem>(
    sys: &mut S,
    stops: &[Stop],
    y0: &[f64],
    t0: f64,
    t_end: f64,
    times: &[f64],
    settings: &BdfSettings,
    pattern: Option<&[Vec<usize>]>,
    mut output: impl FnMut(&mut S, f64, &[f64]) -> bool,
    events: &mut impl Events<S>,
) -> Result<BdfStats, BdfError> {
    let n = y0.len();
    let cell = RefCell::new(Cell {
        sys,
        x: vec![f64::NAN; n],
        t: f64::NAN,
        fx: vec![0.0; n],
        fx_cut: vec![0.0; n],
        fy: vec![0.0; n],
        xp: vec![0.0; n],
        h: vec![0.0; n],
        xc: vec![0.0; n],
        xc_base: vec![0.0; n],
        evaluations: 0,
    });
    let rhs = |x: &[f64], t: f64, y: &mut [f64]| {
        cell.borrow_mut().eval(stops, t, x, y);
    };
    let jac = |x: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        cell.borrow_mut().jac(stops, pattern, t, x, v, y);
    };
    let mut run = Run {
        cell: &cell,
        stops,
        times,
        next: 0,
        t_end,
        settings,
        stats: BdfStats::default(),
        output: &mut output,
        events,
    };
    // Outputs at the start.
    while run.next < times.len() && times[run.next] <= t0 {
        if !(run.output)(&mut *cell.borrow_mut().sys, times[run.next], y0) {
            return Ok(run.stats);
        }
        run.next += 1;
    }
    // Segments: a discrete switch restarts the method from where it happened, so that its
    // history never spans the jump.
    // A segment after a switch starts with the step the method last took before it, where
    // that is longer than the first step diffsol reckons (Hairer's, from the states' size and
    // rates: minute where the states are near zero, so that a mode that chatters restarted the
    // method at such a step at every switch: a relay sliding on its threshold took over 10⁷
    // segments of 1e-7 s for 3 s). Too long a step for what follows is cut by the error test.
    let mut start = (t0, y0.to_vec(), None);
    // A pattern that is not banded goes to a general sparse LU (on its symmetric structure, or
    // faer's), whose factorisation costs a dozen solves or more: its Newton matrix is kept
    // longer (decided once, not per segment).
    let keep_longer = pattern.is_some_and(|p| !sparse_lu::banded(p));
    loop {
        let (seg_t0, seg_y0, h) = &start;
        let (seg_t0, h) = (*seg_t0, *h);
        let end = if settings.explicit {
            let problem =
                problem::<NalgebraMat<f64>, _, _>(rhs, jac, None, seg_t0, seg_y0, settings)?;
            let mut state = problem
                .rk_state(&Tableau::tsit45())
                .map_err(|e| fail(seg_t0, e))?;
            first_step(&mut state, h);
            run.segment(problem.tsit45_solver(state).map_err(|e| fail(seg_t0, e))?)?
        } else if pattern.is_some() {
            let mut problem =
                problem::<FaerSparseMat<f64>, _, _>(rhs, jac, pattern, seg_t0, seg_y0, settings)?;
            if keep_longer {
                keep_the_newton_matrix_longer(&mut problem.ode_options);
            }
            let mut state = problem
                .bdf_state::<PatternLu>()
                .map_err(|e| fail(seg_t0, e))?;
            first_step(&mut state, h);
            run.segment(
                problem
                    .bdf_solver::<PatternLu>(state)
                    .map_err(|e| fail(seg_t0, e))?,
            )?
        } else {
            let problem =
                problem::<NalgebraMat<f64>, _, _>(rhs, jac, None, seg_t0, seg_y0, settings)?;
            let mut state = problem
                .bdf_state::<NalgebraLU<f64>>()
                .map_err(|e| fail(seg_t0, e))?;
            first_step(&mut state, h);
            run.segment(
                problem
                    .bdf_solver::<NalgebraLU<f64>>(state)
                    .map_err(|e| fail(seg_t0, e))?,
            )?
        };
        match end {
            Some((t, y, h)) => {
                run.stats.restarts += 1;
                start = (t, y, Some(h));
            }
            None => break,
        }
    }
    run.stats.evaluations = cell.borrow().evaluations;
    Ok(run.stats)
}

/// A segment's first step: diffsol's reckoning, or `h`, the step before the switch that
/// began the segment, where that is longer (see [`bdf`]).
fn first_step<V: Vector<T = f64>>(state: &mut impl OdeSolverState<V>, h: Option<f64>) {
    if let Some(h) = h {
        let s = state.as_mut();
        *s.h = s.h.max(h);
    }
}

fn fail(t: f64, e: diffsol::error::DiffsolError) -> BdfError {
    BdfError {
        t,
        message: e.to_string(),
        y: Vec::new(),
    }
}

/// One segment's equations, as diffsol's interface for equations of one's own
/// (`OdeEquations`, built with `OdeBuilder::build_from_eqn`): the evaluation `f(x, t, y)` and
/// the Jacobian's action `jv(x, t, v, y)` are the caller's; the Jacobian's sparsity, when a
/// pattern is given, is the pattern's (`jacobian_sparsity`: nothing is probed, and memory and
/// time go with the non-zeros), and diffsol's colouring groups the columns that share no row.
struct System<M: Matrix, F, G> {
    f: F,
    jv: G,
    n: usize,
    ctx: M::C,
    y0: M::V,
    sparsity: Option<M::Sparsity>,
    coloring: Option<JacobianColoring<M>>,
}

impl<M: Matrix<T = f64>, F, G> System<M, F, G> {
    fn new(f: F, jv: G, y0: &[f64], pattern: Option<&[Vec<usize>]>) -> Result<Self, BdfError> {
        let n = y0.len();
        let ctx = M::C::default();
        let (sparsity, coloring) = match pattern {
            Some(p) => {
                // Column by column, each entry once: the order the sparse matrix stores.
                let mut entries: Vec<(usize, usize)> = p
                    .iter()
                    .enumerate()
                    .flat_map(|(i, row)| row.iter().map(move |&j| (i, j)))
                    .collect();
                entries.sort_unstable_by_key(|&(i, j)| (j, i));
                entries.dedup();
                let sparsity =
                    M::Sparsity::try_from_indices(n, n, entries.clone()).map_err(|e| BdfError {
                        t: f64::NAN,
                        message: format!("the Jacobian's pattern: {e}"),
                        y: Vec::new(),
                    })?;
                let coloring = JacobianColoring::new(&sparsity, &entries, ctx.clone());
                (Some(sparsity), Some(coloring))
            }
            None => (None, None),
        };
        Ok(System {
            f,
            jv,
            n,
            y0: M::V::from_slice(y0, ctx.clone()),
            ctx,
            sparsity,
            coloring,
        })
    }
}

/// The right-hand side and the initial state of a [`System`].
struct SystemRhs<'a, M: Matrix, F, G>(&'a System<M, F, G>);
struct SystemInit<'a, M: Matrix, F, G>(&'a System<M, F, G>);

/// The system an operator belongs to.
trait OfSystem<M: Matrix, F, G> {
    fn sys(&self) -> &System<M, F, G>;
}

impl<M: Matrix, F, G> OfSystem<M, F, G> for System<M, F, G> {
    fn sys(&self) -> &System<M, F, G> {
        self
    }
}

impl<M: Matrix, F, G> OfSystem<M, F, G> for SystemRhs<'_, M, F, G> {
    fn sys(&self) -> &System<M, F, G> {
        self.0
    }
}

impl<M: Matrix, F, G> OfSystem<M, F, G> for SystemInit<'_, M, F, G> {
    fn sys(&self) -> &System<M, F, G> {
        self.0
    }
}

macro_rules! system_op {
    ($($ty:ty),*) => {$(
        impl<M: Matrix<T = f64>, F, G> Op for $ty {
            type V = M::V;
            type T = f64;
            type M = M;
            type C = M::C;
            fn context(&self) -> &M::C {
                &self.sys().ctx
            }
            fn nstates(&self) -> usize {
                self.sys().n
            }
            fn nout(&self) -> usize {
                self.sys().n
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    )*};
}

system_op!(System<M, F, G>, SystemRhs<'_, M, F, G>, SystemInit<'_, M, F, G>);

impl<M, F, G> NonLinearOp for SystemRhs<'_, M, F, G>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
{
    fn call_inplace(&self, x: &M::V, t: f64, y: &mut M::V) {
        y.for_each_batch_host([x], |y, [x], _| (self.0.f)(x, t, y));
    }
}

impl<M, F, G> NonLinearOpJacobian for SystemRhs<'_, M, F, G>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
{
    fn jac_mul_inplace(&self, x: &M::V, t: f64, v: &M::V, y: &mut M::V) {
        y.for_each_batch_host([x, v], |y, [x, v], _| (self.0.jv)(x, t, v, y));
    }
    fn jacobian_inplace(&self, x: &M::V, t: f64, y: &mut M) {
        match &self.0.coloring {
            Some(c) => c.jacobian_inplace(self, x, t, y),
            None => self._default_jacobian_inplace(x, t, y),
        }
    }
    fn jacobian_sparsity(&self) -> Option<M::Sparsity> {
        self.0.sparsity.clone()
    }
}

impl<M: Matrix<T = f64>, F, G> ConstantOp for SystemInit<'_, M, F, G> {
    fn call_inplace(&self, _t: f64, y: &mut M::V) {
        y.copy_from(&self.0.y0);
    }
}

impl<'a, M, F, G> OdeEquationsRef<'a> for System<M, F, G>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
{
    type Rhs = SystemRhs<'a, M, F, G>;
    type Init = SystemInit<'a, M, F, G>;
    type Mass = ParameterisedOp<'a, UnitCallable<M>>;
    type Root = ParameterisedOp<'a, UnitCallable<M>>;
    type Out = ParameterisedOp<'a, UnitCallable<M>>;
    type Reset = ParameterisedOp<'a, UnitCallable<M>>;
}

impl<M, F, G> OdeEquations for System<M, F, G>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
{
    fn rhs(&self) -> SystemRhs<'_, M, F, G> {
        SystemRhs(self)
    }
    fn mass(&self) -> Option<ParameterisedOp<'_, UnitCallable<M>>> {
        None
    }
    fn init(&self) -> SystemInit<'_, M, F, G> {
        SystemInit(self)
    }
    /// No parameters: the system reads its own.
    fn set_params(&mut self, _p: &M::V) {}
    fn get_params(&self, _p: &mut M::V) {}
}

/// When the Newton matrix `I - c J` is factorised afresh, where a factorisation costs tens of
/// solves (faer's general sparse LU, whose factors fill in: 17 solves on a mesh of 10⁴
/// volumes, 12 on one of 10⁵; a band LU's costs about two, a small dense one's little).
///
/// diffsol's schedule, CVODE's, refreshes it when `c` has changed by 30 % since (its step
/// size) or after 20 steps. A matrix of an older `c` still converges: on the stiffest modes
/// the iteration contracts the error by about `|c / c_old - 1|`, which is below 1 until the
/// step has doubled. So the matrix is refreshed where that is reached (a change of 100 %), and
/// otherwise with the Jacobian it is made of (every 50 steps); a Newton iteration that does
/// not converge refreshes it as before. The results move within the tolerances; the 10⁴ mesh
/// takes 29 factorisations instead of 147, its solves unchanged (`docs/performance.md`).
fn keep_the_newton_matrix_longer(o: &mut OdeSolverOptions<f64>) {
    o.threshold_to_update_jacobian = 1.0;
    o.update_jacobian_after_steps = o.update_rhs_jacobian_after_steps;
}

/// The problem of one segment: the system from `y0` at `t0`.
fn problem<M, F, G>(
    f: F,
    jv: G,
    pattern: Option<&[Vec<usize>]>,
    t0: f64,
    y0: &[f64],
    settings: &BdfSettings,
) -> Result<OdeSolverProblem<System<M, F, G>>, BdfError>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
{
    OdeBuilder::<M>::new()
        .t0(t0)
        .rtol(settings.rtol)
        .atol(vec![settings.atol; y0.len()])
        .h0(settings.h0)
        .build_from_eqn(System::new(f, jv, y0, pattern)?)
        .map_err(|e| fail(t0, e))
}

/// What the integration loop shares across segments.
struct Run<'r, 's, S, O, E> {
    cell: &'r RefCell<Cell<'s, S>>,
    stops: &'r [Stop],
    times: &'r [f64],
    /// The next of `times` to output.
    next: usize,
    t_end: f64,
    settings: &'r BdfSettings,
    stats: BdfStats,
    output: &'r mut O,
    events: &'r mut E,
}

impl<S, O, E> Run<'_, '_, S, O, E>
where
    S: OdeSystem,
    O: FnMut(&mut S, f64, &[f64]) -> bool,
    E: Events<S>,
{
    /// Writes the outputs at the times up to `upto` from `state` (the method's interpolant);
    /// false where an output asked to stop, an error where the interpolant failed.
    fn emit_until(&mut self, upto: f64, state: &States) -> Result<bool, BdfError> {
        let mut y = Vec::new();
        while self.next < self.times.len() && self.times[self.next] <= upto {
            let t = self.times[self.next];
            if y.is_empty() {
                y.resize(self.cell.borrow().x.len(), 0.0);
            }
            state(t, &mut y)?;
            if !(self.output)(&mut *self.cell.borrow_mut().sys, t, &y) {
                self.next = self.times.len();
                return Ok(false);
            }
            self.next += 1;
        }
        Ok(true)
    }

    /// Steps `solver` to the end, writing the outputs on the way; `Some((t, y, h))` where a
    /// discrete switch ends the segment (the method restarts there, with `h` the last step
    /// it took), `None` at the end (or where an output asked to stop).
    fn segment<'a, Eqn, Sol>(
        &mut self,
        mut solver: Sol,
    ) -> Result<Option<(f64, Vec<f64>, f64)>, BdfError>
    where
        Eqn: OdeEquations<T = f64> + 'a,
        Sol: OdeSolverMethod<'a, Eqn>,
    {
        let (stops, t_end) = (self.stops, self.t_end);
        let t0 = solver.state().t;
        let factorisations = self.stats.factorisations;
        // No cap on the number of steps: the run ends at `t_end`.
        *solver.config_mut().as_base_mut().maximum_number_timesteps = usize::MAX;
        let mut stop = next_stop(self.settings, t0, t_end);
        solver.set_stop_time(stop).map_err(|e| fail(t0, e))?;
        loop {
            let t_before = solver.state().t;
            let reason = solver.step().map_err(|e| BdfError {
                y: solver.state().y.clone_as_vec(),
                ..fail(solver.state().t, e)
            })?;
            self.stats.steps += 1;
            self.stats.factorisations =
                factorisations + solver.get_statistics().number_of_linear_solver_setups as u64;
            let t = solver.state().t;
            let mut y = solver.state().y.clone_as_vec();
            apply_stops(stops, &mut y);
            let interpolant = |x: f64, out: &mut [f64]| -> Result<(), BdfError> {
                let v = solver.interpolate(x).map_err(|e| fail(t, e))?;
                out.copy_from_slice(&v.clone_as_vec());
                apply_stops(stops, out);
                Ok(())
            };
            let step = Step {
                t0: t_before,
                t,
                y: &y,
                interpolant: &interpolant,
            };
            let due = self
                .events
                .after_step(&mut *self.cell.borrow_mut().sys, &step)
                .map(|x| x.clamp(t_before, t));
            // The outputs before a switch are this segment's.
            if !self.emit_until(due.unwrap_or(t), &interpolant)? {
                return Ok(None);
            }
            let near_end = |x: f64| x >= t_end - 1e-12 * t_end.abs().max(1.0);
            if let Some(x) = due {
                let mut yx = y.clone();
                if x < t {
                    interpolant(x, &mut yx)?;
                }
                let switched = self.events.switch(&mut *self.cell.borrow_mut().sys, x, &yx);
                if switched && !near_end(x) {
                    return Ok(Some((x, yx, t - t_before)));
                }
                if !self.emit_until(t, &interpolant)? {
                    return Ok(None);
                }
            }
            // The end, to the solver's round-off (it may land a hair short): the outputs left
            // are at the end, from the last state.
            if near_end(t) {
                let last = |_: f64, out: &mut [f64]| -> Result<(), BdfError> {
                    out.copy_from_slice(&y);
                    Ok(())
                };
                self.emit_until(f64::INFINITY, &last)?;
                return Ok(None);
            }
            // Reached the stop (by stopping there, or by a step that ends on it): the next one.
            if matches!(reason, OdeSolverStopReason::TstopReached) || t >= stop {
                stop = next_stop(self.settings, t, t_end);
                solver.set_stop_time(stop).map_err(|e| fail(t, e))?;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Diffusion on a `k` × `k` grid, zero outside it: `y_a' = d (Σ_b y_b - 4 y_a)` over the
    /// four neighbours `b` of `a`.
    struct Grid {
        k: usize,
        d: f64,
    }

    impl OdeSystem for Grid {
        fn dim(&self) -> usize {
            self.k * self.k
        }

        fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
            for (a, d) in dy.iter_mut().enumerate() {
                let s: f64 = self.neighbours(a).map(|b| y[b]).sum();
                *d = self.d * (s - 4.0 * y[a]);
            }
        }
    }

    impl Grid {
        /// The nodes next to node `a` (row-major), those inside the grid.
        fn neighbours(&self, a: usize) -> impl Iterator<Item = usize> {
            let (k, i, j) = (self.k, a / self.k, a % self.k);
            [
                (i > 0).then(|| a - k),
                (i + 1 < k).then(|| a + k),
                (j > 0).then(|| a - 1),
                (j + 1 < k).then(|| a + 1),
            ]
            .into_iter()
            .flatten()
        }

        fn pattern(&self) -> Vec<Vec<usize>> {
            (0..self.k * self.k)
                .map(|a| {
                    let mut row: Vec<usize> = self.neighbours(a).chain([a]).collect();
                    row.sort_unstable();
                    row
                })
                .collect()
        }

        /// Mode `(p, q)` of the grid: `sin(p π (i + 1) / (k + 1)) sin(q π (j + 1) / (k + 1))`,
        /// and its rate `d (2 cos(p π / (k + 1)) + 2 cos(q π / (k + 1)) - 4)`.
        fn mode(&self, p: usize, q: usize) -> (Vec<f64>, f64) {
            let h = std::f64::consts::PI / (self.k + 1) as f64;
            let v = (0..self.k * self.k)
                .map(|a| {
                    let (i, j) = ((a / self.k + 1) as f64, (a % self.k + 1) as f64);
                    (p as f64 * h * i).sin() * (q as f64 * h * j).sin()
                })
                .collect();
            let rate = self.d * (2.0 * (p as f64 * h).cos() + 2.0 * (q as f64 * h).cos() - 4.0);
            (v, rate)
        }
    }

    /// A stiff grid (its rates from -0.16 d to -7.8 d) started on its slowest and fastest
    /// modes: BDF's dense and sparse runs both follow the closed form, the sum of the two
    /// modes each decaying at its rate, within the tolerances; and the sparse run, whose
    /// pattern goes to faer's LU (a band would store six times its non-zeros), refreshes its
    /// Newton matrix less often than the dense run's schedule does.
    #[test]
    fn a_stiff_grid_follows_its_modes_and_the_sparse_lu_refreshes_less() {
        let mut grid = Grid { k: 10, d: 1e4 };
        let (slow, rate_slow) = grid.mode(1, 1);
        let (fast, rate_fast) = grid.mode(10, 10);
        let y0: Vec<f64> = slow.iter().zip(&fast).map(|(a, b)| a + b).collect();
        let pattern = grid.pattern();
        assert!(!sparse_lu::banded(&pattern));
        let times: Vec<f64> = (1..=20).map(|i| f64::from(i) * 5e-4).collect();
        let settings = BdfSettings {
            rtol: 1e-8,
            atol: 1e-10,
            ..BdfSettings::default()
        };
        let mut factorisations = Vec::new();
        for pattern in [None, Some(&pattern[..])] {
            let mut worst = 0.0f64;
            let stats = bdf(
                &mut grid,
                &[],
                &y0,
                0.0,
                0.01,
                &times,
                &settings,
                pattern,
                |_, t, y| {
                    for (a, v) in y.iter().enumerate() {
                        let exact =
                            slow[a] * (rate_slow * t).exp() + fast[a] * (rate_fast * t).exp();
                        worst = worst.max((v - exact).abs());
                    }
                    true
                },
                &mut (),
            )
            .unwrap();
            assert!(
                worst < 1e-7,
                "sparse: {}: off by {worst:e}",
                pattern.is_some()
            );
            factorisations.push(stats.factorisations);
        }
        assert!(
            factorisations[1] < factorisations[0] && factorisations[1] > 0,
            "factorisations: dense {}, sparse {}",
            factorisations[0],
            factorisations[1]
        );
    }
}
