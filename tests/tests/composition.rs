//! Composition: subsystems, ports, flow ports, arrays and loops, modifications, scheme reuse and
//! shared parameters, each against a hand-written flat version of the same model (the flat
//! models agree modulo names, and the runs give the same CSV), or against values worked out by
//! hand.

use multipole_model::{FlatModel, flat_text};
use multipole_plan::{Goal, PlanOptions, PlanProcess, synthesize};
use multipole_run::{DynamicOptions, run_dynamic, run_static};
use multipole_tests::{check_with_library, out_path, read_csv, repo_root};

fn models(path: &str) -> Vec<FlatModel> {
    let checked = check_with_library(&repo_root().join(path));
    assert!(checked.diags.is_empty(), "{path}: {:#?}", checked.diags);
    checked.models
}

fn model(path: &str, scheme: &str) -> FlatModel {
    models(path)
        .into_iter()
        .find(|m| m.name == scheme)
        .unwrap_or_else(|| panic!("{path}: no scheme {scheme}"))
}

/// The rows of a dynamic run until `until`, with the CSV's header.
fn run(model: &FlatModel, until: f64, tag: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let (plan, diags) = synthesize(
        model,
        &PlanOptions {
            process: PlanProcess::Dynamic,
            goal: Goal::Process,
        },
    );
    assert!(diags.is_empty(), "{diags:#?}");
    let csv = out_path(&format!("composition-{tag}.csv"));
    let options = DynamicOptions {
        until: Some(until),
        ..DynamicOptions::default()
    };
    run_dynamic(model, &plan.unwrap(), &csv, &options).unwrap_or_else(|e| panic!("{tag}: {e}"));
    read_csv(&csv)
}

/// `t1.` to `t[1].`: the flat long line's names as the array's.
fn indexed(text: &str, array: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(array) {
        let before_ok = at == 0
            || !rest[..at]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.');
        let after = &rest[at + array.len()..];
        let digits: String = after.chars().take_while(char::is_ascii_digit).collect();
        let next = after[digits.len()..].chars().next();
        if before_ok && !digits.is_empty() && matches!(next, Some('.' | ':')) {
            out.push_str(&rest[..at]);
            out.push_str(&format!("{array}[{digits}]"));
            rest = &after[digits.len()..];
        } else {
            out.push_str(&rest[..at + array.len()]);
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

/// The lines of two texts that are not in both (each line counted, runs of spaces as one),
/// sorted: empty when the texts hold the same lines in any order.
fn unmatched(a: &str, b: &str) -> Vec<String> {
    let mut count: std::collections::BTreeMap<String, i64> = Default::default();
    let squeeze = |l: &str| l.split_whitespace().collect::<Vec<_>>().join(" ");
    for l in a.lines() {
        *count.entry(squeeze(l)).or_default() += 1;
    }
    for l in b.lines() {
        *count.entry(squeeze(l)).or_default() -= 1;
    }
    count
        .into_iter()
        .filter(|(_, n)| *n != 0)
        .map(|(l, n)| format!("{n:+} {l}"))
        .take(10)
        .collect()
}

#[test]
fn the_long_line_as_an_array_and_a_loop_is_the_hand_written_line() {
    let composed = model("specs/schemes/long_line.spec", "LongLine");
    let flat = model("tests/cases/compose/long_line_flat.spec", "LongLine");
    // The same variables, relations, connections and process, modulo the names `t1` / `t[1]`
    // and the order of the connections (a port's flows are joined after its pressures).
    let diff = unmatched(&flat_text(&composed), &indexed(&flat_text(&flat), "t"));
    assert!(diff.is_empty(), "{diff:#?}");
    let (head, a) = run(&composed, 0.03, "line-array");
    let (_, b) = run(&flat, 0.03, "line-flat");
    assert!(head.iter().any(|h| h.starts_with("t[20].p2")), "{head:?}");
    assert_eq!(a, b, "the runs differ");
}

#[test]
fn the_long_line_as_a_subsystem_runs_as_the_hand_written_line() {
    let nested = model("tests/cases/compose/long_line_nested.spec", "LongLine");
    let flat = model("tests/cases/compose/long_line_flat.spec", "LongLine");
    assert!(nested.var_by_name("line.t[20].Q2").is_some());
    // The segments' lengths come from the subsystem's parameters (`l = len / n`).
    let l = nested.var_by_name("line.t[7].l").unwrap();
    assert_eq!(nested.var(l).value.get(), Some(1.0));
    assert!(nested.definition(l).is_some());
    let (head, a) = run(&nested, 0.03, "line-nested");
    let (_, b) = run(&flat, 0.03, "line-flat2");
    assert_eq!(head[1], "line.t[1].p1 [Pa]");
    assert_eq!(a, b, "the runs differ");
}

#[test]
fn the_generator_scenarios_that_extend_the_first_are_the_hand_written_ones() {
    for scheme in [
        "GeneratorNoInertia",
        "GeneratorInertia",
        "GeneratorHighFrequency",
    ] {
        let composed = model("specs/schemes/generator.spec", scheme);
        let flat = model("tests/cases/compose/generator_flat.spec", scheme);
        assert_eq!(flat_text(&composed), flat_text(&flat), "{scheme}");
    }
}

#[test]
fn the_transmissions_shared_oil_is_the_oil_given_to_every_element() {
    for (file, scheme) in [
        ("transmission_steady", "TransmissionSteady"),
        ("transmission_dynamic", "TransmissionDynamic"),
    ] {
        let composed = model(&format!("specs/schemes/{file}.spec"), scheme);
        let flat = model(&format!("tests/cases/compose/{file}_flat.spec"), scheme);
        assert_eq!(flat_text(&composed), flat_text(&flat), "{scheme}");
    }
}

#[test]
fn flow_ports_close_the_silencers_nodes_as_the_junctions_do() {
    let ports = model("tests/cases/compose/silencers_flow.spec", "SilencersFlow");
    let junctions = model("specs/schemes/silencers.spec", "Silencers");
    // No junction class: the two three-way nodes are equations of their own.
    assert!(ports.instances.iter().all(|i| !i.class.contains("IEH")));
    let (_, a) = run(&ports, 0.05, "silencers-ports");
    let (_, b) = run(&junctions, 0.05, "silencers-ieh");
    assert_eq!(a.len(), b.len());
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300),
                "{x} against {y}"
            );
        }
    }
}

