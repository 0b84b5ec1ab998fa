//! Planning time of generated schemes (parse + flatten + plan) for N = 100, 1,000 and 10,000
//! components: `cargo bench -p multipole-tests --bench plan`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

use multipole_model::{Library, ParsedFile, flatten};
use multipole_plan::{Goal, PlanOptions, PlanProcess, synthesize};
use multipole_syntax::{FileId, parse_file};
use multipole_tests::generate::resistor_volume_chain;

fn front_end(text: &str) -> usize {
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
            process: PlanProcess::Dynamic,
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
