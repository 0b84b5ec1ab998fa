//! Groundwork for the transmission (issue 6): its components checked alone against the
//! reference's numbers (`shared/reference/transmission-models.md`).

use multipole_plan::PlanProcess;
use multipole_run::run_static;
use multipole_tests::{load_scheme, out_path, read_csv, repo_root};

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

/// The drive chain without its feeding and flushing circuit (low side held at 1.16 MPa), with
/// the reference's calibration (§4.3; the pump preload 1.3 mm): the paper's numbers it meets
/// (R-numbers of `transmission-models.md` §5, with the tolerances), at 1500 rpm and,
/// for the control range, at the three engine speeds. Not met yet: R10 at
/// zero load (1.32 MPa against 1.6: the low side's pressure comes from the feed circuit).
#[test]
fn the_drive_chain_meets_the_reported_speeds_angles_strokes_and_control_starts() {
    let path = repo_root().join("tests/cases/run/drive_chain.spec");
    let (model, plan) = load_scheme(&path, "DriveChain", PlanProcess::Static);
    let csv = out_path("drive_chain.csv");
    run_static(&model, &plan, &csv).unwrap();
    let (head, all) = read_csv(&csv);
    let col = |n: &str| {
        head.iter()
            .position(|h| h.split(' ').next() == Some(n))
            .unwrap()
    };
    // The load turns fastest: 121 rows per engine speed (1000, 1500, 2000 rpm).
    assert_eq!(all.len(), 3 * 121);
    let speeds: Vec<&[Vec<f64>]> = all.chunks(121).collect();
    // R3: the control range, the actuator speed at 0 over that at 1200 N m: 35, 28, 25.5 (10 %).
    let om2 = col("acr.om2");
    for (rows, paper) in speeds.iter().zip([35.0, 28.0, 25.5]) {
        let d = rows[0][om2] / rows[120][om2];
        assert!((d - paper).abs() <= 0.1 * paper, "R3: {d} against {paper}");
    }
    let rows = speeds[1];
    assert_eq!(rows[0][col("md.n")], 1500.0);
    let (m, om, p1, pa, ma, py, my, md, ehs, eg) = (
        col("acr.M2"),
        col("acr.om2"),
        col("pv.p1"),
        col("pv.alpha"),
        col("mh.alpha"),
        col("spp.y"),
        col("spm.y"),
        col("md.Md"),
        col("ec.eHS"),
        col("ec.eG"),
    );
    let (first, last) = (&rows[0], rows.last().unwrap());
    let within = |what: &str, got: f64, paper: f64, tol: f64| {
        assert!(
            (got - paper).abs() <= tol * paper.abs(),
            "{what}: {got}, the paper {paper}"
        );
    };
    within("R1 actuator speed at 0", first[om], 105.0, 0.05);
    within("R2 actuator speed at 1200", last[om], 3.75, 0.05);
    within("R10 pump pressure at 1200", last[p1], 38e6, 0.05);
    within("R11 pump stroke at 1200", last[py], 0.038, 0.05);
    within("R12 pump angle at 0", first[pa], 35.0, 0.05);
    within("R12 pump angle at 1200", last[pa], 6.0, 0.05);
    within("R13 motor stroke at 0", first[my], 0.0145, 0.05);
    within("R13 motor stroke at 1200", last[my], 0.047, 0.05);
    within("R14 motor angle at 0", first[ma], 12.0, 0.05);
    within("R14 motor angle at 1200", last[ma], 34.5, 0.05);
    // R5, R6: the pump's control starts near 17 N m, the motor's near 75 N m (10 N m).
    let start = |j: usize, rest: f64| {
        rows.iter()
            .find(|r| (r[j] - rest).abs() > 1e-9)
            .map(|r| r[m])
            .unwrap()
    };
    assert!(
        (start(pa, 35.0) - 17.0).abs() <= 10.0,
        "R5: {}",
        start(pa, 35.0)
    );
    assert!(
        (start(ma, 12.0) - 75.0).abs() <= 10.0,
        "R6: {}",
        start(ma, 12.0)
    );
    // R8: the engine moment peaks near 460 N m of load (10 %).
    let top = rows.iter().max_by(|a, b| a[md].total_cmp(&b[md])).unwrap();
    within("R8 load of the engine moment's peak", top[m], 460.0, 0.1);
    // R22: the hydraulic efficiency peaks near 120 N m (20 %); every efficiency in (0, 1).
    let peak = rows
        .iter()
        .max_by(|a, b| a[ehs].total_cmp(&b[ehs]))
        .unwrap();
    within("R22 load of the best efficiency", peak[m], 120.0, 0.2);
    for r in rows.iter().skip(1) {
        assert!(
            r[ehs] > 0.0 && r[ehs] < 1.0 && r[eg] > 0.0 && r[eg] < r[ehs],
            "{r:?}"
        );
    }
    // The pump's angle falls and the motor's rises with the load.
    for w in rows.windows(2) {
        assert!(w[1][pa] <= w[0][pa] + 1e-12 && w[1][ma] >= w[0][ma] - 1e-12);
    }
}
