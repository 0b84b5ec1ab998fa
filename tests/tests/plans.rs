//! Plans of the planner's cases: RON and text snapshots (so a change of the planner shows in
//! review), and the values a plan computes against closed forms worked out by hand.

use multipole_model::VarId;
use multipole_plan::{Plan, Step, TearOrigin};
use multipole_tests::eval::run_plan;
use multipole_tests::{check_with_library, plan_ron, repo_root, spec_files};

fn planned(case: &str) -> (multipole_model::FlatModel, Plan) {
    let path = repo_root().join("tests/cases/plan/ok").join(case);
    let mut c = check_with_library(&path);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    assert_eq!(c.plans.len(), 1, "one process");
    (c.models.remove(0), c.plans.remove(0))
}

fn value(model: &multipole_model::FlatModel, x: &[f64], name: &str) -> f64 {
    x[model
        .var_by_name(name)
        .unwrap_or_else(|| panic!("no {name}"))
        .index()]
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn snapshots_of_every_planner_case() {
    for path in spec_files(&repo_root().join("tests/cases/plan/ok")) {
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let (model, plan) = planned(&format!("{name}.spec"));
        insta::assert_snapshot!(format!("{name}_text"), plan.text(&model));
        insta::assert_snapshot!(format!("{name}_ron"), plan_ron(&plan));
    }
}

#[test]
fn chain_is_explicit_and_exact() {
    let (m, plan) = planned("chain.spec");
    assert!(plan.blocks().is_empty());
    let x = run_plan(&m, &plan).unwrap();
    // R = dpn / Qn: r1 1e9, r2 3e9; Q = 2e-4.
    assert!(close(value(&m, &x, "r1.p1"), 2e-4 * 4e9, 1e-12));
    assert!(close(value(&m, &x, "r2.p1"), 2e-4 * 3e9, 1e-12));
}

#[test]
fn split_loop_is_torn_at_the_declared_split_and_solves_the_series() {
    let (m, plan) = planned("split_loop.spec");
    let blocks = plan.blocks();
    assert_eq!(blocks.len(), 1);
    assert_eq!(blocks[0].tears.len(), 1);
    assert_eq!(blocks[0].tears[0].origin, TearOrigin::Split);
    let x = run_plan(&m, &plan).unwrap();
    // Series resistors: Q = p0 / (R1 + R2), the middle pressure Q * R2.
    assert!(close(value(&m, &x, "r1.Q"), 3e5 / 3e9, 1e-9));
    assert!(close(value(&m, &x, "r1.p2"), 2e5, 1e-9));
}

#[test]
fn the_same_loop_without_splits_is_torn_automatically_with_one_tear() {
    let (m, plan) = planned("auto_tear.spec");
    let blocks = plan.blocks();
    assert_eq!(blocks.len(), 1);
    assert_eq!(blocks[0].tears.len(), 1);
    assert_eq!(blocks[0].tears[0].origin, TearOrigin::Auto);
    let x = run_plan(&m, &plan).unwrap();
    assert!(close(value(&m, &x, "r1.Q"), 1e-4, 1e-9));
    assert!(close(value(&m, &x, "r2.p1"), 2e5, 1e-9));
}

/// The plan's first top-level loop block.
fn first_block(plan: &Plan) -> &multipole_plan::Block {
    plan.steps
        .iter()
        .find_map(|s| match s {
            Step::Block(b) => Some(b),
            _ => None,
        })
        .expect("a loop block")
}

/// The orifice and mean-pressure resistor of the two-loop cases, against a bisection.
fn matches_the_bisection(m: &multipole_model::FlatModel, plan: &Plan) {
    let x = run_plan(m, plan).unwrap();
    // Independently: p1(Q) = R0 Q / (1 - R0 k Q / 2) and Q = sqrt((p0 - p1) / K); bisection on Q.
    let (p0, k_o, r0, k) = (3e5, 1e13, 1e9, 1e-7);
    let p1 = |q: f64| r0 * q / (1.0 - r0 * k * q / 2.0);
    let f = |q: f64| p0 - k_o * q * q - p1(q);
    let (mut lo, mut hi) = (0.0, 1.5e-4);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    assert!(
        close(value(m, &x, "r.Q"), lo, 1e-9),
        "{} vs {lo}",
        value(m, &x, "r.Q")
    );
    assert!(close(value(m, &x, "r.p1"), p1(lo), 1e-8));
}

#[test]
fn nested_loops_nest_and_match_a_bisection() {
    let (m, plan) = planned("nested_loops.spec");
    let outer = first_block(&plan);
    assert_eq!(outer.tears[0].origin, TearOrigin::Split);
    assert!(
        outer.steps.iter().any(|s| matches!(s, Step::Block(_))),
        "no inner block"
    );
    matches_the_bisection(&m, &plan);
}

#[test]
fn with_newton_a_split_and_an_auto_tear_share_one_block_and_match_a_bisection() {
    let (m, plan) = planned("split_and_auto_newton.spec");
    let outer = first_block(&plan);
    let origins: Vec<TearOrigin> = outer.tears.iter().map(|t| t.origin).collect();
    assert!(origins.contains(&TearOrigin::Split), "{origins:?}");
    assert!(origins.contains(&TearOrigin::Auto), "{origins:?}");
    assert!(
        !outer.steps.iter().any(|s| matches!(s, Step::Block(_))),
        "an inner block"
    );
    matches_the_bisection(&m, &plan);
}

#[test]
fn loops_sharing_a_variable_need_one_tear() {
    let (m, plan) = planned("shared_loops.spec");
    let blocks = plan.blocks();
    assert_eq!(blocks.len(), 1);
    assert_eq!(blocks[0].tears.len(), 1);
    assert_eq!(plan.name(blocks[0].tears[0].var), "s.y");
    let x = run_plan(&m, &plan).unwrap();
    // y = 0.25 (0.5 y + 1) + 0.25 (0.5 y + 2)  =>  y = 1, x = 1.5, z = 2.5.
    assert!(close(value(&m, &x, "s.y"), 1.0, 1e-12));
    assert!(close(value(&m, &x, "s.x"), 1.5, 1e-12));
    assert!(close(value(&m, &x, "s.z"), 2.5, 1e-12));
}

#[test]
fn goal_pruning_drops_what_the_goal_does_not_need() {
    let (m, plan) = planned("goal_pruning.spec");
    let full = plan.text(&m);
    let text = full.split("steps:").nth(1).unwrap();
    assert!(text.contains("r.Q :="), "{text}");
    assert!(!text.contains("r2."), "{text}");
    assert!(!text.contains("pump."), "{text}");
}

#[test]
fn an_orifice_solved_for_its_outlet_pressure_gives_back_its_flow() {
    let (m, plan) = planned("inverted.spec");
    let Step::Assign(a) = plan.steps.last().unwrap() else {
        panic!()
    };
    assert!(a.inverted && !a.branches.is_empty());
    let x = run_plan(&m, &plan).unwrap();
    let (mu, d, rho) = (0.7, 1e-3, 870.0);
    let area = std::f64::consts::PI * d * d / 4.0;
    let (p1, p2) = (value(&m, &x, "o.p1"), value(&m, &x, "o.p2"));
    let q = mu * area * (2.0 * (p1 - p2) / rho).sqrt();
    assert!(close(q, 1e-5, 1e-12), "{q}");
}

#[test]
fn the_example_schemes_plan_and_verify() {
    for path in spec_files(&repo_root().join("specs/schemes")) {
        let c = check_with_library(&path);
        assert!(c.diags.is_empty(), "{}: {:#?}", path.display(), c.diags);
        assert!(!c.plans.is_empty());
    }
}

#[test]
fn generated_chains_plan_with_a_block_every_fifth_joint() {
    let text = multipole_tests::generate::resistor_volume_chain(60);
    let c = multipole_tests::check_text(&text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let plan = &c.plans[0];
    let blocks = plan.blocks();
    assert!(!blocks.is_empty());
    assert!(blocks.iter().all(|b| b.tears.len() == 1));
    // Every state has its derivative.
    assert_eq!(plan.derivatives.len(), c.models[0].states.len());
}

#[test]
fn schemes_that_fail_the_same_way_get_the_same_message() {
    let class = "class ResL { param R: Pa*s/m3 = 1e9; pole p1: Pa; pole p2: Pa; pole Q: m3/s; p1 - p2 = R * Q; }
                 class Source { param p0: Pa = 1e5; pole p: Pa; p = p0; }";
    let a = multipole_tests::check_text(&format!(
        "{class} scheme A {{ s: Source; r: ResL; connect s.p = r.p1; static {{ record r.Q; }} }}"
    ));
    let b = multipole_tests::check_text(&format!(
        "{class} scheme B {{ extra: Source; s: Source(p0 = 3e5); r: ResL; connect s.p = r.p1; static {{ record r.Q; }} }}"
    ));
    let msgs = |c: &multipole_tests::Checked| -> Vec<String> {
        c.diags.iter().map(|d| d.message.clone()).collect()
    };
    assert_eq!(msgs(&a), ["`r.Q` cannot be computed"]);
    assert_eq!(msgs(&a), msgs(&b));
    assert_eq!(a.diags[0].notes, b.diags[0].notes);
}

/// The machine pairs a block's residuals with its tears by position: `verify` refuses a block
/// whose residuals are in another order, or one short.
#[test]
fn verify_checks_that_residuals_pair_with_tears_by_position() {
    let (_, plan) = planned("split_and_auto_newton.spec");
    assert!(multipole_plan::verify(&plan).is_ok());
    let index = plan
        .steps
        .iter()
        .position(|s| matches!(s, Step::Block(b) if b.tears.len() >= 2))
        .expect("a block of two tears");
    let mut swapped = plan.clone();
    if let Step::Block(b) = &mut swapped.steps[index] {
        b.residuals.swap(0, 1);
    }
    let problems = multipole_plan::verify(&swapped).unwrap_err();
    assert!(
        problems
            .iter()
            .any(|p| p.contains("not in the order of the tears")),
        "{problems:?}"
    );
    let mut short = plan.clone();
    if let Step::Block(b) = &mut short.steps[index] {
        b.residuals.pop();
    }
    assert!(multipole_plan::verify(&short).is_err());
}

/// `verify` finds each kind of violation: a step that reads what a later step computes, a
/// variable computed twice, a step that reads an alias instead of its representative, and a
/// goal that nothing computes.
#[test]
fn verify_finds_reads_before_writes_double_writes_aliases_and_missing_goals() {
    let (_, plan) = planned("chain.spec");
    assert!(multipole_plan::verify(&plan).is_ok());
    let fails = |p: &Plan, what: &str| {
        let problems = multipole_plan::verify(p).unwrap_err();
        assert!(
            problems.iter().any(|m| m.contains(what)),
            "{what}: {problems:?}"
        );
    };
    // A step that reads a variable computed by an earlier step, moved to the front.
    let reader = plan
        .steps
        .iter()
        .position(|s| match s {
            Step::Assign(a) => {
                let mut reads = Vec::new();
                a.expr.visit_vars(&mut |x| reads.push(x));
                reads
                    .iter()
                    .any(|x| !plan.known.iter().any(|k| k.var == *x))
            }
            _ => false,
        })
        .expect("a step that reads a computed variable");
    let mut early = plan.clone();
    let step = early.steps.remove(reader);
    early.steps.insert(0, step);
    fails(&early, "before it is computed");
    // The same step twice.
    let mut twice = plan.clone();
    twice.steps.push(plan.steps[reader].clone());
    fails(&twice, "a second time");
    // A goal that nothing computes: the first step removed, its variable asked for.
    let Step::Assign(first) = &plan.steps[0] else {
        panic!("the first step is an assignment")
    };
    let mut missing = plan.clone();
    missing.steps.remove(0);
    missing.goal = vec![first.var];
    fails(&missing, "is not computed");
    // A read of an alias: the first step's variable declared an alias of another.
    let mut alias = plan.clone();
    alias.aliases.push((first.var, VarId(0)));
    fails(&alias, "not a representative");
}

/// The plan of a chain of 10,000 volumes (20,001 components) is made and verified through the
/// path `multipole check` takes (`check_text` runs `verify` on every plan), and the Jacobian's
/// pattern of its program is the chain's: each volume's rate reads itself and its neighbours.
#[test]
fn the_plan_of_a_ten_thousand_volume_chain_is_verified_and_its_pattern_banded() {
    let n = 10_000;
    let text = multipole_tests::generate::stiff_chain(n, "bdf", 1e-7, 1e-3);
    let mut c = multipole_tests::check_text(&text);
    assert!(c.diags.is_empty(), "{:?}", &c.diags[..c.diags.len().min(3)]);
    let (model, plan) = (c.models.remove(0), c.plans.remove(0));
    let prog = multipole_run::program::compile(&model, &plan);
    let pattern = prog.state_pattern();
    assert_eq!(pattern.len(), n);
    // The states and their derivatives each lie in one run of slots, and every variable's
    // slot names a variable of that slot (its representative).
    assert_eq!(prog.derivative_runs(), Some((0, n)));
    for v in 0..model.vars.len() {
        let slot = prog.rep[v];
        let held = prog
            .var_of(slot)
            .expect("a variable's slot holds a variable");
        assert_eq!(prog.rep[held.index()], slot);
    }
    let state_index: std::collections::HashMap<u32, usize> = prog
        .derivatives
        .iter()
        .enumerate()
        .map(|(i, (s, _))| (*s, i))
        .collect();
    let names: Vec<_> = model.var_names().collect();
    let by_name: std::collections::HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    for (i, row) in pattern.iter().enumerate() {
        let state = prog.var_of(prog.derivatives[i].0).expect("a state's slot");
        let name = plan.name(multipole_model::VarId(state.0));
        let k: usize = name
            .trim_start_matches('v')
            .trim_end_matches(".p")
            .parse()
            .unwrap();
        let mut want: Vec<usize> = [k.checked_sub(1), Some(k), (k + 1 < n).then_some(k + 1)]
            .into_iter()
            .flatten()
            .map(|j| state_index[&prog.rep[by_name[format!("v{j}.p").as_str()]]])
            .collect();
        want.sort_unstable();
        assert_eq!(row, &want, "{name}");
    }
}

/// Empties every step's text, as a plan made without them has.
fn without_texts(steps: &mut [Step]) {
    for s in steps {
        match s {
            Step::Assign(a) => a.text = Default::default(),
            Step::Call(c) => c.text = Default::default(),
            Step::Block(b) => {
                without_texts(&mut b.steps);
                for r in &mut b.residuals {
                    r.text.clear();
                }
            }
        }
    }
}

#[test]
fn a_plan_without_texts_is_the_plan_with_its_texts_left_out() {
    // What `check` and `run` plan (no step texts, no names) against what `plan` prints, on every scheme
    // of the planner's and the runs' cases and of the example schemes.
    use multipole_plan::{Goal, PlanOptions, PlanProcess, synthesize, synthesize_without_texts};
    let (mut plans, mut texts) = (0, 0);
    for dir in ["tests/cases/plan/ok", "tests/cases/run", "specs/schemes"] {
        for path in spec_files(&repo_root().join(dir)) {
            for model in check_with_library(&path).models {
                for process in PlanProcess::of(&model) {
                    let goal = if process == PlanProcess::None {
                        Goal::All
                    } else {
                        Goal::Process
                    };
                    let opts = PlanOptions { process, goal };
                    let (with, d1) = synthesize(&model, &opts);
                    let (without, d2) = synthesize_without_texts(&model, &opts);
                    let messages = |d: &[multipole_syntax::Diagnostic]| {
                        d.iter().map(|d| d.message.clone()).collect::<Vec<_>>()
                    };
                    assert_eq!(messages(&d1), messages(&d2), "{}", path.display());
                    let (Some(mut with), Some(without)) = (with, without) else {
                        continue;
                    };
                    multipole_plan::verify(&without).unwrap();
                    texts += with.text(&model).len();
                    without_texts(&mut with.steps);
                    assert_eq!(with.vars.len(), model.vars.len());
                    assert_eq!(
                        with.vars.get(multipole_model::VarId(0)),
                        Some(&*model.var_name(multipole_model::VarId(0)))
                    );
                    assert_eq!(without.vars.get(multipole_model::VarId(0)), None);
                    with.vars = multipole_plan::VarNames::unnamed(with.vars.len());
                    assert_eq!(with, without, "{}: {}", path.display(), model.name);
                    plans += 1;
                }
            }
        }
    }
    assert!(plans >= 40 && texts > 0, "{plans} plans compared");
}

/// A class's equation is solved once for all its instances, each reading the shared solution
/// over its own classes; an instance two of whose variables are connected to each other is
/// solved over its classes instead, where the equation is another one (`a = x + x`): the
/// class's solution `b := a - c` would read what it computes.
#[test]
fn a_class_equation_is_solved_once_unless_an_instance_joins_its_variables() {
    let text = "
class Src { param v = 6; pole p; p = v; }
class Fix { param v = 2; pole p; p = v; }
class Sum { pole a; pole b; pole c; a = b + c; }
scheme S {
    s1: Src; s2: Src; s3: Src; f1: Fix; f2: Fix;
    k1: Sum; k2: Sum; k3: Sum;
    connect s1.p = k1.a; connect f1.p = k1.c;
    connect s2.p = k2.a; connect f2.p = k2.c;
    connect s3.p = k3.a; connect k3.b = k3.c;
}";
    let mut c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let (m, plan) = (c.models.remove(0), c.plans.remove(0));
    let step_of = |name: &str| {
        let v = m.var_by_name(name).unwrap();
        plan.steps.iter().find_map(|s| match s {
            Step::Assign(a) if a.var == v => Some(a),
            _ => None,
        })
    };
    for k in ["k1", "k2"] {
        let a = step_of(&format!("{k}.b")).expect("b computed by an assignment");
        assert!(a.inverted && a.expr.is_shared(), "{}", plan.text(&m));
    }
    assert!(
        step_of("k3.b").is_none() && plan.blocks().len() == 1,
        "k3's b and c are one unknown twice in its equation: {}",
        plan.text(&m)
    );
    let x = run_plan(&m, &plan).unwrap();
    assert!(close(value(&m, &x, "k1.b"), 4.0, 1e-12));
    assert!(close(value(&m, &x, "k2.b"), 4.0, 1e-12));
    assert!(close(value(&m, &x, "k3.b"), 3.0, 1e-9));
}

/// The bindings of a checked text's first model, sorted, each by its ends' names (`named` of
/// each), the text checked without a diagnostic.
fn sorted_bindings(
    c: &multipole_tests::Checked,
    named: impl Fn(&str) -> String,
) -> Vec<(String, String)> {
    assert!(c.diags.is_empty(), "{:?}", &c.diags[..c.diags.len().min(3)]);
    let model = &c.models[0];
    let mut bound: Vec<(String, String)> = model
        .bindings
        .iter()
        .map(|b| (named(&model.var_name(b.a)), named(&model.var_name(b.b))))
        .collect();
    bound.sort();
    bound
}

/// The chain written with three ends a connection, as issue 20 writes it (each written as one
/// group before the instances are placed), is the chain of two ends a connection: the same
/// bindings (each in the order its text has it) and the same plan.
#[test]
fn a_chain_joined_three_ends_a_connection_is_the_chain_joined_two_by_two() {
    let n = 2_000;
    let [two, three] = [
        multipole_tests::generate::stiff_chain(n, "bdf", 1e-7, 1e-3),
        multipole_tests::generate::stiff_chain_joined(n, "bdf", 1e-7, 1e-3),
    ]
    .map(|text| {
        let c = multipole_tests::check_text(&text);
        (sorted_bindings(&c, str::to_string), plan_ron(&c.plans[0]))
    });
    assert_eq!(two.0.len(), 4 * n + 2);
    assert!(two.0 == three.0, "the bindings differ");
    assert!(two.1 == three.1, "the plans differ");
}

/// The chain written with arrays and a loop over its volumes (`r: ResL[n + 1]; v: Volume[n];
/// for i in 1..n { connect r[i].p2 = v[i].p = r[i + 1].p1; ... }`), as an engineer would write
/// a large one, is the chain written instance by instance: element `r[k]` is `r{k-1}` (the last
/// `rt`), `v[k]` is `v{k-1}`, and the bindings are the same.
#[test]
fn a_chain_written_with_arrays_and_a_loop_binds_as_the_chain_written_out() {
    let n = 1_000;
    let written = multipole_tests::generate::stiff_chain(n, "bdf", 1e-7, 1e-3);
    let looped = multipole_tests::generate::stiff_chain_arrays(n, "bdf", 1e-7, 1e-3);
    // An element's name as the chain written out has it.
    let renamed = |name: &str| -> String {
        let Some((array, rest)) = name.split_once('[') else {
            return name.to_string();
        };
        let (k, member) = rest.split_once(']').expect("an index closed");
        let k: usize = k.parse().expect("an index");
        match (array, k) {
            ("r", k) if k == n + 1 => format!("rt{member}"),
            (a, k) => format!("{a}{}{member}", k - 1),
        }
    };
    let [two, three] =
        [written, looped].map(|text| sorted_bindings(&multipole_tests::check_text(&text), renamed));
    assert_eq!(two.len(), 4 * n + 2);
    assert!(two == three, "the bindings differ");
}
