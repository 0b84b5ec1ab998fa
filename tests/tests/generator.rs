//! The hydraulic generator with variable flow direction (`specs/schemes/generator.spec`)
//! against independent expectations: the rectified flow, the tank line's mass balance, the
//! relief valves' opening against a load computed from the valve and motor laws, the speed
//! floor and ripple with inertia. `docs/generator.md`'s table is written by this test
//! (`UPDATE_DOCS=1`) and checked against a run otherwise.

use std::f64::consts::PI;

use multipole_model::FlatModel;
use multipole_plan::{Plan, PlanProcess};
use multipole_run::{DynamicOptions, RunSummary, run_dynamic};
use multipole_tests::{column, load_scheme, out_path, read_csv, refresh_doc_section, repo_root};

const ACAP: f64 = PI * 0.04 * 0.04 / 4.0;
const AROD: f64 = PI * (0.04 * 0.04 - 0.02 * 0.02) / 4.0;
const D: f64 = 5e-6 / (2.0 * PI);
const KHP: f64 = 5e-13;

struct Run {
    head: Vec<String>,
    rows: Vec<Vec<f64>>,
    summary: RunSummary,
}

impl Run {
    fn col(&self, name: &str) -> usize {
        column(&self.head, name)
    }

    fn series(&self, name: &str) -> Vec<f64> {
        let j = self.col(name);
        self.rows.iter().map(|r| r[j]).collect()
    }
}

fn model(scheme: &str) -> (FlatModel, Plan) {
    load_scheme(
        &repo_root().join("specs/schemes/generator.spec"),
        scheme,
        PlanProcess::Dynamic,
    )
}

fn run(model: &FlatModel, plan: &Plan, tag: &str) -> Run {
    let csv = out_path(&format!("generator-{tag}.csv"));
    let summary = run_dynamic(model, plan, &csv, &DynamicOptions::default())
        .unwrap_or_else(|e| panic!("{tag}: {e}"));
    let (head, rows) = read_csv(&csv);
    Run {
        head,
        rows,
        summary,
    }
}

/// The smooth orifice law of the valves, `Q(dp)` for an area `a`.
fn orifice(a: f64, dp: f64) -> f64 {
    0.7 * a * (2.0 / 870.0f64).sqrt() * dp / (dp * dp + 1e6).sqrt().sqrt()
}

fn check_area(dp: f64) -> f64 {
    1e-10 + (1e-4 - 1e-10) * ((dp - 3e4) / 1.2e5).clamp(0.0, 1.0)
}

fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let up = f(hi) > f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == up {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The chamber-to-tank pressure drop at the peak of the cap side's delivery (the largest
/// flow), for the load coefficient `c`, with the relief valves closed: the motor's torque
/// balance and leakage, plus the drop of the check valve into P.
fn peak_chamber_drop(c: f64, q: f64) -> f64 {
    // D dp = 0.05 tanh(om) + c om, om = (q - KHP dp) / D.
    let dp_motor = bisect(0.0, 1e9, |dp| {
        let om = (q - KHP * dp) / D;
        D * dp - 0.05 * om.tanh() - c * om
    });
    let dp_check = bisect(0.0, 1e8, |dp| orifice(check_area(dp), dp) - q);
    dp_motor + dp_check
}

#[test]
fn without_inertia_the_motor_takes_the_rectified_flow_and_never_reverses() {
    let (m, plan) = model("GeneratorNoInertia");
    let r = run(&m, &plan, "rigid");
    let (v, om, q, dp) = (
        r.series("cyl.v"),
        r.series("motor.om"),
        r.series("motor.Q"),
        r.series("motor.dp"),
    );
    let vmax = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(
        (vmax - 0.05 * 2.0 * PI).abs() < 1e-3 * vmax,
        "peak speed {vmax}"
    );
    let peak_flow = ACAP * vmax;
    let mut checked = 0;
    for i in 0..v.len() {
        assert!(
            q[i] >= -1e-12 * peak_flow,
            "t = {}: motor flow {}",
            r.rows[i][0],
            q[i]
        );
        if v[i].abs() < 0.05 * vmax {
            continue;
        }
        // Extending, the rod side delivers; retracting, the cap side.
        let delivered = if v[i] > 0.0 {
            AROD * v[i]
        } else {
            ACAP * -v[i]
        };
        let expected = delivered - KHP * dp[i];
        assert!(
            (D * om[i] - expected).abs() <= 0.01 * expected,
            "t = {}: D om = {}, rectified flow less leakage {expected}",
            r.rows[i][0],
            D * om[i]
        );
        checked += 1;
    }
    assert!(checked > 4000, "{checked} rows checked");
    // The tank line gives what the chambers' difference takes: (Acap - Arod) v, at every row
    // and, over whole cycles, nothing.
    let drawn: Vec<f64> = (0..v.len())
        .map(|i| {
            let g = |n: &str| r.rows[i][r.col(n)];
            g("cTA.Q") + g("cTB.Q") - g("motor.Q") - g("rA.Q") - g("rB.Q")
        })
        .collect();
    for i in 0..v.len() {
        let expected = (ACAP - AROD) * v[i];
        assert!(
            (drawn[i] - expected).abs() <= 1e-9 * peak_flow,
            "t = {}: drawn {} vs {expected}",
            r.rows[i][0],
            drawn[i]
        );
    }
    let t: Vec<f64> = r.rows.iter().map(|row| row[0]).collect();
    let mut net = 0.0;
    for i in 1..t.len() {
        net += 0.5 * (drawn[i] + drawn[i - 1]) * (t[i] - t[i - 1]);
    }
    assert!(
        net.abs() <= 1e-6 * ACAP * 2.0 * 0.05,
        "net volume over 5 cycles {net}"
    );
    // Newton converged at every solve (the run would have stopped otherwise): here at each
    // recorded row only, as no state depends on the network (the cylinder's motion is imposed).
    let (_, mean, most, solves) = r.summary.iterations[0];
    assert!(
        solves == r.rows.len() as u64 && mean < 5.0 && most <= 30,
        "{mean} {most} {solves}"
    );
}

#[test]
fn the_relief_valves_open_under_twice_the_critical_load_and_not_below_it() {
    let q = ACAP * 0.05 * 2.0 * PI;
    let critical = bisect(1e-4, 1.0, |c| peak_chamber_drop(c, q) - 1e7);
    for (factor, opens) in [(2.0, true), (0.9, false)] {
        let (mut m, plan) = model("GeneratorNoInertia");
        m.set("load.c", factor * critical).unwrap();
        let r = run(&m, &plan, &format!("load-{factor}"));
        let peak = r
            .series("rA.dp")
            .into_iter()
            .chain(r.series("rB.dp"))
            .fold(f64::MIN, f64::max);
        let relief = r
            .series("rA.Q")
            .into_iter()
            .chain(r.series("rB.Q"))
            .fold(0.0f64, |a, b| a.max(b));
        if opens {
            assert!(
                (1e7..=1e7 + 5e5).contains(&peak),
                "c = {}: peak drop {peak}",
                factor * critical
            );
            assert!(
                relief > 0.01 * q,
                "c = {}: relief flow {relief}",
                factor * critical
            );
        } else {
            assert!(peak < 1e7, "c = {}: peak drop {peak}", factor * critical);
            // Closed: no more than the leakage area passes at that drop.
            let leak = orifice(1e-10, peak);
            assert!(
                relief <= 1.001 * leak,
                "c = {}: relief flow {relief}",
                factor * critical
            );
        }
    }
}

/// Floor, mean and ripple ((max - min) / mean) of the motor speed over the last cycle.
fn last_cycle(r: &Run, period: f64) -> (f64, f64, f64) {
    let t_end = r.rows.last().unwrap()[0];
    let om: Vec<f64> = r
        .rows
        .iter()
        .filter(|row| row[0] > t_end - period + 1e-9)
        .map(|row| row[r.col("motor.om")])
        .collect();
    let (lo, hi) = om
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let mean = om.iter().sum::<f64>() / om.len() as f64;
    (lo, mean, (hi - lo) / mean)
}

/// Where the motor freewheels: it passes more than the cylinder delivers (the rest comes
/// from the tank line through a tank-side check valve): the share of rows after two cycles.
fn freewheeling(r: &Run, period: f64) -> f64 {
    let (qm, v) = (r.col("motor.Q"), r.col("cyl.v"));
    let rows: Vec<&Vec<f64>> = r.rows.iter().filter(|row| row[0] > 2.0 * period).collect();
    let n = rows
        .iter()
        .filter(|row| {
            let delivered = if row[v] > 0.0 {
                AROD * row[v]
            } else {
                -ACAP * row[v]
            };
            row[qm] - delivered > 0.05 * row[qm].abs()
        })
        .count();
    n as f64 / rows.len() as f64
}

/// Where a relief valve is open (its drop above the 100 bar setting): the share of the rows of
/// the last cycle.
fn relief_open(r: &Run, period: f64) -> f64 {
    let t_end = r.rows.last().unwrap()[0];
    let (a, b) = (r.col("rA.dp"), r.col("rB.dp"));
    let rows: Vec<&Vec<f64>> = r
        .rows
        .iter()
        .filter(|row| row[0] > t_end - period + 1e-9)
        .collect();
    let n = rows
        .iter()
        .filter(|row| row[a] > 1e7 || row[b] > 1e7)
        .count();
    n as f64 / rows.len() as f64
}

#[test]
fn with_inertia_the_speed_keeps_a_floor_and_ripples_less_at_3_hz() {
    let mut table = String::from(
        "| scenario | last cycle: floor [rad/s] | mean [rad/s] | ripple (max - min) / mean | freewheeling (share of the time after two cycles) | relief valve open (share of the last cycle) | Newton iterations: mean, most |\n|---|---|---|---|---|---|---|\n",
    );
    let mut ripples = Vec::new();
    for (scheme, period) in [
        ("GeneratorNoInertia", 1.0),
        ("GeneratorInertia", 1.0),
        ("GeneratorHighFrequency", 1.0 / 3.0),
    ] {
        let (m, plan) = model(scheme);
        let r = run(&m, &plan, scheme);
        let (floor, mean, ripple) = last_cycle(&r, period);
        let (_, it_mean, it_most, _) = r.summary.iterations[0];
        if scheme != "GeneratorNoInertia" {
            // After the first two cycles the speed stays above a positive floor.
            let after: f64 = r
                .rows
                .iter()
                .filter(|row| row[0] > 2.0 * period)
                .map(|row| row[r.col("motor.om")])
                .fold(f64::MAX, f64::min);
            assert!(
                after > 0.2 * mean,
                "{scheme}: speed falls to {after}, mean {mean}"
            );
            ripples.push(ripple);
        }
        // (A floor of a few 1e-12 rad/s below zero shows as 0.0, not -0.0.)
        let floor = if floor.abs() < 0.05 { 0.0 } else { floor };
        table.push_str(&format!(
            "| {scheme} | {floor:.1} | {mean:.1} | {ripple:.3} | {:.2} | {:.2} | {it_mean:.2}, {it_most} |\n",
            freewheeling(&r, period),
            relief_open(&r, period)
        ));
    }
    assert!(
        ripples[1] < ripples[0],
        "ripple at 3 Hz {} vs 1 Hz {}",
        ripples[1],
        ripples[0]
    );
    let q = ACAP * 0.05 * 2.0 * PI;
    let critical = bisect(1e-4, 1.0, |c| peak_chamber_drop(c, q) - 1e7);
    table.push_str(&format!(
        "\nThe load coefficient at which the chamber-to-tank drop would first reach the relief setting (at 1 Hz, no inertia): {critical:.5} N m s/rad, {:.1} times the given 2e-3.\n",
        critical / 2e-3
    ));
    refresh_doc_section("docs/generator.md", &table, "generator");
}
