//! Dimensional analysis of a class's equations.
//!
//! Every expression of a class (equations, `var x = e`, `der`, limits, mode conditions, the
//! values of parameters, inputs, states and splits, the statements of relation blocks) gets a
//! unit from the units of the members it reads, and the places where two units must agree are
//! checked: both sides of `=`, the terms of `+` and `-`, comparisons, the arguments of `min`,
//! `max`, `clamp`, `atan2` and `signv`, the branches of `if`, a table's column against the value
//! it is read at. `*` and `/` combine units; `^` and `pow` of a dimensioned value need a
//! constant exponent, and powers are kept in sixtieths, so a square root may stand on the way
//! (`sqrt(2 / rho) * dp`) as long as the two sides agree; `exp`, `ln`, `log10` and the trigonometric and
//! hyperbolic functions need a dimensionless argument, and the trigonometric ones an angle in
//! radians (`sin(alpha)` with `alpha` in `deg` is E0137: write `sin(radians(alpha))`).
//!
//! A bare number takes the unit of what it stands beside (`p = 1e5`, `x + 1`) and is
//! dimensionless in a product (`2 * x`); `1.5e-9 [m3/(s*Pa)]` gives a number a unit. A member
//! without a unit (or with a unit of unknown names) is not checked: it agrees with anything, and
//! the statement that reads it counts as not fully checked in the coverage
//! (`multipole check --units`). A `var x = e;` or `param k = e;` without a unit takes `e`'s
//! unit where it is known.
//!
//! Values are kept in the units they are declared in (`docs/language.md`, Units), so two units
//! of the same dimension at different scales (`bar` and `Pa`, `rpm` and `rad/s`, `degC` and
//! `K`) meeting where they must agree are an error (E0137), as on a connection; different
//! dimensions are a warning (W0136), since an empirical formula may be right in the units its
//! author fitted it in.

use multipole_runtime::Unit;

use multipole_syntax::ast::{self, BinaryOp, DeclKind, ExprKind, MemberKind, StmtKind, UnaryOp};
use multipole_syntax::{Code, Diagnostic, Span};

use super::{Dimension, dimension};
use crate::builtins::{self, Builtin};

/// Powers of the base units in sixtieths, so that the square root of `m3/kg` inside
/// `sqrt(2 / rho) * dp / sqrt(sqrt(dp^2))` has a dimension until the product makes it whole.
const DEN: i32 = 60;

/// A dimension with fractional powers: `value_in_si = scale * value + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dim {
    pub scale: f64,
    /// Powers of m, kg, s, K, A, in sixtieths.
    pub dims: [i32; 5],
    pub offset: f64,
}

const NONE: [i32; 5] = [0; 5];

impl Dim {
    pub const ONE: Dim = Dim {
        scale: 1.0,
        dims: NONE,
        offset: 0.0,
    };

    fn times(self, other: Dim, sign: i32) -> Dim {
        let mut dims = self.dims;
        for (x, y) in dims.iter_mut().zip(other.dims) {
            *x += sign * y;
        }
        Dim {
            scale: if sign > 0 {
                self.scale * other.scale
            } else {
                self.scale / other.scale
            },
            dims,
            offset: 0.0,
        }
    }

    /// `self ^ r`, where every power stays a whole number of sixtieths.
    fn power(self, r: f64) -> Option<Dim> {
        if !r.is_finite() {
            return None;
        }
        let mut dims = NONE;
        for (out, &x) in dims.iter_mut().zip(&self.dims) {
            let p = f64::from(x) * r;
            if (p - p.round()).abs() > 1e-6 || p.abs() > 1e6 {
                return None;
            }
            *out = p.round() as i32;
        }
        Some(Dim {
            scale: self.scale.powf(r),
            dims,
            offset: 0.0,
        })
    }

    fn is_plain(self) -> bool {
        self.dims == NONE
    }

    /// The same quantity, scale and offset.
    pub(super) fn same(self, other: Dim) -> bool {
        self.dims == other.dims
            && (self.scale - other.scale).abs() <= 1e-12 * self.scale.abs().max(other.scale.abs())
            && self.offset == other.offset
    }
}

