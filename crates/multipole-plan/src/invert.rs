//! Symbolic inversion: an equation `lhs = rhs` solved for one variable that occurs in it once.
//!
//! Inverted: `+ - * /`, unary minus, powers with an exponent free of the variable (and the
//! exponent of a power whose base is free of it), `sqrt`, `exp`, `ln`, `log10`, `pow`, the
//! trigonometric functions and their inverses, and the degree/radian conversions.
//! Where an inverse is not unique, the branch taken is stated in [`Solved::branches`].
//! One form with the variable twice is inverted too: the resistance law `(A + B |x|) x`
//! (`A`, `B` free of `x`), whose root `2 y / (A + sqrt(A^2 + 4 B |y|))` is the only one when
//! `A` and `B` are not negative.
//! Everything else (`abs`, `sign`, `min`, `max`, `clamp`, `signv`, `interp`, `atan2`, the
//! hyperbolic functions, `if`, comparisons and logic) is lossy: it is not inverted.

use multipole_model::builtins::Builtin;
use multipole_model::{Expr, VarId};
use multipole_syntax::ast::{BinaryOp, UnaryOp};

/// How an equation can compute one of its variables.
#[derive(Clone, Debug, PartialEq)]
pub enum Direction<E = Expr> {
    /// Explicitly: `var = expr`.
    Explicit(Solved<E>),
    /// The variable occurs more than once: only numerically (a residual).
    Implicit,
    /// The variable sits under a function that loses information (`abs`, `min`, `if`, ...),
    /// named here: not invertible at all.
    Lossy(&'static str),
}

/// How far an inversion strays from the equation as written, the worst step on the way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Inversion {
    /// Not inverted: the variable stands alone on one side.
    None,
    /// Through `+ - * /`, negation and the angle conversions.
    Linear,
    /// Through an inverse defined everywhere: a square root squared, `ln` or `log10`
    /// exponentiated.
    Total,
    /// Through an inverse with a restricted domain or a choice of branch: `ln` of an `exp`, a
    /// root of a power, `asin` of a `sin`, `tan` of an `atan` (only inside (-pi/2, pi/2)); it may
    /// fail or pick another solution.
    Restricted,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Solved<E = Expr> {
    pub expr: E,
    pub inversion: Inversion,
    /// The branches chosen on the way, such as "asin: principal value in [-pi/2, pi/2]".
    pub branches: Vec<&'static str>,
    /// Whether the equation had to be rearranged (the variable was not alone on one side).
    pub inverted: bool,
}

impl<E> Direction<E> {
    /// The same direction, its solution's expression made by `f`.
    pub fn map<F>(self, f: impl FnOnce(E) -> F) -> Direction<F> {
        match self {
            Direction::Explicit(s) => Direction::Explicit(Solved {
                expr: f(s.expr),
                inversion: s.inversion,
                branches: s.branches,
                inverted: s.inverted,
            }),
            Direction::Implicit => Direction::Implicit,
            Direction::Lossy(f) => Direction::Lossy(f),
        }
    }
}

/// How many times `var` occurs in `e`.
pub fn occurrences(e: &Expr, var: VarId) -> usize {
    let mut n = 0;
    e.visit_vars(&mut |v| n += usize::from(v == var));
    n
}

/// Solves `lhs = rhs` for `var`.
pub fn solve(lhs: &Expr, rhs: &Expr, var: VarId) -> Direction {
    let (nl, nr) = (occurrences(lhs, var), occurrences(rhs, var));
    // Twice on one side: only through the resistance law, else numerically.
    let law_only = nl + nr == 2 && (nl == 0 || nr == 0);
    if nl + nr != 1 && !law_only {
        return Direction::Implicit;
    }
    let (side, other) = if nl == 1 { (lhs, rhs) } else { (rhs, lhs) };
    let mut branches = Vec::new();
    let inverted = !matches!(side, Expr::Var(v) if *v == var);
    let mut inversion = if inverted {
        Inversion::Linear
    } else {
        Inversion::None
    };
    match isolate(side, other.clone(), var, &mut branches, &mut inversion) {
        Ok(expr) => Direction::Explicit(Solved {
            expr,
            inversion,
            branches,
            inverted,
        }),
        Err(_) if law_only => Direction::Implicit,
        Err(f) => Direction::Lossy(f),
    }
}

/// `(A, B)` when `e` is the resistance law `(A + B |x|) x` in `var` (either factor order,
/// `B |x|` or `|x| B`, `A + ...` or `... + A`).
fn resistance_law(e: &Expr, var: VarId) -> Option<(Expr, Expr)> {
    let Expr::Binary(BinaryOp::Mul, p, q) = e else {
        return None;
    };
    let is_x = |e: &Expr| matches!(e, Expr::Var(v) if *v == var);
    let (sum, x) = if is_x(q) { (p, q) } else { (q, p) };
    if !is_x(x) {
        return None;
    }
    let Expr::Binary(BinaryOp::Add, a, b) = &**sum else {
        return None;
    };
    let abs_x =
        |e: &Expr| matches!(e, Expr::Call(Builtin::Abs, args) if args.len() == 1 && is_x(&args[0]));
    let term = |t: &Expr| -> Option<Expr> {
        let Expr::Binary(BinaryOp::Mul, u, w) = t else {
            return None;
        };
        if abs_x(w) && !contains(u, var) {
            Some((**u).clone())
        } else if abs_x(u) && !contains(w, var) {
            Some((**w).clone())
        } else {
            None
        }
    };
    if let Some(k) = term(b).filter(|_| !contains(a, var)) {
        return Some(((**a).clone(), k));
    }
    term(a)
        .filter(|_| !contains(b, var))
        .map(|k| ((**b).clone(), k))
}

/// The root of `(a + b |x|) x = y`: `2 y / (a + sqrt(a^2 + 4 b |y|))`, and 0 at `y = 0`.
fn law_root(a: Expr, b: Expr, y: Expr) -> Expr {
    use BinaryOp as B;
    let root = call(
        Builtin::Sqrt,
        bin(
            B::Add,
            bin(B::Pow, a.clone(), Expr::Num(2.0)),
            bin(
                B::Mul,
                bin(B::Mul, Expr::Num(4.0), b),
                call(Builtin::Abs, y.clone()),
            ),
        ),
    );
    let formula = bin(
        B::Div,
        bin(B::Mul, Expr::Num(2.0), y.clone()),
        bin(B::Add, a, root),
    );
    Expr::If(
        Box::new(bin(B::Eq, y, Expr::Num(0.0))),
        Box::new(Expr::Num(0.0)),
        Box::new(formula),
    )
}

fn contains(e: &Expr, var: VarId) -> bool {
    occurrences(e, var) > 0
}

/// The way down from `e` to the first occurrence of `var`: at each level the index of the
/// operand that holds it (a binary operation's `a` is 0, `b` 1; a call's arguments and an
/// `if`'s condition and branches in order). One walk of `e`, so that peeling a side of
/// thousands of terms (a flow node's sum) costs its size, not its size squared.
fn path_to(e: &Expr, var: VarId, path: &mut Vec<u32>) -> bool {
    let down = |i: u32, e: &Expr, path: &mut Vec<u32>| {
        path.push(i);
        let found = path_to(e, var, path);
        if !found {
            path.pop();
        }
        found
    };
    match e {
        Expr::Var(v) => *v == var,
        Expr::Num(_) | Expr::Local(_) | Expr::List(_) => false,
        Expr::Unary(_, a) => down(0, a, path),
        Expr::Binary(_, a, b) => down(0, a, path) || down(1, b, path),
        Expr::Call(_, args) => args
            .iter()
            .enumerate()
            .any(|(i, a)| down(i as u32, a, path)),
        Expr::If(c, a, b) => down(0, c, path) || down(1, a, path) || down(2, b, path),
    }
}

fn bin(op: BinaryOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, Box::new(a), Box::new(b))
}