#[test]
fn flow_ports_close_the_rectifiers_nodes_as_the_junctions_do() {
    // The rectifier's nodes are an algebraic loop that Newton solves to its tolerance (1e-9);
    // the junction classes give the loop other variables to tear, so the two agree to the
    // loop's tolerance, not to the last bit: compared against each column's largest value.
    let ports = model("tests/cases/compose/generator_flow.spec", "GenFlow");
    let junctions = model("specs/schemes/generator.spec", "GeneratorNoInertia");
    let (head_a, a) = run(&ports, 1.0, "generator-ports");
    let (head_b, b) = run(&junctions, 1.0, "generator-ieh");
    assert_eq!(a.len(), b.len());
    let pairs = [
        ("motor.om", "motor.om"),
        ("motor.Q", "motor.Q"),
        ("cyl.pA", "a.p1"),
        ("cyl.pB", "b.p1"),
        ("motor.p1", "p.p3"),
        ("cAP.Q", "cAP.Q"),
        ("cTB.Q", "cTB.Q"),
        ("rA.Q", "rA.Q"),
    ];
    for (x, y) in pairs {
        let i = multipole_tests::column(&head_a, x);
        let j = multipole_tests::column(&head_b, y);
        let scale = b.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
        let worst = a
            .iter()
            .zip(&b)
            .map(|(ra, rb)| (ra[i] - rb[j]).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-5 * scale, "{x}: {worst} against {scale}");
    }
}

#[test]
fn a_composite_flattens_with_its_arguments_modifications_and_shared_parameters() {
    let m = model("tests/cases/model/ok/composition.spec", "Composed");
    let value = |name: &str| m.var(m.var_by_name(name).unwrap()).value.get().unwrap();
    // Arguments read the enclosing class's parameters; the element modified has its own.
    assert_eq!(value("pairs[1].r2.k"), 4e9);
    assert_eq!(value("pairs[2].r2.k"), 6e9);
    assert_eq!(value("pairs[3].r2.k"), 4e9);
    // The subsystem's shared density reaches its resistors, not the one outside it.
    assert_eq!(value("pairs[3].r1.rho"), 860.0);
    assert_eq!(value("side.rho"), 870.0);
    // The static run: the series chain of pairs and the side branch share the source's flow.
    let (plan, diags) = synthesize(
        &m,
        &PlanOptions {
            process: PlanProcess::Static,
            goal: Goal::Process,
        },
    );
    assert!(diags.is_empty(), "{diags:#?}");
    let csv = out_path("composition-static.csv");
    run_static(&m, &plan.unwrap(), &csv).unwrap();
    let (_, rows) = read_csv(&csv);
    let chain = 3e5 / ((2e9 + 4e9) + (2e9 + 6e9) + (2e9 + 4e9));
    let side = 3e5 / 4e9;
    let row = &rows[0];
    for q in &row[..3] {
        assert!((q - chain).abs() <= 1e-12 * chain, "{q} against {chain}");
    }
    assert!((row[3] - side).abs() <= 1e-12 * side);
    assert!((row[4] - (chain + side)).abs() <= 1e-12 * (chain + side));
    insta::assert_snapshot!(flat_text(&m));
}

