//! Loop solvers for the iteration blocks of a plan.
//!
//! A block is a function of its tear guesses `x` giving residuals `r(x)`: for a tear whose
//! relation computes it, the new value minus the guess; for one found numerically, the
//! equation's `lhs - rhs`. Both solvers stop when every residual is within
//! `abs_tol + rel_tol * |x|` of zero.

use nalgebra::{DMatrix, DVector};

/// How a loop is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopMethod {
    /// `x <- x + adjust * r(x)`: the relaxed fixed point of the authors' process managers.
    Fixed,
    /// Damped Newton on `r(x) = 0`, with a forward-difference Jacobian and LU.
    Newton,
}

/// Settings of a loop solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSettings {
    pub method: LoopMethod,
    pub max_iter: u32,
    /// The relaxation factor of the fixed point, in (0, 1].
    pub adjust: f64,
    pub abs_tol: f64,
    pub rel_tol: f64,
}

impl Default for LoopSettings {
    fn default() -> LoopSettings {
        LoopSettings {
            method: LoopMethod::Newton,
            max_iter: 100,
            adjust: 0.8,
            abs_tol: 1e-9,
            rel_tol: 1e-9,
        }
    }
}

/// A loop: its residuals at a guess.
pub trait LoopSystem {
    /// Writes `r(x)` into `r`.
    fn residuals(&mut self, x: &[f64], r: &mut [f64]);

    /// Whether residual `i` is a new value minus the guess (in the tear's units), so that its
    /// size says how far the guess is off. Otherwise (an equation that must vanish, in its own
    /// units) Newton judges convergence by the size of its step instead.
    fn is_update(&self, _i: usize) -> bool {
        true
    }
}

/// Why a loop was not solved; the caller adds which block, and where and when.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LoopError {
    #[error("no convergence in {iterations} iterations (largest residual {largest:e})")]
    NotConverged {
        iterations: u32,
        largest: f64,
        /// The last guesses and residuals.
        x: Vec<f64>,
        r: Vec<f64>,
    },
    #[error("a residual is not a number after {iterations} iterations")]
    NotFinite {
        iterations: u32,
        x: Vec<f64>,
        r: Vec<f64>,
    },
    #[error("the Jacobian is singular after {iterations} iterations")]
    Singular { iterations: u32, x: Vec<f64> },
}

/// Buffers of a loop solver, kept between calls so that solving allocates nothing after the
/// first call.
#[derive(Clone, Debug, Default)]
pub struct LoopWork {
    r: Vec<f64>,
    trial: Vec<f64>,
    rt: Vec<f64>,
    jac: Vec<f64>,
    /// The last full (undamped) Newton step.
    step: Vec<f64>,
    /// Weights of the residuals in the merit function.
    weights: Vec<f64>,
    /// Iterations of the last solve.
    pub iterations: u32,
}

/// Converged: every update residual within `abs + rel |x|`, and every other residual zero or
/// its last Newton step within the same bound.
fn converged(sys: &impl LoopSystem, x: &[f64], r: &[f64], step: &[f64], s: &LoopSettings) -> bool {
    (0..x.len()).all(|i| {
        let tol = s.abs_tol + s.rel_tol * x[i].abs();
        if sys.is_update(i) {
            r[i].abs() <= tol
        } else {
            r[i] == 0.0 || step[i].abs() <= tol
        }
    })
}