fn call(f: Builtin, a: Expr) -> Expr {
    Expr::Call(f, vec![a])
}

/// Peels `side` (which holds `var` once) down to `var`, applying the inverse operations to
/// `target`. Returns the name of the operation that cannot be inverted, if one is in the way.
fn isolate(
    side: &Expr,
    target: Expr,
    var: VarId,
    branches: &mut Vec<&'static str>,
    inversion: &mut Inversion,
) -> Result<Expr, &'static str> {
    use BinaryOp as B;
    let mut side = side;
    let mut target = target;
    let mut worst = |k: Inversion| *inversion = (*inversion).max(k);
    // Twice in the side: only the resistance law, taken whole.
    if occurrences(side, var) == 2 {
        let Some((a, b)) = resistance_law(side, var) else {
            return Err("two occurrences");
        };
        worst(Inversion::Total);
        branches.push("resistance law (A + B |x|) x: the root for A, B >= 0");
        return Ok(law_root(a, b, target));
    }
    // Once: the way down to it, found in one walk.
    let mut path = Vec::new();
    path_to(side, var, &mut path);
    let mut path = path.into_iter();
    loop {
        match side {
            Expr::Var(v) if *v == var => return Ok(target),
            Expr::Unary(UnaryOp::Neg, a) => {
                path.next();
                target = Expr::Unary(UnaryOp::Neg, Box::new(target));
                side = a;
            }
            Expr::Unary(UnaryOp::Not, _) => return Err("!"),
            Expr::Binary(op, a, b) => {
                let in_a = path.next() == Some(0);
                let (next, t) = match (op, in_a) {
                    (B::Add, true) => (a, bin(B::Sub, target, (**b).clone())),
                    (B::Add, false) => (b, bin(B::Sub, target, (**a).clone())),
                    (B::Sub, true) => (a, bin(B::Add, target, (**b).clone())),
                    (B::Sub, false) => (b, bin(B::Sub, (**a).clone(), target)),
                    (B::Mul, true) => (a, bin(B::Div, target, (**b).clone())),
                    (B::Mul, false) => (b, bin(B::Div, target, (**a).clone())),
                    (B::Div, true) => (a, bin(B::Mul, target, (**b).clone())),
                    (B::Div, false) => (b, bin(B::Div, (**a).clone(), target)),
                    (B::Pow, true) => {
                        worst(Inversion::Restricted);
                        branches.push("power: the principal (non-negative) root");
                        let inv = bin(B::Div, Expr::Num(1.0), (**b).clone());
                        (a, bin(B::Pow, target, inv))
                    }
                    (B::Pow, false) => {
                        worst(Inversion::Restricted);
                        branches.push("exponent: ln(value) / ln(base), for a positive base");
                        let t = bin(
                            B::Div,
                            call(Builtin::Ln, target),
                            call(Builtin::Ln, (**a).clone()),
                        );
                        (b, t)
                    }
                    (B::Or, _) => return Err("||"),
                    (B::And, _) => return Err("&&"),
                    (B::Eq | B::Ne, _) => return Err("a comparison"),
                    (B::Lt | B::Le | B::Gt | B::Ge, _) => return Err("a comparison"),
                };
                side = next;
                target = t;
            }
            Expr::Call(f, args) => {
                // The argument that holds `var` (the first of a one-argument call).
                let step = path.next();
                let (next, t) = match (f, args.as_slice()) {
                    (Builtin::Sqrt, [a]) => {
                        worst(Inversion::Total);
                        branches.push("sqrt: valid where the value is not negative");
                        (a, bin(B::Pow, target, Expr::Num(2.0)))
                    }
                    (Builtin::Exp, [a]) => {
                        worst(Inversion::Restricted);
                        (a, call(Builtin::Ln, target))
                    }
                    (Builtin::Ln, [a]) => {
                        worst(Inversion::Total);
                        (a, call(Builtin::Exp, target))
                    }
                    (Builtin::Log10, [a]) => {
                        worst(Inversion::Total);
                        (a, bin(B::Pow, Expr::Num(10.0), target))
                    }
                    (Builtin::Sin, [a]) => {
                        worst(Inversion::Restricted);
                        branches.push("asin: the principal value in [-pi/2, pi/2]");
                        (a, call(Builtin::Asin, target))
                    }
                    (Builtin::Cos, [a]) => {
                        worst(Inversion::Restricted);
                        branches.push("acos: the principal value in [0, pi]");
                        (a, call(Builtin::Acos, target))
                    }
                    (Builtin::Tan, [a]) => {
                        worst(Inversion::Restricted);
                        branches.push("atan: the principal value in (-pi/2, pi/2)");
                        (a, call(Builtin::Atan, target))
                    }
                    (Builtin::Asin, [a]) => {
                        worst(Inversion::Restricted);
                        (a, call(Builtin::Sin, target))
                    }
                    (Builtin::Acos, [a]) => {
                        worst(Inversion::Restricted);
                        (a, call(Builtin::Cos, target))
                    }
                    (Builtin::Atan, [a]) => {
                        worst(Inversion::Restricted);
                        (a, call(Builtin::Tan, target))
                    }
                    (Builtin::Radians, [a]) => (a, call(Builtin::Degrees, target)),
                    (Builtin::Degrees, [a]) => (a, call(Builtin::Radians, target)),
                    (Builtin::Pow, [a, b]) => {
                        worst(Inversion::Restricted);
                        if step == Some(0) {
                            branches.push("power: the principal (non-negative) root");
                            (
                                a,
                                bin(B::Pow, target, bin(B::Div, Expr::Num(1.0), b.clone())),
                            )
                        } else {
                            branches.push("exponent: ln(value) / ln(base), for a positive base");
                            (
                                b,
                                bin(
                                    B::Div,
                                    call(Builtin::Ln, target),
                                    call(Builtin::Ln, a.clone()),
                                ),
                            )
                        }
                    }
                    (f, _) => return Err(f.name()),
                };
                side = next;
                target = t;
            }
            Expr::If(..) => return Err("if"),
            // A variable other than `var`, a number, a local or a list cannot hold `var`.
            _ => return Err("a constant"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use multipole_model::eval;

    const X: VarId = VarId(0);
    const Y: VarId = VarId(1);
    const Z: VarId = VarId(2);

    fn v(i: VarId) -> Expr {
        Expr::Var(i)
    }
    fn n(x: f64) -> Expr {
        Expr::Num(x)
    }

    /// Solves for `var`, evaluates the solution at `values` (with `var` unknown) and checks that
    /// the equation holds there.
    fn check(lhs: Expr, rhs: Expr, var: VarId, values: [f64; 3]) {
        let Direction::Explicit(s) = solve(&lhs, &rhs, var) else {
            panic!("not solved: {lhs:?} = {rhs:?}")
        };
        let mut vals = values;
        vals[var.index()] = f64::NAN;
        let x = eval(&s.expr, &|id| vals[id.index()], &[]);
        vals[var.index()] = x;
        let l = eval(&lhs, &|id| vals[id.index()], &[]);
        let r = eval(&rhs, &|id| vals[id.index()], &[]);
        assert!(
            (l - r).abs() <= 1e-12 * l.abs().max(1.0),
            "{l} != {r} at x = {x}"
        );
    }

    #[test]
    fn arithmetic_is_inverted_on_either_side() {
        // y = 2 * x + z / (x0 ...) shapes
        let lhs = bin(BinaryOp::Sub, v(X), v(Y));
        let rhs = bin(BinaryOp::Mul, v(Z), n(3.0));
        for var in [X, Y, Z] {
            check(lhs.clone(), rhs.clone(), var, [1.5, -2.0, 0.7]);
        }
        let lhs = bin(BinaryOp::Div, n(5.0), bin(BinaryOp::Add, v(X), v(Y)));
        check(lhs.clone(), v(Z), X, [0.0, 2.0, 4.0]);
        check(lhs, v(Z), Y, [1.0, 0.0, 4.0]);
    }

    #[test]
    fn powers_roots_and_transcendental_functions() {
        let lhs = bin(BinaryOp::Pow, v(X), n(3.0));
        check(lhs, v(Y), X, [0.0, 8.0, 0.0]);
        let lhs = call(Builtin::Sqrt, bin(BinaryOp::Mul, n(2.0), v(X)));
        check(lhs, v(Y), X, [0.0, 3.0, 0.0]);
        let lhs = call(Builtin::Exp, v(X));
        check(lhs, v(Y), X, [0.0, 3.0, 0.0]);
        let lhs = call(Builtin::Ln, v(X));
        check(lhs, v(Y), X, [0.0, 3.0, 0.0]);
        let lhs = call(Builtin::Sin, v(X));
        check(lhs, v(Y), X, [0.0, 0.5, 0.0]);
        let lhs = call(Builtin::Atan, bin(BinaryOp::Mul, v(X), v(Z)));
        check(lhs, v(Y), X, [0.0, 0.5, 2.0]);
        let lhs = bin(BinaryOp::Pow, n(2.0), v(X));
        check(lhs, v(Y), X, [0.0, 8.0, 0.0]);
        let lhs = call(Builtin::Log10, v(X));
        check(lhs, v(Y), X, [0.0, 2.0, 0.0]);
    }

    #[test]
    fn branches_are_stated() {
        let Direction::Explicit(s) = solve(&call(Builtin::Sin, v(X)), &v(Y), X) else {
            panic!()
        };
        assert_eq!(s.branches, ["asin: the principal value in [-pi/2, pi/2]"]);
        assert!(s.inverted);
        let Direction::Explicit(s) = solve(&v(X), &v(Y), X) else {
            panic!()
        };
        assert!(!s.inverted && s.branches.is_empty());
    }

    #[test]
    fn the_resistance_law_is_inverted_for_its_flow() {
        // (2 + 3 |x|) x = y, in two spellings; y from x, then x back from y.
        let law1 = bin(
            BinaryOp::Mul,
            bin(
                BinaryOp::Add,
                n(2.0),
                bin(BinaryOp::Mul, n(3.0), call(Builtin::Abs, v(X))),
            ),
            v(X),
        );
        let law2 = bin(
            BinaryOp::Mul,
            v(X),
            bin(
                BinaryOp::Add,
                bin(BinaryOp::Mul, call(Builtin::Abs, v(X)), n(3.0)),
                n(2.0),
            ),
        );
        for law in [law1, law2] {
            let Direction::Explicit(s) = solve(&v(Y), &law, X) else {
                panic!("not inverted");
            };
            assert_eq!(s.inversion, Inversion::Total);
            for x in [-2.5, -0.1, 0.0, 0.3, 7.0] {
                let y = (2.0 + 3.0 * f64::abs(x)) * x;
                let back = eval(&s.expr, &|id| if id == Y { y } else { f64::NAN }, &[]);
                assert!(
                    (back - x).abs() <= 1e-12 * x.abs().max(1.0),
                    "{x} -> {back}"
                );
            }
        }
        // Not the law: x twice in another shape stays implicit.
        let other = bin(BinaryOp::Mul, v(X), bin(BinaryOp::Add, n(2.0), v(X)));
        assert_eq!(solve(&v(Y), &other, X), Direction::Implicit);
    }

    #[test]
    fn lossy_and_implicit_directions_are_known() {
        assert_eq!(
            solve(&call(Builtin::Abs, v(X)), &v(Y), X),
            Direction::Lossy("abs")
        );
        // x + x^3 = y: x occurs twice.
        let lhs = bin(BinaryOp::Add, v(X), bin(BinaryOp::Pow, v(X), n(3.0)));
        assert_eq!(solve(&lhs, &v(Y), X), Direction::Implicit);
        // ...but y is explicit.
        assert!(matches!(solve(&lhs, &v(Y), Y), Direction::Explicit(_)));
    }

    #[test]
    fn a_long_sum_is_solved_for_any_of_its_terms() {
        // sqrt(1 + x0) - 3 * x1 + 2 * x2 + x3 + ... over 300 terms, left to right as a flow node's sum
        // is written, solved for a term at its start, its middle and its end: the solution
        // makes the equation hold.
        let n = 300u32;
        // Each term holds its variable a level or two down, on either side.
        let term = |i: u32| match i % 4 {
            0 => call(Builtin::Sqrt, bin(BinaryOp::Add, n_(1.0), v(VarId(i)))),
            1 => Expr::Unary(
                UnaryOp::Neg,
                Box::new(bin(BinaryOp::Mul, n_(3.0), v(VarId(i)))),
            ),
            2 => bin(BinaryOp::Mul, n_(2.0), v(VarId(i))),
            _ => v(VarId(i)),
        };
        fn n_(x: f64) -> Expr {
            Expr::Num(x)
        }
        let sum = (1..n).fold(term(0), |s, i| bin(BinaryOp::Add, s, term(i)));
        let value = |i: u32| 1.0 + f64::from(i) / 7.0;
        // The sum's value where every term has its value: solved for any one term, the others
        // given, the solution is that term's value.
        let total = n_(eval(&sum, &|id| value(id.0), &[]));
        for var in [0, 1, 2, 3, 150, 151, n - 2, n - 1] {
            let Direction::Explicit(s) = solve(&sum, &total, VarId(var)) else {
                panic!("{var} not solved")
            };
            let x = eval(&s.expr, &|id| value(id.0), &[]);
            assert!((x - value(var)).abs() < 1e-9 * value(var), "{var}: {x}");
            assert!(s.inverted);
        }
    }
}
