//! The transmission in dynamics (issue 7): `specs/schemes/transmission_dynamic.spec` against the
//! paper's reported behaviour (R23 to R30 of `shared/reference/transmission-models.md` §5, with
//! the tolerances), against the steady-state scheme at 100 N m, without a disturbance,
//! without its check valve, and BDF against RK4 at 1e-6 s. `docs/transmission.md`'s dynamic
//! table is written by this test (`UPDATE_DOCS=1`) and checked against a run otherwise.

use std::sync::OnceLock;

use multipole_model::process::{InitMode, Method, Source};
use multipole_model::{Expr, FlatModel};
use multipole_plan::{Plan, PlanProcess};
use multipole_run::{DynamicOptions, run_dynamic, run_static};
use multipole_tests::{Table, load_scheme, out_path, refresh_doc_part, repo_root};

fn scheme() -> (FlatModel, Plan) {
    let path = repo_root().join("specs/schemes/transmission_dynamic.spec");
    load_scheme(&path, "TransmissionDynamic", PlanProcess::Dynamic)
}

fn run(model: &FlatModel, plan: &Plan, method: Method, until: f64, tag: &str) -> Table {
    let csv = out_path(&format!("transmission-{tag}.csv"));
    let opts = DynamicOptions {
        method: Some(method),
        until: Some(until),
        ..DynamicOptions::default()
    };
    run_dynamic(model, plan, &csv, &opts).unwrap_or_else(|e| panic!("{tag}: {e}"));
    Table::read(&csv)
}

/// The whole 3 s transient with BDF, shared by the tests below.
fn transient() -> &'static Table {
    static RUN: OnceLock<Table> = OnceLock::new();
    RUN.get_or_init(|| {
        let (model, plan) = scheme();
        run(&model, &plan, Method::Bdf, 3.0, "bdf")
    })
}

/// The transient continued until it has settled (8 s; at 3 s the actuator is still speeding up).
fn settled() -> &'static Table {
    static RUN: OnceLock<Table> = OnceLock::new();
    RUN.get_or_init(|| {
        let (model, plan) = scheme();
        run(&model, &plan, Method::Bdf, 8.0, "bdf-settled")
    })
}

/// The steady-state scheme's point at 1500 rpm and 100 N m, with the control pistons' friction
/// against their last motion: out (`dir` 1, a rising load, the scheme as written) or back
/// (`dir` -1, a falling load, as at the end of the impulse).
fn steady_at_100(dir: f64) -> &'static Table {
    static RISING: OnceLock<Table> = OnceLock::new();
    static FALLING: OnceLock<Table> = OnceLock::new();
    let cell = if dir > 0.0 { &RISING } else { &FALLING };
    cell.get_or_init(|| {
        let path = repo_root().join("specs/schemes/transmission_steady.spec");
        let (mut model, plan) = load_scheme(&path, "TransmissionSteady", PlanProcess::Static);
        model.set("dir", dir).unwrap();
        let csv = out_path(&format!("transmission-steady-for-dynamic-{dir}.csv"));
        run_static(&model, &plan, &csv).unwrap();
        let mut t = Table::read(&csv);
        let (m, n) = (t.col("acr.M2"), t.col("md.n"));
        t.rows.retain(|r| r[m] == 100.0 && r[n] == 1500.0);
        t
    })
}

/// The quantities compared between the steady scheme and the transient: name, the steady
/// scheme's column, the dynamic scheme's.
const COMPARED: [(&str, &str, &str); 6] = [
    ("actuator speed, rad/s", "acr.om2", "acr.om2"),
    ("pump pressure, Pa", "pv.p1", "pv.p1"),
    ("pump angle, deg", "pv.alpha", "pv.alpha"),
    ("motor angle, deg", "mh.alpha", "mh.alpha"),
    ("feeding pressure, Pa", "prv1.p1", "ieh_feed.p"),
    ("flushing pressure, Pa", "prv2.p1", "vf.p1"),
];

