//! Loop solvers for the iteration blocks of a plan.
//!
//! A block is a function of its tear guesses `x` giving residuals `r(x)`: for a tear whose
//! relation computes it, the new value minus the guess; for one found numerically, the
//! equation's `lhs - rhs`. Both solvers stop when every residual is within
//! `abs_tol + rel_tol * |x|` of zero.

// The solvers work on parallel arrays (guesses, residuals, steps, the Jacobian's columns) by
// index, as the formulas are written.
#![allow(clippy::needless_range_loop)]

/// How a loop is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum LoopMethod {
    /// `x <- x + adjust * r(x)`: the relaxed fixed point of the authors' process managers.
    Fixed,
    /// Damped Newton on `r(x) = 0`, with a forward-difference Jacobian and LU.
    Newton,
}

/// Settings of a loop solver (a process's `iterate`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopSettings {
    pub method: LoopMethod,
    pub max_iter: u32,
    /// The relaxation factor of the fixed point, in (0, 1].
    pub adjust: f64,
    pub abs_tol: f64,
    pub rel_tol: f64,
}

impl LoopSettings {
    /// The tolerance of a tear at `x`: `abs_tol + rel_tol * |x|`.
    fn tol(&self, x: f64) -> f64 {
        self.abs_tol + self.rel_tol * x.abs()
    }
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
/// first call (at a given size).
#[derive(Clone, Debug, Default)]
pub struct LoopWork {
    r: Vec<f64>,
    trial: Vec<f64>,
    rt: Vec<f64>,
    /// The last Jacobian measured (column-major), and whether it is one of this system: an
    /// earlier solve's stays as the scale of the residuals until a new one is measured.
    jac: Vec<f64>,
    jac_ok: bool,
    /// The last step taken, and what kind of step it was.
    step: Vec<f64>,
    last: LastStep,
    /// Weights of the residuals in the merit function.
    weights: Vec<f64>,
    /// The Newton direction, a Levenberg-Marquardt one, the best of those.
    dx: Vec<f64>,
    dlm: Vec<f64>,
    best: Vec<f64>,
    /// The LU factors (in place of the matrix), J'J, J'r, the row permutation and the scratch
    /// space of the factorisation.
    lu: Vec<f64>,
    jtj: Vec<f64>,
    g: Vec<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    scratch: Vec<std::mem::MaybeUninit<u8>>,
    /// Iterations of the last solve.
    pub iterations: u32,
}

impl LoopWork {
    fn resize(&mut self, n: usize) {
        for v in [
            &mut self.r,
            &mut self.trial,
            &mut self.rt,
            &mut self.dx,
            &mut self.dlm,
            &mut self.best,
            &mut self.g,
            &mut self.weights,
        ] {
            v.resize(n, 0.0);
        }
        if self.jac.len() != n * n {
            self.jac.resize(n * n, 0.0);
            self.jac_ok = false;
        }
        self.lu.resize(n * n, 0.0);
        self.jtj.resize(n * n, 0.0);
        self.perm.resize(n, 0);
        self.perm_inv.resize(n, 0);
        self.step.clear();
        self.step.resize(n, f64::INFINITY);
        self.last = LastStep::None;
    }
}

/// What the last step of a solve was.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum LastStep {
    /// None yet.
    #[default]
    None,
    /// A full Newton step that lowered the merit.
    FullNewton,
    /// A halved, Levenberg-Marquardt or merely small step: Newton stalls.
    Stalled,
}

/// Solves `a x = b` by LU with partial pivoting (faer's, in place): `a` is overwritten by its
/// factors and `b` by the solution. Returns whether the solution is finite (a singular matrix
/// gives an infinite or undefined one).
fn lu_solve(
    n: usize,
    a: &mut [f64],
    b: &mut [f64],
    perm: &mut [usize],
    perm_inv: &mut [usize],
    scratch: &mut Vec<std::mem::MaybeUninit<u8>>,
) -> bool {
    use faer::dyn_stack::MemStack;
    use faer::linalg::lu::partial_pivoting::{factor, solve};
    use faer::{Conj, MatMut, Par};
    let req = factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
        .or(solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq));
    let bytes = req.unaligned_bytes_required();
    if scratch.len() < bytes {
        scratch.resize(bytes, std::mem::MaybeUninit::uninit());
    }
    let stack = MemStack::new(scratch);
    let mut m = MatMut::from_column_major_slice_mut(a, n, n);
    let (_, p) = factor::lu_in_place(
        m.as_mut(),
        perm,
        perm_inv,
        Par::Seq,
        stack,
        Default::default(),
    );
    let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
    solve::solve_in_place_with_conj(m.as_ref(), m.as_ref(), p, Conj::No, rhs, Par::Seq, stack);
    b.iter().all(|v| v.is_finite())
}

