//! The meaning the model gives to declarations, checked on small texts against values worked out
//! by hand.

use multipole_model::{FlatModel, RelKind, VarId, VarKind};
use multipole_tests::check_text;

fn model(text: &str) -> FlatModel {
    let mut c = check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    assert_eq!(c.models.len(), 1);
    c.models.remove(0)
}

fn value(m: &FlatModel, name: &str) -> Option<f64> {
    m.var(m.var_by_name(name).unwrap_or_else(|| panic!("no {name}")))
        .value
        .get()
}

#[test]
fn parameters_follow_overrides_in_dependency_order() {
    let m = model(
        "class A { param b = a * 2; param a = 3; param c = b + a; pole p; p = c; }
         scheme S { x: A; y: A(a = 10); z: A(b = 1); }",
    );
    assert_eq!(value(&m, "x.c"), Some(9.0));
    assert_eq!(value(&m, "y.b"), Some(20.0));
    assert_eq!(value(&m, "y.c"), Some(30.0));
    // An overridden parameter is a constant; the ones defined from it keep their definition.
    assert_eq!(value(&m, "z.c"), Some(4.0));
    assert!(m.definition(m.var_by_name("z.b").unwrap()).is_none());
    assert!(m.definition(m.var_by_name("z.c").unwrap()).is_some());
    // The walk over every variable finds what the search for each finds.
    let walked: Vec<_> = m.definition_of_each().collect();
    assert_eq!(walked.len(), m.vars.len());
    for (i, d) in walked.into_iter().enumerate() {
        assert_eq!(
            d,
            m.definition(multipole_model::VarId(i as u32)),
            "{}",
            m.var_name(VarId(i as u32))
        );
    }
    assert!(m.definitions.len() >= 2, "{:?}", m.definitions);
}

#[test]
fn states_start_at_zero_unless_given() {
    let m = model(
        "class V { param k = 2; state p = k * 5; state q; der p = -p; der q = 1; }
         scheme S { a: V; b: V(p = 1, q = 4); }",
    );
    assert_eq!(value(&m, "a.p"), Some(10.0));
    assert_eq!(value(&m, "a.q"), Some(0.0));
    assert_eq!(value(&m, "b.p"), Some(1.0));
    assert_eq!(value(&m, "b.q"), Some(4.0));
    assert_eq!(m.states.len(), 4);
}

#[test]
fn diamond_inheritance_keeps_one_member() {
    let m = model(
        "class Base { param k = 1; pole p; }
         class L extends Base { var l = k; }
         class R extends Base { var r = 2 * k; }
         class D extends L, R { p = l + r; }
         scheme S { d: D(k = 5); }",
    );
    let names: Vec<_> = m.var_names().collect();
    assert_eq!(names, ["d.k", "d.p", "d.l", "d.r"]);
    assert_eq!(m.relations.len(), 3);
}

/// A base reached through two bases gives its equations, states and splits once (the pump
/// `PumpDyn extends PumpBase, LossFlow`, both on `Displacement`, had its equations twice).
#[test]
fn diamond_inheritance_keeps_one_copy_of_the_bases_relations() {
    let m = model(
        "class Base { pole p; pole q; var d; state s = 1; split pe = p start 2; d = p - q; der s = -s; }
         class L extends Base { var l = d; }
         class R extends Base { var r = 2 * d; }
         class D extends L, R { p = l + r + 1; q = 1; }
         scheme S { d: D; }",
    );
    let equations = m
        .relations
        .iter()
        .filter(|r| matches!(r.kind.shape().0, RelKind::Equation { .. }))
        .count();
    // `d = p - q`, `p = l + r + 1`, `q = 1`, and the definitions of `l` and `r`.
    assert_eq!(equations, 5, "{:#?}", m.relations);
    assert_eq!(m.states.len(), 1);
    assert_eq!(m.splits.len(), 1);
}