/// The spring and preloads of the control cylinders, as in the library and the scheme.
const SPRING: f64 = 8e11 * 0.0034 * 0.0034 * 0.0034 * 0.0034 / (8.0 * 0.024 * 0.024 * 0.024 * 5.0);
const Y0_PUMP: f64 = 1.3e-3;
const Y0_MOTOR: f64 = -7.3e-3;
const A2: f64 = std::f64::consts::PI * (0.04 * 0.04 - 0.035 * 0.035) / 4.0;

/// Coulomb friction's largest force on a control piston at a pressure difference `dp`.
fn friction(dp: f64) -> f64 {
    30.0 + 5e-7 * dp.abs()
}

/// The frequency of a signal's oscillation about its running mean (over 67 ms) from `from` for
/// `span` seconds, by its zero crossings, and the oscillation's amplitude in the first 70 ms and
/// after `span`.
fn ringing(s: &[(f64, f64)], from: f64, span: f64) -> (f64, f64, f64) {
    let w = 33;
    let hp: Vec<(f64, f64)> = (0..s.len())
        .filter(|&i| s[i].0 >= from && s[i].0 <= from + span + 0.05)
        .map(|i| {
            let win = &s[i.saturating_sub(w)..(i + w + 1).min(s.len())];
            let mean = win.iter().map(|p| p.1).sum::<f64>() / win.len() as f64;
            (s[i].0, s[i].1 - mean)
        })
        .collect();
    let crossings: Vec<f64> = hp
        .windows(2)
        .filter(|p| p[0].0 <= from + span && p[0].1 * p[1].1 < 0.0)
        .map(|p| p[1].0)
        .collect();
    let n = crossings.len();
    assert!(n > 2, "no ringing after {from}");
    let f = (n - 1) as f64 / 2.0 / (crossings[n - 1] - crossings[0]);
    let amp = |lo: f64, hi: f64| {
        hp.iter()
            .filter(|p| p.0 >= lo && p.0 <= hi)
            .map(|p| p.1.abs())
            .fold(0.0, f64::max)
    };
    (
        f,
        amp(from, from + 0.07),
        amp(from + span, from + span + 0.05),
    )
}

/// The time after `from` at which `name` has gone `share` of the way from its value at `from`
/// to its value at `to`.
fn time_to(r: &Table, name: &str, from: f64, to: f64, share: f64) -> f64 {
    let (a, b) = (r.at(from, name), r.at(to, name));
    let goal = a + share * (b - a);
    r.series(name)
        .into_iter()
        .find(|&(t, v)| t >= from && (v - goal) * (b - a) >= 0.0)
        .map(|(t, _)| t - from)
        .unwrap()
}

#[test]
fn without_a_disturbance_the_equilibrium_holds() {
    let (mut model, plan) = scheme();
    let process = model.dynamic_process.as_mut().unwrap();
    process.inputs[0].source = Source::Const {
        value: Expr::Num(100.0),
    };
    let r = run(&model, &plan, Method::Bdf, 0.5, "quiet");
    for (j, name) in r.head.iter().enumerate().skip(1) {
        let x0 = r.rows[0][j];
        // The scale of a column that starts at zero (a speed, a displacement flow) is that of
        // the disturbed transient.
        let scale = if x0.abs() > 0.0 {
            x0.abs()
        } else {
            let t = transient();
            let k = t.col(name.split(' ').next().unwrap());
            t.rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max)
        };
        let drift = r
            .rows
            .iter()
            .map(|row| (row[j] - x0).abs())
            .fold(0.0, f64::max);
        assert!(drift <= 1e-6 * scale, "{name}: drift {drift} of {scale}");
    }
}

