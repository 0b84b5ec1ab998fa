//! BDF against RK4 at 1 µs on the stiff chain of 100 volumes over 3 s, in one run, each timed
//! once (the RK4 run alone takes many seconds): `cargo bench -p multipole-tests --bench stiff`.
//! Prints both wall times, their ratio and the largest difference on the recorded pressures.

use std::time::Instant;

use multipole_run::{DynamicOptions, run_dynamic};
use multipole_tests::check_text;
use multipole_tests::generate::stiff_chain;

fn run(method: &str, step: f64, until: f64, name: &str) -> (f64, Vec<Vec<f64>>) {
    let text = stiff_chain(100, method, step, until).replace("every 1e-4", "every 1e-2");
    let c = check_text(&text);
    assert!(c.diags.is_empty(), "{:#?}", c.diags);
    let path = std::env::temp_dir().join(name);
    let started = Instant::now();
    run_dynamic(&c.models[0], &c.plans[0], &path, &DynamicOptions::default()).unwrap();
    let secs = started.elapsed().as_secs_f64();
    let rows = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (secs, rows)
}

fn main() {
    let until = std::env::args()
        .skip(1)
        .find_map(|a| a.strip_prefix("--until=").and_then(|v| v.parse().ok()))
        .unwrap_or(3.0);
    let (t_bdf, bdf) = run("bdf", 1e-7, until, "multipole-stiff-bdf.csv");
    let (t_rk4, rk4) = run("rk4", 1e-6, until, "multipole-stiff-rk4.csv");
    let mut worst = 0.0f64;
    for (a, b) in rk4.iter().zip(&bdf) {
        for (x, y) in a[1..].iter().zip(&b[1..]) {
            worst = worst.max((x - y).abs() / x.abs().max(1e5));
        }
    }
    println!("stiff chain, 100 volumes, {until} s");
    println!("rk4 at 1e-6 s: {t_rk4:.3} s");
    println!("bdf:           {t_bdf:.4} s");
    println!("ratio:         {:.0}", t_rk4 / t_bdf);
    println!("largest difference on recorded pressures: {worst:.2e} (relative, floor 1e5 Pa)");
}
