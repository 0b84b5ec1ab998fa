//! A standalone solver's start-up: reading the scheme it holds (`multipole_runtime::Bundle`,
//! postcard's bytes) and making its `Solver`, against what a solver did before it was standalone (parse,
//! flatten, plan and compile the scheme from its `.spec` files), for the transmission's
//! transient, its steady state and the long line. Criterion, one run:
//! `cargo bench -p multipole-tests --bench standalone`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use multipole_tests::scheme_files as files;

fn startup(c: &mut Criterion) {
    let mut group = c.benchmark_group("startup");
    for (spec, scheme) in [
        (
            "specs/schemes/transmission_dynamic.spec",
            "TransmissionDynamic",
        ),
        (
            "specs/schemes/transmission_steady.spec",
            "TransmissionSteady",
        ),
        ("specs/schemes/long_line.spec", "LongLine"),
    ] {
        let own = files(spec);
        let bytes = multipole_codegen::bundle(&own, scheme)
            .unwrap()
            .to_bytes()
            .unwrap();
        println!("{scheme}: the bundle is {} bytes", bytes.len());
        group.bench_function(format!("{scheme}/standalone"), |b| {
            b.iter(|| {
                let bundle = multipole_runtime::Bundle::from_bytes(black_box(&bytes)).unwrap();
                multipole_runtime::Solver::new(bundle, None, None).unwrap()
            })
        });
        group.bench_function(format!("{scheme}/front end"), |b| {
            b.iter(|| multipole_codegen::bundle(black_box(&own), scheme).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, startup);
criterion_main!(benches);