/// The paper's way to the initial state, a run without a disturbance from approximate values
/// (here the steady scheme's, as written in the scheme), against the equilibrium solved for:
/// they agree within 1 % (the pressures within 1e-4); the pistons stay within friction's band
/// of where they started, and so the run ends there rather than at the frictionless balance.
#[test]
fn a_quiet_run_from_the_steady_values_agrees_with_the_equilibrium() {
    let (mut model, plan) = scheme();
    let process = model.dynamic_process.as_mut().unwrap();
    process.inputs[0].source = Source::Const {
        value: Expr::Num(100.0),
    };
    process.init = InitMode::Given;
    let quiet = run(&model, &plan, Method::Bdf, 3.0, "quiet-given");
    let t = transient();
    for (name, tol) in [
        ("acr.om2", 0.01),
        ("pv.p1", 0.01),
        ("pv.alpha", 0.01),
        ("mh.alpha", 0.01),
        ("ieh_feed.p", 1e-4),
        ("vf.p1", 1e-4),
    ] {
        let (a, b) = (quiet.last(name), t.at(0.0, name));
        assert!((a - b).abs() <= tol * b.abs(), "{name}: {a} against {b}");
    }
    for (y, fh, fsp, y0) in [
        ("spp.y", "spp.Fh", "spp.Fsp", Y0_PUMP),
        ("spm.y", "spm.Fh", "spm.Fsp", Y0_MOTOR),
    ] {
        let net = quiet.last(fh) - quiet.last(fsp) - SPRING * (y0 + quiet.last(y));
        assert!(
            net.abs() <= 1.01 * friction(quiet.last(fh) / A2),
            "{y}: {net}"
        );
    }
}

/// The end of the transient against the steady-state scheme at 100 N m. The load has fallen, so
/// the control pistons came back and friction holds them out: the settled transient is the
/// steady scheme with `dir` -1 (within 0.2 %, the issue asks 1 %); at 3 s, the paper's end,
/// all but the actuator's speed are within 1 % and the speed is still rising towards it. The
/// steady states of a rising and a falling load lie on either side of the frictionless
/// equilibrium (the transient's start), each within friction's band of it.
#[test]
fn the_settled_transient_is_the_steady_state_of_a_falling_load() {
    let (t, end, falling, rising) = (
        transient(),
        settled(),
        steady_at_100(-1.0),
        steady_at_100(1.0),
    );
    for (_, steady, dynamic) in COMPARED {
        let (a, b) = (end.last(dynamic), falling.last(steady));
        assert!(
            (a - b).abs() <= 2e-3 * b.abs(),
            "{dynamic} settled: {a} against {b}"
        );
        let at3 = t.last(dynamic);
        if dynamic == "acr.om2" {
            assert!(at3 < a && t.at(2.5, dynamic) < at3 && a - at3 <= 0.015 * b);
        } else {
            assert!(
                (at3 - b).abs() <= 0.01 * b.abs(),
                "{dynamic} at 3 s: {at3} against {b}"
            );
        }
    }
    for (y, fh, fsp, y0) in [
        ("spp.y", "spp.Fh", "spp.Fsp", Y0_PUMP),
        ("spm.y", "spm.Fh", "spm.Fsp", Y0_MOTOR),
    ] {
        let net = |r: &Table, at_end: bool| {
            let pick = |n: &str| if at_end { r.last(n) } else { r.at(0.0, n) };
            pick(fh) - pick(fsp) - SPRING * (y0 + pick(y))
        };
        let dp = end.last(fh) / A2;
        // Settled, the piston is held back by friction (the spring pulls it in harder than the
        // pressure pushes it out, by less than the friction); at the start it is at the
        // frictionless balance.
        assert!(
            net(end, true) < 0.0 && -net(end, true) <= 1.01 * friction(dp),
            "{y}: {}",
            net(end, true)
        );
        assert!(
            net(t, false).abs() <= 1e-6 * t.last(fh),
            "{y}: {}",
            net(t, false)
        );
        let (up, eq, down) = (rising.last(y), t.at(0.0, y), falling.last(y));
        assert!(
            up < eq && eq < down,
            "{y}: rising {up}, equilibrium {eq}, falling {down}"
        );
        assert!(
            down - up <= 2.02 * friction(dp) / SPRING,
            "{y}: {up} to {down}"
        );
    }
}