impl From<Dimension> for Dim {
    fn from(d: Dimension) -> Dim {
        Dim {
            scale: d.scale,
            dims: d.dims.map(|x| i32::from(x) * DEN),
            offset: d.offset,
        }
    }
}

/// What is known of an expression's unit.
#[derive(Clone, Debug)]
pub enum U {
    /// A unit, with its text where it is a declared one carried through unchanged.
    Known(Dim, Option<Unit>),
    /// A bare number: it takes the unit of what it stands beside.
    Free,
    /// Not known (a member without a unit): agrees with anything, not checked.
    Unknown,
}

impl U {
    fn known(d: Dim) -> U {
        U::Known(d, None)
    }

    fn dimensionless() -> U {
        U::known(Dim::ONE)
    }

    fn radians() -> U {
        U::Known(Dim::ONE, Some(Unit::from("rad")))
    }

    /// The unit as it is shown in messages.
    fn show(&self) -> String {
        match self {
            U::Known(_, Some(t)) => t.to_string(),
            U::Known(d, None) => show(*d),
            U::Free => "a number".to_string(),
            U::Unknown => "unknown".to_string(),
        }
    }
}

/// A statement whose check was not complete: the members it reads that have no unit.
#[derive(Clone, Debug)]
pub struct Gap {
    pub span: Span,
    pub names: Vec<String>,
}

/// How much of a library the dimensional analysis could check.
#[derive(Clone, Debug, Default)]
pub struct Coverage {
    /// Statements (equations, definitions, conditions) looked at.
    pub total: usize,
    /// Of those, the ones whose every member has a unit.
    pub checked: usize,
    /// The others, with the names that lack a unit.
    pub gaps: Vec<Gap>,
}

impl Coverage {
    pub fn merge(&mut self, other: Coverage) {
        self.total += other.total;
        self.checked += other.checked;
        self.gaps.extend(other.gaps);
    }
}

/// The members a checker can see: their units by name (`None` for a name that is not a
/// member).
pub trait KnownUnits {
    fn unit(&self, name: &str) -> Option<U>;
}

/// Checks expressions against the units of a class's members.
#[allow(missing_debug_implementations)]
pub struct Checker<'a> {
    members: &'a dyn KnownUnits,
    locals: Vec<(String, U)>,
    pub diags: Vec<Diagnostic>,
    pub coverage: Coverage,
    /// The names without a unit read by the statement being checked.
    missing: Vec<String>,
}

impl<'a> Checker<'a> {
    pub fn new(members: &'a dyn KnownUnits) -> Checker<'a> {
        Checker {
            members,
            locals: Vec::new(),
            diags: Vec::new(),
            coverage: Coverage::default(),
            missing: Vec::new(),
        }
    }

    /// The unit of an expression, checking everything inside it.
    pub fn expr(&mut self, e: &ast::Expr) -> U {
        match &e.kind {
            ExprKind::Number { unit: None, .. } | ExprKind::Bool(_) => U::Free,
            ExprKind::Number { unit: Some(u), .. } => match dimension(&u.text) {
                Ok(d) => U::Known(d.into(), Some(Unit::from(u.text.as_str()))),
                Err(bad) => {
                    self.diags.push(
                        Diagnostic::new(
                            Code::UnknownUnit,
                            u.span,
                            crate::units::unknown(&bad, &u.text),
                        )
                        .with_primary_label("the number is not checked"),
                    );
                    U::Unknown
                }
            },
            ExprKind::Path(p) => self.path(p),
            ExprKind::Unary { op, operand } => {
                let u = self.expr(operand);
                match op {
                    UnaryOp::Neg => u,
                    UnaryOp::Not => U::Free,
                }
            }
            ExprKind::Binary { op, lhs, rhs } => self.binary(*op, lhs, rhs),
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                self.expr(cond);
                let a = self.expr(then);
                let b = self.expr(otherwise);
                self.agree("the branches of `if`", (a, then.span), (b, otherwise.span))
            }
            ExprKind::List(items) => {
                for i in items {
                    self.expr(i);
                }
                U::Unknown
            }
            ExprKind::Call { func, args } => self.call(func, args),
        }
    }