#[test]
fn instances_are_contiguous_and_relations_are_shifted() {
    let m = model(
        "class R { param g = 1; pole a; pole b; a = g * b; }
         class Src { pole o; o = 3; }
         scheme S { s: Src; r1: R; r2: R(g = 2); connect s.o = r1.b; connect r1.a = r2.b; }",
    );
    assert_eq!(m.vars.len(), 7);
    assert_eq!(m.var_name(VarId(4)), "r2.g");
    let RelKind::Equation { rhs, .. } = &*m.relations[2].kind.get() else {
        panic!()
    };
    let mut seen = Vec::new();
    rhs.visit_vars(&mut |v| seen.push(m.var_name(v)));
    assert_eq!(seen, ["r2.g", "r2.b"]);
    assert_eq!(m.bindings.len(), 2);
    assert_eq!(m.var_name(m.bindings[1].a), "r1.a");
}

#[test]
fn sweeps_are_evenly_spaced_and_nested_in_order() {
    let m = model(
        "class A { param x = 0; input u = 1; pole y; y = x + u; }
         scheme S { a: A; static { sweep a.x from -1 to 1 points 5; sweep a.u over [2, 3]; record a.y; } }",
    );
    let st = m.static_process.unwrap();
    assert_eq!(st.sweeps[0].values, [-1.0, -0.5, 0.0, 0.5, 1.0]);
    assert_eq!(st.sweeps[1].values, [2.0, 3.0]);
    assert_eq!(m.vars[1].kind(), VarKind::Input);
}

#[test]
fn relation_blocks_list_the_parameters_they_read_as_inputs() {
    let m = model(
        "class A { param k = 2; pole x; pole y; x = 3; rel y from (x) { y = k * x; } }
         scheme S { a: A; }",
    );
    let RelKind::Directed { inputs, .. } = &*m.relations[1].kind.get() else {
        panic!()
    };
    let names: Vec<_> = inputs.iter().map(|v| m.var_name(*v)).collect();
    assert_eq!(names, ["a.x", "a.k"]);
}

#[test]
fn expressions_evaluate_as_documented() {
    use multipole_model::eval;
    let m = model(
        "class A { pole y; y = -2^2 + 2^3^2 / 512 + interp(1.5, [1, 2], [10, 20]) + signv(0.5e-7, 1e-7) + (if 1 < 2 && !(3 > 4) then 100 else 0); }
         scheme S { a: A; }",
    );
    let RelKind::Equation { rhs, .. } = &*m.relations[0].kind.get() else {
        panic!()
    };
    // -4 + 1 + 15 + 0.5 + 100
    assert_eq!(eval(rhs, &|_| f64::NAN, &[]), 112.5);
}

/// A deep inheritance chain keeps every member, in order, with its value: the last class of
/// 2,000 has p0 .. p1999 and x, and p1999 = 2000 (each defined as the one before plus one).
#[test]
fn a_deep_inheritance_chain_keeps_every_member() {
    let text = multipole_tests::generate::inheritance_chain(2000);
    let mut c = multipole_tests::check_text(&text);
    assert!(c.diags.is_empty(), "{:?}", &c.diags[..c.diags.len().min(3)]);
    let model = c.models.remove(0);
    // The scheme's pseudo instance has no variables here: c.* are all.
    let names: Vec<_> = model.var_names().collect();
    assert_eq!(names.len(), 2001);
    assert_eq!(names[0], "c.p0");
    assert_eq!(names[1], "c.x");
    assert_eq!(names[2000], "c.p1999");
    let last = model.var_by_name("c.p1999").unwrap();
    assert_eq!(model.vars[last.index()].value.get(), Some(2000.0));
}

#[test]
fn only_a_pair_bound_twice_is_a_repeated_connection() {
    // A ring of connections (a = b, b = c, c = a) joins what is already joined without repeating
    // a pair; `b.p = a.p` and the pair `c.p = b.p` inside a three-end connection repeat one.
    let text = "class B { pole p: Pa; } class P { pole p: Pa; p = 1; }
scheme S {
    a: B; b: B; c: B; d: P;
    connect a.p = b.p;
    connect b.p = c.p;
    connect c.p = a.p;
    connect b.p = a.p;
    connect d.p = c.p = b.p;
}";
    let c = check_text(text);
    let repeats: Vec<(usize, &str)> = c
        .diags
        .iter()
        .map(|d| {
            assert_eq!(d.code, multipole_syntax::Code::DuplicateConnection, "{d:?}");
            let line = text[..d.primary.start as usize].matches('\n').count() + 1;
            (line, &text[d.primary.range()])
        })
        .collect();
    assert_eq!(repeats, vec![(7, "a.p"), (8, "b.p")]);
    let m = &c.models[0];
    // Each repeat is dropped; the ring's closing binding stays.
    assert_eq!(m.bindings.len(), 4);
    let line_of =
        |b: &multipole_model::Binding| text[..b.span.start as usize].matches('\n').count() + 1;
    let lines: Vec<usize> = m.bindings.iter().map(line_of).collect();
    assert_eq!(lines, vec![4, 5, 6, 8]);
}

