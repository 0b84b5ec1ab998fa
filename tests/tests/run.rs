//! Running plans: transients and sweeps against closed forms, loop solvers, failures that name
//! what failed and keep the rows computed before.

use std::path::PathBuf;

use multipole_model::FlatModel;
use multipole_plan::{Plan, PlanProcess};
use multipole_run::{At, DynamicOptions, RunError, run_dynamic, run_static};
use multipole_tests::{check, library, load_scheme, out_path, read_csv, repo_root};

/// The model and plan of `scheme` in a run case, with the library.
fn load(case: &str, scheme: &str, process: PlanProcess) -> (FlatModel, Plan) {
    load_scheme(
        &repo_root().join("tests/cases/run").join(case),
        scheme,
        process,
    )
}

fn out(name: &str) -> PathBuf {
    out_path(name)
}

fn read(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    read_csv(path)
}

/// The rows of a dynamic run case with its own settings, written to `csv`.
fn ran(case: &str, scheme: &str, csv: &str) -> Vec<Vec<f64>> {
    ran_with(case, scheme, &[], csv)
}

/// [`ran`] with parameters set first (`FlatModel::set`, as `--set` does).
fn ran_with(case: &str, scheme: &str, set: &[(&str, f64)], csv: &str) -> Vec<Vec<f64>> {
    let (mut model, plan) = load(case, scheme, PlanProcess::Dynamic);
    for (name, value) in set {
        model.set(name, *value).unwrap();
    }
    let path = out(csv);
    run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    read(&path).1
}

/// Options that run a dynamic process with `method` (its own when `None`).
fn with(method: Option<multipole_model::process::Method>) -> DynamicOptions {
    DynamicOptions {
        method,
        ..DynamicOptions::default()
    }
}

/// The integrator's figures in a run's summary: RK4 takes `until / step` steps and evaluates
/// the derivatives four times a step and once for every recorded row (RK4's definition and
/// the recording rate, not the code's own count); BDF reports its own steps, each with at
/// least one evaluation.
#[test]
fn a_transients_summary_counts_its_steps_and_evaluations() {
    let (model, plan) = load("oscillator.spec", "Released", PlanProcess::Dynamic);
    let path = out("oscillator-counts.csv");
    let rk4 = run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    // `step 1e-4; until 1; record ... every 1e-3;`
    let rows = read(&path).1.len() as u64;
    assert_eq!(rows, 1001);
    let rk4 = rk4.integrator.expect("a transient's figures");
    assert_eq!(
        (rk4.steps, rk4.evaluations, rk4.factorisations),
        (10_000, 4 * 10_000 + rows, 0)
    );
    let bdf = run_dynamic(
        &model,
        &plan,
        &path,
        &with(Some(multipole_model::process::Method::Bdf)),
    )
    .unwrap();
    let bdf = bdf.integrator.expect("a transient's figures");
    let (steps, evaluations, factorisations) = (bdf.steps, bdf.evaluations, bdf.factorisations);
    // At least the first Newton matrix, and at most one a step (and one more for each
    // failed Newton iteration, none on this linear system).
    assert!(
        steps > 0 && evaluations >= steps && factorisations >= 1 && factorisations <= steps,
        "{steps} steps, {evaluations} evaluations, {factorisations} factorisations"
    );
}

#[test]
fn a_volume_discharges_exponentially_with_rk4_bdf_and_dopri5() {
    let (model, plan) = load("discharge.spec", "Discharge", PlanProcess::Dynamic);
    let tau = (2e5 / 1e-4) * (1e-3 * 6.1e-10);
    for (name, method) in [
        ("discharge.csv", None),
        (
            "discharge-bdf.csv",
            Some(multipole_model::process::Method::Bdf),
        ),
        (
            "discharge-dopri5.csv",
            Some(multipole_model::process::Method::Dopri5),
        ),
    ] {
        let path = out(name);
        run_dynamic(&model, &plan, &path, &with(method)).unwrap();
        let (head, rows) = read(&path);
        assert_eq!(head, ["time [s]", "vol.p [Pa]"]);
        assert_eq!(rows.len(), 51);
        for r in &rows {
            let exact = 1e7 * (-r[0] / tau).exp();
            assert!(
                (r[1] - exact).abs() <= 1e-6 * exact,
                "{method:?} t = {}: {} vs {exact}",
                r[0],
                r[1]
            );
        }
    }
}

#[test]
fn a_damped_oscillator_follows_its_closed_form() {
    let (model, plan) = load("oscillator.spec", "Released", PlanProcess::Dynamic);
    let path = out("oscillator.csv");
    run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    let (_, rows) = read(&path);
    let (m, c, d, x0) = (2.0f64, 800.0f64, 8.0f64, 0.01f64);
    let w0 = (c / m).sqrt();
    let zeta = d / (2.0 * (c * m).sqrt());
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    for r in &rows {
        let t = r[0];
        let x = x0
            * (-zeta * w0 * t).exp()
            * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
        assert!((r[1] - x).abs() <= 1e-8 * x0, "t = {t}: {} vs {x}", r[1]);
    }
}

#[test]
fn a_static_sweep_of_a_resistor_network_matches_the_closed_form() {
    let path = repo_root().join("specs/schemes/resistor_network.spec");
    let mut sources = vec![(
        path.display().to_string(),
        std::fs::read_to_string(&path).unwrap(),
    )];
    sources.extend(library());
    let c = check(&sources, 1);
    let (model, plan) = (&c.models[0], &c.plans[0]);
    let csv = out("network.csv");
    let summary = run_static(model, plan, &csv).unwrap();
    let (head, rows) = read(&csv);
    assert_eq!(
        head,
        ["src.p0 [Pa]", "r2.dpn [Pa]", "r1.Q [m3/s]", "mid.pa [Pa]"]
    );
    assert_eq!(rows.len(), 42);
    assert_eq!(summary.rows, 42);
    for r in &rows {
        let (p0, r1, r2) = (r[0], 1e5 / 1e-3, r[1] / 1e-3);
        let q = p0 / (r1 + r2);
        // Relative, with a floor at round-off of the sweep's flows (about 1e-3 m3/s).
        assert!((r[2] - q).abs() <= 1e-9 * q.abs().max(1e-6), "{r:?}");
        assert!(
            (r[3] - q * r2).abs() <= 1e-6 * (q * r2).abs().max(1.0),
            "{r:?}"
        );
    }
    // One figure per `plot`, as SVG and PNG, one curve per outer sweep value.
    assert_eq!(summary.plots.len(), 4, "{:?}", summary.plots);
    let svg = std::fs::read_to_string(&summary.plots[0]).unwrap();
    assert!(svg.contains("<svg") && svg.contains("r2.dpn = 300000") && svg.contains("src.p0 [Pa]"));
    let png = std::fs::read(&summary.plots[1]).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    // Warm starts: after the first point the loop converges at once.
    let (_, mean, most, solves) = summary.iterations[0];
    assert_eq!(solves, 42);
    assert!(mean <= 2.0 && most <= 3, "{:?}", summary.iterations);
}