    fn path(&mut self, p: &ast::Path) -> U {
        if p.len() != 1 {
            return U::Unknown;
        }
        self.name(p.first_name())
    }

    /// The unit of a name: a `let` in scope, a member, `pi`.
    fn name(&mut self, name: &str) -> U {
        if let Some((_, u)) = self.locals.iter().rev().find(|(n, _)| n == name) {
            return u.clone();
        }
        match self.members.unit(name) {
            Some(U::Unknown) => {
                if !self.missing.iter().any(|m| m == name) {
                    self.missing.push(name.to_string());
                }
                U::Unknown
            }
            Some(u) => u,
            None if builtins::constant(name).is_some() => U::Free,
            None => U::Unknown,
        }
    }

    fn binary(&mut self, op: BinaryOp, lhs: &ast::Expr, rhs: &ast::Expr) -> U {
        let a = self.expr(lhs);
        let b = self.expr(rhs);
        match op {
            BinaryOp::Pow => self.power(a, lhs.span, b, rhs),
            BinaryOp::Add | BinaryOp::Sub => {
                let what = if op == BinaryOp::Add {
                    "the terms of `+`"
                } else {
                    "the terms of `-`"
                };
                self.agree(what, (a, lhs.span), (b, rhs.span))
            }
            BinaryOp::Eq
            | BinaryOp::Ne
            | BinaryOp::Lt
            | BinaryOp::Le
            | BinaryOp::Gt
            | BinaryOp::Ge => {
                self.agree(
                    "the two sides of a comparison",
                    (a, lhs.span),
                    (b, rhs.span),
                );
                U::Free
            }
            BinaryOp::And | BinaryOp::Or => U::Free,
            BinaryOp::Mul | BinaryOp::Div => {
                let sign = if op == BinaryOp::Mul { 1 } else { -1 };
                match (a, b) {
                    (U::Unknown, _) | (_, U::Unknown) => U::Unknown,
                    (U::Free, U::Free) => U::Free,
                    (U::Known(d, t), U::Free) => U::Known(d, t),
                    (U::Free, U::Known(d, t)) if sign > 0 => U::Known(d, t),
                    (U::Free, U::Known(d, _)) => U::known(Dim::ONE.times(d, -1)),
                    (U::Known(x, _), U::Known(y, _)) => U::known(x.times(y, sign)),
                }
            }
        }
    }

    /// `base ^ exponent`: a dimensioned base needs a constant exponent.
    fn power(&mut self, base: U, base_span: Span, exponent: U, exp: &ast::Expr) -> U {
        self.dimensionless_argument("the exponent of `^`", &exponent, exp.span, false);
        let U::Known(d, _) = base else {
            return base;
        };
        let Some(r) = constant(exp) else {
            if !d.is_plain() {
                self.diags.push(
                    Diagnostic::new(
                        Code::UnitMismatch,
                        exp.span,
                        format!(
                            "a power of `{}` needs a constant exponent",
                            U::Known(d, None).show()
                        ),
                    )
                    .with_primary_label("not a constant")
                    .with_label(base_span, format!("this is `{}`", show(d))),
                );
                return U::Unknown;
            }
            return U::dimensionless();
        };
        self.raise(d, r, exp.span, base_span)
    }

    /// `d ^ r` for a constant `r` written at `at`; a power that is not a whole number of
    /// sixtieths (`m ^ (1/7)`) is reported.
    fn raise(&mut self, d: Dim, r: f64, at: Span, base_span: Span) -> U {
        match d.power(r) {
            Some(p) => U::known(p),
            None => {
                self.diags.push(
                    Diagnostic::new(
                        Code::UnitMismatch,
                        at,
                        format!("`{}` to the power {r} is not a unit", show(d)),
                    )
                    .with_primary_label("powers of units are kept in sixtieths")
                    .with_label(base_span, format!("this is `{}`", show(d))),
                );
                U::Unknown
            }
        }
    }

