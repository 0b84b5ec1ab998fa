//! Variables and expressions as a run reads them: the ids of the flat model's variables, their
//! kinds, and the expressions a process keeps (modes' conditions, stops' bounds, parameters'
//! definitions, sources' arguments), with their reference semantics ([`eval`]).

use serde::{Deserialize, Serialize};

use crate::builtins::{self, Builtin};
use crate::ops::{BinaryOp, UnaryOp};

/// A variable of the flat model: an index into [`FlatModel::vars`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct VarId(pub u32);

impl VarId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum VarKind {
    /// Known before the run; its value may come from a default, an override or a sweep.
    Param,
    /// Connected to other components' poles.
    Pole,
    /// An inner variable of a component.
    Inner,
    /// Known from outside at run time: a sweep, a source or its default.
    Input,
    /// Integrated over time from its derivative.
    State,
    /// A split variable: handed to neighbours and iterated until it equals its partner.
    Split,
    /// A discrete switch, 0 or 1.
    Mode,
}

impl VarKind {
    pub fn keyword(self) -> &'static str {
        match self {
            VarKind::Param => "param",
            VarKind::Pole => "pole",
            VarKind::Inner => "var",
            VarKind::Input => "input",
            VarKind::State => "state",
            VarKind::Split => "split",
            VarKind::Mode => "mode",
        }
    }

    /// Whether an instance argument (or `--set`) may give it a value: a parameter, an input's
    /// default, a state's initial value, a split's start.
    pub fn settable(self) -> bool {
        matches!(
            self,
            VarKind::Param | VarKind::Input | VarKind::State | VarKind::Split
        )
    }

    /// Whether a connection may bind it.
    pub fn connectable(self) -> bool {
        matches!(self, VarKind::Pole | VarKind::State | VarKind::Split)
    }
}

/// An expression over flat variables and, inside relation blocks, locals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Expr {
    Num(f64),
    Var(VarId),
    /// A local of a relation block (a `let`, or an output before it is written out).
    Local(u32),
    Unary(UnaryOp, Box<Expr>),
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    Call(Builtin, Vec<Expr>),
    If(Box<Expr>, Box<Expr>, Box<Expr>),
    /// A constant table column, only as an argument of `interp`.
    List(Vec<f64>),
}

impl Expr {
    /// Calls `f` on every variable the expression reads, in order, with repeats.
    pub fn visit_vars(&self, f: &mut impl FnMut(VarId)) {
        match self {
            Expr::Var(v) => f(*v),
            Expr::Num(_) | Expr::Local(_) | Expr::List(_) => {}
            Expr::Unary(_, a) => a.visit_vars(f),
            Expr::Binary(_, a, b) => {
                a.visit_vars(f);
                b.visit_vars(f);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.visit_vars(f)),
            Expr::If(c, a, b) => {
                c.visit_vars(f);
                a.visit_vars(f);
                b.visit_vars(f);
            }
        }
    }

    /// Rewrites every variable id.
    pub fn map_vars(&mut self, f: &impl Fn(VarId) -> VarId) {
        match self {
            Expr::Var(v) => *v = f(*v),
            Expr::Num(_) | Expr::Local(_) | Expr::List(_) => {}
            Expr::Unary(_, a) => a.map_vars(f),
            Expr::Binary(_, a, b) => {
                a.map_vars(f);
                b.map_vars(f);
            }
            Expr::Call(_, args) => args.iter_mut().for_each(|a| a.map_vars(f)),
            Expr::If(c, a, b) => {
                c.map_vars(f);
                a.map_vars(f);
                b.map_vars(f);
            }
        }
    }
}

/// Evaluates an expression with variable values from `var` and locals from `locals`.
/// This is the reference semantics of expressions; booleans are 1 and 0.
pub fn eval(e: &Expr, var: &dyn Fn(VarId) -> f64, locals: &[f64]) -> f64 {
    use BinaryOp as B;
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    match e {
        Expr::Num(x) => *x,
        Expr::Var(v) => var(*v),
        Expr::Local(l) => locals.get(*l as usize).copied().unwrap_or(f64::NAN),
        Expr::List(_) => f64::NAN,
        Expr::Unary(op, a) => {
            let x = eval(a, var, locals);
            match op {
                UnaryOp::Neg => -x,
                UnaryOp::Not => b(x == 0.0),
            }
        }
        Expr::Binary(op, l, r) => {
            let x = eval(l, var, locals);
            let y = eval(r, var, locals);
            match op {
                B::Or => b(x != 0.0 || y != 0.0),
                B::And => b(x != 0.0 && y != 0.0),
                B::Eq => b(x == y),
                B::Ne => b(x != y),
                B::Lt => b(x < y),
                B::Le => b(x <= y),
                B::Gt => b(x > y),
                B::Ge => b(x >= y),
                B::Add => x + y,
                B::Sub => x - y,
                B::Mul => x * y,
                B::Div => x / y,
                B::Pow => x.powf(y),
            }
        }
        Expr::If(c, t, o) => {
            if eval(c, var, locals) != 0.0 {
                eval(t, var, locals)
            } else {
                eval(o, var, locals)
            }
        }
        Expr::Call(f, args) => {
            if *f == Builtin::Interp {
                if let [x, Expr::List(xs), Expr::List(ys)] = args.as_slice() {
                    return builtins::interp(eval(x, var, locals), xs, ys);
                }
                return f64::NAN;
            }
            let mut vals = [0.0; 3];
            for (slot, a) in vals.iter_mut().zip(args) {
                *slot = eval(a, var, locals);
            }
            f.eval(&vals[..args.len().min(3)])
        }
    }
}
