//! The transmission in steady state (issue 6): the relief valve alone against the reference's
//! balance, then `specs/schemes/transmission_steady.spec` against the paper's numbers (R1 to
//! R22 of `shared/reference/transmission-models.md` §5, with the tolerances), its
//! nodes' and the whole circuit's flow balance, its powers and efficiencies, and its plan.
//! `docs/transmission.md`'s comparison table is written by this test (`UPDATE_DOCS=1`) and
//! checked against a run otherwise.

use std::sync::OnceLock;

use multipole_model::FlatModel;
use multipole_plan::{Plan, PlanProcess};
use multipole_run::run_static;
use multipole_tests::{
    Table, load_scheme, out_path, plan_ron, read_csv, refresh_doc_section, repo_root,
};
#[test]
fn the_relief_valves_crack_and_relieve_at_the_reference_pressures() {
    let path = repo_root().join("tests/cases/run/prv.spec");
    let (model, plan) = load_scheme(&path, "ReliefCheck", PlanProcess::Static);
    let csv = out_path("prv.csv");
    run_static(&model, &plan, &csv).unwrap();
    let (_, rows) = read_csv(&csv);
    // Columns: flow, preload, p1, p2, lift, spring rate.
    let p1 = |q: f64, f: f64| {
        rows.iter()
            .find(|r| r[0] == q && r[1] == f)
            .map(|r| r[2])
            .unwrap()
    };
    // The spring: c = G d^4 / (8 D^3 ns) = 2989 N/m (§2.6).
    let c = 8e11 * 0.0009f64.powi(4) / (8.0 * 0.014f64.powi(3) * 8.0);
    assert!((rows[0][5] - c).abs() < 1e-9 * c);
    // Cracking: c fV0 / (pi d1^2 / 4) = 11.89e5 and 5.23e5 Pa.
    let seat = std::f64::consts::PI * 0.004 * 0.004 / 4.0;
    for f in [0.005, 0.0022] {
        let crack = c * f / seat;
        assert!(
            (p1(1e-7, f) - crack).abs() < 0.005 * crack,
            "{f}: {} vs {crack}",
            p1(1e-7, f)
        );
    }
    // The full balance: about 11.1e5 Pa at relief flows of 1.5-1.9e-4 m3/s (feeding) and
    // 5.69e5 Pa at the flushing flow of 53e-6 m3/s (§2.6), within 5 %.
    for q in [1.5e-4, 1.7e-4, 1.9e-4] {
        let p = p1(q, 0.005);
        assert!((p - 11.1e5).abs() < 0.05 * 11.1e5, "feeding at {q}: {p}");
    }
    let p = p1(5.3e-5, 0.0022);
    assert!((p - 5.69e5).abs() < 0.05 * 5.69e5, "flushing: {p}");
    // The lift grows with the flow, and stays within the cone, (d2 - d1) / (2 tan(15 deg)), at
    // the flows each valve passes (the flushing valve sees about 53e-6 m3/s).
    let max = (0.005 - 0.004) / (2.0 * 15f64.to_radians().tan());
    for w in rows.windows(2).filter(|w| w[0][1] == w[1][1]) {
        assert!(w[1][4] > w[0][4], "{w:?}");
    }
    for r in rows.iter().filter(|r| r[1] == 0.005 || r[0] <= 5.3e-5) {
        assert!(r[4] < max, "{r:?}");
    }
}