    fn call(&mut self, func: &ast::Ident, args: &[ast::Expr]) -> U {
        let Some(b) = Builtin::from_name(&func.name) else {
            for a in args {
                self.expr(a);
            }
            return U::Unknown;
        };
        if args.len() != b.arity() {
            return U::Unknown; // reported by lowering
        }
        let name = format!("`{}`", b.name());
        match b {
            Builtin::Sin
            | Builtin::Cos
            | Builtin::Tan
            | Builtin::Sinh
            | Builtin::Cosh
            | Builtin::Tanh
            | Builtin::Exp
            | Builtin::Ln
            | Builtin::Log10 => {
                let a = self.expr(&args[0]);
                self.dimensionless_argument(&name, &a, args[0].span, true);
                U::Free
            }
            Builtin::Asin | Builtin::Acos | Builtin::Atan => {
                let a = self.expr(&args[0]);
                self.dimensionless_argument(&name, &a, args[0].span, true);
                U::radians()
            }
            Builtin::Atan2 => {
                let y = self.expr(&args[0]);
                let x = self.expr(&args[1]);
                self.agree(
                    "the arguments of `atan2`",
                    (y, args[0].span),
                    (x, args[1].span),
                );
                U::radians()
            }
            Builtin::Sqrt => {
                let a = self.expr(&args[0]);
                let U::Known(d, _) = a else { return a };
                self.raise(d, 0.5, args[0].span, args[0].span)
            }
            Builtin::Abs => self.expr(&args[0]),
            Builtin::Sign => {
                self.expr(&args[0]);
                U::Free
            }
            Builtin::Min | Builtin::Max => {
                let a = self.expr(&args[0]);
                let c = self.expr(&args[1]);
                let what = format!("the arguments of {name}");
                self.agree(&what, (a, args[0].span), (c, args[1].span))
            }
            Builtin::Clamp => {
                let x = self.expr(&args[0]);
                let lo = self.expr(&args[1]);
                let hi = self.expr(&args[2]);
                let x = self.agree(
                    "the arguments of `clamp`",
                    (x, args[0].span),
                    (lo, args[1].span),
                );
                self.agree(
                    "the arguments of `clamp`",
                    (x, args[0].span),
                    (hi, args[2].span),
                )
            }
            Builtin::Pow => {
                let a = self.expr(&args[0]);
                let e = self.expr(&args[1]);
                self.power(a, args[0].span, e, &args[1])
            }
            Builtin::Radians | Builtin::Degrees => {
                let a = self.expr(&args[0]);
                let deg = super::lookup("deg").map_or(Dim::ONE, Dim::from);
                let (from, to, result) = if b == Builtin::Radians {
                    (deg, "deg", U::radians())
                } else {
                    (Dim::ONE, "rad", U::Known(deg, Some(Unit::from("deg"))))
                };
                if let U::Known(d, _) = &a {
                    if !d.is_plain() {
                        self.dimensionless_argument(&name, &a, args[0].span, false);
                    } else if !d.same(from) {
                        self.diags.push(
                            Diagnostic::new(
                                Code::UnitScale,
                                args[0].span,
                                format!("{name} converts from `{to}`, and this is `{}`", a.show()),
                            )
                            .with_primary_label(format!("this is `{}`", a.show())),
                        );
                    }
                }
                result
            }
            Builtin::Signv => {
                let v = self.expr(&args[0]);
                let eps = self.expr(&args[1]);
                self.agree(
                    "the arguments of `signv`",
                    (v, args[0].span),
                    (eps, args[1].span),
                );
                U::Free
            }
            Builtin::Interp => {
                let x = self.expr(&args[0]);
                let xs = self.column(&args[1]);
                let ys = self.column(&args[2]);
                self.agree(
                    "the value and the first column of `interp`",
                    (x, args[0].span),
                    (xs, args[1].span),
                );
                ys
            }
        }
    }

    /// The unit of a table column of `interp`: its entries' units must agree; a column of bare
    /// numbers is a bare number.
    fn column(&mut self, e: &ast::Expr) -> U {
        let ExprKind::List(items) = &e.kind else {
            return self.expr(e);
        };
        let mut acc = (U::Free, e.span);
        for i in items {
            let u = self.expr(i);
            let u = self.agree("the entries of a table column", acc.clone(), (u, i.span));
            if matches!(acc.0, U::Free) && !matches!(u, U::Free) {
                acc = (u, i.span);
            }
        }
        acc.0
    }

