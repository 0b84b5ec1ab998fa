//! The transmission's 3 s transient (`specs/schemes/transmission_dynamic.spec`) with RK4 at the
//! paper's 1e-6 s (3 million steps) and with BDF, interpreted and with the generated code
//! (`generated/transmission_dynamic.rs`, kept fresh by `cargo xtask codegen`), in one run
//! (integration and recording, no figures): each RK4 run timed once, each BDF run five times
//! (its median; a run of a tenth of a second is at the mercy of the machine's noise). BDF runs at
//! rtol 1e-6, atol 1e-9 (the scheme's `tolerance`: it agrees with RK4 as closely as at the
//! default 1e-9, 1e-12, the difference left being RK4's own) and at the default, for
//! comparison.
//! `cargo bench -p multipole-tests --bench transmission_dynamic` (`-- --until=0.5` for a
//! shorter run). Prints the wall times, their ratios, and the largest difference between RK4
//! and BDF on every recorded variable, relative to that variable's largest magnitude.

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
    // The median wall time of `repeats` runs, and the last run's rows.
    let timed = |method: Method, name: &str, tol: Option<(f64, f64)>, repeats: usize| {
        let csv = out_path(name);
        let opts = DynamicOptions {
            method: Some(method),
            until: Some(until),
            native: name.contains("gen").then_some(transmission_dynamic::NATIVE),
            engine: if name.contains("jit") {
                multipole_run::Engine::Jit(multipole_jit::compile)
            } else {
                multipole_run::Engine::Interp
            },
            rtol: tol.map(|t| t.0),
            atol: tol.map(|t| t.1),
            ..DynamicOptions::default()
        };
        let mut times: Vec<f64> = (0..repeats)
            .map(|_| {
                let started = Instant::now();
                run_dynamic(&model, &plan, &csv, &opts).unwrap();
                started.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let (head, rows) = read_csv(&csv);
        (times[repeats / 2], head, rows)
    };
    let loose = Some((1e-6, 1e-9));
    let (t_bdf, head, bdf) = timed(Method::Bdf, "transmission-bench-bdf.csv", loose, 5);
    let tight = Some((1e-9, 1e-12));
    let (t_tight, _, tight) = timed(Method::Bdf, "transmission-bench-bdf-tight.csv", tight, 5);
    let (t_rk4, _, rk4) = timed(Method::Rk4, "transmission-bench-rk4.csv", None, 1);
    let (t_gen_bdf, _, gen_bdf) = timed(Method::Bdf, "transmission-bench-gen-bdf.csv", loose, 5);
    let (t_gen_rk4, _, gen_rk4) = timed(Method::Rk4, "transmission-bench-gen-rk4.csv", None, 1);
    // The standalone solver (`multipole gen --crate`): its bundle read from bytes, the same
    // generated code, through the runtime's `Solver`.
    let standalone = {
        let mut bundle = multipole_tests::bundle_of(
            "specs/schemes/transmission_dynamic.spec",
            "TransmissionDynamic",
        );
        if let Some(p) = bundle.model.dynamic_process.as_mut() {
            p.plots.clear();
        }
        let bytes = bundle.to_bytes().unwrap();
        let started = Instant::now();
        let bundle = multipole_runtime::Bundle::from_bytes(&bytes).unwrap();
        let solver =
            multipole_runtime::Solver::new(bundle, None, Some(transmission_dynamic::NATIVE))
                .unwrap();
        let csv = out_path("transmission-bench-standalone-rk4.csv");
        let opts = DynamicOptions {
            method: Some(Method::Rk4),
            until: Some(until),
            ..DynamicOptions::default()
        };
        solver.run_dynamic(&csv, opts).unwrap();
        let t = started.elapsed().as_secs_f64();
        (t, read_csv(&csv).1)
    };
    let (t_jit_bdf, _, jit_bdf) = timed(Method::Bdf, "transmission-bench-jit-bdf.csv", loose, 5);
    let (t_jit_rk4, _, jit_rk4) = timed(Method::Rk4, "transmission-bench-jit-rk4.csv", None, 1);
    assert!(
        jit_bdf == bdf && jit_rk4 == rk4,
        "the JIT computes what the interpreter does"
    );
    let prog = multipole_run::program::compile(&model, &plan);
    let started = Instant::now();
    let code = multipole_jit::compile(&prog).unwrap();
    let t_compile = started.elapsed().as_secs_f64();
    println!(
        "jit: rk4 {t_jit_rk4:.3} s ({:.2} times the generated code's {t_gen_rk4:.3} s), bdf {t_jit_bdf:.4} s; compile of {} of the {} operations (the setup is interpreted) {:.1} ms",
        t_jit_rk4 / t_gen_rk4,
        code.operations(),
        prog.ops.len(),
        t_compile * 1e3
    );
    assert!(
        gen_bdf == bdf && gen_rk4 == rk4,
        "the generated code computes what the interpreter does"
    );
    // The largest difference from RK4 of any recorded variable, relative to its magnitude.
    let worst = |other: &[Vec<f64>]| {
        let mut worst = (0.0f64, String::new(), 0.0);
        for j in 1..head.len() {
            let range = other
                .iter()
                .map(|r| r[j].abs())
                .fold(0.0, f64::max)
                .max(1e-300);
            for (a, b) in rk4.iter().zip(other) {
                let d = (a[j] - b[j]).abs() / range;
                if d > worst.0 {
                    worst = (d, head[j].clone(), a[0]);
                }
            }
        }
        worst
    };
    let (w, w_tight) = (worst(&bdf), worst(&tight));
    println!(
        "transmission transient, {until} s, {} recorded rows",
        bdf.len()
    );
    println!("rk4 at 1e-6 s:             {t_rk4:.2} s");
    println!(
        "bdf, rtol 1e-6, atol 1e-9: {t_bdf:.3} s, ratio {:.0}; largest difference {:.2e}, {} at {} s",
        t_rk4 / t_bdf,
        w.0,
        w.1,
        w.2
    );
    println!(
        "bdf, rtol 1e-9, atol 1e-12: {t_tight:.3} s, ratio {:.0}; largest difference {:.2e}, {} at {} s",
        t_rk4 / t_tight,
        w_tight.0,
        w_tight.1,
        w_tight.2
    );
    println!(
        "generated rk4: {t_gen_rk4:.2} s ({:.2} times faster than interpreted)",
        t_rk4 / t_gen_rk4
    );
    assert!(
        standalone.1 == gen_rk4,
        "the standalone solver computes what the run does"
    );
    println!(
        "standalone solver rk4: {:.2} s ({:.3} times the generated code's run)",
        standalone.0,
        standalone.0 / t_gen_rk4
    );
    println!(
        "generated bdf (rtol 1e-6): {t_gen_bdf:.3} s ({:.2} times faster than interpreted; ratio to generated rk4 {:.0})",
        t_bdf / t_gen_bdf,
        t_gen_rk4 / t_gen_bdf
    );
}
