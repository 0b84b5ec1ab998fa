//! Design studies of the example schemes: a sample's statistics at each point of a grid, the
//! transmission's Monte Carlo study against its nominal steady state, and a point of the
//! transmission's impulse sweep against the single transient it stands for.

use multipole_model::process::Method;
use multipole_plan::PlanProcess;
use multipole_run::{DynamicOptions, run_dynamic, run_static};
use multipole_tests::{check, column, library, load_scheme, out_path, read_csv, repo_root};

/// The `p`-quantile of sorted values, linear between order statistics (type 7).
fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// `sample.csv`'s rows as (grid values, quantity, statistics from `n` on).
fn sample_rows(path: &std::path::Path, grid: usize) -> Vec<(Vec<f64>, String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            (
                cells[..grid].iter().map(|c| c.parse().unwrap()).collect(),
                cells[grid].to_string(),
                cells[grid + 1..]
                    .iter()
                    .map(|c| c.parse().unwrap())
                    .collect(),
            )
        })
        .collect()
}

/// A sample nested with a grid sweep: `sample.csv` has the statistics over the sample at each
/// grid value, leading its rows; they are those of the CSV's rows at that value, and, since the
/// sample is the same at every grid value, `p = k x` has `x` times the mean and spread of `k`.
#[test]
fn a_sample_over_a_grid_has_its_statistics_at_each_grid_value() {
    let text = "class C {
            param k: 1 = 1;
            param x: 1 = 1;
            var p: 1 = k * x;
        }
        scheme S {
            c: C;
            static {
                sweep c.x over [1, 2, 3];
                sweep c.k random normal(10, 1) points 200 seed 4;
                record c.p;
            }
        }";
    let mut sources = vec![("grid.spec".to_string(), text.to_string())];
    sources.extend(library());
    let mut c = check(&sources, 1);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let (model, plan) = (c.models.remove(0), c.plans.remove(0));
    let csv = out_path("grid-sample/static.csv");
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    run_static(&model, &plan, &csv).unwrap();
    let (head, rows) = read_csv(&csv);
    let (xi, pi) = (column(&head, "c.x"), column(&head, "c.p"));
    let stats = sample_rows(&csv.with_file_name("sample.csv"), 1);
    assert_eq!(stats.len(), 3, "one row per grid value and quantity");
    let mut base = None;
    for (at, quantity, s) in &stats {
        assert_eq!(quantity, "c.p [1]");
        let x = at[0];
        let mut v: Vec<f64> = rows.iter().filter(|r| r[xi] == x).map(|r| r[pi]).collect();
        v.sort_by(f64::total_cmp);
        assert_eq!(s[0], 200.0, "n");
        let (mean, sd) = mean_sd(&v);
        assert!(close(s[1], mean, 1e-12), "{} against {mean}", s[1]);
        assert!(close(s[2], sd, 1e-9), "{} against {sd}", s[2]);
        let expected = [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0].map(|p| quantile(&v, p));
        for (got, want) in s[3..].iter().zip(expected) {
            assert!(close(*got, want, 1e-12), "{got} against {want}");
        }
        match base {
            None => base = Some((x, mean, sd)),
            Some((x0, m0, s0)) => {
                assert!(close(mean, m0 * x / x0, 1e-12));
                assert!(close(sd, s0 * x / x0, 1e-9));
            }
        }
    }
}