    /// A function argument or exponent that must be dimensionless (and, with `radians`, at
    /// scale one: an angle in `deg` given to `sin` is wrong by a factor of 57).
    fn dimensionless_argument(&mut self, what: &str, u: &U, span: Span, radians: bool) {
        let U::Known(d, _) = u else { return };
        if !d.is_plain() {
            self.diags.push(
                Diagnostic::new(
                    Code::UnitMismatch,
                    span,
                    format!("{what} needs a dimensionless argument, not `{}`", u.show()),
                )
                .with_primary_label(format!("this is `{}`", u.show()))
                .with_note(
                    "divide by a reference value, or give an empirical constant its unit: \
                     `0.02 [1/K] * T`",
                ),
            );
        } else if radians && !d.same(Dim::ONE) {
            let mut diag = Diagnostic::new(
                Code::UnitScale,
                span,
                format!("{what} needs a plain number or radians, not `{}`", u.show()),
            )
            .with_primary_label(format!(
                "this is `{}`; {what} reads its argument as radians",
                u.show()
            ));
            if matches!(u, U::Known(_, Some(t)) if &**t == "deg") {
                diag = diag.with_note("convert it with `radians(...)`");
            }
            self.diags.push(diag);
        }
    }

    /// Two units that must agree (the sides of `=`, the terms of a sum, ...): the result is the
    /// one known, or the left one; a mismatch is reported at the right one.
    pub fn agree(&mut self, what: &str, (a, sa): (U, Span), (b, sb): (U, Span)) -> U {
        match (&a, &b) {
            (U::Unknown, U::Unknown) | (U::Free, U::Unknown) | (U::Unknown, U::Free) => U::Unknown,
            (U::Unknown | U::Free, U::Known(..)) => b,
            (_, U::Free | U::Unknown) => a,
            (U::Known(da, _), U::Known(db, _)) => {
                if da.dims != db.dims {
                    let mut diag = Diagnostic::new(
                        Code::UnitMismatch,
                        sb,
                        format!(
                            "{what} have different dimensions: `{}` against `{}`",
                            a.show(),
                            b.show()
                        ),
                    )
                    .with_primary_label(format!("this is `{}`", b.show()))
                    .with_label(sa, format!("this is `{}`", a.show()));
                    let extra = Dim {
                        scale: 1.0,
                        dims: sub(db.dims, da.dims),
                        offset: 0.0,
                    };
                    diag = diag.with_note(format!(
                        "`{}` is `{}` times `{}`",
                        b.show(),
                        a.show(),
                        show(extra)
                    ));
                    self.diags.push(diag);
                    U::Unknown
                } else if !da.same(*db) {
                    let note = if da.offset != db.offset {
                        format!(
                            "`{}` and `{}` differ by an offset, not a factor; values are kept in \
                             their declared units, so declare both in the same one",
                            a.show(),
                            b.show()
                        )
                    } else {
                        let factor = db.scale / da.scale;
                        let (ta, tb) = (a.show(), b.show());
                        let wrap = |t: &str| {
                            if t.contains(['*', '/', ' ']) {
                                format!("({t})")
                            } else {
                                t.to_string()
                            }
                        };
                        let exact = if number(factor).parse::<f64>() == Ok(factor) {
                            number(factor)
                        } else {
                            format!("{factor}")
                        };
                        format!(
                            "values are kept in their declared units, and 1 `{tb}` is {} `{ta}`: \
                             convert with `* {exact} [{}/{}]`, or declare both in the same unit",
                            number(factor),
                            wrap(&ta),
                            wrap(&tb),
                        )
                    };
                    self.diags.push(
                        Diagnostic::new(
                            Code::UnitScale,
                            sb,
                            format!(
                                "{what} are different units of the same quantity: `{}` against `{}`",
                                a.show(),
                                b.show()
                            ),
                        )
                        .with_primary_label(format!("this is `{}`", b.show()))
                        .with_label(sa, format!("this is `{}`", a.show()))
                        .with_note(note),
                    );
                    U::Unknown
                } else {
                    a
                }
            }
        }
    }