fn largest(r: &[f64]) -> f64 {
    r.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Solves the loop from the guesses in `x` (warm start); leaves the solution in `x` and the
/// system evaluated at it (its last call of `residuals` is at `x`), so the caller need not
/// evaluate it again. On failure, `x` holds the last guess.
pub fn solve_loop(
    sys: &mut impl LoopSystem,
    x: &mut [f64],
    s: &LoopSettings,
    w: &mut LoopWork,
) -> Result<(), LoopError> {
    let n = x.len();
    w.r.resize(n, 0.0);
    w.trial.resize(n, 0.0);
    w.rt.resize(n, 0.0);
    w.step.clear();
    w.step.resize(n, f64::INFINITY);
    sys.residuals(x, &mut w.r);
    let mut iter = 0;
    loop {
        w.iterations = iter;
        if w.r.iter().any(|v| !v.is_finite()) {
            return Err(LoopError::NotFinite {
                iterations: iter,
                x: x.to_vec(),
                r: w.r.clone(),
            });
        }
        if converged(sys, x, &w.r, &w.step, s) {
            return Ok(());
        }
        if iter >= s.max_iter {
            return Err(LoopError::NotConverged {
                iterations: iter,
                largest: largest(&w.r),
                x: x.to_vec(),
                r: w.r.clone(),
            });
        }
        iter += 1;
        match s.method {
            LoopMethod::Fixed => {
                for (xi, ri) in x.iter_mut().zip(&w.r) {
                    *xi += s.adjust * ri;
                }
                sys.residuals(x, &mut w.r);
            }
            LoopMethod::Newton => newton_step(sys, x, w, iter)?,
        }
    }
}

/// One damped Newton step: the Jacobian by forward differences (step `1.5e-8` times the larger
/// of the guess, its new value and 1, widened where a column comes out zero), LU, then halving
/// the step until the weighted residual norm falls (at most 20 halvings); where the Jacobian
/// is singular or the Newton direction does not descend, Levenberg-Marquardt steps.
fn newton_step(
    sys: &mut impl LoopSystem,
    x: &mut [f64],
    w: &mut LoopWork,
    iter: u32,
) -> Result<(), LoopError> {
    let n = x.len();
    w.jac.resize(n * n, 0.0);
    for j in 0..n {
        // The step scales with the tear (or its new value), but not below 1.5e-8: a tear near
        // zero (a pressure drop at rest) often enters as `p = dp + p0`, where a smaller step
        // would vanish in the rounding of `p0`.
        let scale = x[j].abs().max((x[j] + w.r[j]).abs()).max(1.0);
        let mut h = 1.5e-8 * scale;
        // A column that comes out all zero (a square law at zero flow, a flat stretch) is
        // measured again with a wider step, up to 1e24 times wider.
        for _ in 0..9 {
            w.trial.copy_from_slice(x);
            w.trial[j] += h;
            let step = w.trial[j] - x[j];
            sys.residuals(&w.trial, &mut w.rt);
            let mut zero = true;
            for i in 0..n {
                let d = (w.rt[i] - w.r[i]) / step;
                zero &= d == 0.0;
                w.jac[j * n + i] = d;
            }
            if !zero {
                break;
            }
            h *= 1e3;
        }
    }
    let jac = DMatrix::from_column_slice(n, n, &w.jac);
    let rhs = DVector::from_iterator(n, w.r.iter().map(|v| -v));
    // The merit of a guess: each residual divided by how much it changes when the unknowns
    // change by their own size (the row of the Jacobian times max(|x|, 1)), so that residuals
    // in different units (a flow, a torque) count alike.
    w.weights.clear();
    w.weights.extend((0..n).map(|i| {
        let row: f64 = (0..n)
            .map(|j| (w.jac[j * n + i] * x[j].abs().max(1.0)).abs())
            .sum();
        if row > 0.0 && row.is_finite() {
            1.0 / row
        } else {
            1.0
        }
    }));
    let weights = &w.weights;
    let merit = |r: &[f64]| {
        r.iter()
            .zip(weights)
            .map(|(v, s)| (v * s).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let r0 = merit(&w.r);
    // The LU consumes its matrix; the Levenberg-Marquardt fallback below (rare) rebuilds the
    // Jacobian from the work buffer instead of cloning it at every iteration.
    let newton = match jac.lu().solve(&rhs) {
        Some(dx) if dx.iter().all(|v| v.is_finite()) => Some(dx),
        _ => None,
    };
    if let Some(dx) = &newton {
        w.step.clear();
        w.step.extend(dx.iter());
        // Backtracking: halve the step until the merit falls by at least a tenth of what the
        // linear model promises (a step that only flips the sign of a square-root residual,
        // as Newton does far out on `sqrt`, falls by almost nothing and is halved).
        let mut lambda = 1.0;
        for _ in 0..20 {
            for i in 0..n {
                w.trial[i] = x[i] + lambda * dx[i];
            }
            sys.residuals(&w.trial, &mut w.rt);
            let rn = merit(&w.rt);
            if rn.is_finite() && rn <= (1.0 - 0.1 * lambda) * r0 {
                x.copy_from_slice(&w.trial);
                std::mem::swap(&mut w.r, &mut w.rt);
                return Ok(());
            }
            lambda *= 0.5;
        }
    }
    // Singular, or no descent along the Newton direction (a kink, a flat stretch):
    // Levenberg-Marquardt steps on the weighted residuals, (J'J + mu D) dx = -J'r with D the
    // diagonal of J'J (floored), the damping raised until the merit falls. A large damping
    // turns the step towards the (scaled) steepest descent, which always descends.
    let jac = DMatrix::from_column_slice(n, n, &w.jac);
    let sw = DMatrix::from_diagonal(&DVector::from_column_slice(weights));
    let jw = &sw * &jac;
    let rw = &sw * &rhs;
    let jtj = jw.transpose() * &jw;
    let g = jw.transpose() * &rw;
    let top = (0..n).map(|i| jtj[(i, i)]).fold(0.0, f64::max);
    if top == 0.0 || !top.is_finite() {
        return Err(LoopError::Singular {
            iterations: iter,
            x: x.to_vec(),
        });
    }
    let mut mu = 1e-6;
    let mut best: Option<(f64, Vec<f64>)> = None;
    for _ in 0..16 {
        let mut m = jtj.clone();
        for i in 0..n {
            m[(i, i)] += mu * jtj[(i, i)].max(1e-12 * top);
        }
        if let Some(dx) = m.lu().solve(&g).filter(|d| d.iter().all(|v| v.is_finite())) {
            for i in 0..n {
                w.trial[i] = x[i] + dx[i];
            }
            sys.residuals(&w.trial, &mut w.rt);
            let rn = merit(&w.rt);
            if rn.is_finite() && rn < r0 {
                w.step.clear();
                w.step.extend(dx.iter());
                x.copy_from_slice(&w.trial);
                std::mem::swap(&mut w.r, &mut w.rt);
                return Ok(());
            }
            if rn.is_finite() && best.as_ref().is_none_or(|(b, _)| rn < *b) {
                best = Some((rn, dx.iter().copied().collect()));
            }
        }
        mu *= 10.0;
    }
    // Nothing descends (the guess is as good as rounding allows, or the residual jumps):
    // take the Newton step if there is one, so that the iteration goes on, else the best.
    let dx: Vec<f64> = match (newton, best) {
        (Some(dx), _) => dx.iter().copied().collect(),
        (None, Some((_, dx))) => dx,
        (None, None) => {
            return Err(LoopError::Singular {
                iterations: iter,
                x: x.to_vec(),
            });
        }
    };
    w.step.clear();
    w.step.extend(&dx);
    for i in 0..n {
        w.trial[i] = x[i] + dx[i];
    }
    sys.residuals(&w.trial, &mut w.rt);
    x.copy_from_slice(&w.trial);
    std::mem::swap(&mut w.r, &mut w.rt);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x = cos(x): the fixed point converges (|sin| < 1), Newton faster.
    struct Cos;
    impl LoopSystem for Cos {
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            r[0] = x[0].cos() - x[0];
        }
    }

    /// x = 3 - 2x (solution 1): the plain fixed point diverges (|G'| = 2), Newton converges.
    struct Steep;
    impl LoopSystem for Steep {
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            r[0] = 3.0 - 2.0 * x[0] - x[0];
        }
    }

    const DOTTIE: f64 = 0.739_085_133_215_160_6;

    #[test]
    fn fixed_point_and_newton_find_the_dottie_number() {
        for method in [LoopMethod::Fixed, LoopMethod::Newton] {
            let s = LoopSettings {
                method,
                adjust: 1.0,
                ..LoopSettings::default()
            };
            let mut x = [0.0];
            let mut w = LoopWork::default();
            solve_loop(&mut Cos, &mut x, &s, &mut w).unwrap();
            assert!((x[0] - DOTTIE).abs() < 1e-8, "{method:?}: {}", x[0]);
        }
    }

    #[test]
    fn the_fixed_point_diverges_where_newton_converges() {
        let mut w = LoopWork::default();
        let fixed = LoopSettings {
            method: LoopMethod::Fixed,
            adjust: 1.0,
            max_iter: 50,
            ..LoopSettings::default()
        };
        let mut x = [0.0];
        let err = solve_loop(&mut Steep, &mut x, &fixed, &mut w).unwrap_err();
        assert!(
            matches!(
                err,
                LoopError::NotConverged { .. } | LoopError::NotFinite { .. }
            ),
            "{err}"
        );
        let mut x = [0.0];
        solve_loop(&mut Steep, &mut x, &LoopSettings::default(), &mut w).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-9, "{}", x[0]);
        assert!(w.iterations <= 2);
    }
}