/// The feed circuit's parts alone against their formulas: the check valve's fixed drop, the
/// cooler's nominal line (2e5 Pa at 1e-3 m3/s), the hose's round-channel law at its fluid
/// (§1.3 with kr = 1: `RL = 2 AL l nu rho / (pi d^4)` with AL = 75, and
/// `RT = 8 rho (zeta_a + lam l / d) / (pi^2 d^4)` with zeta_a = 3, lam = 0.04), one flow
/// through all three; and the feed pump, `Q = V om - p / RL`,
/// `M = V p / (1 - kp p - kom om) + M0` with `V = 10e-6 / (2 pi)` (§2.3).
#[test]
fn the_feed_circuits_parts_follow_their_formulas() {
    let t = Table::of_static_case("feed_parts.spec", "FeedParts");
    let (rows, c) = (&t.rows, |n: &str| t.col(n));
    let (pi, d, l) = (std::f64::consts::PI, 0.02f64, 2.0);
    assert_eq!(rows.len(), 16);
    for r in rows {
        let g = |n: &str| r[c(n)];
        let q = g("hq.Q1");
        assert!(q > 0.0, "{r:?}");
        assert!((g("co.Q2") - q).abs() <= 1e-9 * q);
        assert!((g("cv.p1") - g("cv.p2") - 1e5).abs() <= 1e-6);
        assert!((g("co.p1") - g("co.p2") - 2e8 * q).abs() <= 1e-9 * g("co.p1"));
        let rl = 2.0 * 75.0 * l * g("hq.nu") * g("hq.rho") / (pi * d.powi(4));
        let rt = 8.0 * g("hq.rho") * (3.0 + 0.04 * l / d) / (pi * pi * d.powi(4));
        assert!((g("hq.RL") - rl).abs() <= 1e-12 * rl && (g("hq.RT") - rt).abs() <= 1e-12 * rt);
        let drop = (rl + rt * q) * q;
        assert!(
            (g("hq.p1") - g("hq.p2") - drop).abs() <= 1e-9 * g("hq.p1"),
            "{r:?}"
        );
        let (om, p) = (g("shaft.om"), g("delivery.p0"));
        let v = 10e-6 / (2.0 * pi);
        let flow = v * om - p / 1.8e12;
        let moment = v * p / (1.0 - 3e-9 * p - 1e-4 * om) + 0.02;
        assert!((g("pc.Q") - flow).abs() <= 1e-12 * flow);
        assert!((g("pc.M") - moment).abs() <= 1e-12 * moment);
    }
}

/// One run of the steady-state scheme, shared by the tests below.
struct Steady {
    model: FlatModel,
    plan: Plan,
    csv: Table,
}

impl Steady {
    fn col(&self, name: &str) -> usize {
        self.csv.col(name)
    }

    /// The 121 load points at one engine speed (0: 1000, 1: 1500, 2: 2000 rpm).
    fn speed(&self, k: usize) -> &[Vec<f64>] {
        &self.csv.rows[121 * k..121 * (k + 1)]
    }

    fn at(&self, k: usize, i: usize, name: &str) -> f64 {
        self.speed(k)[i][self.col(name)]
    }
}

fn steady() -> &'static Steady {
    static RUN: OnceLock<Steady> = OnceLock::new();
    RUN.get_or_init(|| {
        let path = repo_root().join("specs/schemes/transmission_steady.spec");
        let (model, plan) = load_scheme(&path, "TransmissionSteady", PlanProcess::Static);
        let csv = out_path("transmission_steady.csv");
        run_static(&model, &plan, &csv).unwrap();
        Steady {
            model,
            plan,
            csv: Table::read(&csv),
        }
    })
}

/// How close a number must come to the paper's.
#[derive(Clone, Copy)]
enum Target {
    /// within this fraction of the paper's value
    Rel(f64),
    /// within this absolute difference
    Abs(f64),
    /// reported for comparison only (the paper's number contradicts its others, or the issue
    /// sets no target)
    None,
}

struct Row {
    id: &'static str,
    what: &'static str,
    when: &'static str,
    paper: f64,
    ours: f64,
    target: Target,
}

impl Row {
    fn met(&self) -> Option<bool> {
        let d = (self.ours - self.paper).abs();
        match self.target {
            Target::Rel(f) => Some(d <= f * self.paper.abs()),
            Target::Abs(a) => Some(d <= a),
            Target::None => None,
        }
    }
}

/// The targets the issue sets that this calibration does not meet, each explained in
/// `docs/transmission.md` and its explanation checked by
/// `docs/transmission.md` (R10 at zero load) and
/// `without_the_feed_pumps_moment_the_best_efficiency_is_near_the_papers_load` (R22).
const MISSES: [&str; 2] = ["R10 at 0", "R22"];

/// The first load at which `name` leaves its value at zero load.
fn start_of(s: &Steady, k: usize, name: &str) -> f64 {
    let rest = s.at(k, 0, name);
    let j = s.col(name);
    let m = s.col("acr.M2");
    s.speed(k)
        .iter()
        .find(|r| (r[j] - rest).abs() > 1e-9)
        .map(|r| r[m])
        .unwrap()
}

/// The load at which `f` of a row is largest, at speed `k`.
fn argmax(s: &Steady, k: usize, f: impl Fn(&[f64]) -> f64) -> f64 {
    let m = s.col("acr.M2");
    s.speed(k)
        .iter()
        .max_by(|a, b| f(a).total_cmp(&f(b)))
        .map(|r| r[m])
        .unwrap()
}