#[test]
fn a_parameter_that_fixes_an_array_cannot_be_set() {
    let mut m = model("specs/schemes/line200.spec", "Line200");
    assert!(m.var_by_name("line.t[200].p2").is_some());
    let err = m.set("line.n", 100.0).unwrap_err();
    assert!(err.contains("array"), "{err}");
    // The length is not structural: the segments' lengths follow it.
    m.set("line.len", 100.0).unwrap();
}

#[test]
fn an_outer_modification_wins_over_an_inner_one() {
    let text = "
        class T { param k = 1; pole p; p = k; }
        class Two { a: T(k = 2); b: T; b(k = 3); }
        scheme S {
            two: Two;
            two.b(k = 4);
            static { record two.a.p, two.b.p; }
        }
    ";
    let c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let m = &c.models[0];
    let value = |name: &str| m.var(m.var_by_name(name).unwrap()).value.get().unwrap();
    assert_eq!(value("two.a.k"), 2.0);
    assert_eq!(value("two.b.k"), 4.0);
}

/// Modifications of array elements written in loops, inside a class and in the scheme: each
/// element's values worked out by hand from the order of the text (an inner namespace's first,
/// then the outer one's; within one, the later word wins).
#[test]
fn modifications_written_by_loops_apply_in_the_order_of_the_text() {
    let text = "
        class T { param k = 1; param c = 0; pole p; p = k + c; }
        class Line {
            param n = 3;
            t: T[4];
            for i in 1..4 { t[i](k = n * i); }
            t[2](k = 50);
            for i in 3..4 { t[i](c = i); }
        }
        scheme S {
            param a = 2;
            l: Line[2];
            for j in 1..2 { l[j](n = j + 10); }
            l[2].t[4](k = 100);
            for j in 1..2 { for i in 1..2 { l[j].t[i](c = a * j); } }
            w: T[5];
            for i in 1..5 { w[i](k = a + i); }
            w[2..3](k = 7);
            for i in 4..5 { w[i](c = 9); }
            w[5](k = 0);
        }
    ";
    let c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let m = &c.models[0];
    let value = |name: &str| m.var(m.var_by_name(name).unwrap()).value.get().unwrap();
    let values = |names: &[String]| names.iter().map(|n| value(n)).collect::<Vec<f64>>();
    let of = |array: &str, n: usize, member: &str| {
        (1..=n)
            .map(|i| format!("{array}[{i}].{member}"))
            .collect::<Vec<_>>()
    };
    assert_eq!(values(&of("l", 2, "n")), [11.0, 12.0]);
    assert_eq!(values(&of("l[1].t", 4, "k")), [11.0, 50.0, 33.0, 44.0]);
    assert_eq!(values(&of("l[2].t", 4, "k")), [12.0, 50.0, 36.0, 100.0]);
    assert_eq!(values(&of("l[1].t", 4, "c")), [2.0, 2.0, 3.0, 4.0]);
    assert_eq!(values(&of("l[2].t", 4, "c")), [4.0, 4.0, 3.0, 4.0]);
    assert_eq!(values(&of("w", 5, "k")), [3.0, 7.0, 7.0, 6.0, 0.0]);
    assert_eq!(values(&of("w", 5, "c")), [0.0, 0.0, 0.0, 9.0, 9.0]);
}

