//! Planning time of generated schemes (parse + flatten + plan) for N = 100, 1,000 and 10,000
//! components, of inheritance chains of 1,000 and 10,000 classes, and of a chain of 10,000
//! cells written flat against the same chain as an array inside a subsystem inside a
//! subsystem: `cargo bench -p multipole-tests --bench plan`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

use multipole_model::{Library, ParsedFile, flatten};
use multipole_plan::{Goal, PlanOptions, PlanProcess, synthesize};
use multipole_syntax::{FileId, parse_file};
use multipole_tests::generate::{cell_chain, inheritance_chain, resistor_volume_chain};

fn front_end(text: &str) -> usize {
    front_end_of(text, PlanProcess::Dynamic)
}

fn front_end_of(text: &str, process: PlanProcess) -> usize {
    let (ast, _) = parse_file(FileId(0), text);
    let (lib, _) = Library::new(vec![ParsedFile {
        file: FileId(0),
        ast: ast.expect("parses"),
    }]);
    let scheme = if text.contains("scheme Cells") {
        "Cells"
    } else {
        "Chain"
    };
    let (model, _) = flatten(&lib, scheme);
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
    let mut group = c.benchmark_group("10,000 cells: parse+classes+flatten+plan");
    group.sample_size(10);
    for (name, nested) in [("flat", false), ("nested", true)] {
        let text = cell_chain(10_000, nested);
        group.bench_with_input(BenchmarkId::from_parameter(name), &text, |b, text| {
            b.iter(|| front_end(text))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
