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

fn norm(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum::<f64>().sqrt()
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
/// of the guess and its new value, widened where a column comes out zero), LU (a
/// Levenberg-Marquardt step where the Jacobian is singular), then halving the step until the
/// residual norm falls (at most 30 halvings).
fn newton_step(
    sys: &mut impl LoopSystem,
    x: &mut [f64],
    w: &mut LoopWork,
    iter: u32,
) -> Result<(), LoopError> {
    let n = x.len();
    w.jac.resize(n * n, 0.0);
    for j in 0..n {
        // The step scales with the tear, or with its new value when the guess is zero.
        let scale = x[j].abs().max((x[j] + w.r[j]).abs()).max(1e-10);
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
    let dx = match jac.clone().lu().solve(&rhs) {
        Some(dx) if dx.iter().all(|v| v.is_finite()) => dx,
        // Singular: a Levenberg-Marquardt step, (J'J + mu D) dx = -J'r with D the diagonal
        // of J'J (floored), which is defined for any J and turns towards the gradient.
        _ => {
            let jtj = jac.transpose() * &jac;
            let g = jac.transpose() * &rhs;
            let top = (0..n).map(|i| jtj[(i, i)]).fold(0.0, f64::max);
            if top == 0.0 || !top.is_finite() {
                return Err(LoopError::Singular {
                    iterations: iter,
                    x: x.to_vec(),
                });
            }
            let mut m = jtj.clone();
            for i in 0..n {
                m[(i, i)] += 1e-3 * jtj[(i, i)].max(1e-12 * top);
            }
            match m.lu().solve(&g) {
                Some(dx) if dx.iter().all(|v| v.is_finite()) => dx,
                _ => {
                    return Err(LoopError::Singular {
                        iterations: iter,
                        x: x.to_vec(),
                    });
                }
            }
        }
    };
    w.step.clear();
    w.step.extend(dx.iter());
    let r0 = norm(&w.r);
    let mut lambda = 1.0;
    for _ in 0..30 {
        for i in 0..n {
            w.trial[i] = x[i] + lambda * dx[i];
        }
        sys.residuals(&w.trial, &mut w.rt);
        let rn = norm(&w.rt);
        if rn.is_finite() && rn < r0 {
            break;
        }
        lambda *= 0.5;
    }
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