#[test]
fn the_fixed_point_diverges_where_newton_converges_and_the_failure_names_block_and_point() {
    let (model, plan) = load("loop_methods.spec", "Fixed", PlanProcess::Static);
    let path = out("fixed.csv");
    // Every point diverges; each is reported with its values, and its row is NaN.
    let summary = run_static(&model, &plan, &path).unwrap();
    assert_eq!(summary.failed.len(), 2);
    let err = &*summary.failed[0].error;
    let RunError::Loop {
        block, tears, at, ..
    } = err
    else {
        panic!("{err}")
    };
    assert_eq!((*block, tears.as_str()), (1, "s.ye"));
    assert!(
        matches!(
            at,
            At::Point {
                index: 1,
                of: 2,
                ..
            }
        ),
        "{at}"
    );
    assert!(err.to_string().contains("s.a = 3e0"), "{err}");
    let (head, rows) = read(&path);
    assert_eq!(head, ["s.a", "s.x"]);
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r[1].is_nan()), "{rows:?}");

    let (model, plan) = load("loop_methods.spec", "Newton", PlanProcess::Static);
    let path = out("newton.csv");
    run_static(&model, &plan, &path).unwrap();
    let (_, rows) = read(&path);
    for r in rows {
        assert!((r[1] - r[0] / 3.0).abs() < 1e-8, "{r:?}");
    }
}

#[test]
fn a_value_that_is_not_a_number_is_named_with_its_time_and_the_rows_before_stay() {
    for scheme in ["Nan", "NanClamped"] {
        not_a_number_named(scheme);
    }
}

/// A parameter that is not a number reaches `interp` (at check time and in the run): no panic,
/// and the run names the first value not a number.
#[test]
fn interp_of_a_value_that_is_not_a_number_is_not_a_number() {
    let (model, plan) = load("nan.spec", "NanTable", PlanProcess::Dynamic);
    let err = run_dynamic(
        &model,
        &plan,
        &out("nan-table.csv"),
        &DynamicOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, RunError::NotFinite { var, .. } if var == "l.y" || var == "der l.x"),
        "{err}"
    );
}

fn not_a_number_named(scheme: &str) {
    let (model, plan) = load("nan.spec", scheme, PlanProcess::Dynamic);
    let path = out("nan.csv");
    let err = run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap_err();
    let RunError::NotFinite {
        var,
        at: At::Time(t),
        ..
    } = &err
    else {
        panic!("{err}")
    };
    assert_eq!(var, "f.q");
    assert!((t - 1.0).abs() <= 2e-3, "{t}");
    let (_, rows) = read(&path);
    // Every 10th step of 1 ms up to the failure near t = 1 s.
    assert!(rows.len() >= 99, "{} rows", rows.len());
    assert!(rows.iter().all(|r| r[1].is_finite()));
}

#[test]
fn a_poppet_on_its_seat_stays_there_until_the_pressure_lifts_it() {
    let (model, plan) = load("poppet.spec", "Lift", PlanProcess::Dynamic);
    let path = out("poppet.csv");
    run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    let (_, rows) = read(&path);
    // p A exceeds the preload F0 = 100 N when p = 1e6 Pa, at t = 0.5 + 1e6 / 2e6 = 1 s.
    for r in &rows {
        let (t, y, v) = (r[0], r[1], r[2]);
        assert!((0.0..=5e-3).contains(&y), "t = {t}: y = {y}");
        if t <= 1.0 {
            assert_eq!((y, v), (0.0, 0.0), "t = {t}");
        }
    }
    let late = rows.iter().find(|r| r[0] > 1.05).unwrap();
    assert!(late[1] > 0.0);
    // It ends on its upper stop, at rest.
    let last = rows.last().unwrap();
    assert_eq!((last[1], last[2]), (5e-3, 0.0));
}

/// Runs a generated scheme's dynamic process; returns its rows.
fn run_text(text: &str, name: &str) -> Vec<Vec<f64>> {
    let mut c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let (model, plan) = (c.models.remove(0), c.plans.remove(0));
    let path = out(name);
    run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    read(&path).1
}

#[test]
fn a_stiff_chain_of_fifty_volumes_agrees_between_bdf_and_rk4() {
    use multipole_tests::generate::stiff_chain;
    let rk = run_text(&stiff_chain(50, "rk4", 1e-6, 2e-3), "stiff-rk4.csv");
    let bdf = run_text(&stiff_chain(50, "bdf", 1e-7, 2e-3), "stiff-bdf.csv");
    assert_eq!(rk.len(), bdf.len());
    // The source pressure scale: errors relative to it (early on, far volumes are near 0).
    for (a, b) in rk.iter().zip(&bdf) {
        assert!((a[0] - b[0]).abs() < 1e-12);
        for (x, y) in a[1..].iter().zip(&b[1..]) {
            assert!(
                (x - y).abs() <= 1e-4 * x.abs().max(1e5),
                "t = {}: {x} vs {y}",
                a[0]
            );
        }
    }
    // The pressure front has moved down the chain.
    assert!(rk.last().unwrap()[1] > 1e6);
}

