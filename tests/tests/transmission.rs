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
