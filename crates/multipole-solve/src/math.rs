//! The piecewise functions of the language, once for the interpreter, the generated code, the
//! table sources and the model's constant evaluation: every one propagates a value that is not
//! a number, so that a run's "first value not a number" report sees it where it arose (the
//! standard library's `f64::max` and `f64::min` drop it).

/// The larger of two values; not a number if either is.
pub fn max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The smaller of two values; not a number if either is.
pub fn min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// `x` limited to `[lo, hi]` (`lo` first where `lo > hi`, as `min(max(x, lo), hi)`); not a
/// number if any argument is.
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    min(max(x, lo), hi)
}

/// Piecewise-linear interpolation in a table with increasing `xs`; constant beyond both ends.
/// Not a number where `x` is not one, where the table is empty, or where a table value that is
/// not a number takes part.
pub fn interp(x: f64, xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 || x.is_nan() {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    // First index with xs[i] > x; 1 <= i <= n-1 for an increasing table, and kept there for
    // one that is not (a value not a number in it).
    let i = xs[..n].partition_point(|&xi| xi <= x).clamp(1, n - 1);
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_goes_through_every_piecewise_function() {
        let nan = f64::NAN;
        assert!(max(nan, 1.0).is_nan() && max(1.0, nan).is_nan());
        assert!(min(nan, 1.0).is_nan() && min(1.0, nan).is_nan());
        assert!(clamp(nan, 0.0, 1.0).is_nan());
        assert!(clamp(0.5, nan, 1.0).is_nan());
        assert_eq!(clamp(2.0, 0.0, 1.0), 1.0);
        assert_eq!(clamp(-2.0, 0.0, 1.0), 0.0);
        assert_eq!((max(-0.5, 3.0), min(-0.5, 3.0)), (3.0, -0.5));
    }

    #[test]
    fn interp_is_linear_inside_constant_outside_and_never_panics() {
        let (xs, ys) = ([0.0, 1.0, 3.0], [10.0, 20.0, 0.0]);
        assert_eq!(interp(0.5, &xs, &ys), 15.0);
        assert_eq!(interp(2.0, &xs, &ys), 10.0);
        assert_eq!(interp(-1.0, &xs, &ys), 10.0);
        assert_eq!(interp(9.0, &xs, &ys), 0.0);
        assert!(interp(f64::NAN, &xs, &ys).is_nan());
        assert!(interp(1.0, &[], &[]).is_nan());
        // A table with a value not a number: no panic, wherever x falls.
        for x in [-1.0, 0.0, 0.5, 1.0, 2.0, 5.0, f64::NAN] {
            let _ = interp(x, &[0.0, f64::NAN, 2.0], &[1.0, 2.0, 3.0]);
            let _ = interp(x, &[f64::NAN, 1.0], &[1.0, 2.0]);
            let _ = interp(x, &[0.0, 1.0], &[f64::NAN, 2.0]);
        }
    }
}