/// R26, R27: the feeding and flushing pressures settle at 11.1e5 and 5.2e5 Pa, the feed pump's
/// flow at 2.38e-4 m3/s (within 5 %).
#[test]
fn the_feeding_pressures_and_the_feed_flow_settle_at_the_papers_values() {
    let t = transient();
    for (name, paper) in [("ieh_feed.p", 11.1e5), ("vf.p1", 5.2e5), ("pc.Q", 2.38e-4)] {
        let v = t.last(name);
        assert!(
            (v - paper).abs() <= 0.05 * paper,
            "{name}: {v} against {paper}"
        );
    }
}

/// R24: the actuator's speed follows the impulse without overshoot, and its response to the
/// drop takes longer than its response to the rise.
#[test]
fn the_actuator_speed_follows_the_impulse_without_overshoot() {
    let t = transient();
    let w = t.series("acr.om2");
    for p in w.windows(2) {
        let (t1, dv) = (p[1].0, p[1].1 - p[0].1);
        if t1 <= 1.01 {
            assert!(dv <= 1e-9, "rising at {t1}");
        } else if t1 > 1.02 {
            assert!(dv >= -1e-9, "falling at {t1}");
        }
    }
    let (start, low, end) = (
        t.at(0.0, "acr.om2"),
        t.at(1.01, "acr.om2"),
        t.last("acr.om2"),
    );
    assert!(
        low < 0.6 * start && end > 0.95 * start,
        "{start} {low} {end}"
    );
    let rise = time_to(t, "acr.om2", 0.0, 1.01, 0.63);
    let drop = time_to(t, "acr.om2", 1.01, 3.0, 0.63);
    assert!(drop > 1.5 * rise, "rise {rise} s, drop {drop} s");
}

/// R25: the engine's speed rings near 15 Hz after the rise and after the drop, and has settled
/// within about 0.25 s (the amplitude below a twentieth of its first swing).
#[test]
fn the_engine_speed_rings_near_15_hz_and_settles_within_a_quarter_second() {
    let t = transient();
    let om = t.series("md.om");
    for from in [0.01, 1.02] {
        let (f, first, after) = ringing(&om, from, 0.25);
        assert!((f - 15.0).abs() <= 1.5, "{f} Hz after {from}");
        assert!(after < 0.05 * first, "{after} against {first}");
    }
}

/// R29: without the check valve the feeding flow turns negative during the load's drop (the
/// paper: at 1.025 s); with it, never.
#[test]
fn without_the_check_valve_the_feeding_flow_reverses_during_the_drop() {
    let t = transient();
    let q4 = t.series("ieh_low.Q4");
    assert!(
        q4.iter().all(|p| p.1 >= -1e-12),
        "reverse flow through the check valve"
    );
    let (mut model, plan) = scheme();
    model.set("cv.check", 0.0).unwrap();
    let r = run(&model, &plan, Method::Bdf, 1.2, "no-check");
    let q4 = r.series("ieh_low.Q4");
    let reversed: Vec<&(f64, f64)> = q4.iter().filter(|p| p.1 < 0.0).collect();
    assert!(!reversed.is_empty());
    assert!(
        reversed.iter().all(|p| p.0 > 1.01 && p.0 < 1.1),
        "{reversed:?}"
    );
    let most = q4.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert!((most.0 - 1.025).abs() <= 0.01, "{most:?}");
}

