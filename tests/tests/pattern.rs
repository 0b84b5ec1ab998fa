//! The Jacobian's sparsity from the program (`Program::state_pattern`) against finite
//! differences of the derivatives, on random relations with locals, branches and `repeat`s
//! that carry values round from the end of their body to its start: every dependency the
//! differences see must be in the pattern.

use proptest::prelude::*;

use multipole_run::Derivatives;
use multipole_solve::OdeSystem;

/// A statement of the relation's body over locals `L0..` and states `s0..`.
#[derive(Clone, Debug)]
enum Stmt {
    /// `L[a] = L[b] * c + s[d]`
    Lin(usize, usize, f64, usize),
    /// `L[a] = sin(L[b]) + L[e]`
    Sin(usize, usize, usize),
    /// `if L[b] > 0 { L[a] = s[d]; } else { L[a] = L[e]; }`
    If(usize, usize, usize, usize),
    /// `repeat n { ... }`
    Repeat(u8, Vec<Stmt>),
}

fn stmt(n: usize, k: usize) -> impl Strategy<Value = Stmt> {
    let leaf = prop_oneof![
        (0..k, 0..k, -1.0f64..1.0, 0..n).prop_map(|(a, b, c, d)| Stmt::Lin(a, b, c, d)),
        (0..k, 0..k, 0..k).prop_map(|(a, b, e)| Stmt::Sin(a, b, e)),
        (0..k, 0..k, 0..n, 0..k).prop_map(|(a, b, d, e)| Stmt::If(a, b, d, e)),
    ];
    leaf.prop_recursive(2, 12, 4, move |inner| {
        (2u8..4, prop::collection::vec(inner, 1..4)).prop_map(|(r, b)| Stmt::Repeat(r, b))
    })
}

fn text(s: &Stmt, out: &mut String) {
    match s {
        Stmt::Lin(a, b, c, d) => out.push_str(&format!("L{a} = L{b} * {c:?} + s{d};\n")),
        Stmt::Sin(a, b, e) => out.push_str(&format!("L{a} = sin(L{b}) + 0.5 * L{e};\n")),
        Stmt::If(a, b, d, e) => out.push_str(&format!(
            "if L{b} > 0 {{ L{a} = s{d}; }} else {{ L{a} = 0.5 * L{e}; }}\n"
        )),
        Stmt::Repeat(r, body) => {
            out.push_str(&format!("repeat {r} {{\n"));
            body.iter().for_each(|s| text(s, out));
            out.push_str("}\n");
        }
    }
}

/// A class of `n` states whose derivatives read the outputs of one relation.
fn spec(n: usize, k: usize, body: &[Stmt], outs: &[usize], starts: &[f64]) -> String {
    let mut s = String::from("class P {\n");
    for (i, v) in starts.iter().enumerate() {
        s.push_str(&format!("state s{i} = {v:?};\n"));
    }
    for j in 0..outs.len() {
        s.push_str(&format!("var o{j};\n"));
    }
    let outputs: Vec<String> = (0..outs.len()).map(|j| format!("o{j}")).collect();
    let inputs: Vec<String> = (0..n).map(|i| format!("s{i}")).collect();
    s.push_str(&format!(
        "rel ({}) from ({}) {{\n",
        outputs.join(", "),
        inputs.join(", ")
    ));
    for l in 0..k {
        s.push_str(&format!("let L{l} = 0.25;\n"));
    }
    body.iter().for_each(|st| text(st, &mut s));
    for (j, l) in outs.iter().enumerate() {
        s.push_str(&format!("o{j} = L{l};\n"));
    }
    s.push_str("}\n");
    for i in 0..n {
        s.push_str(&format!("der s{i} = o{} - 0.1 * s{i};\n", i % outs.len()));
    }
    s.push_str("}\nscheme S { p: P; dynamic { until 1; record p.s0; } }\n");
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn the_pattern_holds_every_dependency_the_differences_see(
        (n, k, body, outs, starts) in (2usize..6, 2usize..5).prop_flat_map(|(n, k)| (
            Just(n),
            Just(k),
            prop::collection::vec(stmt(n, k), 1..6),
            prop::collection::vec(0..k, 1..3),
            prop::collection::vec(-1.0f64..1.0, n),
        ))
    ) {
        let text = spec(n, k, &body, &outs, &starts);
        let c = multipole_tests::check_text(&text);
        prop_assert!(c.diags.is_empty(), "{text}\n{:#?}", c.diags);
        let prog = multipole_run::program::compile(&c.models[0], &c.plans[0]);
        let pattern = prog.state_pattern();
        let mut sys = Derivatives::new(&multipole_run::initial_values(&c.models[0]), &prog);
        let y0 = sys.initial();
        let mut f0 = vec![0.0; n];
        sys.rhs(0.0, &y0, &mut f0);
        for j in 0..n {
            // A step large enough to cross a branch's condition where it is near.
            for h in [1e-6, 0.3] {
                let mut y = y0.clone();
                y[j] += h;
                let mut f = vec![0.0; n];
                sys.rhs(0.0, &y, &mut f);
                for i in 0..n {
                    if f[i] != f0[i] {
                        prop_assert!(
                            pattern[i].contains(&j),
                            "der s{i} moves with s{j} but the pattern is {:?}\n{text}",
                            pattern[i]
                        );
                    }
                }
            }
        }
    }
}

/// The case: `repeat 2 { a = b; b = s2; } y = a;` carries s2 into `a` on the second
/// round only.
#[test]
fn a_value_carried_round_a_repeat_is_a_dependency() {
    let text = "class P {\nstate s0 = 1; state s1 = 1; state s2 = 1;\nvar y;\nrel y from (s0, s1, s2) {\nlet a = 0; let b = 0;\nrepeat 2 { a = b; b = s2; }\ny = a;\n}\nder s0 = y; der s1 = -s1; der s2 = -s2;\n}\nscheme S { p: P; dynamic { until 1; record p.s0; } }\n";
    let c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let prog = multipole_run::program::compile(&c.models[0], &c.plans[0]);
    assert_eq!(prog.state_pattern()[0], vec![2]);
}