#[test]
fn a_class_declares_its_members_once_for_all_its_instances() {
    let m = model(
        "class A { param k: Pa = 1; pole p: Pa; p = k; }
         class B { param g = 2; pole q: m3/s; q = g; }
         class Line { a: A; b: B; }
         scheme S { param t: Pa = 4; a1: A; bb: B; a11: A(k = t); line: Line; }",
    );
    let names: Vec<_> = m.var_names().collect();
    assert_eq!(
        names,
        [
            "t", "a1.k", "a1.p", "bb.g", "bb.q", "a11.k", "a11.p", "line.a.k", "line.a.p",
            "line.b.g", "line.b.q"
        ]
    );
    // One member each for the scheme's parameter, A's two and B's two, whatever the instances.
    assert_eq!(m.members.len(), 5, "{:#?}", m.members);
    let a1 = m.var_by_name("a1.k").unwrap();
    let a11 = m.var_by_name("a11.k").unwrap();
    let deep = m.var_by_name("line.a.k").unwrap();
    assert_eq!(m.var(a1).member(), m.var(a11).member());
    assert_eq!(m.var(a1).member(), m.var(deep).member());
    assert_eq!(m.var_unit(a1).map(|u| &**u), Some("Pa"));
    assert_eq!(m.var_unit(m.var_by_name("bb.g").unwrap()), None);
    assert_eq!(m.var_span(a1), m.var_span(deep));
    // Each instance keeps its own value.
    assert_eq!(value(&m, "a1.k"), Some(1.0));
    assert_eq!(value(&m, "a11.k"), Some(4.0));
    // Every name finds its variable, and nothing near one finds any.
    for (i, n) in names.iter().enumerate() {
        assert_eq!(m.var_by_name(n), Some(VarId(i as u32)), "{n}");
        assert_eq!(m.view(VarId(i as u32)).name, *n);
    }
    for near in [
        "a1k", "a1xk", "a1.kk", "a1.", ".k", "a11", "a1..k", "line.ak", "line.a", "tt", "",
    ] {
        assert_eq!(m.var_by_name(near), None, "{near}");
    }
    // A parameter defined by others: one tree for the class's instances, each read over its
    // own variables.
    let m2 = model(
        "class A { param k = 1; param k2 = 2 * k + 1; pole p; p = k2; }
         scheme S { x: A; y: A(k = 3); z: A; }",
    );
    let (dx, dz) = (
        m2.definition(m2.var_by_name("x.k2").unwrap()).unwrap(),
        m2.definition(m2.var_by_name("z.k2").unwrap()).unwrap(),
    );
    assert!(std::ptr::eq(dx.shape().0, dz.shape().0));
    assert_ne!(dx.shape().1, dz.shape().1);
    let mut read = vec![];
    dz.visit_vars(&mut |v| read.push(m2.var_name(v)));
    assert_eq!(read, ["z.k"]);
    assert_eq!(value(&m2, "y.k2"), Some(7.0));
    // The model's text still writes each variable out in full.
    let text = ron::to_string(&m).unwrap();
    assert!(text.contains("name:\"line.a.k\""), "{text}");
    let back: FlatModel = ron::from_str(&text).unwrap();
    assert_eq!(back.var_names().collect::<Vec<_>>(), names);
    assert_eq!(back, m);
}

/// The text as written, and with each connection inside a loop of one turn (`for i in 1..1`),
/// which the flattener resolves the general way, once the instances are placed: a scheme's
/// connection of two ends `instance.member` is found among its instances before they are placed
/// (`Pending::Pair`), and must bind as that does, report the same mistakes and leave out the
/// same ends.
fn connected_both_ways(
    classes: &str,
    instances: &str,
    connects: &[&str],
    after: &str,
) -> [String; 2] {
    let direct: String = connects.iter().map(|c| format!("    {c}\n")).collect();
    let looped: String = connects
        .iter()
        .map(|c| format!("    for i in 1..1 {{ {c} }}\n"))
        .collect();
    [direct, looped].map(|body| format!("{classes}\nscheme S {{\n{instances}\n{body}{after}\n}}\n"))
}

