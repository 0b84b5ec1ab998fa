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

use diffsol::{
    FaerSparseLU, FaerSparseMat, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};

use crate::ode::{OdeSystem, Stop, apply_stops, cut_rates};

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

    /// `J(x) v` by forward differences. With a pattern, a `NaN` in `v` (diffsol's probe for the
    /// sparsity) is answered from the pattern, and a group of columns (a 0/1 vector) gets a step
    /// scaled to each column's own state.
    fn jac(
        &mut self,
        stops: &[Stop],
        pattern: Option<&[Vec<usize>]>,
        t: f64,
        x: &[f64],
        v: &[f64],
        y: &mut [f64],
    ) {
        if let Some(p) = pattern
            && v.iter().any(|a| a.is_nan())
        {
            for (yi, row) in y.iter_mut().zip(p) {
                *yi = if row.iter().any(|&j| v[j].is_nan()) {
                    f64::NAN
                } else {
                    0.0
                };
            }
            return;
        }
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

/// Why the method stopped before the end: what diffsol said, and the time it had reached.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct BdfError {
    pub t: f64,
    pub message: String,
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

/// Integrates from `t0` with states `y0` to `t_end`, calling `output(sys, t, y)` at each of
/// `times` (interpolated; it returns false to stop early) and `on_step(sys, t, y)` after every
/// step (it returns true when a discrete switch changed, which restarts the method there).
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
    mut on_step: impl FnMut(&mut S, f64, &[f64]) -> bool,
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
    let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
        cell.borrow_mut().eval(stops, t, x, y);
    };
    let jac = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        cell.borrow_mut().jac(stops, pattern, t, x, v, y);
    };
    let fail = |t: f64, e: diffsol::error::DiffsolError| BdfError {
        t,
        message: e.to_string(),
    };
    let mut stats = BdfStats::default();
    let mut next = 0;
    // Outputs at the start.
    while next < times.len() && times[next] <= t0 {
        if !output(&mut *cell.borrow_mut().sys, times[next], y0) {
            return Ok(stats);
        }
        next += 1;
    }
    // Segments: a discrete switch restarts the method from where it happened, so that its
    // history never spans the jump.
    let mut seg_t0 = t0;
    let mut seg_y0 = y0.to_vec();
    loop {
        let start = seg_y0.clone();
        let init = |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&start);
        macro_rules! segment {
            ($mat:ty, $coloring:expr, $($make:tt)+) => {{
                let problem = OdeBuilder::<$mat>::new()
                    .t0(seg_t0)
                    .rtol(settings.rtol)
                    .atol(vec![settings.atol; n])
                    .h0(settings.h0)
                    .use_coloring($coloring)
                    .rhs_implicit(rhs, jac)
                    .init(init, n)
                    .build()
                    .map_err(|e| fail(seg_t0, e))?;
                let mut solver = problem.$($make)+().map_err(|e| fail(seg_t0, e))?;
                // No cap on the number of steps: the run ends at `t_end`.
                solver.config_mut().maximum_number_timesteps = usize::MAX;
                let mut stop = next_stop(settings, seg_t0, t_end);
                solver.set_stop_time(stop).map_err(|e| fail(seg_t0, e))?;
                let mut switched = false;
                loop {
                    let reason = solver.step().map_err(|e| fail(solver.state().t, e))?;
                    stats.steps += 1;
                    let t = solver.state().t;
                    while next < times.len() && times[next] <= t {
                        let mut y = solver
                            .interpolate(times[next])
                            .map_err(|e| fail(t, e))?
                            .clone_as_vec();
                        apply_stops(stops, &mut y);
                        if !output(&mut *cell.borrow_mut().sys, times[next], &y) {
                            stats.evaluations = cell.borrow().evaluations;
                            return Ok(stats);
                        }
                        next += 1;
                    }
                    // The end, to the solver's round-off (it may land a hair short): the
                    // outputs left are at the end, from the last state.
                    if t >= t_end - 1e-12 * t_end.abs().max(1.0) {
                        let mut y = solver.state().y.clone_as_vec();
                        apply_stops(stops, &mut y);
                        while next < times.len() {
                            if !output(&mut *cell.borrow_mut().sys, times[next], &y) {
                                break;
                            }
                            next += 1;
                        }
                        break;
                    }
                    // Reached the stop (by stopping there, or by a step that ends on it):
                    // the next one.
                    if matches!(reason, OdeSolverStopReason::TstopReached) || t >= stop {
                        stop = next_stop(settings, t, t_end);
                        solver.set_stop_time(stop).map_err(|e| fail(t, e))?;
                    }
                    let mut y = solver.state().y.clone_as_vec();
                    apply_stops(stops, &mut y);
                    if on_step(&mut *cell.borrow_mut().sys, t, &y) {
                        stats.restarts += 1;
                        seg_t0 = t;
                        seg_y0 = y;
                        switched = true;
                        break;
                    }
                }
                switched
            }};
        }
        let switched = if settings.explicit {
            segment!(NalgebraMat<f64>, false, tsit45)
        } else if pattern.is_some() {
            segment!(FaerSparseMat<f64>, true, bdf::<FaerSparseLU<f64>>)
        } else {
            segment!(NalgebraMat<f64>, false, bdf::<NalgebraLU<f64>>)
        };
        if !switched {
            break;
        }
    }
    stats.evaluations = cell.borrow().evaluations;
    Ok(stats)
}