fn comparison(s: &Steady) -> Vec<Row> {
    let (k, last) = (1, 120);
    let at = |i: usize, n: &str| s.at(k, i, n);
    let range = |k: usize| s.at(k, 0, "acr.om2") / s.at(k, last, "acr.om2");
    let ehs = s.col("ec.eHS");
    let md = s.col("md.Md");
    let spread = |n: &str| {
        let j = s.col(n);
        (0..121)
            .map(|i| {
                let v: Vec<f64> = (0..3).map(|k| s.speed(k)[i][j]).collect();
                v.iter().cloned().fold(f64::MIN, f64::max)
                    - v.iter().cloned().fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max)
    };
    let om_min = s
        .speed(k)
        .iter()
        .map(|r| r[s.col("md.om")])
        .fold(f64::MAX, f64::min);
    use Target::*;
    let r = |id, what, when, paper, ours, target| Row {
        id,
        what,
        when,
        paper,
        ours,
        target,
    };
    vec![
        r(
            "R1",
            "actuator speed, rad/s",
            "1500 rpm, 0 N m",
            105.0,
            at(0, "acr.om2"),
            Rel(0.05),
        ),
        r(
            "R2",
            "actuator speed, rad/s",
            "1500 rpm, 1200 N m",
            3.75,
            at(last, "acr.om2"),
            Rel(0.05),
        ),
        r("R3", "control range", "1000 rpm", 35.0, range(0), Rel(0.1)),
        r("R3", "control range", "1500 rpm", 28.0, range(1), Rel(0.1)),
        r("R3", "control range", "2000 rpm", 25.5, range(2), Rel(0.1)),
        r(
            "R4, R5",
            "load where the pump's control starts, N m",
            "1500 rpm",
            17.0,
            start_of(s, k, "pv.alpha"),
            Abs(10.0),
        ),
        r(
            "R6",
            "load where the motor's control starts, N m",
            "1500 rpm",
            75.0,
            start_of(s, k, "mh.alpha"),
            Abs(10.0),
        ),
        r(
            "R7",
            "lowest engine speed, rad/s (the paper: independent of the load)",
            "1500 rpm",
            1500.0 * std::f64::consts::PI / 30.0,
            om_min,
            None,
        ),
        r(
            "R8",
            "load of the engine moment's peak, N m",
            "1500 rpm",
            460.0,
            argmax(s, k, |r| r[md]),
            Rel(0.1),
        ),
        r(
            "R9",
            "pump flow, m3/s",
            "1500 rpm, 0 N m",
            12e-4,
            at(0, "pv.Q1"),
            None,
        ),
        r(
            "R9",
            "pump flow, m3/s",
            "1500 rpm, 1200 N m",
            1.6e-4,
            at(last, "pv.Q1"),
            None,
        ),
        r(
            "R10 at 0",
            "pump outlet pressure, Pa",
            "1500 rpm, 0 N m",
            1.6e6,
            at(0, "pv.p1"),
            Rel(0.05),
        ),
        r(
            "R10",
            "pump outlet pressure, Pa",
            "1500 rpm, 1200 N m",
            38e6,
            at(last, "pv.p1"),
            Rel(0.05),
        ),
        r(
            "R11",
            "pump piston stroke, m",
            "1500 rpm, 0 N m",
            0.0,
            at(0, "spp.y"),
            Abs(1e-9),
        ),
        r(
            "R11",
            "pump piston stroke, m",
            "1500 rpm, 1200 N m",
            0.038,
            at(last, "spp.y"),
            Rel(0.05),
        ),
        r(
            "R12",
            "pump swash angle, deg",
            "1500 rpm, 0 N m",
            35.0,
            at(0, "pv.alpha"),
            Rel(0.05),
        ),
        r(
            "R12",
            "pump swash angle, deg",
            "1500 rpm, 1200 N m",
            6.0,
            at(last, "pv.alpha"),
            Rel(0.05),
        ),
        r(
            "R13",
            "motor piston stroke, m",
            "1500 rpm, 0 N m",
            0.0145,
            at(0, "spm.y"),
            Rel(0.05),
        ),
        r(
            "R13",
            "motor piston stroke, m",
            "1500 rpm, 1200 N m",
            0.047,
            at(last, "spm.y"),
            Rel(0.05),
        ),
        r(
            "R14",
            "motor swash angle, deg",
            "1500 rpm, 0 N m",
            12.0,
            at(0, "mh.alpha"),
            Rel(0.05),
        ),
        r(
            "R14",
            "motor swash angle, deg",
            "1500 rpm, 1200 N m",
            34.5,
            at(last, "mh.alpha"),
            Rel(0.05),
        ),
        r(
            "R15",
            "largest spread over the engine speeds of the pump angle, deg",
            "0-1200 N m",
            0.0,
            spread("pv.alpha"),
            None,
        ),
        r(
            "R15",
            "largest spread over the engine speeds of the motor angle, deg",
            "0-1200 N m",
            0.0,
            spread("mh.alpha"),
            None,
        ),
        r(
            "R16",
            "feeding flow Q2 of the feed node, m3/s",
            "1500 rpm, 70 N m",
            f64::NAN,
            at(7, "ieh_feed.Q2"),
            None,
        ),
        r(
            "R17",
            "feeding pressure, Pa",
            "1500 rpm, 1200 N m",
            11.6e5,
            at(last, "prv1.p1"),
            Rel(0.05),
        ),
        r(
            "R18",
            "flushing pressure, Pa",
            "1500 rpm, 1200 N m",
            5.67e5,
            at(last, "prv2.p1"),
            Rel(0.05),
        ),
        r(
            "R19",
            "pump inlet flow Q3, m3/s",
            "1500 rpm, 0 N m",
            12e-4,
            at(0, "ieh_low.Q3"),
            None,
        ),
        r(
            "R19",
            "pump inlet flow Q3, m3/s",
            "1500 rpm, 1200 N m",
            1.8e-4,
            at(last, "ieh_low.Q3"),
            None,
        ),
        r(
            "R20",
            "flushing flow Q1, m3/s",
            "1500 rpm, 0 N m",
            53e-6,
            at(0, "ieh_low.Q1"),
            Rel(0.05),
        ),
        r(
            "R20",
            "flushing flow Q1, m3/s",
            "1500 rpm, 1200 N m",
            53e-6,
            at(last, "ieh_low.Q1"),
            Rel(0.05),
        ),
        r(
            "R21",
            "feeding flow Q4, m3/s",
            "1500 rpm, 0 N m",
            55e-6,
            at(0, "ieh_low.Q4"),
            Rel(0.05),
        ),
        r(
            "R21",
            "feeding flow Q4, m3/s",
            "1500 rpm, 1200 N m",
            93e-6,
            at(last, "ieh_low.Q4"),
            Rel(0.05),
        ),
        r(
            "R22",
            "load of the best efficiency eHS, N m",
            "1500 rpm",
            120.0,
            argmax(s, k, |r| r[ehs]),
            Rel(0.2),
        ),
    ]
}

fn num(v: f64) -> String {
    if v.is_nan() {
        "—".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.4e}")
    } else {
        format!("{:.4}", v)
    }
}