/// A mode with hysteresis, switched where its condition comes to hold inside a step: the
/// relief valve's sawtooth (`relief.spec`, 17 periods in 20 ms) follows its closed form
/// ([`multipole_tests::relief_sawtooth`]) with RK4 (1 µs steps), BDF and dopri5 at their
/// default tolerances. Switched at the ends of the steps instead, RK4 was 1.7e-2 of `pon`
/// off by the end and BDF 1.6e-1.
#[test]
fn a_switch_with_hysteresis_is_made_where_its_condition_comes_to_hold() {
    use multipole_model::process::Method;
    let (model, plan) = load("relief.spec", "Relief", PlanProcess::Dynamic);
    let pon = 2e5;
    for (name, method, tol) in [
        ("relief-rk4.csv", None, 1e-9),
        ("relief-bdf.csv", Some(Method::Bdf), 1e-7),
        ("relief-dopri5.csv", Some(Method::Dopri5), 1e-7),
    ] {
        let path = out(name);
        run_dynamic(&model, &plan, &path, &with(method)).unwrap();
        let rows = read(&path).1;
        assert_eq!(rows.len(), 2001, "{method:?}: a row every 1e-5 s");
        let mut worst: f64 = 0.0;
        for r in &rows {
            let exact = multipole_tests::relief_sawtooth(r[0]).0;
            worst = worst.max((r[1] - exact).abs());
        }
        assert!(
            worst <= tol * pon,
            "{method:?}: {worst:e} Pa from the closed form"
        );
        eprintln!("{method:?}: {:e} of pon from the closed form", worst / pon);
        // The valve opens as often as the closed form's.
        let opened = |open: &dyn Fn(&[f64]) -> bool| {
            rows.windows(2)
                .filter(|w| !open(&w[0]) && open(&w[1]))
                .count()
        };
        let exact = opened(&|r| multipole_tests::relief_sawtooth(r[0]).1);
        assert!(exact >= 15, "{exact} openings in the closed form");
        assert_eq!(opened(&|r| r[2] == 1.0), exact, "{method:?}");
    }
}

#[test]
fn the_jacobian_pattern_of_a_chain_is_tridiagonal() {
    let c = multipole_tests::check_text(&multipole_tests::generate::stiff_chain(
        5, "bdf", 1e-6, 1e-3,
    ));
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let prog = multipole_run::program::compile(&c.models[0], &c.plans[0]);
    let pattern = prog.state_pattern();
    let expect: Vec<Vec<usize>> = vec![
        vec![0, 1],
        vec![0, 1, 2],
        vec![1, 2, 3],
        vec![2, 3, 4],
        vec![3, 4],
    ];
    assert_eq!(pattern, expect);
    // Through a loop block, the pattern still holds every true dependency.
    let c = multipole_tests::check_text(&multipole_tests::generate::resistor_volume_chain(14));
    let prog = multipole_run::program::compile(&c.models[0], &c.plans[0]);
    let pattern = prog.state_pattern();
    for (i, row) in pattern.iter().enumerate() {
        assert!(
            row.contains(&i),
            "derivative {i} does not depend on its own state: {row:?}"
        );
        if i > 0 {
            assert!(
                row.contains(&(i - 1)),
                "derivative {i} misses its upstream state: {row:?}"
            );
        }
    }
}

#[test]
fn the_poppet_keeps_to_its_stops_with_bdf_too() {
    let (model, plan) = load("poppet.spec", "Lift", PlanProcess::Dynamic);
    let path = out("poppet-bdf.csv");
    run_dynamic(
        &model,
        &plan,
        &path,
        &with(Some(multipole_model::process::Method::Bdf)),
    )
    .unwrap();
    let (_, rows) = read(&path);
    for r in &rows {
        assert!((0.0..=5e-3).contains(&r[1]), "t = {}: y = {}", r[0], r[1]);
        if r[0] <= 1.0 {
            // At rest on the seat, to the method's tolerances.
            assert!(r[1] <= 1e-12 && r[2].abs() < 1e-9, "t = {}: {r:?}", r[0]);
        }
    }
    assert_eq!(rows.last().unwrap()[1], 5e-3);
}

#[test]
fn initial_states_from_the_steady_state_and_from_der_zero_do_not_drift() {
    // A volume fed at Q and drained through R settles at p = Q R.
    let text = |init: &str| {
        format!(
            "use hydraulics.basic.*;
             scheme Fed {{
                 pump: FlowSource(Q0 = 1e-4);
                 vol: Volume(V = 1e-3, beta = 6.1e-10, p = 0);
                 r: ResL(dpn = 2e5, Qn = 1e-4);
                 tank: Tank;
                 connect pump.Q = vol.Qin;
                 connect vol.p = r.p1;
                 connect vol.Qout = r.Q;
                 connect r.p2 = tank.p;
                 dynamic {{ method rk4; step 1e-5; until 0.01; init {init}; record vol.p every 1e-3; }}
             }}"
        )
    };
    for init in ["steady", "equilibrium"] {
        let mut sources = vec![("fed.spec".to_string(), text(init))];
        sources.extend(library());
        let c = check(&sources, 1);
        assert!(c.diags.is_empty(), "{:#?}", c.diags);
        let path = out(&format!("fed-{init}.csv"));
        run_dynamic(&c.models[0], &c.plans[0], &path, &DynamicOptions::default()).unwrap();
        let (_, rows) = read(&path);
        let p = 1e-4 * (2e5 / 1e-4);
        for r in &rows {
            assert!(
                (r[1] - p).abs() <= 1e-6 * p,
                "{init}: t = {}: {} vs {p}",
                r[0],
                r[1]
            );
        }
    }
}

/// Scheme parameters reach the instances that read them: a sweep of `scale` moves `R2` (a
/// scheme parameter defined by it), `r2.R` (given `R2`), `r2.k` (given `scale / 2`) and `r2.Rk`
/// (the class's product), so the flow is `ps / (1e9 + 1e9 scale * scale / 2)`; setting `ps`
/// on the model (as `--set ps=...` does) moves the source.
#[test]
fn scheme_parameters_reach_the_arguments_that_read_them() {
    let (mut model, plan) = load("scheme_params.spec", "S", PlanProcess::Static);
    for ps in [3e5, 6e5] {
        model.set("ps", ps).unwrap();
        let csv = out(&format!("scheme-params-{ps}.csv"));
        run_static(&model, &plan, &csv).unwrap();
        let (head, rows) = read(&csv);
        assert_eq!(head, ["scale", "r1.Q [m3/s]", "r2.Rk", "ps [Pa]"]);
        assert_eq!(rows.len(), 3);
        for r in &rows {
            let scale = r[0];
            let q = ps / (1e9 + 1e9 * scale * scale / 2.0);
            assert!((r[1] - q).abs() <= 1e-9 * q, "{r:?}");
            assert_eq!(r[2], 1e9 * scale * scale / 2.0);
            assert_eq!(r[3], ps);
        }
    }
}

