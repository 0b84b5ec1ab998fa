//! Random sparse systems of linear and mildly nonlinear equations with a known solution, written
//! as `.spec` text, planned and evaluated twice: by the test crate's own evaluator of plans, and
//! by the interpreter that `multipole run` uses (the compiled program, the machine and its loop
//! solvers). Both must give back the solution, and every plan passes `verify` (checked inside
//! `check_text`).

use proptest::prelude::*;

use multipole_tests::eval::run_plan;
use multipole_tests::{check_text, run_machine};

/// A term `c * f(x_j)`.
#[derive(Clone, Debug)]
struct Term {
    coef: f64,
    var: usize,
    func: u8,
}

fn f(func: u8, x: f64) -> f64 {
    match func {
        0 => x,
        1 => x.sin(),
        2 => x.tanh(),
        _ => x.atan(),
    }
}

fn f_text(func: u8, x: &str) -> String {
    match func {
        0 => x.to_string(),
        1 => format!("sin({x})"),
        2 => format!("tanh({x})"),
        _ => format!("atan({x})"),
    }
}

/// Equation i: `a_i * x_i + sum c * f(x_j) = rhs_i`, written in one of several shapes, with
/// |a_i| >= 1, the sum of |c| below 0.6 and every f 1-Lipschitz (x, sin, tanh, atan), so the
/// system is a contraction everywhere and its solution is unique.
/// No coefficient is zero: an equation solved through a zero factor divides by it.
#[derive(Clone, Debug)]
struct System {
    solution: Vec<f64>,
    diag: Vec<f64>,
    terms: Vec<Vec<Term>>,
    shapes: Vec<u8>,
    /// Split the variables over two connected components at this index (0: one component).
    split_at: usize,
}

fn system() -> impl Strategy<Value = System> {
    (2usize..9).prop_flat_map(|n| {
        let terms = prop::collection::vec(
            prop::collection::vec(
                (prop_oneof![0.01f64..0.2, -0.2f64..-0.01], 0..n, 0u8..4),
                0..3,
            )
            .prop_map(|ts| {
                ts.into_iter()
                    .map(|(coef, var, func)| Term { coef, var, func })
                    .collect::<Vec<_>>()
            }),
            n,
        );
        (
            prop::collection::vec(-2.0f64..2.0, n),
            prop::collection::vec(prop_oneof![1.0f64..3.0, -3.0f64..-1.0], n),
            terms,
            prop::collection::vec(0u8..3, n),
            0..n,
        )
            .prop_map(|(solution, diag, terms, shapes, split_at)| System {
                solution,
                diag,
                terms,
                shapes,
                split_at,
            })
    })
}

impl System {
    fn rhs(&self, i: usize) -> f64 {
        let x = &self.solution;
        self.diag[i] * x[i]
            + self.terms[i]
                .iter()
                .map(|t| t.coef * f(t.func, x[t.var]))
                .sum::<f64>()
    }

    /// The equation of row `i`, with variables named by `name`.
    fn equation(&self, i: usize, name: &dyn Fn(usize) -> String) -> String {
        let mut sum = format!("{:?} * {}", self.diag[i], name(i));
        for t in &self.terms[i] {
            sum.push_str(&format!(
                " + {:?} * {}",
                t.coef,
                f_text(t.func, &name(t.var))
            ));
        }
        let rhs = format!("{:?}", self.rhs(i));
        match self.shapes[i] {
            0 => format!("{sum} = {rhs};"),
            1 => format!("{rhs} = {sum};"),
            _ => format!("0 = {sum} - {rhs};"),
        }
    }

