//! The long line (`specs/schemes/long_line.spec`: 20 TubeG segments, 40 states, the fluid at
//! each segment's mean pressure) over 0.3 s: RK4 at 1e-5 s (30,000 steps) and BDF, each the
//! best of three runs, in one run: `cargo bench -p multipole-tests --bench lines`.
//! Prints the wall times (integration and recording; no plots), their ratio, and how far each
//! is from RK4 at 2.5e-6 s, the reference, on every recorded column (relative to the column's
//! largest magnitude); BDF also at tolerances that bring it near RK4's accuracy. The same runs
//! with the generated code (`generated/long_line.rs`, kept fresh by `cargo xtask codegen`), the
//! JIT compiled before the run, and `auto`, which compiles it on another thread while the run
//! begins interpreted.

use std::time::Instant;

// The module has more than this benchmark uses.
#[allow(dead_code)]
#[path = "generated/long_line.rs"]
mod long_line;

use multipole_model::process::Method;
use multipole_plan::PlanProcess;
use multipole_run::{DynamicOptions, run_dynamic};
use multipole_tests::{load_scheme, read_csv, repo_root};

fn main() {
    let path = repo_root().join("specs/schemes/long_line.spec");
    let (mut model, plan) = load_scheme(&path, "LongLine", PlanProcess::Dynamic);
    // Time the integration, not the figures.
    if let Some(p) = model.dynamic_process.as_mut() {
        p.plots.clear();
    }
    let run = |method: Option<Method>, step: Option<f64>, name: &str, times: usize| {
        let csv = std::env::temp_dir().join(name);
        let tight = name.contains("tight");
        let opts = DynamicOptions {
            method,
            step,
            // BDF at tolerances that bring it near RK4's accuracy.
            rtol: tight.then_some(1e-10),
            atol: tight.then_some(1e-14),
            // The generated code for the runs named so.
            native: name.contains("gen").then_some(long_line::NATIVE),
            // The JIT for the runs named so (its compile is inside the time).
            // `auto`: compiled on another thread while the run begins interpreted.
            engine: if name.contains("auto") {
                multipole_run::Engine::Auto(multipole_jit::compile)
            } else if name.contains("jit") {
                multipole_run::Engine::Jit(multipole_jit::compile)
            } else {
                multipole_run::Engine::Interp
            },
            ..DynamicOptions::default()
        };
        let mut best = f64::INFINITY;
        for _ in 0..times {
            let started = Instant::now();
            run_dynamic(&model, &plan, &csv, &opts).unwrap();
            best = best.min(started.elapsed().as_secs_f64());
        }
        (best, read_csv(&csv).1)
    };
    let (_, reference) = run(None, Some(2.5e-6), "multipole-line-ref.csv", 1);
    let (t_rk4, rk4) = run(None, None, "multipole-line-rk4.csv", 3);
    let (t_bdf, bdf) = run(Some(Method::Bdf), None, "multipole-line-bdf.csv", 3);
    let (t_tight, tight) = run(Some(Method::Bdf), None, "multipole-line-bdf-tight.csv", 3);
    let (t_gen, gen_rk4) = run(None, None, "multipole-line-gen-rk4.csv", 3);
    let (t_gen_bdf, _) = run(Some(Method::Bdf), None, "multipole-line-gen-bdf.csv", 3);
    let (t_jit, jit_rk4) = run(None, None, "multipole-line-jit-rk4.csv", 3);
    let (t_jit_bdf, jit_bdf) = run(Some(Method::Bdf), None, "multipole-line-jit-bdf.csv", 3);
    let (t_auto, auto_rk4) = run(None, None, "multipole-line-auto-rk4.csv", 3);
    let (t_jit2, _) = run(None, None, "multipole-line-jit-rk4.csv", 3);
    assert_eq!(
        gen_rk4, rk4,
        "the generated code computes what the interpreter does"
    );
    assert!(
        jit_rk4 == rk4 && jit_bdf == bdf && auto_rk4 == rk4,
        "the JIT computes what the interpreter does"
    );
    let error = |rows: &[Vec<f64>]| {
        let mut worst = 0.0f64;
        for j in 1..reference[0].len() {
            let scale = reference.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
            for (a, b) in reference.iter().zip(rows) {
                worst = worst.max((a[j] - b[j]).abs() / scale);
            }
        }
        worst
    };
    println!("long line, 20 TubeG segments, 0.3 s");
    println!(
        "rk4 at 1e-5 s (30,000 steps): {t_rk4:.3} s, error {:.1e}",
        error(&rk4)
    );
    println!(
        "bdf:                          {t_bdf:.3} s, error {:.1e}",
        error(&bdf)
    );
    println!("ratio rk4 / bdf:              {:.1}", t_rk4 / t_bdf);
    println!(
        "bdf, rtol 1e-10, atol 1e-14:  {t_tight:.3} s, error {:.1e}",
        error(&tight)
    );
    println!(
        "generated rk4:                {t_gen:.3} s ({:.1} times faster than interpreted)",
        t_rk4 / t_gen
    );
    println!("generated bdf:                {t_gen_bdf:.3} s");
    println!(
        "jit rk4, compile included:    {t_jit:.3} s ({:.1} times faster than interpreted, {:.2} times the generated code's time)",
        t_rk4 / t_jit,
        t_jit / t_gen
    );
    println!("jit bdf, compile included:    {t_jit_bdf:.3} s");
    println!(
        "auto rk4, compiled beside:    {t_auto:.3} s (the jit's compile first, again after it: {t_jit2:.3} s; {:.2} times that)",
        t_auto / t_jit2
    );
    let prog = multipole_run::program::compile(&model, &plan);
    let started = Instant::now();
    let code = multipole_jit::compile(&prog).unwrap();
    println!(
        "jit compile of the program ({} of its {} operations; the setup is interpreted): {:.1} ms",
        code.operations(),
        prog.ops.len(),
        started.elapsed().as_secs_f64() * 1e3
    );
}