/// What only the records read is computed at the recorded rows, not at every evaluation: the
/// power lost in the resistor, `P = (p1 - p2) Q`, and the energy fraction left, are recorded
/// but read by no derivative, so the compiled program keeps them out of the steps the
/// integrator calls, and the rows still hold them (against the closed form of the discharge).
#[test]
fn values_only_the_records_read_are_computed_at_the_rows() {
    let text = r#"
class Vol {
    param C = 1e-9;
    state p = 1e7;
    pole Q;
    der p = -Q / C;
}
class Res {
    param R = 1e6;
    pole p1;
    pole Q;
    var P;
    var left;
    Q = p1 / R;
    P = p1 * Q;
    left = (p1 / 1e7)^2;
}
scheme S {
    v: Vol;
    r: Res;
    connect v.p = r.p1;
    connect v.Q = r.Q;
    dynamic {
        method rk4;
        step 1e-6;
        until 2e-3;
        record v.p, r.P, r.left every 1e-4;
    }
}
"#;
    let mut c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let (model, plan) = (c.models.remove(0), c.plans.remove(0));
    let prog = multipole_run::program::compile(&model, &plan);
    assert!(
        prog.extra.len() >= 2,
        "the power and the fraction are extras"
    );
    assert!(
        !prog.main.is_empty(),
        "the flow is a step the derivative needs"
    );
    let path = out("extras.csv");
    run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    let rows = read(&path).1;
    assert_eq!(rows.len(), 21);
    for r in &rows {
        // RC = 1e-3 s.
        let p = 1e7 * (-r[0] / 1e-3).exp();
        assert!((r[1] - p).abs() <= 1e-9 * 1e7, "{r:?}");
        assert!((r[2] - r[1] * r[1] / 1e6).abs() <= 1e-12 * r[2], "{r:?}");
        assert!((r[3] - (r[1] / 1e7).powi(2)).abs() <= 1e-12, "{r:?}");
    }
}

/// A dynamic process's `tolerance` reaches the adaptive method: the discharge `p0 exp(-t/RC)`
/// with BDF at rtol 1e-3 is off by more than at 1e-9 (by at least a hundred times), and both
/// are within their tolerance's reach of the closed form.
#[test]
fn the_process_tolerance_sets_the_adaptive_methods_accuracy() {
    let text = |tol: &str| {
        format!(
            r#"
class Vol {{
    param C = 1e-9;
    state p = 1e7;
    pole Q;
    der p = -Q / C;
}}
class Res {{
    param R = 1e6;
    pole p1;
    pole Q;
    Q = p1 / R;
}}
scheme S {{
    v: Vol;
    r: Res;
    connect v.p = r.p1;
    connect v.Q = r.Q;
    dynamic {{
        method bdf;
        {tol}
        until 5e-3;
        record v.p every 1e-4;
    }}
}}
"#
        )
    };
    let error = |rows: &[Vec<f64>]| {
        rows.iter()
            .map(|r| (r[1] - 1e7 * (-r[0] / 1e-3).exp()).abs() / 1e7)
            .fold(0.0, f64::max)
    };
    let loose = error(&run_text(
        &text("tolerance rel 1e-3 abs 1e-6;"),
        "tol-loose.csv",
    ));
    let tight = error(&run_text(&text(""), "tol-default.csv"));
    assert!(loose > 100.0 * tight, "{loose} against {tight}");
    assert!(loose < 1e-2 && tight < 1e-6, "{loose} {tight}");
}

/// An equilibrium that cannot be sought names what is not a number: here a derivative divided
/// by a zero mass.
#[test]
fn a_failed_equilibrium_names_the_derivative_that_is_not_a_number() {
    let text = r#"
class A {
    param m = 0;
    state x = 1;
    der x = -x / m;
}
scheme S {
    a: A;
    dynamic {
        init equilibrium;
        until 1;
    }
}
"#;
    let mut c = multipole_tests::check_text(text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let (model, plan) = (c.models.remove(0), c.plans.remove(0));
    let e = run_dynamic(
        &model,
        &plan,
        &out("no-equilibrium.csv"),
        &DynamicOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("while finding the initial state") && e.contains("`der a.x` is -inf"),
        "{e}"
    );
}

/// A loop that fails on a value that is not a number names the first such value computed up to
/// it: here the transmission's high-pressure hose with a zero bore, whose laminar resistance
/// factor is infinite, at every sweep point; each point's failure is named, and its row is its
/// sweep values and NaN.
#[test]
fn a_loop_that_fails_on_a_value_not_a_number_names_where_it_came_from() {
    let path = repo_root().join("specs/schemes/transmission_steady.spec");
    let (mut model, plan) = load_scheme(&path, "TransmissionSteady", PlanProcess::Static);
    model.set("h1.d", 0.0).unwrap();
    let csv = out("zero-bore.csv");
    let summary = run_static(&model, &plan, &csv).unwrap();
    assert_eq!(summary.failed.len(), 363, "every point fails");
    let err = &*summary.failed[0].error;
    let RunError::Loop { last, at, .. } = err else {
        panic!("{err}")
    };
    assert!(
        last.starts_with("; `h1.kRL` is inf; last values: md.om = "),
        "{err}"
    );
    assert!(matches!(at, At::Point { index: 1, .. }), "{at}");
    let (_, rows) = read(&csv);
    assert_eq!(rows.len(), 363);
    assert!(rows.iter().all(|r| r[0].is_finite() && r[2].is_nan()));
}

/// `init equilibrium` from p = 100 on `der p = 1 - sqrt(p)`: Newton's first full step lands
/// where the square root is not a number, a trial the line search rejects; the equilibrium is
/// p = 1, q = 1, and the run from it stays there.
#[test]
fn a_trial_point_that_is_not_a_number_does_not_end_the_equilibrium() {
    let rows = ran("trials.spec", "AtRest", "trials-at-rest.csv");
    assert_eq!(rows.len(), 101);
    for r in &rows {
        assert!(
            (r[1] - 1.0).abs() < 1e-9 && (r[2] - 1.0).abs() < 1e-9,
            "{r:?}"
        );
    }
}

/// The same tank draining from p = 100 with a hundred times the outflow (`der p = 1 - k
/// sqrt(p)`, k = 100), with BDF at a loose tolerance, whose Newton iterates try negative
/// pressures near the end of the fall: the run finishes and follows the closed form. With
/// u = sqrt(p) and w = 1 - k u, `2 u du/dt = 1 - k u` gives
/// `t = (2 / k^2) (ln(|w0| / |w|) + w - w0)`, and the level is p = 1 / k^2.
#[test]
fn bdf_trials_that_are_not_numbers_are_rejected_steps() {
    let rows = ran("trials.spec", "Draining", "trials-draining.csv");
    assert_eq!(rows.len(), 101);
    let (k, u0) = (100.0f64, 10.0f64);
    let w0 = 1.0 - k * u0;
    for r in &rows[1..] {
        let (t, p) = (r[0], r[1]);
        let w = 1.0 - k * p.sqrt();
        if w < -0.05 {
            // Falling: the time at which the closed form has this pressure.
            let exact = 2.0 / (k * k) * ((w0.abs() / w.abs()).ln() + w - w0);
            assert!((exact - t).abs() <= 1e-4, "{r:?}: closed form t = {exact}");
        } else if t >= 0.5 {
            // At the level, to the method's tolerances.
            let level = 1.0 / (k * k);
            assert!((p - level).abs() <= 1e-3 * level + 1e-9, "{r:?}");
        }
    }
}

/// A stop's bound defined by a parameter follows `--set` (here `FlatModel::set`, as the command
/// line does): with L = 4 the state rises to 2, not to the 0.5 of L = 1.
#[test]
fn stops_are_evaluated_after_the_parameters_are_set() {
    for (set, stop) in [(&[][..], 0.5), (&[("c.L", 4.0)][..], 2.0)] {
        let rows = ran_with(
            "trials.spec",
            "Stop",
            set,
            &format!("trials-stop-{stop}.csv"),
        );
        let last = rows.last().unwrap();
        assert_eq!((last[1], last[2]), (stop, stop), "{last:?}");
        // Before it reaches the stop, the state rises at its rate.
        let r = &rows[40];
        assert!((r[1] - r[0]).abs() < 1e-12, "{r:?}");
    }
}

/// RK4 ends exactly at `until` when the step does not divide it: 0.01 s in steps of 0.003 s is
/// three steps and a last one of 0.001 s.
#[test]
fn rk4_ends_at_until_with_a_shorter_last_step() {
    let rows = ran("trials.spec", "Short", "trials-short.csv");
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times.len(), 5, "{times:?}");
    assert_eq!(*times.last().unwrap(), 0.01);
    for r in &rows {
        assert!((r[1] - r[0]).abs() < 1e-15, "{r:?}");
    }
}

