//! The interpreter's RK4 step against generated and hand-written Rust of the same model, in
//! one run: `cargo bench -p multipole-tests --bench rk4`. The generated code is
//! `generated/oscillator.rs`, kept fresh by `cargo xtask codegen`.
//!
//! The model is the damped oscillator of `tests/cases/run/oscillator.spec` (two states); each
//! measurement is 1,000 RK4 steps of 1e-4 s.

use std::hint::black_box;

// The module has more than this benchmark uses.
#[allow(dead_code)]
#[path = "generated/oscillator.rs"]
mod oscillator;

use criterion::{Criterion, criterion_group, criterion_main};

use multipole_plan::{Goal, PlanOptions, PlanProcess, synthesize};
use multipole_run::Derivatives;
use multipole_run::program::compile;
use multipole_solve::{OdeSystem, Rk4};
use multipole_tests::{check, repo_root};

/// The oscillator written by hand: what the interpreter's program computes.
struct Hand {
    m: f64,
    c: f64,
    d: f64,
}

impl OdeSystem for Hand {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -(self.c * y[0] + self.d * y[1]) / self.m;
    }
}

fn steps(sys: &mut impl OdeSystem, y0: &[f64]) -> f64 {
    let mut rk = Rk4::new(y0.len());
    let mut y = y0.to_vec();
    for k in 0..1000 {
        rk.step(sys, &[], k as f64 * 1e-4, &mut y, 1e-4);
    }
    y[0]
}

fn bench(c: &mut Criterion) {
    let path = repo_root().join("tests/cases/run/oscillator.spec");
    let text = std::fs::read_to_string(&path).unwrap();
    let checked = check(&[(path.display().to_string(), text)], 1);
    let model = &checked.models[0];
    let (plan, _) = synthesize(
        model,
        &PlanOptions {
            process: PlanProcess::Dynamic,
            goal: Goal::Process,
        },
    );
    let prog = compile(model, &plan.unwrap());
    let mut interp = Derivatives::new(&multipole_run::initial_values(model), &prog);
    let y0 = interp.initial();
    let mut hand = Hand {
        m: 2.0,
        c: 800.0,
        d: 8.0,
    };
    let mut generated = Derivatives::new(&multipole_run::initial_values(model), &prog)
        .with_native(oscillator::NATIVE);
    assert!(generated.is_native(), "generated/oscillator.rs is stale");
    // All three compute the same motion.
    assert!((steps(&mut interp, &y0) - steps(&mut hand, &y0)).abs() < 1e-12);
    assert_eq!(steps(&mut interp, &y0), steps(&mut generated, &y0));
    let mut group = c.benchmark_group("rk4 1000 steps");
    group.bench_function("hand-written", |b| {
        b.iter(|| steps(&mut hand, black_box(&y0)))
    });
    // The generated code as an ODE system of its own, and through the interpreter's machine
    // (what the generated solver's Process managers run).
    let values = multipole_run::initial_values(model);
    let mut direct = oscillator::System::new(&values);
    assert_eq!(steps(&mut interp, &y0), steps(&mut direct, &y0));
    group.bench_function("generated", |b| {
        b.iter(|| steps(&mut direct, black_box(&y0)))
    });
    group.bench_function("generated through the machine", |b| {
        b.iter(|| steps(&mut generated, black_box(&y0)))
    });
    group.bench_function("interpreter", |b| {
        b.iter(|| steps(&mut interp, black_box(&y0)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