/// How far a guess is from converged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    Yes,
    No,
    /// Converged if the last Jacobian is a fair scale of the residuals here (see [`confirm`]).
    IfScaleHolds,
}

/// Converged: every update residual within `abs + rel |x|` of its tear; every other residual
/// (an equation's `lhs - rhs`, in its own units) zero, or after a full Newton step within the
/// tolerance, or small at its own scale: within what the tears' tolerances make of it through
/// the last Jacobian, `|r_i| <= share * sum_j |J_ij| (abs + rel |x_j|)`. The share is a
/// thousandth while Newton takes full steps (or has taken none yet), which then go on to meet
/// the step test with the tolerance to spare; it is whole where they do not (a singular
/// Jacobian, a line search that rounding defeats), where the residual is all there is to judge
/// by, and then only once [`confirm`] has found the scale fair. A damped or
/// Levenberg-Marquardt step says nothing of how far the root is, so its size never counts.
fn converged(
    sys: &impl LoopSystem,
    x: &[f64],
    r: &[f64],
    w: &LoopWork,
    s: &LoopSettings,
) -> Verdict {
    let n = x.len();
    let tol = |j: usize| s.tol(x[j]);
    let mut verdict = Verdict::Yes;
    for i in 0..n {
        if sys.is_update(i) {
            if r[i].abs() > tol(i) {
                return Verdict::No;
            }
            continue;
        }
        if r[i] == 0.0 || (w.last == LastStep::FullNewton && w.step[i].abs() <= tol(i)) {
            continue;
        }
        if !w.jac_ok {
            return Verdict::No;
        }
        let scale: f64 = (0..n).map(|j| (w.jac[j * n + i] * tol(j)).abs()).sum();
        if r[i].abs() <= 1e-3 * scale {
            continue;
        }
        if w.last == LastStep::Stalled && r[i].abs() <= scale {
            verdict = Verdict::IfScaleHolds;
        } else {
            return Verdict::No;
        }
    }
    verdict
}

/// Whether the residuals' scale holds at `x`: measured again by backward differences, each
/// entry the smaller of the two one-sided slopes, every equation residual still within what the
/// tolerances make of it. A forward difference across a jump of the residual is steep only
/// because the probe crossed it; the backward one is not, so a residual left over at a jump
/// (where there is no root) is not taken for one at its scale. Leaves the system evaluated at
/// `x`.
fn confirm(sys: &mut impl LoopSystem, x: &[f64], w: &mut LoopWork, s: &LoopSettings) -> bool {
    let n = x.len();
    for j in 0..n {
        let h = 1.5e-8 * x[j].abs().max(1.0);
        w.trial.copy_from_slice(x);
        w.trial[j] -= h;
        let step = x[j] - w.trial[j];
        sys.residuals(&w.trial, &mut w.rt);
        for i in 0..n {
            let back = (w.r[i] - w.rt[i]) / step;
            let fwd = w.jac[j * n + i];
            w.lu[j * n + i] = if back.is_finite() {
                back.abs().min(fwd.abs())
            } else {
                0.0
            };
        }
    }
    let tol = |j: usize| s.tol(x[j]);
    let holds = (0..n).all(|i| {
        sys.is_update(i)
            || w.r[i] == 0.0
            || w.r[i].abs() <= (0..n).map(|j| w.lu[j * n + i] * tol(j)).sum::<f64>()
    });
    sys.residuals(x, &mut w.rt);
    holds
}