    /// Starts a statement: what it reads without a unit is collected from here.
    pub fn begin(&mut self) {
        self.missing.clear();
    }

    /// Ends a statement written at `span`, counting it as fully checked or not.
    pub fn end(&mut self, span: Span) {
        self.coverage.total += 1;
        if self.missing.is_empty() {
            self.coverage.checked += 1;
        } else {
            self.coverage.gaps.push(Gap {
                span,
                names: std::mem::take(&mut self.missing),
            });
        }
    }

    /// `lhs = rhs` as one statement.
    pub fn equation(&mut self, what: &str, lhs: (U, Span), rhs: &ast::Expr, span: Span) -> U {
        let b = self.expr(rhs);
        let u = self.agree(what, lhs, (b, rhs.span));
        self.end(span);
        u
    }

    /// The statements of a relation block, with its `let`s in scope.
    pub fn block(&mut self, block: &ast::Block) {
        let depth = self.locals.len();
        for s in &block.stmts {
            self.stmt(s);
        }
        self.locals.truncate(depth);
    }

    /// One statement of a relation block; a `let` stays in scope to the end of its block.
    fn stmt(&mut self, s: &ast::Stmt) {
        match &s.kind {
            StmtKind::Let { name, value } => {
                self.begin();
                let u = self.expr(value);
                self.end(s.span);
                self.locals.push((name.name.to_string(), u));
            }
            StmtKind::Assign { name, value } => {
                self.begin();
                let target = self.name(&name.name);
                self.equation("the two sides of `=`", (target, name.span), value, s.span);
            }
            StmtKind::If {
                cond,
                then,
                otherwise,
            } => {
                self.begin();
                self.expr(cond);
                self.end(cond.span);
                self.block(then);
                match otherwise.as_deref() {
                    Some(ast::Else::Block(b)) => self.block(b),
                    Some(ast::Else::If(s)) => self.stmt(s),
                    None => {}
                }
            }
            StmtKind::Repeat { body, .. } => self.block(body),
            StmtKind::Break => {}
        }
    }
}

/// A class's members by name, as a template knows them.
pub(crate) struct TemplateMembers<'t>(pub &'t crate::classes::Template);

impl KnownUnits for TemplateMembers<'_> {
    fn unit(&self, name: &str) -> Option<U> {
        let &id = self.0.by_name.get(name)?;
        let v = &self.0.vars[id as usize];
        Some(match v.dim {
            Some(d) => U::Known(d, v.unit.clone()),
            None => U::Unknown,
        })
    }
}

