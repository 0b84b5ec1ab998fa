//! FMI 2.0 export checked by an independent importer: `multipole fmu` builds each FMU, and
//! fmpy (from the package registry, in a virtual environment under `target/` that this test
//! makes, with its own CVode; `tests/fmi/fmpy_check.py`) validates it, simulates it as
//! Co-Simulation and as Model Exchange, and calls it out of order. The results are compared
//! with `multipole run`'s CSV of the same scheme.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fmi")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The virtual environment's Python with fmpy, made once (and kept under `target/`).
fn python() -> &'static Path {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(|| {
        let venv = root().join("target/fmpy-venv");
        let py = venv.join("bin/python");
        let has_fmpy = |py: &Path| {
            Command::new(py)
                .args(["-c", "import fmpy"])
                .status()
                .is_ok_and(|s| s.success())
        };
        if !has_fmpy(&py) {
            let venv_made = || {
                Command::new("python3")
                    .args(["-m", "venv", "--clear"])
                    .arg(&venv)
                    .status()
                    .is_ok_and(|s| s.success())
            };
            // Debian keeps `venv`'s pip in a package of its own.
            if !venv_made() {
                let _ = Command::new("apt-get")
                    .args(["install", "-y", "--no-install-recommends", "python3-venv"])
                    .env("DEBIAN_FRONTEND", "noninteractive")
                    .status();
            }
            assert!(
                venv_made(),
                "python3 -m venv {} failed (the FMI tests need Python 3 with venv)",
                venv.display()
            );
            let pip = Command::new(&py)
                .args(["-m", "pip", "install", "--quiet", "fmpy==0.3.*"])
                .status()
                .unwrap();
            assert!(pip.success(), "pip could not install fmpy");
        }
        assert!(
            has_fmpy(&py),
            "fmpy is not importable from {}",
            py.display()
        );
        py
    })
}