/// A loop's modifications flatten to the model of the same modifications written out one
/// element at a time.
#[test]
fn a_loop_of_modifications_is_the_modifications_written_out() {
    let n = 200;
    let head = format!(
        "class T {{ param k = 1; param c = 0; pole p; p = k + c; }}\n\
         scheme S {{\n    param a = 2;\n    w: T[{n}];\n    v: T[{n}];\n"
    );
    let mut looped = head.clone();
    looped.push_str(&format!(
        "    for i in 1..{n} {{ w[i](k = a * i); v[i](c = 5); }}\n\
         for i in 1..{n} {{ w[i](c = i + 1); }}\n    v[7](c = 1);\n}}\n"
    ));
    let mut written = head;
    for i in 1..=n {
        written.push_str(&format!("    w[{i}](k = a * {i});\n    v[{i}](c = 5);\n"));
    }
    for i in 1..=n {
        written.push_str(&format!("    w[{i}](c = {i} + 1);\n"));
    }
    written.push_str("    v[7](c = 1);\n}\n");
    let (a, b) = (
        multipole_tests::check_text(&looped),
        multipole_tests::check_text(&written),
    );
    assert!(
        a.diags.is_empty() && b.diags.is_empty(),
        "{:#?}",
        (a.diags, b.diags)
    );
    assert_eq!(flat_text(&a.models[0]), flat_text(&b.models[0]));
    let m = &a.models[0];
    let value = |name: &str| m.var(m.var_by_name(name).unwrap()).value.get().unwrap();
    assert_eq!(value("w[150].k"), 300.0);
    assert_eq!(value("w[150].c"), 151.0);
    assert_eq!((value("v[7].c"), value("v[8].c")), (1.0, 5.0));
}

#[test]
fn an_array_inside_two_subsystems_is_the_flat_chain() {
    let nested = multipole_tests::check_text(&multipole_tests::generate::cell_chain(50, true));
    let flat = multipole_tests::check_text(&multipole_tests::generate::cell_chain(50, false));
    assert!(nested.diags.is_empty(), "{:#?}", nested.diags);
    assert!(flat.diags.is_empty(), "{:#?}", flat.diags);
    let (n, f) = (&nested.models[0], &flat.models[0]);
    // The subsystems add two instances (`o`, `o.inner`) and `o.inner.n`; the rest is the same.
    assert_eq!(n.instances.len(), f.instances.len() + 2);
    assert_eq!(n.vars.len(), f.vars.len() + 1);
    let text = flat_text(n).replace("o.inner.c[", "c[");
    let diff: Vec<String> = unmatched(&text, &indexed(&flat_text(f), "c"))
        .into_iter()
        .filter(|l| {
            !l.contains(": Outer") && !l.contains(": Inner") && !l.contains("o.inner.n param")
        })
        .collect();
    assert!(diff.is_empty(), "{diff:#?}");
    let (_, a) = run(n, 0.01, "cells-nested");
    let (_, b) = run(f, 0.01, "cells-flat");
    assert_eq!(a, b);
}

#[test]
fn a_scenario_replaces_modifies_adds_and_amends() {
    let base = model("tests/cases/model/ok/scheme_extends.spec", "Base");
    let m = model("tests/cases/model/ok/scheme_extends.spec", "Scenario");
    let value =
        |m: &FlatModel, name: &str| m.var(m.var_by_name(name).unwrap()).value.get().unwrap();
    // The scheme parameter given again replaces the base's; the instance reading it follows.
    assert_eq!(value(&m, "high.p0"), 2e5);
    assert_eq!(value(&base, "high.p0"), 3e5);
    assert_eq!(value(&m, "low.p0"), 1e4);
    // `r` is another class in the scenario, connected as in the base.
    assert!(m.var_by_name("r.K").is_some() && m.var_by_name("r.R").is_none());
    assert_eq!(m.bindings.len(), base.bindings.len() + 2);
    // The amended process: the sweep replaced, the records added to.
    let st = m.static_process.as_ref().unwrap();
    assert_eq!(st.sweeps.len(), 1);
    assert_eq!(st.sweeps[0].values.len(), 3);
    assert_eq!(st.records.len(), 2);
    insta::assert_snapshot!(flat_text(&m));
}

#[test]
fn a_cycle_of_composition_is_named_class_by_class() {
    let c = multipole_tests::check_text(
        "class A { pole p; b: B; }\nclass B { pole p; c: C; }\nclass C { pole p; a: A; }\nclass D { pole p; d: D; }\nscheme S { x: B; }\n",
    );
    let notes: Vec<&String> = c
        .diags
        .iter()
        .filter(|d| d.code.as_str() == "E0119")
        .flat_map(|d| &d.notes)
        .collect();
    assert!(
        notes.iter().any(|n| *n == "the cycle: A -> B -> C -> A"),
        "{notes:?}"
    );
    assert!(notes.iter().any(|n| *n == "the cycle: D -> D"), "{notes:?}");
}