/// A source's arguments read parameters after they are set: `u = 2 A + B` with `B = A / 2`,
/// so x(1) = 2.5 A; with `--set d.A=4` (`FlatModel::set`) it is 10, and a static sweep of `A`
/// gives `y = 2.5 A` at each point.
#[test]
fn sources_read_parameters_after_they_are_set() {
    for (set, want) in [(&[][..], 2.5), (&[("d.A", 4.0)][..], 10.0)] {
        let rows = ran_with(
            "trials.spec",
            "Drive",
            set,
            &format!("trials-drive-{want}.csv"),
        );
        let last = rows.last().unwrap();
        assert_eq!(last[0], 1.0);
        assert!((last[1] - want).abs() < 1e-12, "{last:?} vs {want}");
    }
    let (model, plan) = load("trials.spec", "DriveSweep", PlanProcess::Static);
    let path = out("trials-drive-sweep.csv");
    run_static(&model, &plan, &path).unwrap();
    let (_, rows) = read(&path);
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert!((r[1] - 2.5 * r[0]).abs() < 1e-12, "{r:?}");
    }
}

/// On small meshes, BDF's sparse and dense Jacobians give the same transient within the
/// method's tolerance (the 4 × 4 mesh's sparse Newton matrix solved in its band, the 8 × 8
/// mesh's by faer's sparse LU: its band would store more than four times its non-zeros), and
/// the pattern handed to the integrator is exactly the finite-difference Jacobian's non-zeros
/// (the model is linear: no entry is zero by accident).
#[test]
fn a_mesh_runs_the_same_with_a_sparse_and_a_dense_jacobian_and_its_pattern_is_exact() {
    use multipole_run::Jacobian;
    // The 4 × 4 mesh's model and plan, for the pattern below.
    let mut small = None;
    for k in [8, 4] {
        let text = multipole_tests::generate::mesh(k, "bdf", 2e-3);
        let mut c = multipole_tests::check_text(&text);
        assert!(c.diags.is_empty(), "{:?}", &c.diags[..c.diags.len().min(3)]);
        let (model, plan) = (c.models.remove(0), c.plans.remove(0));
        let mut results = Vec::new();
        for j in [Jacobian::Dense, Jacobian::Sparse] {
            let path = out(&format!("mesh{k}-{j:?}.csv"));
            let opts = DynamicOptions {
                jacobian: Some(j),
                rtol: Some(1e-8),
                atol: Some(1e-6),
                ..DynamicOptions::default()
            };
            run_dynamic(&model, &plan, &path, &opts).unwrap();
            results.push(read(&path).1);
        }
        assert_eq!(results[0].len(), results[1].len());
        for (a, b) in results[0].iter().zip(&results[1]) {
            for (x, y) in a.iter().zip(b).skip(1) {
                assert!((x - y).abs() <= 1e-5 * 1e7, "{k} x {k}: {a:?} vs {b:?}");
            }
        }
        // The last row has the pressure falling from the source's corner to the tank's.
        let last = results[1].last().unwrap();
        assert!(
            last[1] > last[2] && last[2] > last[3] && last[3] > 0.0,
            "{k} x {k}: {last:?}"
        );
        small = Some((model, plan));
    }
    let (model, plan) = small.unwrap();
    // The pattern against finite differences of the derivatives.
    let prog = multipole_run::program::compile(&model, &plan);
    let pattern = prog.state_pattern();
    let mut m = multipole_run::Machine::new(&prog, &multipole_run::initial_values(&model));
    let n = prog.derivatives.len();
    let base: Vec<f64> = (0..n).map(|i| 1e5 * (i as f64 + 1.0)).collect();
    let eval = |m: &mut multipole_run::Machine<'_>, x: &[f64]| -> Vec<f64> {
        for ((s, _), v) in prog.derivatives.iter().zip(x) {
            m.slots[*s as usize] = *v;
        }
        m.run_with_derivatives().unwrap();
        prog.derivatives
            .iter()
            .map(|(_, d)| m.slots[*d as usize])
            .collect()
    };
    let f0 = eval(&mut m, &base);
    let mut fd: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        let mut x = base.clone();
        x[j] += 1e3;
        let f = eval(&mut m, &x);
        for i in 0..n {
            if f[i] != f0[i] {
                fd[i].push(j);
            }
        }
    }
    assert_eq!(pattern, fd);
}

