//! The transmission's steady state (`specs/schemes/transmission_steady.spec`, 3 × 121 load
//! points): `cargo bench -p multipole-tests --bench transmission`. Timed: the front end
//! (parse, flatten, plan), the whole static run as `multipole run` does it (CSV and the twelve
//! figures as SVG and PNG), and the same run without its figures (the solves and the CSV).

use criterion::{Criterion, criterion_group, criterion_main};

use multipole_plan::PlanProcess;
use multipole_run::run_static;
use multipole_tests::{load_scheme, out_path, repo_root};

fn bench(c: &mut Criterion) {
    let path = repo_root().join("specs/schemes/transmission_steady.spec");
    let text = std::fs::read_to_string(&path).unwrap();
    // The same scheme without its `plot` items (each ends with `against acr.M2;`, some on the
    // next line).
    let mut bare = String::new();
    let mut in_plot = false;
    for line in text.lines() {
        in_plot |= line.trim_start().starts_with("plot ");
        if !in_plot {
            bare.push_str(line);
            bare.push('\n');
        }
        in_plot &= !line.ends_with("against acr.M2;");
    }
    let bare_path = out_path("transmission_bare.spec");
    std::fs::write(&bare_path, &bare).unwrap();
    let mut group = c.benchmark_group("transmission steady");
    group.sample_size(10);
    group.bench_function("front end", |b| {
        b.iter(|| load_scheme(&path, "TransmissionSteady", PlanProcess::Static))
    });
    let (model, plan) = load_scheme(&path, "TransmissionSteady", PlanProcess::Static);
    let csv = out_path("transmission_steady.csv");
    group.bench_function("run with figures", |b| {
        b.iter(|| run_static(&model, &plan, &csv).unwrap())
    });
    let (model, plan) = load_scheme(&bare_path, "TransmissionSteady", PlanProcess::Static);
    let csv = out_path("transmission_bare.csv");
    group.bench_function("run without figures", |b| {
        b.iter(|| run_static(&model, &plan, &csv).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