/// The bindings [`bound_and_reported`] found, each as `a = b`, in order.
fn bound_of(r: &(Vec<(String, String)>, Vec<String>)) -> Vec<String> {
    r.0.iter().map(|(a, b)| format!("{a} = {b}")).collect()
}

/// The codes of what [`bound_and_reported`] reports, in order.
fn codes_of(r: &(Vec<(String, String)>, Vec<String>)) -> Vec<&str> {
    r.1.iter().filter_map(|d| d.split(' ').next()).collect()
}

/// What a text flattens to, for comparing two texts: each binding by its ends' names, and each
/// diagnostic by its code, its message and the text under its caret.
fn bound_and_reported(text: &str) -> (Vec<(String, String)>, Vec<String>) {
    let c = check_text(text);
    let bindings = c
        .models
        .iter()
        .flat_map(|m| {
            m.bindings
                .iter()
                .map(|b| (m.var_name(b.a).to_string(), m.var_name(b.b).to_string()))
        })
        .collect();
    let diags = c
        .diags
        .iter()
        .map(|d| {
            let at = &text[d.primary.start as usize..d.primary.end as usize];
            format!("{:?} {} at `{at}`", d.code, d.message)
        })
        .collect();
    (bindings, diags)
}

#[test]
fn a_connection_found_before_its_instances_are_placed_binds_as_one_found_after() {
    let classes = "
class R { param k = 1; pole p1; pole p2; pole Q; Q = (p1 - p2) / k; port a = (p1, flow Q); port b = (p2, flow -Q); }
class V { pole p; pole Qa; pole Qb; state x = 0; der x = Qa - Qb; p = x; }";
    // Poles, flows (nodes of a flow and its partner), ports, one instance declared after the
    // connections that name it.
    let ok = connected_both_ways(
        classes,
        "r1: R; r2: R; v: V; w: V;",
        &[
            "connect r1.p2 = v.p;",
            "connect v.p = r2.p1;",
            "connect r1.Q = v.Qa;",
            "connect r2.Q = v.Qb;",
            "connect r2.b = r3.a;",
            "connect w.p = r3.p2;",
            "connect w.Qa = r3.Q;",
            "connect w.Qb = r1.Q;",
        ],
        "    r3: R;",
    );
    let (direct, looped) = (bound_and_reported(&ok[0]), bound_and_reported(&ok[1]));
    assert!(
        !direct.1.iter().any(|d| d.starts_with('E')),
        "{:#?}",
        direct.1
    );
    assert_eq!(direct.0.len(), 9, "{:#?}", direct.0);
    assert_eq!(direct, looped);
    // Of two instances of one name the first is meant, also where the second is declared just
    // after the instance the connection names before it (the flattener tries the instances
    // declared beside those named last before its table of names).
    let dup = connected_both_ways(
        classes,
        "a: R; b: R; a: V;",
        &["connect b.p1 = a.Qa;", "connect b.p2 = a.p1;"],
        "",
    );
    let (direct, looped) = (bound_and_reported(&dup[0]), bound_and_reported(&dup[1]));
    assert!(
        direct.1.join("\n").contains("UnknownMember `a` (R)"),
        "{direct:#?}"
    );
    assert_eq!(direct, looped);
    // A member that is a parameter, one that does not exist, an instance that does not, one
    // whose class has errors (left out, reported at its class), one declared twice (the first
    // is meant), an array named without an index, and a pole connected to itself.
    let with_bad = format!("{classes}\nclass Bad {{ pole p; p = nosuch; }}");
    let bad = connected_both_ways(
        &with_bad,
        "r1: R; r2: R; v: V; x: Bad; v: R; t: R[2];",
        &[
            "connect r1.k = v.p;",
            "connect r1.nope = v.p;",
            "connect zz.p = v.p;",
            "connect r2.p1 = x.p;",
            "connect v.Qa = r2.p2;",
            "connect t.p1 = r1.p1;",
            "connect t[1].p1 = r1.p2;",
            "connect r2.p2 = r2.p2;",
        ],
        "",
    );
    let (direct, looped) = (bound_and_reported(&bad[0]), bound_and_reported(&bad[1]));
    let codes = |r: &(Vec<(String, String)>, Vec<String>)| r.1.join("\n");
    for code in [
        "NotAPole",
        "UnknownMember",
        "UnknownInstance",
        "UnknownName",
        "DuplicateInstance",
        "BadIndex",
        "SelfConnection",
    ] {
        assert!(
            codes(&direct).contains(code),
            "{code} in {}",
            codes(&direct)
        );
    }
    assert_eq!(direct, looped);
    // Every connection of two plain ends, so that each is written where its binding will be
    // before the instances are placed (none is left for after): the bindings made inside a
    // subsystem come before the scheme's own, in the order written; the mistakes among them are
    // reported once the instances are placed, in the order written, and their bindings left out.
    let classes = format!("{classes}\nclass Two {{ r: R; s: R; connect r.p2 = s.p1; }}");
    let pairs = [
        "connect r1.p2 = v.p;",
        "connect v.Qa = r2.p1;",
        "connect r2.Q = v.Qb;",
        "connect v.x = r1.Q;",
    ];
    let both = |connects: &[&str]| {
        connected_both_ways(&classes, "tw: Two; r1: R; r2: R; v: V;", connects, "")
            .map(|text| bound_and_reported(&text))
    };
    let [direct, looped] = both(&pairs);
    assert_eq!(
        bound_of(&direct),
        [
            "tw.r.p2 = tw.s.p1",
            "r1.p2 = v.p",
            "v.Qa = r2.p1",
            "r2.Q = v.Qb",
            "v.x = r1.Q"
        ],
        "{direct:#?}"
    );
    assert_eq!(direct, looped);
    let mistaken = [
        "connect r1.p2 = v.p;",
        "connect r1.k = v.p;",
        "connect r2.p2 = r2.p2;",
        "connect v.x = r2.k;",
    ];
    let [direct, looped] = both(&mistaken);
    assert_eq!(
        codes_of(&direct),
        ["NotAPole", "SelfConnection", "NotAPole"],
        "{direct:#?}"
    );
    assert_eq!(direct, looped);
    // Connections of three ends and more among the pairs, each written as one group: each end
    // is bound to the next, and an end left out (no pole, an end the connection has already,
    // an instance not placed) joins its neighbours, as when the connection waits as written.
    let classes = format!("{classes}\nclass Bad {{ pole p; p = nosuch; }}");
    let groups = |connects: &[&str]| {
        connected_both_ways(
            &classes,
            "tw: Two; r1: R; r2: R; v: V; w: V; x: Bad;",
            connects,
            "",
        )
        .map(|text| bound_and_reported(&text))
    };
    let [direct, looped] = groups(&[
        "connect r1.p2 = v.p = r2.p1;",
        "connect r1.Q = v.Qa;",
        "connect r2.Q = v.Qb = w.Qa = w.Qb;",
        "connect w.p = r2.p2;",
    ]);
    assert_eq!(
        bound_of(&direct),
        [
            "tw.r.p2 = tw.s.p1",
            "r1.p2 = v.p",
            "v.p = r2.p1",
            "r1.Q = v.Qa",
            "r2.Q = v.Qb",
            "v.Qb = w.Qa",
            "w.Qa = w.Qb",
            "w.p = r2.p2"
        ],
        "{direct:#?}"
    );
    assert_eq!(direct, looped);
    let [direct, looped] = groups(&[
        "connect r1.p2 = r1.k = v.p;",
        "connect r2.p1 = v.Qa = r2.p1;",
        "connect v.x = x.p = w.p;",
        "connect w.Qa = w.Qb = r1.k = r2.Q;",
    ]);
    // A model with errors has no bindings to show: the mistakes, in the order written (the
    // instance not placed reported at its class, once).
    assert_eq!(
        codes_of(&direct),
        ["UnknownName", "NotAPole", "SelfConnection", "NotAPole"],
        "{direct:#?}"
    );
    assert_eq!(direct, looped);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(96))]

    /// Random connections of two to five ends, now and then a mistake among them (a parameter,
    /// an unknown member or instance, an instance whose class has errors, an array's element,
    /// an end repeated), with a loop among them or not: written as they are (found before the
    /// instances are placed, and written where their bindings will be while they can be) and
    /// each inside a one-turn loop (resolved as written once the instances are placed), they
    /// bind and report the same.
    #[test]
    fn random_connections_bind_as_they_would_once_the_instances_are_placed(
        connects in proptest::collection::vec(
            proptest::collection::vec(0usize..30, 2..=5),
            1..12,
        ),
        with_loop in proptest::prelude::any::<bool>(),
        bad_class in proptest::prelude::any::<bool>(),
    ) {
        let classes = "
class R { param k = 1; pole p1; pole p2; pole Q; Q = (p1 - p2) / k; }
class V { pole p; pole Qa; pole Qb; state x = 0; der x = Qa - Qb; p = x; }
class Two { r: R; s: R; connect r.p2 = s.p1; }
class Bad { pole p; p = nosuch; }";
        let mut ends: Vec<String> = Vec::new();
        for i in ["r1", "r2", "r3"] {
            ends.extend(["p1", "p2", "Q"].map(|m| format!("{i}.{m}")));
        }
        for i in ["v", "w"] {
            ends.extend(["p", "Qa", "Qb", "x"].map(|m| format!("{i}.{m}")));
        }
        ends.extend(["tw.r.p1", "tw.s.p2", "r1.k", "r2.nope", "zz.p", "x.p", "t[1].p1"].map(String::from));
        // The first 17 are poles of the scheme's own instances, the next two of a subsystem's,
        // the last five mistakes; past the 17, only every third number takes its own end (the
        // others one of the 17), so that most ends are poles.
        let text: Vec<String> = connects
            .iter()
            .map(|c| {
                let names: Vec<&str> = c
                    .iter()
                    .map(|&k| match k {
                        k if k < ends.len() && (k < 17 || k % 3 == 0) => ends[k].as_str(),
                        k => ends[k % 17].as_str(),
                    })
                    .collect();
                format!("connect {};", names.join(" = "))
            })
            .collect();
        let mut connects: Vec<&str> = text.iter().map(String::as_str).collect();
        if with_loop {
            connects.insert(connects.len() / 2, "for i in 1..2 { connect t[i].p2 = r3.p2; }");
        }
        let instances = match bad_class {
            true => "tw: Two; r1: R; r2: R; r3: R; v: V; w: V; t: R[2]; x: Bad;",
            false => "tw: Two; r1: R; r2: R; r3: R; v: V; w: V; t: R[2];",
        };
        let [direct, looped] = connected_both_ways(classes, instances, &connects, "")
            .map(|text| bound_and_reported(&text));
        proptest::prop_assert_eq!(direct, looped);
    }
}

