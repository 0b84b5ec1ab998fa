//! The built-in functions and constants of the language, with their arity and their meaning.
//! The interpreter and the generated solvers evaluate them through [`Builtin::eval`], so each is
//! defined once.

use serde::{Deserialize, Serialize};

macro_rules! builtins {
    ($($variant:ident = $name:literal, $arity:expr, $doc:literal;)*) => {
        /// A built-in function.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        pub enum Builtin {
            $(#[doc = $doc] $variant,)*
        }

        impl Builtin {
            pub const ALL: &'static [Builtin] = &[$(Builtin::$variant,)*];

            pub fn name(self) -> &'static str {
                match self { $(Builtin::$variant => $name,)* }
            }

            /// The number of arguments it takes.
            pub fn arity(self) -> usize {
                match self { $(Builtin::$variant => $arity,)* }
            }

            pub fn doc(self) -> &'static str {
                match self { $(Builtin::$variant => $doc,)* }
            }

            pub fn from_name(name: &str) -> Option<Builtin> {
                match name { $($name => Some(Builtin::$variant),)* _ => None }
            }
        }
    };
}

builtins! {
    Sin = "sin", 1, "sine of an angle in radians";
    Cos = "cos", 1, "cosine of an angle in radians";
    Tan = "tan", 1, "tangent of an angle in radians";
    Asin = "asin", 1, "inverse sine, in [-pi/2, pi/2]";
    Acos = "acos", 1, "inverse cosine, in [0, pi]";
    Atan = "atan", 1, "inverse tangent, in (-pi/2, pi/2)";
    Atan2 = "atan2", 2, "atan2(y, x): the angle of the point (x, y), in (-pi, pi]";
    Sinh = "sinh", 1, "hyperbolic sine";
    Cosh = "cosh", 1, "hyperbolic cosine";
    Tanh = "tanh", 1, "hyperbolic tangent";
    Sqrt = "sqrt", 1, "square root";
    Exp = "exp", 1, "e to the power x";
    Ln = "ln", 1, "natural logarithm";
    Log10 = "log10", 1, "decimal logarithm";
    Abs = "abs", 1, "absolute value";
    Sign = "sign", 1, "-1, 0 or 1";
    Min = "min", 2, "the smaller of two values";
    Max = "max", 2, "the larger of two values";
    Clamp = "clamp", 3, "clamp(x, lo, hi): x limited to [lo, hi]";
    Pow = "pow", 2, "pow(x, y): x to the power y";
    Radians = "radians", 1, "degrees to radians";
    Degrees = "degrees", 1, "radians to degrees";
    Signv = "signv", 2, "signv(v, eps): v/eps when |v| < eps, else sign(v) (Coulomb friction with a linear zone)";
    Interp = "interp", 3, "interp(x, [x0, x1, ...], [y0, y1, ...]): piecewise-linear table lookup, constant beyond the ends";
}

/// The named constants: `pi`.
pub fn constant(name: &str) -> Option<f64> {
    match name {
        "pi" => Some(std::f64::consts::PI),
        _ => None,
    }
}

impl Builtin {
    /// Which arguments are lists (only `interp`'s table columns).
    pub fn list_argument(self, index: usize) -> bool {
        self == Builtin::Interp && index > 0
    }

    /// Evaluates a function of scalar arguments. `args.len()` is the arity; for `interp` use
    /// [`interp`].
    pub fn eval(self, args: &[f64]) -> f64 {
        let a = |i: usize| args.get(i).copied().unwrap_or(f64::NAN);
        match self {
            Builtin::Sin => a(0).sin(),
            Builtin::Cos => a(0).cos(),
            Builtin::Tan => a(0).tan(),
            Builtin::Asin => a(0).asin(),
            Builtin::Acos => a(0).acos(),
            Builtin::Atan => a(0).atan(),
            Builtin::Atan2 => a(0).atan2(a(1)),
            Builtin::Sinh => a(0).sinh(),
            Builtin::Cosh => a(0).cosh(),
            Builtin::Tanh => a(0).tanh(),
            Builtin::Sqrt => a(0).sqrt(),
            Builtin::Exp => a(0).exp(),
            Builtin::Ln => a(0).ln(),
            Builtin::Log10 => a(0).log10(),
            Builtin::Abs => a(0).abs(),
            Builtin::Sign => {
                let x = a(0);
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    x * 0.0
                }
            }
            Builtin::Min => min(a(0), a(1)),
            Builtin::Max => max(a(0), a(1)),
            Builtin::Clamp => clamp(a(0), a(1), a(2)),
            Builtin::Pow => a(0).powf(a(1)),
            Builtin::Radians => a(0).to_radians(),
            Builtin::Degrees => a(0).to_degrees(),
            Builtin::Signv => signv(a(0), a(1)),
            Builtin::Interp => f64::NAN,
        }
    }
}

/// Coulomb friction with a linear zone: `v/eps` inside `|v| < eps`, `sign(v)` outside.
pub fn signv(v: f64, eps: f64) -> f64 {
    if v.abs() < eps { v / eps } else { v.signum() }
}

pub use multipole_solve::math::{clamp, interp, max, min};