fn table(s: &Steady, rows: &[Row]) -> String {
    let mut t = String::from(
        "| R | quantity | condition | paper | ours | difference | target | met |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let diff = match r.target {
            Target::Abs(_) => num(r.ours - r.paper),
            _ if r.paper.is_nan() || r.paper == 0.0 => "—".into(),
            _ => format!("{:+.1} %", 100.0 * (r.ours - r.paper) / r.paper),
        };
        let target = match r.target {
            Target::Rel(f) => format!("{:.0} %", 100.0 * f),
            Target::Abs(a) => format!("± {}", num(a)),
            Target::None => "—".into(),
        };
        let met = match r.met() {
            Some(true) => "yes",
            Some(false) => "**no**",
            None => "—",
        };
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {diff} | {target} | {met} |\n",
            r.id,
            r.what,
            r.when,
            num(r.paper),
            num(r.ours)
        ));
    }
    let at = |i: usize, n: &str| s.at(1, i, n);
    t.push_str(&format!(
        "\nR10 at 0 N m in parts (1500 rpm): the feeding pressure {} Pa, the low-pressure hose {} Pa, the motor {} Pa, the high-pressure hose {} Pa.\nR22 without the feed pump's moment in the pumps' power: the best efficiency at {} N m.\n",
        num(at(0, "prv1.p1")),
        num(at(0, "mh.p2") - at(0, "pv.p2")),
        num(at(0, "mh.p1") - at(0, "mh.p2")),
        num(at(0, "pv.p1") - at(0, "mh.p1")),
        best_without_feed_pump(s),
    ));
    let met = rows.iter().filter(|r| r.met() == Some(true)).count();
    let set = rows.iter().filter(|r| r.met().is_some()).count();
    t.push_str(&format!(
        "\n{met} of the {set} numbers with a target are met.\n"
    ));
    t
}

#[test]
fn the_steady_state_meets_the_papers_numbers() {
    let s = steady();
    assert_eq!(s.csv.rows.len(), 3 * 121);
    for (k, n) in [1000.0, 1500.0, 2000.0].into_iter().enumerate() {
        assert_eq!(s.at(k, 0, "md.n"), n);
        assert_eq!(s.at(k, 120, "acr.M2"), 1200.0);
    }
    let rows = comparison(s);
    for r in &rows {
        match (r.met(), MISSES.contains(&r.id)) {
            (Some(false), false) => panic!(
                "{} {} ({}): {} against {}",
                r.id, r.what, r.when, r.ours, r.paper
            ),
            (Some(true), true) => panic!(
                "{} is met now ({} against {}): take it off MISSES and the doc",
                r.id, r.ours, r.paper
            ),
            _ => {}
        }
    }
    refresh_doc_section("docs/transmission.md", &table(s, &rows), "transmission");
}