/// Paths through elements of arrays, an array inside each element of another among them: each
/// end binds the instance its path names (through the last element, or through an element to
/// an instance inside it), written directly, in a loop, and three ends a connection; an index
/// out of range, and one on a single instance, are reported where they are written.
#[test]
fn paths_through_elements_bind_the_instances_they_name() {
    let classes = "
class R { param k = 1; pole p1; pole p2; pole Q; Q = (p1 - p2) / k; }
class Bank { l: R[3]; t: R; }";
    let scheme = |connects: &str| {
        format!("{classes}\nscheme S {{\n    b: Bank[2];\n    r: R[2];\n{connects}\n}}\n")
    };
    let ok = bound_and_reported(&scheme(
        "    connect b[2].l[3].p1 = b[1].t.p2;
    for i in 1..2 { connect r[i].p2 = b[i].l[i + 1].p1; }
    connect b[1].t.p1 = r[1].p1 = b[2].l[1].p2;",
    ));
    assert_eq!(
        bound_of(&ok),
        [
            "b[2].l[3].p1 = b[1].t.p2",
            "r[1].p2 = b[1].l[2].p1",
            "r[2].p2 = b[2].l[3].p1",
            "b[1].t.p1 = r[1].p1",
            "r[1].p1 = b[2].l[1].p2",
        ],
        "{ok:#?}"
    );
    let mistaken = bound_and_reported(&scheme(
        "    connect b[1].l[4].p1 = r[1].p1;
    connect b[1].t[1].p1 = r[2].p1;",
    ));
    assert_eq!(
        mistaken.1,
        [
            "BadIndex index 4 is out of range at `b[1].l[4].p1`",
            "BadIndex `t` is not an array at `t`",
        ],
        "{mistaken:#?}"
    );
}
