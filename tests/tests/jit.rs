//! The JIT (`multipole-jit`) against the interpreter on every example scheme and every run
//! case: the same CSV, byte for byte, or the same failure with the same message. A transient
//! is cut to its first 20,000 steps (the transmission's RK4 at 1e-6 s would take minutes in a
//! test build); its figures are not drawn (they are made from the same rows).

use std::path::Path;

use multipole_plan::PlanProcess;
use multipole_run::{DynamicOptions, Engine, StaticOptions, run_dynamic, run_static_opts};
use multipole_tests::{load_scheme, out_path, repo_root, spec_files};

fn schemes(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("scheme "))
        .map(|l| l.split([' ', '{']).next().unwrap_or("").to_string())
        .collect()
}

/// The CSV (or the failure) of one process under `engine`.
fn run(path: &Path, scheme: &str, process: PlanProcess, engine: Engine, tag: &str) -> String {
    let (mut model, plan) = load_scheme(path, scheme, process);
    let csv = out_path(&format!("jit-{scheme}-{tag}/run.csv"));
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    let result = match process {
        PlanProcess::Static => {
            model.static_process.as_mut().unwrap().plots.clear();
            let opts = StaticOptions {
                engine,
                ..StaticOptions::default()
            };
            run_static_opts(&model, &plan, &csv, &opts)
        }
        _ => {
            let p = model.dynamic_process.as_mut().unwrap();
            p.plots.clear();
            p.surfaces.clear();
            let h = p.step.unwrap_or(p.until / 10_000.0);
            let opts = DynamicOptions {
                until: Some(p.until.min(20_000.0 * h)),
                engine,
                ..DynamicOptions::default()
            };
            run_dynamic(&model, &plan, &csv, &opts)
        }
    };
    let engine_used = result
        .as_ref()
        .map(|s| s.engine.clone())
        .unwrap_or_default();
    let outcome = match result {
        Ok(s) => match s.failed.first() {
            Some(f) => format!("failed {}: {}", f.at, f.error),
            None => "ok".to_string(),
        },
        Err(e) => format!("failed: {e}"),
    };
    if let Engine::Jit(_) = engine {
        assert!(
            engine_used.starts_with("jit") || outcome.starts_with("failed"),
            "{scheme}: {engine_used}"
        );
    }
    let text = std::fs::read_to_string(&csv).unwrap_or_default();
    format!("{outcome}\n{text}")
}

#[test]
fn every_scheme_and_run_case_runs_the_same_compiled_as_interpreted() {
    let root = repo_root();
    let mut files = spec_files(&root.join("specs/schemes"));
    files.extend(spec_files(&root.join("tests/cases/run")));
    let mut compared = 0;
    let mut failures = 0;
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        for scheme in schemes(&text) {
            for (process, has) in [
                (PlanProcess::Static, text.contains("static")),
                (PlanProcess::Dynamic, text.contains("dynamic")),
            ] {
                if !has {
                    continue;
                }
                let (model, _) = load_scheme(&path, &scheme, PlanProcess::None);
                let present = match process {
                    PlanProcess::Static => model.static_process.is_some(),
                    _ => model.dynamic_process.is_some(),
                };
                if !present {
                    continue;
                }
                let interp = run(&path, &scheme, process, Engine::Interp, "interp");
                let jit = run(
                    &path,
                    &scheme,
                    process,
                    Engine::Jit(multipole_jit::compile),
                    "jit",
                );
                assert!(
                    interp == jit,
                    "{} {scheme} {process:?}: the compiled run differs\ninterpreted: {}\ncompiled: {}",
                    path.display(),
                    interp.lines().next().unwrap_or(""),
                    jit.lines().next().unwrap_or("")
                );
                compared += 1;
                failures += usize::from(interp.starts_with("failed"));
            }
        }
    }
    assert!(compared >= 30, "only {compared} processes compared");
    assert!(
        failures >= 2,
        "the failing cases fail the same way ({failures})"
    );
}

/// A compiler that fails leaves the run to the interpreter, which says why; the results are
/// the interpreter's.
#[test]
fn a_failed_compile_falls_back_to_the_interpreter() {
    fn refuse(
        _: &multipole_run::program::Program,
    ) -> Result<Box<dyn multipole_run::Compiled>, String> {
        Err("no code for this machine".to_string())
    }
    let path = repo_root().join("specs/schemes/volume_discharge.spec");
    let (model, plan) = load_scheme(&path, "VolumeDischarge", PlanProcess::Dynamic);
    let csv = out_path("jit-fallback/dynamic.csv");
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    let opts = DynamicOptions {
        engine: Engine::Jit(refuse),
        ..DynamicOptions::default()
    };
    let ran = run_dynamic(&model, &plan, &csv, &opts).unwrap();
    assert!(
        ran.engine
            .contains("the jit failed: no code for this machine"),
        "{}",
        ran.engine
    );
    let fell_back = std::fs::read(&csv).unwrap();
    let plain = out_path("jit-fallback-interp/dynamic.csv");
    std::fs::create_dir_all(plain.parent().unwrap()).unwrap();
    run_dynamic(&model, &plan, &plain, &DynamicOptions::default()).unwrap();
    assert_eq!(fell_back, std::fs::read(&plain).unwrap());
    // Auto leaves a small program to the interpreter.
    let small = DynamicOptions {
        engine: Engine::Auto(multipole_jit::compile),
        ..DynamicOptions::default()
    };
    let prog = multipole_run::program::compile(&model, &plan);
    let ran = run_dynamic(&model, &plan, &plain, &small).unwrap();
    if prog.ops.len() < multipole_run::AUTO_MIN_OPS {
        assert_eq!(ran.engine, "interpreter");
    } else {
        assert!(ran.engine.starts_with("jit"), "{}", ran.engine);
    }
}

/// `auto` on a run of one thread of work (a transient without sweeps) compiles on another
/// thread while the run begins interpreted, and the machine takes the code at its first range
/// after the compile is done: the CSV is the interpreter's, byte for byte (both compute the
/// same slots, so the switch changes nothing), and the run says the code was compiled beside
/// it. The long line: 941 of its 3,002 operations compiled (its setup is interpreted), in
/// milliseconds, against seconds of interpreting in a test build.
#[test]
fn auto_compiles_beside_the_run_and_switches_without_changing_a_bit() {
    let path = repo_root().join("specs/schemes/long_line.spec");
    let (mut model, plan) = load_scheme(&path, "LongLine", PlanProcess::Dynamic);
    model.dynamic_process.as_mut().unwrap().plots.clear();
    let mut csvs = Vec::new();
    for (tag, engine) in [
        ("interp", Engine::Interp),
        ("auto", Engine::Auto(multipole_jit::compile)),
    ] {
        let csv = out_path(&format!("jit-beside-{tag}/run.csv"));
        std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
        let opts = DynamicOptions {
            engine,
            ..DynamicOptions::default()
        };
        let ran = run_dynamic(&model, &plan, &csv, &opts).unwrap();
        if tag == "auto" && std::thread::available_parallelism().is_ok_and(|n| n.get() > 1) {
            assert!(
                ran.engine.starts_with("jit") && ran.engine.contains("on another thread"),
                "{}",
                ran.engine
            );
        }
        csvs.push(std::fs::read(&csv).unwrap());
    }
    assert!(csvs[0] == csvs[1], "the run with the switch differs");
}
