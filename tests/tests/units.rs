//! Dimensional analysis on random expressions: a tree built so that its units agree never
//! warns, and the same tree with one leaf's unit changed warns at a place that holds that leaf.
//! The expected dimension of every subtree is chosen first and the leaves are declared to fit,
//! so the expectation does not come from the checker.

use proptest::prelude::*;

use multipole_syntax::{Code, Severity};
use multipole_tests::check_text;

/// Powers of m, kg, s, K.
type Dims = [i32; 4];

struct Gen {
    state: u64,
    /// The leaves: their dimensions and the byte range of their name in the expression.
    leaves: Vec<(Dims, std::ops::Range<usize>)>,
    text: String,
}

impl Gen {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        self.state.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn small_dims(&mut self) -> Dims {
        let mut d = [0; 4];
        for x in &mut d {
            *x = self.below(5) as i32 - 2;
        }
        d
    }

    fn leaf(&mut self, d: Dims) {
        let name = format!("x{}", self.leaves.len());
        let start = self.text.len();
        self.text.push_str(&name);
        self.leaves.push((d, start..self.text.len()));
    }

    /// Writes an expression of dimension `d`.
    fn expr(&mut self, d: Dims, depth: u32) {
        if depth == 0 {
            return self.leaf(d);
        }
        let sub = |a: Dims, b: Dims| [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]];
        let twice = |a: Dims| a.map(|x| 2 * x);
        match self.below(11) {
            0 => self.leaf(d),
            1 | 2 => {
                self.text.push('(');
                self.expr(d, depth - 1);
                let op = if self.below(2) == 0 { " + " } else { " - " };
                self.text.push_str(op);
                self.expr(d, depth - 1);
                self.text.push(')');
            }
            3 => {
                let a = self.small_dims();
                self.text.push('(');
                self.expr(a, depth - 1);
                self.text.push_str(" * ");
                self.expr(sub(d, a), depth - 1);
                self.text.push(')');
            }
            4 => {
                let b = self.small_dims();
                self.text.push('(');
                self.expr(
                    [d[0] + b[0], d[1] + b[1], d[2] + b[2], d[3] + b[3]],
                    depth - 1,
                );
                self.text.push_str(" / ");
                self.expr(b, depth - 1);
                self.text.push(')');
            }
            5 => {
                self.text.push_str("sqrt(");
                self.expr(twice(d), depth - 1);
                self.text.push(')');
            }
            6 => {
                let f = if self.below(2) == 0 { "min" } else { "max" };
                self.text.push_str(f);
                self.text.push('(');
                self.expr(d, depth - 1);
                self.text.push_str(", ");
                self.expr(d, depth - 1);
                self.text.push(')');
            }
            7 => {
                let c = self.small_dims();
                self.text.push_str("(if ");
                self.expr(c, depth - 1);
                self.text.push_str(" > ");
                self.expr(c, depth - 1);
                self.text.push_str(" then ");
                self.expr(d, depth - 1);
                self.text.push_str(" else ");
                self.expr(d, depth - 1);
                self.text.push(')');
            }
            8 => {
                // A dimensionless function of a ratio, times the value.
                let f = ["exp", "tanh", "sin", "atan"][self.below(4) as usize];
                let a = self.small_dims();
                self.text.push('(');
                self.text.push_str(f);
                self.text.push('(');
                self.expr(a, depth - 1);
                self.text.push_str(" / ");
                self.expr(a, depth - 1);
                self.text.push_str(") * ");
                self.expr(d, depth - 1);
                self.text.push(')');
            }
            9 if d.iter().all(|x| x % 2 == 0) => {
                self.text.push('(');
                self.expr(d.map(|x| x / 2), depth - 1);
                self.text.push_str(")^2");
            }
            _ => {
                // A bare number beside the value: it takes the value's unit.
                self.text.push_str("(2.5 * ");
                self.expr(d, depth - 1);
                self.text.push_str(" + 1)");
            }
        }
    }
}

fn unit_text(d: Dims) -> String {
    let names = ["m", "kg", "s", "K"];
    let parts: Vec<String> = names
        .iter()
        .zip(d)
        .filter(|(_, p)| *p != 0)
        .map(|(n, p)| format!("{n}^{p}"))
        .collect();
    if parts.is_empty() {
        "1".to_string()
    } else {
        parts.join("*")
    }
}

/// The class text: every leaf a parameter with its unit (the `scaled` one in millimetres per
/// metre more: the same dimension at another scale), and `var y: D = expr;`.
fn class(leaves: &[Dims], scaled: Option<usize>, target: Dims, expr: &str) -> (String, usize) {
    let mut text = String::from("class P {\n");
    for (i, d) in leaves.iter().enumerate() {
        let mut unit = unit_text(*d);
        if scaled == Some(i) {
            unit = format!("{unit}*mm/m");
        }
        text.push_str(&format!("    param x{i}: {unit} = 1.5;\n"));
    }
    text.push_str(&format!("    var y: {} = ", unit_text(target)));
    let at = text.len();
    text.push_str(expr);
    text.push_str(";\n}\n");
    (text, at)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn agreeing_units_never_warn_and_a_changed_leaf_warns_where_it_is(seed in 1u64.., pick in 0usize..1000) {
        let mut g = Gen { state: seed, leaves: Vec::new(), text: String::new() };
        let target = g.small_dims();
        g.expr(target, 4);
        let dims: Vec<Dims> = g.leaves.iter().map(|(d, _)| *d).collect();
        let (text, _) = class(&dims, None, target, &g.text);
        let checked = check_text(&text);
        prop_assert!(checked.diags.is_empty(), "{text}\n{:#?}", checked.diags);

        // One leaf changed: its unit gets one more kelvin.
        let k = pick % dims.len();
        let mut changed = dims.clone();
        changed[k][3] += 1;
        for (leaves, scaled, code, severity) in [
            (&changed, None, Code::UnitMismatch, Severity::Warning),
            // The same dimension at another scale: an error.
            (&dims, Some(k), Code::UnitScale, Severity::Error),
        ] {
            let (text, at) = class(leaves, scaled, target, &g.text);
            let checked = check_text(&text);
            let leaf = (g.leaves[k].1.start + at) as u32..(g.leaves[k].1.end + at) as u32;
            let holds = |s: multipole_syntax::Span| s.start <= leaf.start && leaf.end <= s.end;
            let found = checked.diags.iter().any(|d| {
                d.code == code
                    && d.severity == severity
                    && (holds(d.primary) || d.labels.iter().any(|l| holds(l.span)))
            });
            prop_assert!(found, "x{k} changed in\n{text}\n{:#?}", checked.diags);
        }
    }
}

/// Every statement of the component library reads only members with units, so the dimensional
/// analysis checks all of it (`multipole check --units`), and finds nothing to warn of.
#[test]
fn the_library_is_fully_checked_and_clean() {
    let mut parsed = Vec::new();
    for (i, (path, text)) in multipole_tests::library().iter().enumerate() {
        let (ast, diags) = multipole_syntax::parse_file(multipole_syntax::FileId(i as u32), text);
        assert!(diags.is_empty(), "{path}: {diags:#?}");
        parsed.push(multipole_model::ParsedFile {
            file: multipole_syntax::FileId(i as u32),
            ast: ast.unwrap(),
        });
    }
    let (lib, diags) = multipole_model::Library::new(parsed);
    assert!(diags.is_empty(), "{diags:#?}");
    let c = &lib.coverage;
    assert!(c.total > 250, "{} statements", c.total);
    assert_eq!(c.checked, c.total, "not fully checked: {:#?}", c.gaps);
}
