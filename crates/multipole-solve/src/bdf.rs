//! The adaptive implicit method for stiff systems: BDF from the `diffsol` crate, with the
//! Jacobian by forward differences of the system (one column per state, `f(x)` computed once per
//! Jacobian), a dense LU (nalgebra).
//!
//! Hard stops cut the rates that push into them, in every evaluation; the implicit method keeps
//! its own history, so states are not clamped after a step as with RK4: a state may overshoot its
//! stop by what one step's rate cut lets through.

use std::cell::RefCell;

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};

use crate::ode::{OdeSystem, Stop, cut_rates};

/// Tolerances and first step of the BDF method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BdfSettings {
    pub rtol: f64,
    /// Absolute tolerance of every state.
    pub atol: f64,
    pub h0: f64,
}

impl Default for BdfSettings {
    fn default() -> BdfSettings {
        BdfSettings {
            rtol: 1e-8,
            atol: 1e-10,
            h0: 1e-6,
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
    fx: Vec<f64>,
    fy: Vec<f64>,
    evaluations: u64,
}

impl<S: OdeSystem> Cell<'_, S> {
    fn eval(&mut self, stops: &[Stop], t: f64, x: &[f64], y: &mut [f64]) {
        self.sys.rhs(t, x, y);
        cut_rates(stops, x, y);
        self.evaluations += 1;
    }
}

/// Integrates from `t0` with states `y0` to `t_end`, calling `output(sys, t, y)` at each of
/// `times` (interpolated; it returns false to stop early) and `on_step(sys, t, y)` after every
/// step (it returns true when a discrete switch changed, which restarts the method there).
#[allow(clippy::too_many_arguments)] // reason: the problem, its tolerances and its output, each once
pub fn bdf<S: OdeSystem>(
    sys: &mut S,
    stops: &[Stop],
    y0: &[f64],
    t0: f64,
    t_end: f64,
    times: &[f64],
    settings: &BdfSettings,
    mut output: impl FnMut(&mut S, f64, &[f64]) -> bool,
    mut on_step: impl FnMut(&mut S, f64, &[f64]) -> bool,
) -> Result<BdfStats, String> {
    let n = y0.len();
    let cell = RefCell::new(Cell {
        sys,
        x: vec![f64::NAN; n],
        t: f64::NAN,
        fx: vec![0.0; n],
        fy: vec![0.0; n],
        evaluations: 0,
    });
    let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
        cell.borrow_mut().eval(stops, t, x, y);
    };
    let jac = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        let mut c = cell.borrow_mut();
        let c = &mut *c;
        if c.t != t || c.x != x {
            c.x.copy_from_slice(x);
            c.t = t;
            let mut fx = std::mem::take(&mut c.fx);
            c.eval(stops, t, x, &mut fx);
            c.fx = fx;
        }
        // A column of the Jacobian (v a unit vector) gets a step scaled to its own state.
        let nonzero: Vec<usize> = (0..v.len()).filter(|&i| v[i] != 0.0).collect();
        let vmax = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if vmax == 0.0 {
            y.fill(0.0);
            return;
        }
        let xscale = nonzero
            .iter()
            .fold(0.0f64, |m, &i| m.max(x[i].abs()))
            .max(1e-8);
        let eps = 1.5e-8 * xscale / vmax;
        let xp: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + eps * b).collect();
        let mut fy = std::mem::take(&mut c.fy);
        c.eval(stops, t, &xp, &mut fy);
        for i in 0..y.len() {
            y[i] = (fy[i] - c.fx[i]) / eps;
        }
        c.fy = fy;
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
        let problem = OdeBuilder::<NalgebraMat<f64>>::new()
            .t0(seg_t0)
            .rtol(settings.rtol)
            .atol(vec![settings.atol; n])
            .h0(settings.h0)
            .use_coloring(false)
            .rhs_implicit(rhs, jac)
            .init(init, n)
            .build()
            .map_err(|e| e.to_string())?;
        let mut solver = problem
            .bdf::<NalgebraLU<f64>>()
            .map_err(|e| e.to_string())?;
        solver.set_stop_time(t_end).map_err(|e| e.to_string())?;
        let mut switched = false;
        loop {
            let reason = solver
                .step()
                .map_err(|e| format!("{e} (at t = {})", solver.state().t))?;
            stats.steps += 1;
            let t = solver.state().t;
            while next < times.len() && times[next] <= t {
                let y = solver.interpolate(times[next]).map_err(|e| e.to_string())?;
                if !output(
                    &mut *cell.borrow_mut().sys,
                    times[next],
                    y.batch_as_slice(0),
                ) {
                    stats.evaluations = cell.borrow().evaluations;
                    return Ok(stats);
                }
                next += 1;
            }
            if matches!(reason, OdeSolverStopReason::TstopReached) || t >= t_end {
                break;
            }
            let y = solver.state().y.batch_as_slice(0).to_vec();
            if on_step(&mut *cell.borrow_mut().sys, t, &y) {
                stats.restarts += 1;
                seg_t0 = t;
                seg_y0 = y;
                switched = true;
                break;
            }
        }
        if !switched {
            break;
        }
    }
    stats.evaluations = cell.borrow().evaluations;
    Ok(stats)
}
