//! Units as written on declarations, and their dimensions where the unit names are known.
//!
//! A unit is kept as its text (for CSV headers and plot axes). Where every name in it is known,
//! it also has a scale to SI and a dimension vector, so that connections of poles of different
//! units can be found; `rpm` and `rad/s` have the same dimension but not the same scale.
//! [`check`] checks the dimensions of every equation of a class.

pub mod check;

/// Exponents of metre, kilogram, second, kelvin, ampere.
pub type Dims = [i8; 5];

/// A unit reduced to SI: `value_in_si = scale * value + offset` (the offset is 273.15 for
/// `degC` alone, zero for every other unit: a product or power of `degC` is a temperature
/// difference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dimension {
    pub scale: f64,
    pub dims: Dims,
    pub offset: f64,
}

impl Dimension {
    /// The plain number.
    pub const ONE: Dimension = Dimension {
        scale: 1.0,
        dims: ONE,
        offset: 0.0,
    };
}

const SECOND_DIM: Dimension = Dimension {
    scale: 1.0,
    dims: S,
    offset: 0.0,
};

const M: Dims = [1, 0, 0, 0, 0];
const KG: Dims = [0, 1, 0, 0, 0];
const S: Dims = [0, 0, 1, 0, 0];
const K: Dims = [0, 0, 0, 1, 0];
const A: Dims = [0, 0, 0, 0, 1];
const ONE: Dims = [0; 5];
const N: Dims = [1, 1, -2, 0, 0];
const PA: Dims = [-1, 1, -2, 0, 0];
const J: Dims = [2, 1, -2, 0, 0];
const W: Dims = [2, 1, -3, 0, 0];
const HZ: Dims = [0, 0, -1, 0, 0];
const V: Dims = [2, 1, -3, 0, -1];
const L3: Dims = [3, 0, 0, 0, 0];

/// The unit names the compiler knows, with their scale to SI.
pub const KNOWN: &[(&str, f64, Dims)] = &[
    ("m", 1.0, M),
    ("mm", 1e-3, M),
    ("cm", 1e-2, M),
    ("km", 1e3, M),
    ("um", 1e-6, M),
    ("kg", 1.0, KG),
    ("g", 1e-3, KG),
    ("t", 1e3, KG),
    ("s", 1.0, S),
    ("ms", 1e-3, S),
    ("min", 60.0, S),
    ("h", 3600.0, S),
    ("K", 1.0, K),
    ("degC", 1.0, K),
    ("A", 1.0, A),
    ("N", 1.0, N),
    ("kN", 1e3, N),
    ("Pa", 1.0, PA),
    ("kPa", 1e3, PA),
    ("MPa", 1e6, PA),
    ("bar", 1e5, PA),
    ("J", 1.0, J),
    ("kJ", 1e3, J),
    ("W", 1.0, W),
    ("kW", 1e3, W),
    ("V", 1.0, V),
    ("Hz", 1.0, HZ),
    ("rpm", std::f64::consts::PI / 30.0, HZ),
    ("rad", 1.0, ONE),
    ("deg", std::f64::consts::PI / 180.0, ONE),
    ("rev", 2.0 * std::f64::consts::PI, ONE),
    ("l", 1e-3, L3),
    ("L", 1e-3, L3),
    ("%", 1e-2, ONE),
];

fn lookup(name: &str) -> Option<Dimension> {
    if let Some(&(_, scale, dims)) = KNOWN.iter().find(|(n, _, _)| *n == name) {
        let offset = if name == "degC" { 273.15 } else { 0.0 };
        return Some(Dimension {
            scale,
            dims,
            offset,
        });
    }
    // A trailing power written without `^`: `m3`, `s2`, `mm2`.
    let split = name.find(|c: char| c.is_ascii_digit())?;
    let (base, power) = name.split_at(split);
    let power: i8 = power.parse().ok()?;
    let d = lookup(base)?;
    pow(d, power)
}

/// `d ^ p`; `None` where a power leaves the range of the exponents.
fn pow(d: Dimension, p: i8) -> Option<Dimension> {
    let mut dims = ONE;
    for (out, x) in dims.iter_mut().zip(d.dims) {
        *out = x.checked_mul(p)?;
    }
    Some(Dimension {
        scale: d.scale.powi(p as i32),
        dims,
        offset: if p == 1 { d.offset } else { 0.0 },
    })
}

/// `a * b` (`sign` 1) or `a / b` (`sign` -1); `None` where a power leaves the range.
fn checked_mul(a: Dimension, b: Dimension, sign: i8) -> Option<Dimension> {
    let mut dims = a.dims;
    for (x, y) in dims.iter_mut().zip(b.dims) {
        *x = x.checked_add(y.checked_mul(sign)?)?;
    }
    Some(Dimension {
        scale: if sign > 0 {
            a.scale * b.scale
        } else {
            a.scale / b.scale
        },
        dims,
        offset: 0.0,
    })
}