/// Checks every own statement of a class; `var x = e;` and `param k = e;` without a unit take
/// `e`'s unit first. Returns the diagnostics and the coverage.
pub(crate) fn class(
    t: &mut crate::classes::Template,
    decl: &ast::ClassDecl,
) -> (Vec<Diagnostic>, Coverage) {
    // Inference: a few rounds, so that the order of declarations does not matter.
    for _ in 0..4 {
        let mut found = Vec::new();
        {
            let members = TemplateMembers(t);
            let mut c = Checker::new(&members);
            for m in &decl.members {
                let MemberKind::Decl(d) = &m.kind else {
                    continue;
                };
                if d.unit.is_some() || !matches!(d.kind, DeclKind::Var | DeclKind::Param) {
                    continue;
                }
                let (Some(value), Some(&id)) = (&d.value, t.by_name.get(d.name.name.as_str()))
                else {
                    continue;
                };
                if t.vars[id as usize].dim.is_some()
                    || !t.vars[id as usize].span.same_place(d.name.span)
                {
                    continue;
                }
                if let U::Known(dim, _) = c.expr(value) {
                    found.push((id, dim));
                }
            }
        }
        if found.is_empty() {
            break;
        }
        for (id, dim) in found {
            if let Some(v) = t.vars.get_mut(id as usize) {
                std::sync::Arc::make_mut(v).dim = Some(dim);
            }
        }
    }

    let members = TemplateMembers(t);
    let mut c = Checker::new(&members);
    let eq = "the two sides of `=`";
    for m in &decl.members {
        c.begin();
        match &m.kind {
            MemberKind::Decl(d) => {
                let Some(value) = &d.value else { continue };
                // A bare number as a value is not an equation to check.
                if matches!(value.kind, ExprKind::Number { unit: None, .. }) {
                    continue;
                }
                let u = c.name(&d.name.name);
                let what = match d.kind {
                    DeclKind::Var | DeclKind::Pole => eq,
                    _ => "the member and its value",
                };
                c.equation(what, (u, d.name.span), value, m.span);
            }
            MemberKind::Split {
                name,
                partner,
                start,
                ..
            } => {
                let u = c.name(&name.name);
                let p = c.name(&partner.name);
                c.agree(
                    "a split and its partner",
                    (u.clone(), name.span),
                    (p, partner.span),
                );
                match start {
                    Some(s) if !matches!(s.kind, ExprKind::Number { unit: None, .. }) => {
                        c.equation("the split and its start value", (u, name.span), s, m.span);
                    }
                    _ => c.end(m.span),
                }
            }
            MemberKind::Mode { on, off, .. } => {
                c.expr(on);
                c.expr(off);
                c.end(m.span);
            }
            MemberKind::Equation { lhs, rhs } => {
                let a = c.expr(lhs);
                c.equation(eq, (a, lhs.span), rhs, m.span);
            }
            MemberKind::Der { name, rhs } => {
                let rate = match c.name(&name.name) {
                    U::Known(d, text) => {
                        let text = text.map(|t| {
                            let t = if t.contains(['*', '/']) {
                                format!("({t})")
                            } else {
                                t.to_string()
                            };
                            Unit::from(format!("{t}/s"))
                        });
                        U::Known(d.times(super::SECOND_DIM.into(), -1), text)
                    }
                    other => other,
                };
                c.equation(
                    "the state's rate and its `der`",
                    (rate, name.span),
                    rhs,
                    m.span,
                );
            }
            MemberKind::Limit { name, lo, hi } => {
                let u = c.name(&name.name);
                let l = c.expr(lo);
                c.agree(
                    "a state and its lower limit",
                    (u.clone(), name.span),
                    (l, lo.span),
                );
                let h = c.expr(hi);
                c.agree("a state and its upper limit", (u, name.span), (h, hi.span));
                c.end(m.span);
            }
            MemberKind::Rel(r) => c.block(&r.body),
            MemberKind::Port(_)
            | MemberKind::Instance(_)
            | MemberKind::Connect(_)
            | MemberKind::For(_)
            | MemberKind::Modify(_) => {}
        }
    }
    (c.diags, c.coverage)
}

/// The value of an exponent written with numbers only (`2`, `-1`, `1/3`, `0.5`).
fn constant(e: &ast::Expr) -> Option<f64> {
    match &e.kind {
        ExprKind::Number {
            value, unit: None, ..
        } => Some(*value),
        ExprKind::Unary {
            op: UnaryOp::Neg,
            operand,
        } => constant(operand).map(|v| -v),
        ExprKind::Binary { op, lhs, rhs } => {
            let (a, b) = (constant(lhs)?, constant(rhs)?);
            match op {
                BinaryOp::Add => Some(a + b),
                BinaryOp::Sub => Some(a - b),
                BinaryOp::Mul => Some(a * b),
                BinaryOp::Div => Some(a / b),
                _ => None,
            }
        }
        _ => None,
    }
}

fn sub(a: [i32; 5], b: [i32; 5]) -> [i32; 5] {
    let mut d = a;
    for (x, y) in d.iter_mut().zip(b) {
        *x -= y;
    }
    d
}

/// A number as short as it reads: `100000` as `1e5`, `0.10471975511965977` as `0.10472`.
fn number(x: f64) -> String {
    let r = x.round();
    if (x - r).abs() <= 1e-9 * x.abs() && r.abs() < 1e4 {
        return format!("{r}");
    }
    let e = x.abs().log10().floor();
    let m = x / 10f64.powf(e);
    if (m - m.round()).abs() <= 1e-9 * m.abs() {
        format!("{}e{e}", m.round())
    } else if (1e-3..1e4).contains(&x.abs()) {
        format!("{:.6}", x)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{x:.6e}")
    }
}