/// The memory check counts the dense matrices: a loop block's two of its tears, a dense BDF's
/// three of its states, and refuses what does not fit, naming the larger.
#[test]
fn the_memory_check_counts_the_dense_matrices() {
    use multipole_run::memory::{check, dense_bytes};
    let c = multipole_tests::check_text(&multipole_tests::generate::stiff_chain(
        20, "bdf", 1e-6, 1e-3,
    ));
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let model = &c.models[0];
    let (plan, diags) = multipole_plan::synthesize(
        model,
        &multipole_plan::PlanOptions {
            process: multipole_plan::PlanProcess::Dynamic,
            goal: multipole_plan::Goal::Process,
        },
    );
    assert!(diags.is_empty(), "{diags:#?}");
    let prog = multipole_run::program::compile(model, &plan.unwrap());
    assert!(prog.blocks.is_empty());
    assert_eq!(dense_bytes(&prog, None), 0);
    assert_eq!(dense_bytes(&prog, Some(20)), 3 * 20 * 20 * 8);
    assert!(check(&prog, Some(20), Some(9600)).is_ok());
    assert!(check(&prog, Some(20), None).is_ok());
    let err = check(&prog, Some(20), Some(9599)).unwrap_err().to_string();
    assert!(
        err.contains("9600 bytes of memory for the dense Jacobian of 20 states"),
        "{err}"
    );
}

/// A variable recorded in another unit of its dimension: the CSV's column is the declared
/// one converted (MPa is Pa / 1e6, bar is Pa / 1e5, l/min is m3/s * 6e4, degC is K - 273.15),
/// and its header names the unit shown; the figure of a `plot` in another unit does not change
/// the CSV.
#[test]
fn a_variable_recorded_in_another_unit_is_converted_on_output_only() {
    let scheme = |record: &str| {
        format!(
            "class V {{
                param T0: K = 300;
                state p: Pa = 1e7;
                state T: K = 300;
                var Q: m3/s = p * 1e-12 [m3/(s*Pa)];
                der p = -p * 1000 [1/s];
                der T = (T0 + 10 - T) * 50 [1/s];
            }}
            scheme S {{
                v: V;
                dynamic {{
                    method rk4; step 1e-5; until 0.002;
                    record {record} every 1e-4;
                    plot \"pressure\" v.p in bar against time;
                }}
            }}"
        )
    };
    let plain = run_text(&scheme("v.p, v.Q, v.T"), "display-si.csv");
    let shown = run_text(
        &scheme("v.p in MPa, v.Q in l/min, v.T in degC"),
        "display-shown.csv",
    );
    assert_eq!(plain.len(), shown.len());
    for (a, b) in plain.iter().zip(&shown) {
        assert_eq!(a[0], b[0], "the same times");
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(1e-300);
        assert!(close(b[1], a[1] / 1e6), "{} MPa against {} Pa", b[1], a[1]);
        assert!(
            close(b[2], a[2] * 6e4),
            "{} l/min against {} m3/s",
            b[2],
            a[2]
        );
        assert!(
            (b[3] - (a[3] - 273.15)).abs() <= 1e-9,
            "{} degC against {} K",
            b[3],
            a[3]
        );
    }
    let (head, _) = read(&out("display-shown.csv"));
    assert_eq!(head, ["time [s]", "v.p [MPa]", "v.Q [l/min]", "v.T [degC]"]);
    // The plot in bar does not change the CSV: `v.p` is recorded, in Pa.
    let (head, _) = read(&out("display-si.csv"));
    assert_eq!(head[1], "v.p [Pa]");
}

/// A dynamic sweep runs one whole transient per point, each from its own initial state: the
/// volume discharge over three resistances and two initial pressures follows
/// p0 exp(-t / (R C)) at every point; the long CSV leads with the sweep values (the first
/// sweep fastest); one thread or two write the same bytes.
#[test]
fn a_sweep_of_transients_follows_the_exponential_at_every_point_on_any_number_of_threads() {
    let (model, plan) = load(
        "discharge_sweep.spec",
        "DischargeSweep",
        PlanProcess::Dynamic,
    );
    let mut bytes = Vec::new();
    for jobs in [1, 2, 3] {
        let path = out(&format!("discharge-sweep-{jobs}.csv"));
        let opts = DynamicOptions {
            jobs: Some(jobs),
            ..DynamicOptions::default()
        };
        let summary = run_dynamic(&model, &plan, &path, &opts).unwrap();
        assert!(summary.failed.is_empty());
        assert_eq!(summary.rows, 6 * 51);
        bytes.push(std::fs::read(&path).unwrap());
    }
    assert_eq!(bytes[0], bytes[1], "two threads write what one writes");
    assert_eq!(bytes[0], bytes[2], "three threads write what one writes");
    let (head, rows) = read(&out("discharge-sweep-1.csv"));
    // `r.Q` is recorded for its summary.
    assert_eq!(
        head,
        [
            "r.Qn [m3/s]",
            "vol.p(0) [MPa]",
            "time [s]",
            "vol.p [MPa]",
            "r.Q [m3/s]"
        ]
    );
    let c = 1e-3 * 6.1e-10;
    let mut points = Vec::new();
    for r in &rows {
        let (qn, p0, t, p) = (r[0], r[1] * 1e6, r[2], r[3] * 1e6);
        let exact = p0 * (-t / (2e5 / qn * c)).exp();
        assert!(
            (p - exact).abs() <= 1e-6 * p0,
            "Qn = {qn}, p0 = {p0}, t = {t}: {p} against {exact}"
        );
        if !points.contains(&(qn, p0)) {
            points.push((qn, p0));
        }
    }
    assert_eq!(
        points,
        [
            (1e-4, 5e6),
            (2e-4, 5e6),
            (4e-4, 5e6),
            (1e-4, 1e7),
            (2e-4, 1e7),
            (4e-4, 1e7)
        ],
        "the first sweep turns fastest"
    );
}