/// Builds the FMU of `scheme` in `spec` (all builds share one target folder).
fn fmu(spec: &str, scheme: &str, dir: &Path) -> PathBuf {
    let out = dir.join(format!("{scheme}.fmu"));
    let run = Command::new(env!("CARGO_BIN_EXE_multipole"))
        .args(["fmu", spec, "--scheme", scheme, "-o"])
        .arg(&out)
        .arg("--build-dir")
        .arg(root().join("target/fmu-build"))
        .current_dir(root())
        .env_remove("MULTIPOLE_LIB")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "multipole fmu {spec}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

/// fmpy's answer (one JSON line) to a command of the check script.
fn fmpy(args: &[&str]) -> String {
    let out = Command::new(python())
        .arg(root().join("tests/fmi/fmpy_check.py"))
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "fmpy {args:?}: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// `multipole run`'s CSV of a scheme, with `args` added.
fn run_csv(spec: &str, scheme: &str, dir: &Path, args: &[&str]) -> PathBuf {
    let out = dir.join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_multipole"))
        .args(["run", spec, "--scheme", scheme, "--out"])
        .arg(&out)
        .args(args)
        .current_dir(root())
        .env_remove("MULTIPOLE_LIB")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "multipole run {spec}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    out.join("dynamic.csv")
}

/// A CSV's columns by name (units dropped: `vol.p [Pa]` is `vol.p`), `time` first.
fn columns(path: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.split(" [").next().unwrap().trim_matches('"').to_string())
        .collect();
    let mut cols: Vec<(String, Vec<f64>)> = head.into_iter().map(|h| (h, Vec::new())).collect();
    for l in lines {
        for (c, x) in cols.iter_mut().zip(l.split(',')) {
            c.1.push(x.trim().parse().unwrap());
        }
    }
    cols
}

/// The largest difference between the FMU's columns and the run's (every column the FMU
/// has), relative to each column's largest magnitude, at the run's times.
fn largest_difference(fmu: &Path, run: &Path) -> f64 {
    let (f, r) = (columns(fmu), columns(run));
    let time = |c: &[(String, Vec<f64>)]| {
        c.iter()
            .find(|c| c.0 == "time" || c.0 == "time [s]")
            .map(|c| c.1.clone())
            .unwrap()
    };
    let (tf, tr) = (time(&f), time(&r));
    assert!(tr.len() > 10, "the run has {} rows", tr.len());
    let mut worst: f64 = 0.0;
    for (name, values) in f.iter().filter(|c| c.0 != "time") {
        let Some((_, theirs)) = r.iter().find(|c| c.0 == *name) else {
            panic!("the run has no column `{name}`");
        };
        let scale = theirs
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(1e-300);
        for (k, t) in tr.iter().enumerate() {
            let j = tf
                .iter()
                .position(|u| (u - t).abs() <= 1e-9 * t.abs().max(1e-9))
                .unwrap_or_else(|| panic!("the FMU has no row at t = {t}"));
            worst = worst.max((values[j] - theirs[k]).abs() / scale);
        }
    }
    worst
}

/// Checks that the CSV's `vol.p` is the volume discharge's closed form p0 exp(-t / (R C))
/// within 1e-7 of p0, for a volume of 1 l of oil (beta 6.1e-10 1/Pa) drained through a
/// laminar resistor of nominal drop `dpn` at 1e-4 m3/s (R = dpn / Qn, C = V beta:
/// `specs/lib/hydraulics/basic.spec`); the number of rows.
fn follows_the_discharge(csv: &Path, p0: f64, dpn: f64) -> usize {
    let cols = columns(csv);
    let (t, p) = (&cols[0].1, &cols.iter().find(|c| c.0 == "vol.p").unwrap().1);
    let tau = (dpn / 1e-4) * (1e-3 * 6.1e-10);
    for (t, p) in t.iter().zip(p) {
        let exact = p0 * (-t / tau).exp();
        assert!(
            (p - exact).abs() <= 1e-7 * p0,
            "t = {t}: {p} against {exact}"
        );
    }
    t.len()
}

/// The volume discharge, the long line, the generator with inertia and a poppet between two
/// stops (`tests/cases/run/poppet.spec`): valid FMUs whose
/// Co-Simulation (RK4 at the scheme's step) gives the run's rows within 1e-9 of each
/// variable's range; and the volume discharge and the long line as Model Exchange under
/// fmpy's CVode (relative tolerance 1e-10, absolute from the FMU's nominals) within 1e-5
/// of `multipole run --method bdf --rtol 1e-11`. Both integrators are held well below the
/// comparison's 1e-5: at BDF's default 1e-9 the long line's flows carry a global error of
/// about 2e-5 of their range (against the same BDF at 1e-11 and 1e-12, and RK4 at 1e-5 s).
#[test]
fn fmus_validate_and_reproduce_the_runs() {
    let dir = scratch("runs");
    for (spec, scheme, me) in [
        (
            "specs/schemes/volume_discharge.spec",
            "VolumeDischarge",
            true,
        ),
        ("specs/schemes/long_line.spec", "LongLine", true),
        ("specs/schemes/generator.spec", "GeneratorInertia", false),
        // Two stops: Model Exchange seats the poppet and frees it by its event indicators.
        ("tests/cases/run/poppet.spec", "Lift", true),
    ] {
        let d = dir.join(scheme);
        std::fs::create_dir_all(&d).unwrap();
        let fmu = fmu(spec, scheme, &d);
        let fmu_s = fmu.to_str().unwrap();
        let valid = fmpy(&["validate", fmu_s]);
        assert!(valid.contains("\"problems\": []"), "{scheme}: {valid}");
        let cs = d.join("cs.csv");
        fmpy(&["simulate", fmu_s, "cs", cs.to_str().unwrap()]);
        let run = run_csv(spec, scheme, &d.join("rk4"), &[]);
        let diff = largest_difference(&cs, &run);
        assert!(diff <= 1e-9, "{scheme}: Co-Simulation differs by {diff:e}");
        if me {
            let me_csv = d.join("me.csv");
            fmpy(&["simulate", fmu_s, "me", me_csv.to_str().unwrap()]);
            let bdf = run_csv(
                spec,
                scheme,
                &d.join("bdf"),
                &["--method", "bdf", "--rtol", "1e-11"],
            );
            let diff = largest_difference(&me_csv, &bdf);
            assert!(diff <= 1e-5, "{scheme}: Model Exchange differs by {diff:e}");
        }
    }
}

/// Start values given through FMI change the result as `--set` does: the volume discharge
/// from 5 MPa through a resistor of twice the resistance follows p0 exp(-t / (R C)).
#[test]
fn start_values_through_fmi_are_the_command_lines_set() {
    let dir = scratch("start");
    let fmu = fmu(
        "specs/schemes/volume_discharge.spec",
        "VolumeDischarge",
        &dir,
    );
    let cs = dir.join("cs.csv");
    fmpy(&[
        "simulate",
        fmu.to_str().unwrap(),
        "cs",
        cs.to_str().unwrap(),
        "vol.p=5e6",
        "r.dpn=4e5",
    ]);
    let rows = follows_the_discharge(&cs, 5e6, 4e5);
    assert_eq!(rows, 101, "a row every 1e-4 s to 0.01 s");
    let run = run_csv(
        "specs/schemes/volume_discharge.spec",
        "VolumeDischarge",
        &dir,
        &["--set", "vol.p=5e6", "--set", "r.dpn=4e5"],
    );
    let diff = largest_difference(&cs, &run);
    assert!(diff <= 1e-12, "the FMU and --set differ by {diff:e}");
}

/// A scheme integrated by BDF, with no step: its Co-Simulation integrates each
/// communication step with BDF, and follows the closed form p0 exp(-t / (R C)) and the run
/// (which integrates the whole transient at once) within the method's tolerance.
#[test]
fn a_bdf_schemes_co_simulation_steps_with_bdf() {
    let dir = scratch("bdf");
    let spec = "tests/fmi/volume_discharge_bdf.spec";
    let fmu = fmu(spec, "VolumeDischargeBdf", &dir);
    let fmu_s = fmu.to_str().unwrap();
    let valid = fmpy(&["validate", fmu_s]);
    assert!(valid.contains("\"problems\": []"), "{valid}");
    let cs = dir.join("cs.csv");
    fmpy(&["simulate", fmu_s, "cs", cs.to_str().unwrap()]);
    let rows = follows_the_discharge(&cs, 1e7, 2e5);
    assert_eq!(rows, 101, "a row every 1e-4 s to 0.01 s");
    let run = run_csv(spec, "VolumeDischargeBdf", &dir, &[]);
    let diff = largest_difference(&cs, &run);
    assert!(
        diff <= 1e-7,
        "BDF by communication steps and the run differ by {diff:e}"
    );
}

/// A mode with hysteresis under Model Exchange: the relief valve of
/// `tests/cases/run/relief.spec` opens when the pressure rises above `pon` and closes when it
/// falls below `poff`. Its event indicator lets CVode put each switch where the pressure
/// crosses its threshold, so the sawtooth follows the closed form (a ramp of Qin / C while
/// shut; an exponential towards Qin R with time constant R C while open) over its 17 periods.
#[test]
fn model_exchange_locates_a_modes_switch_by_its_event_indicator() {
    let dir = scratch("relief");
    let fmu = fmu("tests/cases/run/relief.spec", "Relief", &dir);
    let me = dir.join("me.csv");
    fmpy(&[
        "simulate",
        fmu.to_str().unwrap(),
        "me",
        me.to_str().unwrap(),
    ]);
    let cols = columns(&me);
    let (t, p) = (&cols[0].1, &cols.iter().find(|c| c.0 == "v.p").unwrap().1);
    let pon = 2e5;
    assert!(t.last().copied().unwrap() >= 0.02 - 1e-12);
    for (t, p) in t.iter().zip(p) {
        let e = multipole_tests::relief_sawtooth(*t).0;
        assert!((p - e).abs() <= 1e-6 * pon, "t = {t}: {p} against {e}");
    }
}

/// A bad call sequence returns fmi2Error (3) with a logged message, never a crash: a
/// variable set before instantiation, a wrong value reference, a step before
/// initialization or from the wrong time, and a step after the model failed.
#[test]
fn a_bad_call_sequence_is_an_error_not_a_crash() {
    let dir = scratch("misuse");
    let fmu = fmu("tests/cases/run/nan.spec", "Nan", &dir);
    let out = fmpy(&["misuse", fmu.to_str().unwrap()]);
    for (call, status) in [
        ("setReal before instantiation", 3),
        ("getReal of a wrong value reference", 3),
        ("doStep before initialization", 3),
        ("doStep from a wrong time", 3),
        ("doStep 0.5 s", 0),
        ("doStep 0.6 s", 0),
        ("getReal of a value that is NaN", 3),
        ("doStep after an error", 3),
    ] {
        assert!(
            out.contains(&format!("\"{call}\": {status}")),
            "{call} should return {status}: {out}"
        );
    }
    for message in [
        "no variable has the value reference 1000000",
        "fmi2DoStep is not allowed now",
        "but the FMU is at t = 0",
        "`f.q` is NaN",
        "after an error",
    ] {
        assert!(out.contains(message), "no message `{message}`: {out}");
    }
}

/// What an FMU cannot be is refused with what is missing, and no FMU is written.
#[test]
fn a_scheme_an_fmu_cannot_carry_is_refused() {
    let dir = scratch("refused");
    for (spec, scheme, why) in [
        (
            "specs/schemes/transmission_steady.spec",
            "TransmissionSteady",
            "has no dynamic process",
        ),
        (
            "tests/cases/run/discharge_sweep.spec",
            "",
            "an FMU is one transient",
        ),
    ] {
        let out = dir.join("x.fmu");
        let mut args = vec!["fmu", spec, "-o", out.to_str().unwrap()];
        if !scheme.is_empty() {
            args.extend(["--scheme", scheme]);
        }
        let run = Command::new(env!("CARGO_BIN_EXE_multipole"))
            .args(&args)
            .current_dir(root())
            .env_remove("MULTIPOLE_LIB")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{spec}: {err}");
        assert!(err.contains(why), "{spec}: {err}");
        assert!(!out.exists(), "{spec}: an FMU was written");
    }
}