fn largest(r: &[f64]) -> f64 {
    r.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Solves the loop from the guesses in `x` (warm start); leaves the solution in `x` and the
/// system evaluated at it (its last call of `residuals` is at `x`), so the caller need not
/// evaluate it again. On failure, `x` holds the last guess, and the system was last evaluated
/// there too.
///
/// A trial point whose residuals are not numbers (a line-search step or a difference probe
/// into where a square root's argument is negative) is a rejected trial, not a failure: only
/// an iterate that is not a number fails.
pub fn solve_loop(
    sys: &mut impl LoopSystem,
    x: &mut [f64],
    s: &LoopSettings,
    w: &mut LoopWork,
) -> Result<(), LoopError> {
    let n = x.len();
    w.resize(n);
    sys.residuals(x, &mut w.r);
    let mut iter = 0;
    let result = loop {
        w.iterations = iter;
        if w.r.iter().any(|v| !v.is_finite()) {
            break Err(LoopError::NotFinite {
                iterations: iter,
                x: x.to_vec(),
                r: w.r.clone(),
            });
        }
        match converged(sys, x, &w.r, w, s) {
            Verdict::Yes => break Ok(()),
            Verdict::IfScaleHolds if confirm(sys, x, w, s) => break Ok(()),
            _ => {}
        }
        if iter >= s.max_iter {
            break Err(LoopError::NotConverged {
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
            LoopMethod::Newton => {
                if let Err(e) = newton_step(sys, x, w, s, iter) {
                    break Err(e);
                }
            }
        }
    };
    if result.is_err() {
        // A failed solve's Jacobian is no scale for the next one (which starts afresh).
        w.jac_ok = false;
    }
    result
}

/// The Jacobian at `x` by forward differences (step `1.5e-8` times the larger of the guess,
/// its new value and 1, widened where a column comes out zero; backwards where the forward
/// probe is not a number).
fn jacobian(sys: &mut impl LoopSystem, x: &[f64], w: &mut LoopWork) {
    let n = x.len();
    for j in 0..n {
        // The step scales with the tear (or its new value), but not below 1.5e-8: a tear near
        // zero (a pressure drop at rest) often enters as `p = dp + p0`, where a smaller step
        // would vanish in the rounding of `p0`.
        let scale = x[j].abs().max((x[j] + w.r[j]).abs()).max(1.0);
        let mut h = 1.5e-8 * scale;
        // A column that comes out all zero (a square law at zero flow, a flat stretch) is
        // measured again with a wider step, up to 1e24 times wider.
        for _ in 0..9 {
            let mut probe = |h: f64, w: &mut LoopWork| {
                w.trial.copy_from_slice(x);
                w.trial[j] += h;
                let step = w.trial[j] - x[j];
                sys.residuals(&w.trial, &mut w.rt);
                w.rt.iter().all(|v| v.is_finite()).then_some(step)
            };
            let Some(step) = probe(h, w).or_else(|| probe(-h, w)) else {
                // Not a number on either side: nothing is known of this column.
                w.jac[j * n..(j + 1) * n].fill(0.0);
                break;
            };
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
    w.jac_ok = true;
}

/// One damped Newton step: the Jacobian, LU, then halving the step until the weighted residual
/// norm falls (at most 20 halvings); where the Jacobian is singular or the Newton direction
/// does not descend, Levenberg-Marquardt steps.
fn newton_step(
    sys: &mut impl LoopSystem,
    x: &mut [f64],
    w: &mut LoopWork,
    s: &LoopSettings,
    iter: u32,
) -> Result<(), LoopError> {
    let n = x.len();
    jacobian(sys, x, w);
    // The merit of a guess: each residual divided by how much it changes when the unknowns
    // change by their own size (the row of the Jacobian times max(|x|, 1)), so that residuals
    // in different units (a flow, a torque) count alike.
    for i in 0..n {
        let row: f64 = (0..n)
            .map(|j| (w.jac[j * n + i] * x[j].abs().max(1.0)).abs())
            .sum();
        w.weights[i] = if row > 0.0 && row.is_finite() {
            1.0 / row
        } else {
            1.0
        };
    }
    let merit = |r: &[f64], weights: &[f64]| {
        r.iter()
            .zip(weights)
            .map(|(v, s)| (v * s).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let r0 = merit(&w.r, &w.weights);
    w.lu.copy_from_slice(&w.jac);
    for (d, r) in w.dx.iter_mut().zip(&w.r) {
        *d = -r;
    }
    let newton = lu_solve(
        n,
        &mut w.lu,
        &mut w.dx,
        &mut w.perm,
        &mut w.perm_inv,
        &mut w.scratch,
    );
    if newton {
        // A full step within the tolerance is taken even where rounding keeps the merit from
        // falling, unless the residuals grow more than twice.
        let within = (0..n).all(|i| w.dx[i].abs() <= s.tol(x[i]));
        // Backtracking: halve the step until the merit falls by at least a tenth of what the
        // linear model promises (a step that only flips the sign of a square-root residual,
        // as Newton does far out on `sqrt`, falls by almost nothing and is halved). A trial
        // that is not a number is rejected like one that does not fall.
        let mut lambda = 1.0;
        for _ in 0..20 {
            for i in 0..n {
                w.trial[i] = x[i] + lambda * w.dx[i];
            }
            sys.residuals(&w.trial, &mut w.rt);
            let rn = merit(&w.rt, &w.weights);
            let descends = rn <= (1.0 - 0.1 * lambda) * r0;
            let small = within && lambda == 1.0 && rn <= 2.0 * r0;
            if rn.is_finite() && (descends || small) {
                w.step.copy_from_slice(&w.dx);
                // A step taken only for being small proves nothing (next to a jump it is small
                // because the probe crossed the jump): the residuals then judge, confirmed.
                w.last = if lambda == 1.0 && descends {
                    LastStep::FullNewton
                } else {
                    LastStep::Stalled
                };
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
    for a in 0..n {
        for b in 0..n {
            w.jtj[b * n + a] = (0..n)
                .map(|i| w.weights[i].powi(2) * w.jac[a * n + i] * w.jac[b * n + i])
                .sum();
        }
        w.g[a] = -(0..n)
            .map(|i| w.weights[i].powi(2) * w.jac[a * n + i] * w.r[i])
            .sum::<f64>();
    }
    let top = (0..n).map(|i| w.jtj[i * n + i]).fold(0.0, f64::max);
    if top == 0.0 || !top.is_finite() {
        return Err(LoopError::Singular {
            iterations: iter,
            x: x.to_vec(),
        });
    }
    let mut mu = 1e-6;
    let mut best = f64::INFINITY;
    for _ in 0..16 {
        w.lu.copy_from_slice(&w.jtj);
        for i in 0..n {
            w.lu[i * n + i] += mu * w.jtj[i * n + i].max(1e-12 * top);
        }
        w.dlm.copy_from_slice(&w.g);
        if lu_solve(
            n,
            &mut w.lu,
            &mut w.dlm,
            &mut w.perm,
            &mut w.perm_inv,
            &mut w.scratch,
        ) {
            for i in 0..n {
                w.trial[i] = x[i] + w.dlm[i];
            }
            sys.residuals(&w.trial, &mut w.rt);
            let rn = merit(&w.rt, &w.weights);
            if rn.is_finite() && rn < r0 {
                w.step.copy_from_slice(&w.dlm);
                w.last = LastStep::Stalled;
                x.copy_from_slice(&w.trial);
                std::mem::swap(&mut w.r, &mut w.rt);
                return Ok(());
            }
            if rn.is_finite() && rn < best {
                best = rn;
                w.best.copy_from_slice(&w.dlm);
            }
        }
        mu *= 10.0;
    }
    // Nothing descends (the guess is as good as rounding allows, or the residual jumps):
    // take the Newton step if there is one, so that the iteration goes on, else the best.
    if newton {
        w.step.copy_from_slice(&w.dx);
    } else if best.is_finite() {
        w.step.copy_from_slice(&w.best);
    } else {
        return Err(LoopError::Singular {
            iterations: iter,
            x: x.to_vec(),
        });
    }
    w.last = LastStep::Stalled;
    for i in 0..n {
        w.trial[i] = x[i] + w.step[i];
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
    /// An equation residual `lhs - rhs` (not an update): convergence is judged on it.
    struct Equation<F: FnMut(&[f64], &mut [f64])>(F);
    impl<F: FnMut(&[f64], &mut [f64])> LoopSystem for Equation<F> {
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            (self.0)(x, r);
        }
        fn is_update(&self, _i: usize) -> bool {
            false
        }
    }

    /// Solves with the default settings.
    fn solve(sys: &mut impl LoopSystem, x: &mut [f64], w: &mut LoopWork) -> Result<(), LoopError> {
        solve_loop(sys, x, &LoopSettings::default(), w)
    }

    fn sign(x: f64) -> f64 {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    }

    #[test]
    fn a_residual_with_no_root_is_never_reported_solved() {
        // x + 0.5 sign(x) + c jumps over zero at x = 0 for |c| < 0.5: no root, whichever side
        // is nearer zero.
        for c in [0.1, 0.45, -0.3, 0.499] {
            let mut sys = Equation(|x: &[f64], r: &mut [f64]| r[0] = x[0] + 0.5 * sign(x[0]) + c);
            for start in [0.0, 1.0, -2.0] {
                let mut x = [start];
                let mut w = LoopWork::default();
                let out = solve(&mut sys, &mut x, &mut w);
                let mut r = [0.0];
                sys.residuals(&x, &mut r);
                assert!(
                    out.is_err(),
                    "c = {c}, from {start}: solved at {x:?}, r = {r:?}"
                );
            }
        }
    }

    #[test]
    fn an_inconsistent_linear_system_is_reported_and_a_consistent_one_solved() {
        // x + y = 1 and 2x + 2y = 3: the Jacobian is singular everywhere and nothing solves it.
        let mut bad = Equation(|x: &[f64], r: &mut [f64]| {
            r[0] = x[0] + x[1] - 1.0;
            r[1] = 2.0 * x[0] + 2.0 * x[1] - 3.0;
        });
        let mut x = [0.0, 0.0];
        let err = solve(&mut bad, &mut x, &mut LoopWork::default());
        assert!(err.is_err(), "solved at {x:?}");
        // x + y = 1 and x - y = 0.5.
        let mut good = Equation(|x: &[f64], r: &mut [f64]| {
            r[0] = x[0] + x[1] - 1.0;
            r[1] = x[0] - x[1] - 0.5;
        });
        let mut x = [0.0, 0.0];
        solve(&mut good, &mut x, &mut LoopWork::default()).unwrap();
        assert!(
            (x[0] - 0.75).abs() < 1e-12 && (x[1] - 0.25).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn a_root_from_a_flat_start_is_reached_through_levenberg_marquardt() {
        // x^2 = 4 from x = 0: the Jacobian there is (almost) zero and the Newton step
        // enormous; the damped steps find the root.
        let mut sys = Equation(|x: &[f64], r: &mut [f64]| r[0] = x[0] * x[0] - 4.0);
        let mut x = [0.0];
        solve(&mut sys, &mut x, &mut LoopWork::default()).unwrap();
        assert!((x[0].abs() - 2.0).abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn a_trial_that_is_not_a_number_is_rejected_not_a_failure() {
        // sqrt(x) = 1 from x = 100: the full Newton step lands at x < 0, where the square root
        // is not a number; the line search halves it.
        let mut sys = Equation(|x: &[f64], r: &mut [f64]| r[0] = 1.0 - x[0].sqrt());
        let mut x = [100.0];
        solve(&mut sys, &mut x, &mut LoopWork::default()).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-9, "{x:?}");
        // At x = 0 the forward probe is fine but a root at the domain's edge needs the
        // backward one: sqrt(1 - x) = 0.5 from x = 1.
        let mut edge = Equation(|x: &[f64], r: &mut [f64]| r[0] = (1.0 - x[0]).sqrt() - 0.5);
        let mut x = [1.0];
        solve(&mut edge, &mut x, &mut LoopWork::default()).unwrap();
        assert!((x[0] - 0.75).abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn a_residual_at_round_off_of_its_scale_has_converged() {
        // x + y = 2 written twice, the second time with a noise of 5e-10 that changes sign at
        // every evaluation, as rounding may: no step can remove it, the Jacobian is all but
        // singular and Newton stalls; the residuals, at their scale, say the loop has converged.
        let mut k = 0u32;
        let mut sys = Equation(|x: &[f64], r: &mut [f64]| {
            k += 1;
            let noise = if k.is_multiple_of(2) { 5e-10 } else { -5e-10 };
            r[0] = x[0] + x[1] - 2.0;
            r[1] = 2.0 * (x[0] + x[1]) - 4.0 + noise;
        });
        let mut x = [0.3, 0.1];
        let mut w = LoopWork::default();
        solve(&mut sys, &mut x, &mut w).unwrap();
        assert!((x[0] + x[1] - 2.0).abs() < 1e-9, "{x:?}");
        assert!(w.iterations <= 10, "{}", w.iterations);
    }
}