    /// As a spec: one class holding every equation, or two classes each holding the equations
    /// of its own variables and reading the other's through connected poles.
    fn spec(&self) -> String {
        let n = self.solution.len();
        let mut out = String::new();
        let record: Vec<String>;
        if self.split_at == 0 {
            out.push_str("class Sys {\n");
            for i in 0..n {
                out.push_str(&format!("    pole x{i};\n"));
            }
            for i in 0..n {
                out.push_str(&format!("    {}\n", self.equation(i, &|j| format!("x{j}"))));
            }
            out.push_str("}\n");
            record = (0..n).map(|i| format!("s.x{i}")).collect();
            out.push_str(&format!(
                "scheme S {{\n    s: Sys;\n    static {{ record {}; }}\n}}\n",
                record.join(", ")
            ));
        } else {
            let k = self.split_at;
            let part = |name: &str, range: std::ops::Range<usize>| {
                let mut c = format!("class {name} {{\n");
                for i in 0..n {
                    c.push_str(&format!("    pole x{i};\n"));
                }
                for i in range {
                    c.push_str(&format!("    {}\n", self.equation(i, &|j| format!("x{j}"))));
                }
                c.push_str("}\n");
                c
            };
            out.push_str(&part("A", 0..k));
            out.push_str(&part("B", k..n));
            out.push_str("scheme S {\n    a: A;\n    b: B;\n");
            for i in 0..n {
                out.push_str(&format!("    connect a.x{i} = b.x{i};\n"));
            }
            record = (0..n).map(|i| format!("a.x{i}")).collect();
            out.push_str(&format!(
                "    static {{ record {}; }}\n}}\n",
                record.join(", ")
            ));
        }
        out
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn plans_of_random_systems_give_the_known_solution(sys in system()) {
        let text = sys.spec();
        let mut c = check_text(&text);
        prop_assert!(c.diags.is_empty(), "{:#?}\n{text}", c.diags);
        let model = c.models.remove(0);
        let plan = c.plans.remove(0);
        let fail = |e: String| TestCaseError::fail(format!("{e}\n{text}\n{}", plan.text(&model)));
        let by_plan = run_plan(&model, &plan).map_err(fail)?;
        let by_machine = run_machine(&model, &plan).map_err(fail)?;
        let prefix = if sys.split_at == 0 { "s" } else { "a" };
        for (i, want) in sys.solution.iter().enumerate() {
            let v = model.var_by_name(&format!("{prefix}.x{i}")).unwrap().index();
            for (how, x) in [("plan", &by_plan), ("machine", &by_machine)] {
                let got = x[v];
                prop_assert!((got - want).abs() <= 1e-7 * want.abs().max(1.0), "{how}: x{i}: {got} != {want}\n{text}\n{}", plan.text(&model));
            }
        }
    }
}

/// A ring of directed relations `b = c * f(a) + d`, each instance's `b` connected to the next
/// one's `a` and the last's to the first's: a ring of one is a relation whose output is
/// connected to its own input. Every ring is a fixed point `x = g(x)` with |g'| < 0.6, so it
/// has one solution, found here by iterating g (the independent oracle).
#[derive(Clone, Debug)]
struct Rings {
    rings: Vec<Vec<(u8, f64, f64)>>,
}

fn rings() -> impl Strategy<Value = Rings> {
    prop::collection::vec(
        prop::collection::vec(
            (
                0u8..4,
                prop_oneof![0.05f64..0.6, -0.6f64..-0.05],
                -2.0f64..2.0,
            ),
            1..4,
        ),
        1..4,
    )
    .prop_map(|rings| Rings { rings })
}

impl Rings {
    /// The value of each ring's first `a`, by iterating the ring's composition.
    fn fixed_points(&self) -> Vec<f64> {
        self.rings
            .iter()
            .map(|ring| {
                let mut x = 0.0;
                for _ in 0..500 {
                    x = ring.iter().fold(x, |a, &(func, c, d)| c * f(func, a) + d);
                }
                x
            })
            .collect()
    }

    fn spec(&self) -> String {
        let mut out = String::new();
        for func in 0..4u8 {
            out.push_str(&format!(
                "class R{func} {{ pole a; pole b; param c = 0; param d = 0; rel b from (a) {{ b = c * {} + d; }} }}\n",
                f_text(func, "a")
            ));
        }
        out.push_str("scheme S {\n");
        let mut record = Vec::new();
        for (k, ring) in self.rings.iter().enumerate() {
            for (i, (func, c, d)) in ring.iter().enumerate() {
                out.push_str(&format!("    r{k}_{i}: R{func}(c = {c:?}, d = {d:?});\n"));
            }
            for i in 0..ring.len() {
                let next = (i + 1) % ring.len();
                out.push_str(&format!("    connect r{k}_{i}.b = r{k}_{next}.a;\n"));
            }
            record.push(format!("r{k}_0.a"));
        }
        out.push_str(&format!(
            "    static {{ record {}; }}\n}}\n",
            record.join(", ")
        ));
        out
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Rings of directed relations, self-connected ones among them, are torn and solved: the
    /// plan is valid and the interpreter finds each ring's fixed point.
    #[test]
    fn rings_of_relations_self_connected_or_not_are_solved(r in rings()) {
        let text = r.spec();
        let mut c = check_text(&text);
        prop_assert!(c.diags.is_empty(), "{:#?}\n{text}", c.diags);
        let model = c.models.remove(0);
        let plan = c.plans.remove(0);
        let fail = |e: String| TestCaseError::fail(format!("{e}\n{text}\n{}", plan.text(&model)));
        let x = run_machine(&model, &plan).map_err(fail)?;
        for (k, want) in r.fixed_points().iter().enumerate() {
            let got = x[model.var_by_name(&format!("r{k}_0.a")).unwrap().index()];
            prop_assert!((got - want).abs() <= 1e-7 * want.abs().max(1.0), "ring {k}: {got} != {want}\n{text}\n{}", plan.text(&model));
        }
    }
}
