//! The transmission's 3 s transient (`specs/schemes/transmission_dynamic.spec`) with RK4 at the
//! paper's 1e-6 s (3 million steps) and with BDF, interpreted and with the generated code
//! (`generated/transmission_dynamic.rs`, kept fresh by `cargo xtask codegen`), in one run, each
//! timed once (integration and recording, no figures):
//! `cargo bench -p multipole-tests --bench transmission_dynamic` (`-- --until=0.5` for a
//! shorter run). Prints the wall times, their ratios, and the largest difference between RK4
//! and BDF on every recorded variable, relative to that variable's range.

// The module has more than this benchmark uses.
#[allow(dead_code)]
#[path = "generated/transmission_dynamic.rs"]
mod transmission_dynamic;

use std::time::Instant;

use multipole_model::process::Method;
use multipole_plan::PlanProcess;
use multipole_run::{DynamicOptions, run_dynamic};
use multipole_tests::{load_scheme, out_path, read_csv, repo_root};

fn main() {
    let until = std::env::args()
        .skip(1)
        .find_map(|a| a.strip_prefix("--until=").and_then(|v| v.parse().ok()))
        .unwrap_or(3.0);
    let path = repo_root().join("specs/schemes/transmission_dynamic.spec");
    let (mut model, plan) = load_scheme(&path, "TransmissionDynamic", PlanProcess::Dynamic);
    if let Some(p) = model.dynamic_process.as_mut() {
        p.plots.clear();
    }
    let timed = |method: Method, name: &str| {
        let csv = out_path(name);
        let opts = DynamicOptions {
            method: Some(method),
            until: Some(until),
            native: name.contains("gen").then_some(transmission_dynamic::NATIVE),
            ..DynamicOptions::default()
        };
        let started = Instant::now();
        let summary = run_dynamic(&model, &plan, &csv, &opts).unwrap();
        let secs = started.elapsed().as_secs_f64();
        let (head, rows) = read_csv(&csv);
        (secs, head, rows, summary)
    };
    let (t_bdf, head, bdf, _) = timed(Method::Bdf, "transmission-bench-bdf.csv");
    let (t_rk4, _, rk4, _) = timed(Method::Rk4, "transmission-bench-rk4.csv");
    let (t_gen_bdf, _, gen_bdf, _) = timed(Method::Bdf, "transmission-bench-gen-bdf.csv");
    let (t_gen_rk4, _, gen_rk4, _) = timed(Method::Rk4, "transmission-bench-gen-rk4.csv");
    assert!(
        gen_bdf == bdf && gen_rk4 == rk4,
        "the generated code computes what the interpreter does"
    );
    let mut worst = (0.0f64, String::new(), 0.0);
    for j in 1..head.len() {
        let range = bdf
            .iter()
            .map(|r| r[j].abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        for (a, b) in rk4.iter().zip(&bdf) {
            let d = (a[j] - b[j]).abs() / range;
            if d > worst.0 {
                worst = (d, head[j].clone(), a[0]);
            }
        }
    }
    println!(
        "transmission transient, {until} s, {} recorded rows",
        bdf.len()
    );
    println!("rk4 at 1e-6 s: {t_rk4:.2} s");
    println!("bdf:           {t_bdf:.3} s");
    println!("ratio:         {:.0}", t_rk4 / t_bdf);
    println!(
        "generated rk4: {t_gen_rk4:.2} s ({:.2} times faster than interpreted)",
        t_rk4 / t_gen_rk4
    );
    println!(
        "generated bdf: {t_gen_bdf:.3} s ({:.2} times faster than interpreted)",
        t_bdf / t_gen_bdf
    );
    println!(
        "largest difference: {:.2e} of the range, {} at {} s",
        worst.0, worst.1, worst.2
    );
}
