//! Event location: where inside a step a discrete condition comes to hold.
//!
//! The condition is a test of the state at a time and a function whose sign follows it (for
//! `a > b`, `a - b`). The bracket is closed by regula falsi with the Illinois modification
//! (Dowell and Jarratt, "A modified regula falsi method for computing the root of an
//! equation", BIT 11, 1971): superlinear where the function is smooth, and no worse than
//! bisection where it is only a sign (a condition that is not a comparison, ±1).

/// The earliest time in `(a, b]` at which `test` holds, to within `tol`, given that it does
/// not hold at `a` (where its function is `fa`) and holds at `b` (`fb`). `test(t)` gives
/// whether the condition holds at `t` and its function there. Returns the bracket's holding
/// end, so that the condition holds at what is returned; an error of `test` ends the search.
pub fn first_holding<E>(
    mut test: impl FnMut(f64) -> Result<(bool, f64), E>,
    (mut a, fa): (f64, f64),
    (mut b, fb): (f64, f64),
    tol: f64,
) -> Result<f64, E> {
    // The function's values with the side they stand for: never positive where the condition
    // does not hold, never negative where it does.
    let (mut fa, mut fb) = (fa.min(0.0), fb.max(0.0));
    // Which end moved last (-1 the lower, +1 the upper): an end that stays twice is halved.
    let mut side = 0;
    for _ in 0..MAX_ITERATIONS {
        let width = b - a;
        if width <= tol {
            break;
        }
        let secant = if fb > fa && fa.is_finite() && fb.is_finite() {
            b - fb * width / (fb - fa)
        } else {
            f64::NAN
        };
        // Inside the bracket by at least a fraction of the tolerance, so that every trial
        // shrinks it; else the midpoint.
        let margin = 0.25 * tol.min(width);
        let x = if secant > a + margin && secant < b - margin {
            secant
        } else if secant.is_finite() {
            secant.clamp(a + margin, b - margin)
        } else {
            0.5 * (a + b)
        };
        let (holds, fx) = test(x)?;
        if holds {
            b = x;
            fb = fx.max(0.0);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = x;
            fa = fx.min(0.0);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    Ok(b)
}

/// The most trials of one search: bisection alone halves a step 200 times, far below any
/// tolerance.
const MAX_ITERATIONS: usize = 200;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_smooth_crossing_is_found_in_few_trials() {
        // cos t = 0.5 at pi / 3, in (0, 2].
        let mut trials = 0;
        let f = |t: f64| 0.5 - t.cos();
        let t = first_holding::<()>(
            |t| {
                trials += 1;
                Ok((f(t) > 0.0, f(t)))
            },
            (0.0, f(0.0)),
            (2.0, f(2.0)),
            1e-14,
        )
        .unwrap();
        assert!((t - std::f64::consts::FRAC_PI_3).abs() <= 1e-14, "{t}");
        assert!(f(t) > 0.0);
        assert!(trials <= 12, "{trials} trials");
    }

    #[test]
    fn a_condition_without_a_measure_is_bisected() {
        // Holds from 0.3 on; its function is only a sign.
        let sign = |t: f64| if t >= 0.3 { 1.0 } else { -1.0 };
        let t = first_holding::<()>(|t| Ok((t >= 0.3, sign(t))), (0.0, -1.0), (1.0, 1.0), 1e-12)
            .unwrap();
        assert!(t >= 0.3 && t - 0.3 <= 1e-12, "{t}");
    }

    #[test]
    fn the_earliest_of_two_crossings_in_the_bracket_is_not_promised_but_a_holding_time_is() {
        // A condition that holds on (0.2, 0.4) and from 0.8: what is returned holds.
        let holds = |t: f64| (t > 0.2 && t < 0.4) || t > 0.8;
        let t = first_holding::<()>(
            |t| Ok((holds(t), if holds(t) { 1.0 } else { -1.0 })),
            (0.0, -1.0),
            (1.0, 1.0),
            1e-12,
        )
        .unwrap();
        assert!(holds(t), "{t}");
    }

    #[test]
    fn an_error_of_the_test_ends_the_search() {
        let r = first_holding(|_| Err("failed"), (0.0, -1.0), (1.0, 1.0), 1e-12);
        assert_eq!(r, Err("failed"));
    }
}