/// A point whose transient fails is named with its sweep values; the others run to the end,
/// and the failed one keeps its rows, closed by a row of NaN at the time it failed.
#[test]
fn a_failing_point_of_a_sweep_is_named_and_the_others_complete() {
    let (model, plan) = load("failing_point.spec", "FailingPoint", PlanProcess::Dynamic);
    let path = out("sweep-failure.csv");
    let summary = run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    // x = exp(k t) passes 2 (ln of a negative number) only for k = 2, after t = ln 2 / 2.
    assert_eq!(summary.failed.len(), 1);
    let f = &summary.failed[0];
    let at = f.at.to_string();
    assert!(at.contains("sweep point 2 of 3"), "{at}");
    assert!(at.contains("v.k = 2e0"), "{at}");
    assert!(f.error.to_string().contains("v.y"), "{}", f.error);
    let (_, rows) = read(&path);
    let of = |k: f64| rows.iter().filter(|r| r[0] == k).collect::<Vec<_>>();
    assert_eq!(of(0.1).len(), 11, "the first point ran to the end");
    assert_eq!(of(0.2).len(), 11, "the last point ran to the end");
    let failed = of(2.0);
    let last = failed.last().unwrap();
    assert!(last[2].is_nan() && last[3].is_nan(), "{last:?}");
    // `y` is computed where rows are recorded: the first after ln 2 / 2 = 0.347 s is 0.4 s.
    assert!((last[1] - 0.4).abs() < 1e-12, "failed at t = {}", last[1]);
    assert_eq!(
        failed.len(),
        5,
        "rows at 0, 0.1, 0.2, 0.3, then the failure's"
    );
}

/// The summaries of a sweep of transients, one row per point in `summary.csv`, equal the same
/// statistics computed here from the long CSV's rows of each point (max and min of the values,
/// the last value, the trapezoidal time average and root mean square, the time of the
/// minimum), in the units they are shown in.
#[test]
fn summaries_agree_with_the_statistics_of_each_points_rows() {
    let (model, plan) = load(
        "discharge_sweep.spec",
        "DischargeSweep",
        PlanProcess::Dynamic,
    );
    let path = out("summary-sweep/dynamic.csv");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let summary = run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    let summary_csv = summary.summary.clone().unwrap();
    assert!(
        summary
            .plots
            .iter()
            .any(|p| p.ends_with("summary_end_pressure.svg"))
    );
    // The surface: a cell for each of the three flows (the other sweep at its first value)
    // and each of the 51 recorded times, a colour bar of 100 levels, the background; its axes
    // in the units asked for.
    let svg = path.with_file_name("surface_pressure_over_time_and_flow.svg");
    let svg = std::fs::read_to_string(svg).unwrap();
    assert_eq!(svg.matches("<rect").count(), 3 * 51 + 100 + 1);
    assert!(svg.contains("r.Qn [l/min]") && svg.contains("vol.p [bar]"));
    let (head, rows) = read(&path);
    let (shead, srows) = read(&summary_csv);
    assert_eq!(
        shead,
        [
            "r.Qn [m3/s]",
            "vol.p(0) [MPa]",
            "max(vol.p) [MPa]",
            "min(vol.p) [Pa]",
            "final(vol.p) [Pa]",
            "mean(vol.p) [Pa]",
            "rms(vol.p) [Pa]",
            "time_of_min(vol.p) [s]",
            "final(r.Q) [l/min]",
            "failed"
        ],
        "the plot's statistics are the summary's own, not repeated"
    );
    assert_eq!(srows.len(), 6);
    let q = multipole_tests::column(&head, "r.Q");
    let p = multipole_tests::column(&head, "vol.p");
    for s in &srows {
        let point: Vec<&Vec<f64>> = rows
            .iter()
            .filter(|r| r[0] == s[0] && r[1] == s[1])
            .collect();
        let t: Vec<f64> = point.iter().map(|r| r[2]).collect();
        let pa: Vec<f64> = point.iter().map(|r| r[p] * 1e6).collect();
        let n = t.len();
        let max = pa.iter().cloned().fold(f64::MIN, f64::max);
        let min = pa.iter().cloned().fold(f64::MAX, f64::min);
        let (mut mean, mut sq) = (0.0, 0.0);
        for i in 1..n {
            let dt = t[i] - t[i - 1];
            mean += 0.5 * (pa[i] + pa[i - 1]) * dt;
            sq += 0.5 * (pa[i] * pa[i] + pa[i - 1] * pa[i - 1]) * dt;
        }
        let span = t[n - 1] - t[0];
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12);
        assert!(close(s[2] * 1e6, max), "max {} against {max}", s[2]);
        assert!(close(s[3], min), "min {} against {min}", s[3]);
        assert!(close(s[4], pa[n - 1]));
        assert!(
            close(s[5], mean / span),
            "mean {} against {}",
            s[5],
            mean / span
        );
        assert!(close(s[6], (sq / span).sqrt()));
        let t_min = t[pa.iter().position(|x| *x == min).unwrap()];
        assert_eq!(s[7], t_min);
        // The flow is recorded for its summary though no `record` names it: the CSV is in m3/s.
        let last_q = point[n - 1][q];
        assert!(
            close(s[8], last_q * 6e4),
            "{} l/min against {last_q} m3/s",
            s[8]
        );
        assert_eq!(s[9], 0.0, "not failed");
    }
}