/// A dimension in readable form: one named unit where it shortens the text (`Pa*kg`, `J`,
/// `W`), the base units after it, the denominator after `/`, fractional powers as `m^(3/2)`;
/// a scale other than one in front (`1e-3 m3`).
pub fn show(d: Dim) -> String {
    const NAMED: &[(&str, super::Dims)] = &[
        ("N", super::N),
        ("Pa", super::PA),
        ("J", super::J),
        ("W", super::W),
        ("V", super::V),
    ];
    let cost = |d: &[i32; 5]| d.iter().map(|x| x.unsigned_abs()).sum::<u32>();
    let mut dims = d.dims;
    // A named unit, counted as one term whatever its power, where it takes away mass (so that
    // `m/s2` is not `N/kg`) and shortens.
    let mut named: Option<(&str, super::Dims, i32)> = None;
    let mut best = cost(&dims);
    for &(name, nd) in NAMED {
        for p in [DEN, -DEN, 2 * DEN, -2 * DEN] {
            let mut rest = dims;
            for (x, y) in rest.iter_mut().zip(nd) {
                *x -= p * i32::from(y);
            }
            if rest[1].abs() < dims[1].abs() && cost(&rest) + (DEN as u32) < best {
                best = cost(&rest) + DEN as u32;
                named = Some((name, nd, p));
            }
        }
    }
    if let Some((_, nd, p)) = named {
        for (x, y) in dims.iter_mut().zip(nd) {
            *x -= p * i32::from(y);
        }
    }
    const BASE: [&str; 5] = ["m", "kg", "s", "K", "A"];
    let mut num: Vec<String> = Vec::new();
    let mut den: Vec<String> = Vec::new();
    let term = |name: &str, p: i32| {
        let p = p.unsigned_abs() as i32;
        if p == DEN {
            name.to_string()
        } else if p % DEN == 0 {
            format!("{name}{}", p / DEN)
        } else {
            let g = gcd(p, DEN);
            format!("{name}^({}/{})", p / g, DEN / g)
        }
    };
    if let Some((name, _, p)) = named {
        if p > 0 {
            num.push(term(name, p));
        } else {
            den.push(term(name, p));
        }
    }
    // kg first, as in `kg*m2`: the usual order of a derived unit.
    for i in [1usize, 0, 2, 3, 4] {
        match dims[i] {
            0 => {}
            p if p > 0 => num.push(term(BASE[i], p)),
            p => den.push(term(BASE[i], p)),
        }
    }
    let mut text = if num.is_empty() {
        "1".to_string()
    } else {
        num.join("*")
    };
    match den.len() {
        0 => {}
        1 => text = format!("{text}/{}", den[0]),
        _ => text = format!("{text}/({})", den.join("*")),
    }
    if (d.scale - 1.0).abs() > 1e-12 {
        text = format!("{} {text}", number(d.scale));
    }
    if d.offset != 0.0 {
        text = format!("{text} (from {})", number(-d.offset));
    }
    text
}

fn gcd(a: i32, b: i32) -> i32 {
    if b == 0 { a.abs() } else { gcd(b, a % b) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimensions_read_as_engineers_write_them() {
        let s = |t: &str| show(dimension(t).unwrap().into());
        assert_eq!(s("Pa*kg"), "Pa*kg");
        assert_eq!(s("N*m"), "J");
        assert_eq!(s("m3/s"), "m3/s");
        assert_eq!(s("kg*m^2"), "kg*m2");
        assert_eq!(s("1/s"), "1/s");
        assert_eq!(s("Pa*s/m3"), "Pa*s/m3");
        assert_eq!(s("1"), "1");
        assert_eq!(s("l/s"), "1e-3 m3/s");
        assert_eq!(s("1/Pa"), "1/Pa");
        assert_eq!(s("1/Pa^2"), "1/Pa2");
        let root = Dim::from(dimension("m3/kg").unwrap()).power(0.5).unwrap();
        assert_eq!(show(root), "m^(3/2)/kg^(1/2)");
    }
}