/// The implicit method against RK4 at the paper's 1e-6 s over the rise of the load (the whole
/// 3 s is the benchmark's): within 0.5 % of each recorded variable's range.
#[test]
fn bdf_and_rk4_at_a_microsecond_agree() {
    let (model, plan) = scheme();
    let rk4 = run(&model, &plan, Method::Rk4, 0.05, "rk4");
    let bdf = transient();
    for (j, name) in rk4.head.iter().enumerate().skip(1) {
        let k = bdf.col(name.split(' ').next().unwrap());
        let range = bdf.rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
        for r in &rk4.rows {
            let b = bdf.at(r[0], name.split(' ').next().unwrap());
            assert!(
                (r[j] - b).abs() <= 0.005 * range,
                "{name} at {}: {} against {b}",
                r[0],
                r[j]
            );
        }
    }
}

fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 1e-2) {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

/// The comparison with the paper's dynamic numbers, for `docs/transmission.md`.
#[test]
fn the_dynamic_comparison_table_is_up_to_date() {
    let t = transient();
    let om = t.series("md.om");
    let (f_rise, a_rise, e_rise) = ringing(&om, 0.01, 0.25);
    let (f_drop, a_drop, e_drop) = ringing(&om, 1.02, 0.25);
    let rise = time_to(t, "acr.om2", 0.0, 1.01, 0.63);
    let drop = time_to(t, "acr.om2", 1.01, 3.0, 0.63);
    let (mut model, plan) = scheme();
    model.set("cv.check", 0.0).unwrap();
    let nc = run(&model, &plan, Method::Bdf, 1.2, "no-check-table");
    let q4 = nc.series("ieh_low.Q4");
    let first = q4.iter().find(|p| p.1 < 0.0).unwrap();
    let most = q4.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let rows: Vec<(&str, &str, String, String)> = vec![
        ("R23", "set-up", "Δt 1e-6 s RK4, 3 s, 1500 rpm, load 100 N m + 200 N m impulse (rise and drop 0.01 s, 1 s)".into(), "the same (`method rk4; step 1e-6;`), BDF as the fast alternative".into()),
        ("R24", "actuator speed", "exponential, drop ≈ 2 × longer than rise".into(), format!("no overshoot; 63 % of the change {rise:.3} s after the rise, {drop:.3} s after the drop ({:.1} ×)", drop / rise)),
        ("R25", "engine speed", "oscillates at 15 Hz for 0.25 s at rise and drop".into(), format!("{f_rise:.1} Hz and {f_drop:.1} Hz; swing {a_rise:.2} and {a_drop:.2} rad/s, after 0.25 s {e_rise:.3} and {e_drop:.3}")),
        ("R26", "feeding, flushing pressure at the end", "11.1e5, 5.2e5 Pa".into(), format!("{}, {} Pa ({:+.1} %, {:+.1} %)", num(t.last("ieh_feed.p")), num(t.last("vf.p1")), 100.0 * (t.last("ieh_feed.p") / 11.1e5 - 1.0), 100.0 * (t.last("vf.p1") / 5.2e5 - 1.0))),
        ("R27", "feed pump flow at the end", "2.38e-4 m3/s".into(), format!("{} m3/s ({:+.1} %)", num(t.last("pc.Q")), 100.0 * (t.last("pc.Q") / 2.38e-4 - 1.0))),
        ("R28", "relief and feeding flows at the end", "1.87e-4 and 0.51e-4 m3/s".into(), format!("{} and {} m3/s", num(t.last("ieh_feed.Q3")), num(t.last("ieh_feed.Q2")))),
        ("R29", "feeding flow Q4 during the drop", "negative at 1.025 s without the check valve; with it, never".into(), format!("without: negative from {:.3} s, least {} m3/s at {:.3} s; with: never below {}", first.0, num(most.1), most.0, num(t.series("ieh_low.Q4").iter().map(|p| p.1).fold(f64::MAX, f64::min)))),
        ("R30", "pistons and angles", "pump and motor piston strokes and the motor angle move together, the pump angle opposite".into(), format!("pump stroke {} → {} m, motor stroke {} → {} m, motor angle {:.2} → {:.2}°, pump angle {:.2} → {:.2}° (start → end of the impulse)", num(t.at(0.0, "spp.y")), num(t.at(1.01, "spp.y")), num(t.at(0.0, "spm.y")), num(t.at(1.01, "spm.y")), t.at(0.0, "mh.alpha"), t.at(1.01, "mh.alpha"), t.at(0.0, "pv.alpha"), t.at(1.01, "pv.alpha"))),
    ];
    let mut table = String::from("| R | quantity | paper | ours |\n|---|---|---|---|\n");
    for (id, what, paper, ours) in rows {
        table.push_str(&format!("| {id} | {what} | {paper} | {ours} |\n"));
    }
    let (end, falling, rising) = (settled(), steady_at_100(-1.0), steady_at_100(1.0));
    table.push_str("\nThe end of the transient against the steady-state scheme at 100 N m (1500 rpm), with the control pistons' friction against a rising load (`dir` 1, the scheme as written) and a falling one (`dir` -1, as after the impulse):\n\n| quantity | steady, rising load | steady, falling load | start (equilibrium) | 3 s | settled (8 s) | settled − steady (falling) |\n|---|---|---|---|---|---|---|\n");
    for (name, steady, dynamic) in COMPARED {
        let (a, b) = (falling.last(steady), end.last(dynamic));
        table.push_str(&format!(
            "| {name} | {} | {} | {} | {} | {} | {:+.3} % |\n",
            num(rising.last(steady)),
            num(a),
            num(t.at(0.0, dynamic)),
            num(t.last(dynamic)),
            num(b),
            100.0 * (b / a - 1.0)
        ));
    }
    refresh_doc_part(
        "docs/transmission.md",
        "dynamic table",
        &table,
        "transmission_dynamic",
    );
}

/// The paper's two dynamic flow openings are one law in two causalities: RPPC's flow, fed to
/// RPC_rel_dyn at the same lift, gives back the inlet pressure; the flow is
/// `mu_o A sqrt(2 dp / rho)` with the conical poppet's area.
#[test]
fn the_two_dynamic_openings_are_inverses() {
    let t = Table::of_static_case("openings.spec", "Openings");
    let (rows, c) = (&t.rows, |n: &str| t.col(n));
    let (sb, cb) = (15f64.to_radians().sin(), 15f64.to_radians().cos());
    assert_eq!(rows.len(), 16);
    for r in rows {
        let (p1, y) = (r[c("hi.p0")], r[c("lift.y")]);
        assert!((r[c("b.p1")] - p1).abs() <= 1e-9 * p1, "{r:?}");
        let area = std::f64::consts::PI * 0.004 * y * sb * (1.0 - y * sb * cb / 0.004) + 1e-10;
        let q = 0.8 * area * (2.0 * (p1 - 1e5) / r[c("a.rho")]).sqrt();
        assert!((r[c("a.Q")] - q).abs() <= 1e-12 * q, "{r:?}");
    }
}

/// Two ways to the initial state agree: `init steady` (the steady plan of the same model, its
/// tears started from the transient's plan at the written values) and `init equilibrium`
/// (Newton on der = 0 for the states) start the transient at the same state, within 1e-6 of
/// each recorded variable (the speeds and displacement flows that are zero, within 1e-12).
#[test]
fn init_steady_and_init_equilibrium_start_at_the_same_state() {
    let (mut model, plan) = scheme();
    model.dynamic_process.as_mut().unwrap().init = InitMode::Steady;
    let s = run(&model, &plan, Method::Bdf, 0.002, "init-steady");
    let e = transient();
    assert_eq!(s.head, e.head);
    for (j, name) in s.head.iter().enumerate().skip(1) {
        let (a, b) = (s.rows[0][j], e.rows[0][j]);
        assert!(
            (a - b).abs() <= 1e-6 * b.abs() + 1e-12,
            "{name}: {a} against {b}"
        );
    }
}
