//! Planning time of generated schemes (parse + flatten + plan) for N = 100, 1,000 and 10,000
//! components, and of inheritance chains of 1,000 and 10,000 classes: `cargo bench -p
//! multipole-tests --bench plan`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

use multipole_model::{Library, ParsedFile, flatten};
use multipole_plan::{Goal, PlanOptions, PlanProcess, synthesize};
use multipole_syntax::{FileId, parse_file};
use multipole_tests::generate::{inheritance_chain, resistor_volume_chain};

fn front_end(text: &str) -> usize {
    front_end_of(text, PlanProcess::Dynamic)
}

fn front_end_of(text: &str, process: PlanProcess) -> usize {
    let (ast, _) = parse_file(FileId(0), text);
    let (lib, _) = Library::new(vec![ParsedFile {
        file: FileId(0),
        ast: ast.expect("parses"),
    }]);
    let (model, _) = flatten(&lib, "Chain");
    let model = model.expect("flattens");
    let (plan, diags) = synthesize(
        &model,
        &PlanOptions {
            process,
            goal: Goal::Process,
        },
    );
    assert!(diags.is_empty());
    plan.expect("plans").steps.len()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("flatten+plan");
    group.sample_size(10);
    for n in [100usize, 1_000, 10_000] {
        let text = resistor_volume_chain(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, text| {
            b.iter(|| front_end(text))
        });
    }
    group.finish();
    let mut group = c.benchmark_group("inheritance chain: parse+classes+flatten+plan");
    group.sample_size(10);
    for n in [1_000usize, 10_000] {
        let text = inheritance_chain(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, text| {
            b.iter(|| front_end_of(text, PlanProcess::Static))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