/// The message for a unit text whose dimension cannot be found (`bad` from [`dimension`]).
pub fn unknown(bad: &str, text: &str) -> String {
    if bad == OUT_OF_RANGE {
        format!("a power out of range in `{text}`")
    } else {
        format!("unknown unit `{bad}` in `{text}`")
    }
}

const OUT_OF_RANGE: &str = "a power out of range";

/// A declared unit whose dimension cannot be found: a warning-level error that keeps the unit
/// as written.
pub(crate) fn check_declared(
    u: &multipole_syntax::ast::Unit,
) -> Option<multipole_syntax::Diagnostic> {
    let bad = dimension(&u.text).err()?;
    Some(
        multipole_syntax::Diagnostic::new(
            multipole_syntax::Code::UnknownUnit,
            u.span,
            crate::units::unknown(&bad, &u.text),
        )
        .with_primary_label("kept as written; its dimension is not checked"),
    )
}

/// The dimension of a unit text such as `Pa*s/m3` or `kg/(m^3)`, or the first unknown name in it.
/// `*` and `/` associate to the left, as in expressions. A model has few distinct units and
/// many variables, so each text is parsed once per thread.
pub fn dimension(text: &str) -> Result<Dimension, String> {
    thread_local! {
        static SEEN: std::cell::RefCell<std::collections::HashMap<String, Result<Dimension, String>>> =
            std::cell::RefCell::new(std::collections::HashMap::new());
    }
    SEEN.with(|seen| {
        if let Some(d) = seen.borrow().get(text) {
            return d.clone();
        }
        let d = parse_dimension(text);
        seen.borrow_mut().insert(text.to_string(), d.clone());
        d
    })
}

fn parse_dimension(text: &str) -> Result<Dimension, String> {
    let mut p = UnitParser {
        s: text.as_bytes(),
        i: 0,
    };
    let d = p.product()?;
    if p.i != p.s.len() {
        return Err(text[p.i..].to_string());
    }
    Ok(d)
}

struct UnitParser<'a> {
    s: &'a [u8],
    i: usize,
}

impl UnitParser<'_> {
    fn product(&mut self) -> Result<Dimension, String> {
        let mut acc = self.factor()?;
        while self.i < self.s.len() && (self.s[self.i] == b'*' || self.s[self.i] == b'/') {
            let sign = if self.s[self.i] == b'*' { 1 } else { -1 };
            self.i += 1;
            let f = self.factor()?;
            acc = checked_mul(acc, f, sign).ok_or_else(|| OUT_OF_RANGE.to_string())?;
        }
        Ok(acc)
    }

    fn factor(&mut self) -> Result<Dimension, String> {
        let base = if self.s.get(self.i) == Some(&b'(') {
            self.i += 1;
            let d = self.product()?;
            if self.s.get(self.i) == Some(&b')') {
                self.i += 1;
            }
            d
        } else {
            let start = self.i;
            while self.i < self.s.len()
                && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'%')
            {
                self.i += 1;
            }
            let name = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            if name == "1" {
                Dimension::ONE
            } else {
                lookup(name).ok_or_else(|| name.to_string())?
            }
        };
        if self.s.get(self.i) == Some(&b'^') {
            self.i += 1;
            let start = self.i;
            if self.s.get(self.i) == Some(&b'-') {
                self.i += 1;
            }
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
            let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            let p: i8 = text.parse().map_err(|_| text.to_string())?;
            return pow(base, p).ok_or_else(|| OUT_OF_RANGE.to_string());
        }
        Ok(base)
    }
}

/// Whether two dimensions are the same quantity at the same scale and offset (`degC` is not
/// `K`).
pub fn same(a: Dimension, b: Dimension) -> bool {
    check::Dim::from(a).same(b.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(a: &str, b: &str, equal: bool) {
        let (da, db) = (dimension(a).unwrap(), dimension(b).unwrap());
        assert_eq!(same(da, db), equal, "{a} vs {b}: {da:?} {db:?}");
    }

    #[test]
    fn units_compare_by_dimension_and_scale() {
        check("m3/s", "m^3/s", true);
        check("Pa", "N/m2", true);
        check("Pa*s/m3", "N*s/m^5", true);
        check("bar", "Pa", false);
        check("rpm", "rad/s", false);
        check("1/s", "Hz", true);
        check("W", "N*m/s", true);
        check("kg/(m*s)", "Pa*s", true);
        check("degC", "K", false);
        check("degC/s", "K/s", true);
        assert_eq!(dimension("furlong/s").unwrap_err(), "furlong");
    }
}