/// The transmission's Monte Carlo study (`specs/schemes/transmission_monte_carlo.spec`, which
/// extends the steady scheme of another file): at 1200 N m, `sample.csv`'s mean and 5 and 95 %
/// quantiles of the actuator speed and efficiency are those of the CSV's 1,000 rows there, and
/// the nominal steady state (the steady scheme's own sweep at 1500 rpm) lies between the
/// quantiles, near the mean.
#[test]
fn the_transmission_monte_carlo_study_spreads_around_its_nominal_steady_state() {
    let root = repo_root().join("specs/schemes");
    let (model, plan) = load_scheme(
        &root.join("transmission_monte_carlo.spec"),
        "TransmissionMonteCarlo",
        PlanProcess::Static,
    );
    let csv = out_path("transmission-monte-carlo/static.csv");
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    let ran = run_static(&model, &plan, &csv).unwrap();
    assert!(ran.failed.is_empty(), "{:?}", ran.failed);
    let (head, rows) = read_csv(&csv);
    let load = column(&head, "acr.M2");
    let at_full: Vec<&Vec<f64>> = rows.iter().filter(|r| r[load] == 1200.0).collect();
    assert_eq!(at_full.len(), 1000);
    // The nominal steady state: the steady scheme at 1200 N m and 1500 rpm.
    let (steady, steady_plan) = load_scheme(
        &root.join("transmission_steady.spec"),
        "TransmissionSteady",
        PlanProcess::Static,
    );
    let steady_csv = out_path("transmission-monte-carlo-nominal/static.csv");
    std::fs::create_dir_all(steady_csv.parent().unwrap()).unwrap();
    run_static(&steady, &steady_plan, &steady_csv).unwrap();
    let (sh, srows) = read_csv(&steady_csv);
    let nominal_row = srows
        .iter()
        .find(|r| r[column(&sh, "acr.M2")] == 1200.0 && r[column(&sh, "md.n")] == 1500.0)
        .unwrap();
    let stats = sample_rows(&csv.with_file_name("sample.csv"), 1);
    for (name, shown) in [
        ("acr.om2", 30.0 / std::f64::consts::PI),
        ("ec.eG", 1.0),
        ("ec.eHS", 1.0),
    ] {
        let (_, _, s) = stats
            .iter()
            .find(|(at, q, _)| at[0] == 1200.0 && q.split(' ').next() == Some(name))
            .unwrap_or_else(|| panic!("no statistics of {name} at 1200 N m"));
        let i = column(&head, name);
        let mut v: Vec<f64> = at_full.iter().map(|r| r[i]).collect();
        v.sort_by(f64::total_cmp);
        let (mean, sd) = mean_sd(&v);
        assert!(
            close(s[1], mean, 1e-12),
            "{name}: mean {} against {mean}",
            s[1]
        );
        let (p5, p95) = (quantile(&v, 0.05), quantile(&v, 0.95));
        assert!(
            close(s[4], p5, 1e-12) && close(s[8], p95, 1e-12),
            "{name}: {s:?}"
        );
        // The steady scheme records in SI units; the study shows the speed in rpm.
        let nominal = nominal_row[column(&sh, name)] * shown;
        assert!(
            p5 < nominal && nominal < p95,
            "{name}: {nominal} outside [{p5}, {p95}]"
        );
        assert!(
            (mean - nominal).abs() < 0.5 * sd,
            "{name}: mean {mean}, nominal {nominal}, sd {sd}"
        );
        assert!(sd > 0.0);
    }
}

/// A point of the transmission's impulse sweep (`transmission_impulse_sweep.spec`: the load
/// impulse's height a swept scheme parameter) is the single transient of the dynamic scheme
/// with that height, row for row: the height 200 N m is the dynamic scheme's own impulse.
#[test]
fn a_point_of_the_transmission_impulse_sweep_is_the_transient_it_stands_for() {
    let root = repo_root().join("specs/schemes");
    let (model, plan) = load_scheme(
        &root.join("transmission_impulse_sweep.spec"),
        "TransmissionImpulseSweep",
        PlanProcess::Dynamic,
    );
    // The first 0.2 s: the rise, the peak and part of the hold.
    let opts = DynamicOptions {
        until: Some(0.2),
        ..DynamicOptions::default()
    };
    let csv = out_path("impulse-sweep/dynamic.csv");
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    let ran = run_dynamic(&model, &plan, &csv, &opts).unwrap();
    assert!(ran.failed.is_empty(), "{:?}", ran.failed);
    let (head, rows) = read_csv(&csv);
    let height = column(&head, "impulse");
    let heights: std::collections::BTreeSet<u64> =
        rows.iter().map(|r| r[height].to_bits()).collect();
    assert_eq!(heights.len(), 10, "ten heights");
    let (base, base_plan) = load_scheme(
        &root.join("transmission_dynamic.spec"),
        "TransmissionDynamic",
        PlanProcess::Dynamic,
    );
    let base_opts = DynamicOptions {
        method: Some(Method::Bdf),
        until: Some(0.2),
        ..DynamicOptions::default()
    };
    let base_csv = out_path("impulse-sweep-base/dynamic.csv");
    std::fs::create_dir_all(base_csv.parent().unwrap()).unwrap();
    run_dynamic(&base, &base_plan, &base_csv, &base_opts).unwrap();
    let (bh, brows) = read_csv(&base_csv);
    let point: Vec<&Vec<f64>> = rows.iter().filter(|r| r[height] == 200.0).collect();
    assert_eq!(point.len(), brows.len(), "the same recorded rows");
    for (j, name) in bh.iter().enumerate() {
        let i = head
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no {name}"));
        for (r, b) in point.iter().zip(&brows) {
            assert_eq!(r[i].to_bits(), b[j].to_bits(), "{name} at t = {}", b[0]);
        }
    }
    // A higher impulse raises the pump's peak pressure: the summary grows with the height.
    let summary = read_csv(&csv.with_file_name("summary.csv")).1;
    assert!(summary.windows(2).all(|w| w[1][1] > w[0][1]), "{summary:?}");
}