/// A Monte Carlo sweep draws the same sample for its seed on every run; its statistics
/// (`sample.csv`) are those of the CSV's column; the sample has its distributions' moments
/// (within four standard errors); and every point solves p = R Q. A Latin hypercube puts one
/// point in each stratum of each range.
#[test]
fn a_random_sample_is_reproducible_and_has_its_distributions_moments() {
    let (model, plan) = load("monte_carlo.spec", "MonteCarlo", PlanProcess::Static);
    let mut bytes = Vec::new();
    for run in 0..2 {
        let path = out(&format!("monte-carlo-{run}/static.csv"));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let summary = run_static(&model, &plan, &path).unwrap();
        assert!(summary.summary.unwrap().ends_with("sample.csv"));
        bytes.push(std::fs::read(&path).unwrap());
    }
    assert_eq!(bytes[0], bytes[1], "the same seed, the same sample");
    let path = out("monte-carlo-0/static.csv");
    let (head, rows) = read(&path);
    assert_eq!(
        head,
        ["r.dpn [Pa]", "src.Q0 [m3/s]", "r.p1 [bar]", "r.R [Pa*s/m3]"]
    );
    assert_eq!(rows.len(), 2000);
    let n = rows.len() as f64;
    let mean_sd = |c: usize| {
        let m = rows.iter().map(|r| r[c]).sum::<f64>() / n;
        let v = rows.iter().map(|r| (r[c] - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    };
    let (m, s) = mean_sd(0);
    assert!((m - 2e5).abs() < 4.0 * 1e4 / n.sqrt(), "mean of dpn {m}");
    assert!((s - 1e4).abs() < 0.05 * 1e4, "sd of dpn {s}");
    let (m, s) = mean_sd(1);
    assert!(
        (m - 1.5e-4).abs() < 4.0 * (1e-4 / 12f64.sqrt()) / n.sqrt(),
        "mean of Q {m}"
    );
    assert!(
        (s - 1e-4 / 12f64.sqrt()).abs() < 0.05 * 1e-4 / 12f64.sqrt(),
        "sd of Q {s}"
    );
    assert!(rows.iter().all(|r| (1e-4..=2e-4).contains(&r[1])));
    for r in &rows {
        let p = r[0] / 1e-4 * r[1];
        assert!((r[2] * 1e5 - p).abs() <= 1e-9 * p, "p = R Q at {r:?}");
    }
    // The statistics file against the column, the quantiles as R's and NumPy's default.
    let text = std::fs::read_to_string(path.with_file_name("sample.csv")).unwrap();
    let line = text.lines().find(|l| l.starts_with("r.p1 [bar],")).unwrap();
    let f: Vec<f64> = line
        .split(',')
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    let mut p: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    p.sort_by(f64::total_cmp);
    let (m, s) = mean_sd(2);
    let q = |x: f64| {
        let h = (p.len() - 1) as f64 * x;
        let i = h.floor() as usize;
        p[i] + (h - h.floor()) * (p[(i + 1).min(p.len() - 1)] - p[i])
    };
    assert_eq!(f[0], 2000.0);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(f[1], m) && close(f[2], s), "{line}");
    assert!(close(f[3], p[0]) && close(f[9], p[1999]));
    for (k, x) in [0.05, 0.25, 0.5, 0.75, 0.95].into_iter().enumerate() {
        assert!(
            close(f[4 + k], q(x)),
            "quantile {x}: {} against {}",
            f[4 + k],
            q(x)
        );
    }

    let (model, plan) = load("monte_carlo.spec", "Hypercube", PlanProcess::Static);
    let path = out("hypercube/static.csv");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    run_static(&model, &plan, &path).unwrap();
    let (_, rows) = read(&path);
    for (c, lo, hi) in [(0, 1.8e5, 2.2e5), (1, 1e-4, 2e-4)] {
        let mut strata: Vec<usize> = rows
            .iter()
            .map(|r| ((r[c] - lo) / (hi - lo) * 100.0).floor() as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..100).collect::<Vec<_>>(), "column {c}");
    }
}

/// A static sweep runs its lines (one turn of the first sweep each, warm-started point to
/// point from a cold start) on any number of threads with the same bytes: the transmission's
/// three speeds on one thread and on three.
#[test]
fn a_static_sweep_writes_the_same_bytes_on_any_number_of_threads() {
    let path = repo_root().join("specs/schemes/transmission_steady.spec");
    let (model, plan) = load_scheme(&path, "TransmissionSteady", PlanProcess::Static);
    let mut bytes = Vec::new();
    for jobs in [1, 3] {
        let csv = out(&format!("static-jobs-{jobs}/static.csv"));
        std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
        let summary =
            multipole_run::run_static_jobs(&model, &plan, &csv, None, None, Some(jobs)).unwrap();
        assert!(summary.failed.is_empty());
        assert_eq!(summary.rows, 363);
        bytes.push(std::fs::read(&csv).unwrap());
    }
    assert_eq!(bytes[0], bytes[1]);
}

/// A relay that chatters (`sliding.spec`: no hysteresis, the state driven onto the threshold
/// from both sides) is not located at every crossing: a mode that switched less than a step
/// before is switched at the step's end, so the slide costs about what a step does (four
/// evaluations, one at its end, a row's), where locating every crossing took 64 located
/// switches a step, 933 evaluations. The state reaches 0 at t = 1 and stays within a step's
/// travel of it.
#[test]
fn a_chattering_relay_slides_at_the_cost_of_its_steps() {
    let (model, plan) = load("sliding.spec", "Sliding", PlanProcess::Dynamic);
    let path = out("sliding.csv");
    let ran = run_dynamic(&model, &plan, &path, &DynamicOptions::default()).unwrap();
    let multipole_run::Integrated {
        steps, evaluations, ..
    } = ran.integrator.unwrap();
    assert_eq!(steps, 3000);
    assert!(
        evaluations <= 7 * steps,
        "{evaluations} evaluations over {steps} steps"
    );
    for r in &read(&path).1 {
        let exact = (1.0 - r[0]).max(0.0);
        assert!((r[1] - exact).abs() <= 2e-3, "t = {}: x = {}", r[0], r[1]);
    }
}

/// The adaptive methods on the same relay: after each switch they start again with the step
/// they last took (diffsol's own first step, reckoned from the states' size, is 1e-7 s with
/// the state at zero: the run took over 60 s, 10⁴ steps for every millisecond of sliding).
/// The state slides within one longest step (the recording interval, 1e-2 s, at a rate of 1)
/// of the threshold.
#[test]
fn a_chattering_relay_slides_under_the_adaptive_methods_too() {
    use multipole_model::process::Method;
    let (model, plan) = load("sliding.spec", "Sliding", PlanProcess::Dynamic);
    for method in [Method::Bdf, Method::Dopri5] {
        let path = out(&format!("sliding-{method:?}.csv"));
        let opts = DynamicOptions {
            method: Some(method),
            ..DynamicOptions::default()
        };
        let ran = run_dynamic(&model, &plan, &path, &opts).unwrap();
        let steps = ran.integrator.unwrap().steps;
        // 3 s at no more than 1e-2 s a step, twice over for the switches.
        assert!(steps <= 600, "{method:?}: {steps} steps");
        for r in &read(&path).1 {
            let exact = (1.0 - r[0]).max(0.0);
            assert!(
                (r[1] - exact).abs() <= 1e-2 * (1.0 + 1e-9),
                "{method:?}: t = {}: x = {}",
                r[0],
                r[1]
            );
        }
    }
}