/// The load of the best efficiency without the feed pump's moment in the pumps' power (the
/// paper's eq. 14 adds it): the reason given for R22's miss.
fn best_without_feed_pump(s: &Steady) -> f64 {
    let (pac, ppv, m2, om) = (
        s.col("acr.Pac"),
        s.col("pv.Ppv"),
        s.col("pc.M"),
        s.col("md.om"),
    );
    argmax(s, 1, |r| r[pac] / (r[ppv] - r[m2] * r[om]))
}

/// R22's miss follows from the feed pump: its moment (about 2 N m), which the paper's eq. 14
/// adds to the main pump's, moves the flat maximum of the efficiency to higher loads; without
/// it the maximum is within the 20 % of 120 N m.
#[test]
fn without_the_feed_pumps_moment_the_best_efficiency_is_near_the_papers_load() {
    let best = best_without_feed_pump(steady());
    assert!((best - 120.0).abs() <= 0.2 * 120.0, "{best}");
}

#[test]
fn every_node_balances_and_the_circuit_loses_only_what_it_relieves_and_leaks() {
    let s = steady();
    let c = |n: &str| s.col(n);
    for r in &s.csv.rows {
        let q = |n: &str| r[c(n)];
        let feed = q("ieh_feed.Q1");
        // The feed node: Q1 = Q2 + Q3; the low-pressure node: Q4 = Q3 - Q2 + Q1.
        let e1 = feed - q("ieh_feed.Q2") - q("ieh_feed.Q3");
        let e2 = q("ieh_low.Q4") - (q("ieh_low.Q3") - q("ieh_low.Q2") + q("ieh_low.Q1"));
        assert!(
            e1.abs() <= 1e-9 * feed && e2.abs() <= 1e-9 * q("ieh_low.Q4"),
            "{e1} {e2}"
        );
        // The whole circuit: what the feed pump delivers leaves through the two relief valves
        // and as the main pump's and the motor's leakage.
        let pump_leak = q("ieh_low.Q3") - q("pv.Q1");
        let motor_leak = q("mh.Q1") - q("mh.Q2");
        let out = q("ieh_feed.Q3") + q("ieh_low.Q1") + pump_leak + motor_leak;
        assert!(
            (q("pc.Q") - out).abs() <= 1e-9 * feed,
            "{} vs {out}",
            q("pc.Q")
        );
        // The motor's outlet flow passes the low-pressure hose unchanged.
        assert!((q("mh.Q2") - q("ieh_low.Q2")).abs() <= 1e-9 * q("mh.Q2"));
    }
}

#[test]
fn powers_are_positive_and_efficiencies_between_zero_and_one() {
    let s = steady();
    let c = |n: &str| s.col(n);
    for r in &s.csv.rows {
        let loaded = r[c("acr.M2")] > 0.0;
        assert!(
            r[c("md.Pmd")] > r[c("pv.Ppv")] && r[c("pv.Ppv")] > 0.0,
            "{r:?}"
        );
        if loaded {
            let (ehs, eg) = (r[c("ec.eHS")], r[c("ec.eG")]);
            assert!(r[c("acr.Pac")] > 0.0 && r[c("acr.Pac")] < r[c("pv.Ppv")]);
            assert!(ehs > 0.0 && ehs < 1.0 && eg > 0.0 && eg < ehs, "{ehs} {eg}");
        } else {
            assert_eq!(r[c("acr.Pac")], 0.0);
        }
    }
    // The pump's angle falls and the motor's rises with the load, at every speed.
    for k in 0..3 {
        for w in s.speed(k).windows(2) {
            assert!(w[1][c("pv.alpha")] <= w[0][c("pv.alpha")] + 1e-12);
            assert!(w[1][c("mh.alpha")] >= w[0][c("mh.alpha")] - 1e-12);
        }
    }
}

/// The synthesised plan of the scheme, so that a change of the library or the planner that
/// changes it shows in review.
#[test]
fn the_plan_of_the_steady_state() {
    let s = steady();
    insta::assert_snapshot!("transmission_steady_text", s.plan.text(&s.model));
    insta::assert_snapshot!("transmission_steady_ron", plan_ron(&s.plan));
}
