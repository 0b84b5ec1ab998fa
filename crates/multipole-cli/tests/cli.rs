//! The `multipole` binary as a user runs it: exit codes, rendered diagnostics with file, line,
//! column and caret, and the flat model in both forms.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn multipole(args: &[&str]) -> Output {
    multipole_with(args, &[])
}

/// [`multipole`] with these variables set in its environment.
fn multipole_with(args: &[&str], vars: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_multipole"))
        .args(args)
        .current_dir(root())
        .env_remove("MULTIPOLE_LIB")
        .envs(vars.iter().copied())
        .output()
        .expect("the binary runs")
}

fn spec_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            spec_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "spec") {
            out.push(p);
        }
    }
}

#[test]
fn check_accepts_every_file_under_specs() {
    let out = multipole(&["check", "specs"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("ok:"));
}

#[test]
fn check_rejects_every_error_case_with_its_code_and_position() {
    let mut files = Vec::new();
    spec_files(&root().join("tests/cases"), &mut files);
    files.sort();
    let mut n = 0;
    // The run's failures (`tests/cases/run/err`) pass `check`: they fail when run (below).
    for path in files.iter().filter(|p| {
        p.parent()
            .is_some_and(|d| d.ends_with("err") && !d.ends_with("run/err"))
    }) {
        let text = std::fs::read_to_string(path).unwrap();
        let rel = path.strip_prefix(root()).unwrap().display().to_string();
        let out = multipole(&["check", &rel]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{rel}: {stderr}");
        for line in text.lines().take_while(|l| l.starts_with("//")) {
            let Some(rest) = line
                .strip_prefix("// error[")
                .or_else(|| line.strip_prefix("// warning["))
            else {
                continue;
            };
            let (code, pos) = rest.split_once("]: ").unwrap();
            assert!(
                stderr.contains(&format!("[{code}]")),
                "{rel}: no {code} in\n{stderr}"
            );
            assert!(
                stderr.contains(&format!("{rel}:{pos}")),
                "{rel}: no position {pos} in\n{stderr}"
            );
            // The source line and a caret are shown.
            assert!(stderr.contains('^'), "{rel}: no caret in\n{stderr}");
        }
        n += 1;
    }
    assert!(n >= 40);
}

#[test]
fn check_reports_every_error_not_only_the_first() {
    let out = multipole(&["check", "tests/cases/model/err/several_errors.spec"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    for code in ["E0106", "E0107", "E0121"] {
        assert!(stderr.contains(code), "{stderr}");
    }
}

#[test]
fn flat_prints_text_and_ron() {
    let text = multipole(&["flat", "specs/schemes/resistor_network.spec"]);
    assert!(text.status.success());
    let s = String::from_utf8_lossy(&text.stdout);
    assert!(s.contains("r1.p1 - r1.p2 = r1.R * r1.Q;"), "{s}");
    assert!(s.contains("src.p = r1.p1"), "{s}");
    let ron = multipole(&[
        "flat",
        "specs/schemes/resistor_network.spec",
        "--format",
        "ron",
    ]);
    assert!(ron.status.success());
    let s = String::from_utf8_lossy(&ron.stdout);
    assert!(s.contains("name: \"r1.Q\""), "{s}");
}

#[test]
fn flat_names_an_unknown_scheme() {
    let out = multipole(&[
        "flat",
        "specs/schemes/resistor_network.spec",
        "--scheme",
        "Nope",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("E0133") && stderr.contains("ResistorNetwork"),
        "{stderr}"
    );
}

#[test]
fn a_missing_file_is_a_user_error() {
    let out = multipole(&["check", "no/such/file.spec"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
}

#[test]
fn plan_prints_text_and_ron_and_names_an_unknown_goal() {
    let text = multipole(&["plan", "tests/cases/plan/ok/split_loop.spec"]);
    assert!(
        text.status.success(),
        "{}",
        String::from_utf8_lossy(&text.stderr)
    );
    let s = String::from_utf8_lossy(&text.stdout);
    assert!(s.contains("tear r1.p2 (Split"), "{s}");
    let ron = multipole(&[
        "plan",
        "tests/cases/plan/ok/split_loop.spec",
        "--format",
        "ron",
    ]);
    assert!(String::from_utf8_lossy(&ron.stdout).contains("origin: Split"));
    let goal = multipole(&[
        "plan",
        "tests/cases/plan/ok/goal_pruning.spec",
        "--goal",
        "r2.p1",
    ]);
    let s = String::from_utf8_lossy(&goal.stdout);
    assert!(s.contains("r2.p1 :=") && !s.contains("r.Q :="), "{s}");
    let bad = multipole(&[
        "plan",
        "tests/cases/plan/ok/goal_pruning.spec",
        "--goal",
        "r9.x",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("E0205"));
}

#[test]
fn set_gives_values_and_says_where_a_process_overrides_them() {
    let out = multipole_tests::out_path("set");
    let out_s = out.to_str().unwrap();
    let run = |set: &str| {
        multipole(&[
            "run",
            "specs/schemes/transmission_steady.spec",
            "--out",
            out_s,
            "--set",
            set,
        ])
    };
    // A swept parameter: the run goes on, and the user is told the sweep wins.
    let swept = run("md.n=1200");
    assert!(swept.status.success());
    let err = String::from_utf8_lossy(&swept.stderr);
    assert!(
        err.contains(
            "warning: `--set md.n=1200` does not reach where the static process sweeps it"
        ),
        "{err}"
    );
    // A scheme parameter reaches the instances: a warmer oil, a lower zero-load pressure.
    let csv = out.join("static.csv");
    let zero_load_pressure = || {
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |n: &str| head.iter().position(|h| h.starts_with(n)).unwrap();
        let (m, n, p) = (col("acr.M2 "), col("md.n "), col("pv.p1 "));
        lines
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .find(|r| r[m] == 0.0 && r[n] == 1500.0)
            .unwrap()[p]
    };
    assert!(run("temp=40").status.success());
    let at_40 = zero_load_pressure();
    let warm = run("temp=60");
    assert!(warm.status.success());
    assert!(!String::from_utf8_lossy(&warm.stderr).contains("warning"));
    assert!(zero_load_pressure() < at_40 - 1e4, "{at_40}");
    // A name the model does not have is an error.
    let bad = run("nosuch=1");
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("has no variable `nosuch`"));
}

/// Output never depends on hash-map order (which differs from one process to the next): two
/// runs of `check` over every error case give the same bytes.
#[test]
fn check_gives_the_same_bytes_every_run() {
    let mut files = Vec::new();
    for phase in ["syntax", "model", "plan"] {
        spec_files(
            &root().join("tests/cases").join(phase).join("err"),
            &mut files,
        );
    }
    files.sort();
    assert!(files.len() > 20, "{files:?}");
    let args: Vec<String> = std::iter::once("check".to_string())
        .chain(files.iter().map(|f| f.display().to_string()))
        .collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let first = multipole(&args);
    for _ in 0..3 {
        let again = multipole(&args);
        assert_eq!(first.status.code(), again.status.code());
        assert!(
            first.stderr == again.stderr && first.stdout == again.stdout,
            "two runs differ"
        );
    }
}

/// Time settings on the command line are checked as the same settings in a process are: a
/// step or an end time that is not a positive number, or a run of absurdly many steps, is an
/// error at once (not a run without end, nor two rows); `run` offers no `--process none`.
#[test]
fn command_line_time_settings_are_checked_and_none_is_no_process_to_run() {
    let scheme = "specs/schemes/volume_discharge.spec";
    let out_dir = multipole_tests::out_path("times");
    let out_dir = out_dir.display().to_string();
    for (flag, value, says) in [
        ("--step", "0", "step must be a positive number"),
        ("--step=-1", "", "step must be a positive number"),
        ("--until", "inf", "until must be a positive number"),
        ("--until=-1", "", "until must be a positive number"),
        ("--until", "NaN", "until must be a positive number"),
        ("--step", "1e-300", "steps, more than 1e10"),
        // A negative number is the value of its option, not an option of its own.
        ("--until", "-1", "until must be a positive number, not -1"),
        (
            "--atol",
            "-1e-300",
            "atol must be a positive number, not -1e-300",
        ),
        ("--rtol", "-0.5", "rtol must be a positive number, not -0.5"),
        // A number of many digits is shown with its exponent.
        ("--step", "1e-300", "a step of 1e-300 s until"),
    ] {
        let mut args = vec!["run", scheme, "--out", &out_dir, flag];
        if !value.is_empty() {
            args.push(value);
        }
        let out = multipole(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{flag} {value}: {err}");
        assert!(err.contains(says), "{flag} {value}: {err}");
    }
    // A refused setting ran nothing: the file an earlier run left is not this run's rows.
    let out = multipole(&["run", scheme, "--out", &out_dir]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = multipole(&["run", scheme, "--out", &out_dir, "--until", "inf"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("rows computed before the failure"), "{err}");
    let out = multipole(&["run", scheme, "--out", &out_dir, "--process", "none"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("invalid value 'none'"));
}

/// A relation connected to its own input is a fixed point: `check`, `plan` and `run` accept it
/// (they used to exit 2 with an invalid plan), and the run finds `a = sin(a) + 1`.
#[test]
fn a_relation_connected_to_its_own_input_is_solved() {
    let case = "tests/cases/run/self_loop.spec";
    for cmd in ["check", "plan"] {
        let out = multipole(&[cmd, case]);
        assert!(
            out.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let dir = multipole_tests::out_path("self-loop");
    let out = multipole(&["run", case, "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("static.csv")).unwrap();
    let a: f64 = text.lines().nth(1).unwrap().trim().parse().unwrap();
    // The fixed point by iteration (a contraction: |cos a| < 1 near the root).
    let want = (0..200).fold(0.0f64, |a, _| a.sin() + 1.0);
    assert!((a - want).abs() < 1e-8, "{a} vs {want}");
    assert!((a - (a.sin() + 1.0)).abs() < 1e-8);
}

/// A fresh folder outside the repository (so no `specs/lib` is found above it): in the
/// system's temporary folder, not the build's (which is inside the repository), under a fixed
/// name made empty at each use.
fn outside(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("multipole-cli-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scheme in a folder of its own finds the standard library built into the binary; with
/// `--no-default-lib` it does not, and the error says where classes were looked for.
#[test]
fn a_scheme_outside_the_repository_uses_the_embedded_library() {
    let dir = outside("embedded");
    let spec = dir.join("my.spec");
    std::fs::copy(root().join("specs/schemes/volume_discharge.spec"), &spec).unwrap();
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_multipole"))
            .args(["run", "my.spec", "--out", "out"])
            .args(extra)
            .current_dir(&dir)
            .env_remove("MULTIPOLE_LIB")
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("out/dynamic.csv")).unwrap();
    // p(t) = p0 exp(-t / (R C)) as in the repository's run of the same scheme.
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let tau = (2e5 / 1e-4) * (1e-3 * 6.1e-10);
    let want = 1e7 * (-last[0] / tau).exp();
    assert!((last[1] - want).abs() <= 1e-6 * 1e7, "{last:?} vs {want}");
    let out = run(&["--no-default-lib"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("classes are looked up in the files given"),
        "{err}"
    );
    assert_eq!(
        err.matches("classes are looked up").count(),
        1,
        "said once: {err}"
    );
}

/// One misspelt class used by many instances is one error with the count of its uses, and the
/// connections to those instances give no follow-on errors.
#[test]
fn an_unknown_class_is_reported_once_with_its_uses() {
    let dir = outside("unknown-class");
    let mut text = String::from(
        "class Res { pole p1; pole p2; pole Q; param R = 1; p1 - p2 = R * Q; }\nscheme Many {\n",
    );
    for i in 0..1000 {
        text.push_str(&format!("    r{i}: Rez;\n"));
    }
    for i in 0..999 {
        text.push_str(&format!("    connect r{i}.p2 = r{}.p1;\n", i + 1));
    }
    text.push_str("}\n");
    std::fs::write(dir.join("many.spec"), text).unwrap();
    let out = multipole(&["check", dir.join("many.spec").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("error[").count(), 1, "{err}");
    assert!(err.contains("1000 instances use this class"), "{err}");
    assert!(err.contains("did you mean `Res`?"), "{err}");
}

/// Diagnostics past the first hundred are counted, not printed.
#[test]
fn diagnostics_are_capped_with_a_count_of_the_rest() {
    let dir = outside("capped");
    let mut text = String::from("class A { pole x; }\nscheme S {\n    a: A;\n");
    for i in 0..150 {
        text.push_str(&format!("    connect a.x = a.y{i};\n"));
    }
    text.push_str("}\n");
    std::fs::write(dir.join("capped.spec"), text).unwrap();
    let out = multipole(&["check", dir.join("capped.spec").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("error[").count(), 100, "{err}");
    assert!(err.contains("and 50 more errors"), "{err}");
}

/// A usage error exits 2 (clap's), apart from an internal error (70); every help screen lists
/// the exit codes and where classes are found, and `check`'s says that it plans.
#[test]
fn help_lists_exit_codes_and_usage_errors_are_not_internal_errors() {
    let out = multipole(&["run", "--no-such-flag", "x.spec"]);
    assert_eq!(out.status.code(), Some(2));
    for cmd in ["check", "run", "plan", "flat", "gen", "doc"] {
        let out = multipole(&[cmd, "--help"]);
        assert!(out.status.success());
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(
            help.contains("Exit codes: 0 success; 1 an error in the input"),
            "{cmd}: {help}"
        );
        assert!(help.contains("70 an internal error"), "{cmd}: {help}");
        assert!(help.contains("MULTIPOLE_LIB"), "{cmd}: {help}");
    }
    let help = String::from_utf8_lossy(&multipole(&["check", "--help"]).stdout).to_string();
    assert!(help.contains("plan each"), "{help}");
}

/// A (p, Q) pair with the Q line forgotten: the error points first at the user's scheme (the
/// instance whose pole is connected to nothing), the library line second, and names the
/// connection that was likely meant.
#[test]
fn an_unconnected_pole_points_at_the_scheme_and_names_the_likely_connection() {
    let dir = outside("forgot");
    let text = std::fs::read_to_string(root().join("specs/schemes/volume_discharge.spec"))
        .unwrap()
        .replace("    connect vol.Qout = r.Q;\n", "");
    std::fs::write(dir.join("forgot.spec"), text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_multipole"))
        .args(["check", "forgot.spec"])
        .current_dir(&dir)
        .env_remove("MULTIPOLE_LIB")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    let first_place = err.lines().find(|l| l.contains("┌─")).unwrap_or_default();
    assert!(first_place.contains("forgot.spec:"), "{err}");
    assert!(err.contains("`vol.Qout` is connected to nothing"), "{err}");
    assert!(err.contains("declared here, in its class"), "{err}");
    assert!(
        err.contains("did you forget `connect vol.Qout = r.Q;`?"),
        "{err}"
    );
}

/// Run-time failures have stable codes and the place of the equation that failed, rendered
/// like compile-time diagnostics: every case under `tests/cases/run/err` fails with the code
/// at the line and column its first line states, exits 1, and keeps the rows computed so far.
#[test]
fn run_failures_have_codes_and_the_place_of_the_equation() {
    let dir = root().join("tests/cases/run/err");
    let mut cases = Vec::new();
    spec_files(&dir, &mut cases);
    cases.sort();
    assert!(cases.len() >= 3, "{cases:?}");
    for case in cases {
        let text = std::fs::read_to_string(&case).unwrap();
        let first = text.lines().next().unwrap();
        let (code, place) = first
            .strip_prefix("// error[")
            .and_then(|r| r.split_once("]: "))
            .unwrap_or_else(|| panic!("{}: no expectation", case.display()));
        let out_dir = multipole_tests::out_path(&format!(
            "run-err-{}",
            case.file_stem().unwrap().to_string_lossy()
        ));
        let _ = std::fs::remove_dir_all(&out_dir);
        let out = multipole(&[
            "run",
            case.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(1), "{}", case.display());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("error[{code}]")),
            "{}: {err}",
            case.display()
        );
        let name = case.file_name().unwrap().to_string_lossy();
        assert!(
            err.contains(&format!("{name}:{place}")),
            "{}: {err}",
            case.display()
        );
        // A transient keeps its rows before the failure; a sweep marks each failed point.
        assert!(
            err.contains("the rows computed before the failure are in")
                || err.contains("marked in") && err.contains("by a row of NaN"),
            "{err}"
        );
    }
}

/// `--timings` reports every phase of the command and the peak memory on standard error,
/// after the command's own output.
#[test]
fn timings_report_every_phase() {
    let out = multipole(&["check", "specs/schemes/volume_discharge.spec", "--timings"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find(|l| l.starts_with("timings: "))
        .unwrap_or_default();
    for phase in ["read and parse", "classes", "flatten", "plan", "verify"] {
        assert!(line.contains(&format!("{phase} ")), "{phase}: {err}");
    }
    if cfg!(target_os = "linux") {
        assert!(line.contains("peak memory"), "{err}");
        // The peak when each phase ended: never falling, and at most the whole run's.
        let memory: Vec<f64> = err
            .lines()
            .find_map(|l| l.strip_prefix("memory: "))
            .unwrap_or_default()
            .split(", ")
            .filter_map(|p| p.strip_suffix(" MB")?.rsplit_once(' ')?.1.parse().ok())
            .collect();
        assert_eq!(memory.len(), 5, "{err}");
        assert!(memory.windows(2).all(|w| w[0] <= w[1]), "{err}");
        let peak: f64 = line
            .rsplit_once("peak memory ")
            .and_then(|(_, m)| m.strip_suffix(" MB")?.parse().ok())
            .unwrap_or(f64::NAN);
        assert!(memory[4] <= peak, "{err}");
        // The process's own times and faults: a check has faulted pages in, and its times are
        // at most the wall time of a command that has one thread at work (the clock of the
        // times is coarse, 10 ms).
        let cpu: Vec<f64> = err
            .lines()
            .find_map(|l| l.strip_prefix("cpu: "))
            .unwrap_or_default()
            .split(", ")
            .filter_map(|p| p.trim_end_matches(" s").rsplit_once(' ')?.1.parse().ok())
            .collect();
        assert_eq!(cpu.len(), 3, "{err}");
        let wall: f64 = line
            .split(", ")
            .filter_map(|p| {
                p.strip_suffix(" s")?
                    .rsplit_once(' ')?
                    .1
                    .parse::<f64>()
                    .ok()
            })
            .sum();
        assert!(cpu[2] > 0.0, "{err}");
        assert!(cpu[0] + cpu[1] <= wall + 0.5, "{err}");
    }
}

/// Issue 20's chain of 100,000 volumes (BDF over 1 ms) written into a folder of the tests'
/// output named `name`: the folder and the spec.
fn chain_100000(name: &str) -> (PathBuf, PathBuf) {
    let dir = multipole_tests::out_path(name);
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("chain.spec");
    std::fs::write(
        &spec,
        multipole_tests::generate::stiff_chain(100_000, "bdf", 1e-6, 1e-3),
    )
    .unwrap();
    (dir, spec)
}

/// A plan large enough for the helper that faults memory in ahead of the command (`heap.rs`)
/// to start: the command's memory comes from the allocator's region, and the plan (30 MB of
/// it) is byte for byte the plan made with the helper off (`MULTIPOLE_PRETOUCH=0`), which has
/// no region.
#[test]
fn memory_faulted_in_ahead_changes_no_output() {
    let (_, spec) = chain_100000("pretouch");
    let plan = |pretouch: &str| {
        let args = [
            "plan",
            spec.to_str().unwrap(),
            "--no-default-lib",
            "--timings",
        ];
        multipole_with(&args, &[("MULTIPOLE_PRETOUCH", pretouch)])
    };
    let (on, off) = (plan("1"), plan("0"));
    assert!(on.status.success() && off.status.success());
    assert!(on.stdout.len() > 10 << 20, "a plan of every step");
    assert!(on.stdout == off.stdout, "the plans differ");
    // (MB faulted in ahead, MB the allocator took from the region), from the `thread:` line.
    let ahead = |out: &Output| -> Option<(f64, f64)> {
        let err = String::from_utf8_lossy(&out.stderr);
        let line = err
            .lines()
            .find_map(|l| l.strip_prefix("thread: "))?
            .to_string();
        let (faulted, rest) = line
            .split_once("; faulted in ahead ")?
            .1
            .split_once(" MB of the allocator's ")?;
        Some((
            faulted.parse().ok()?,
            rest.strip_suffix(" MB")?.parse().ok()?,
        ))
    };
    if cfg!(target_os = "linux") {
        // The plan's memory came from the region (how much the helper faulted in depends on
        // when it got the second core; `heap.rs`'s own test waits for it).
        let (faulted, used) = ahead(&on).unwrap_or((f64::NAN, 0.0));
        let err = String::from_utf8_lossy(&on.stderr);
        assert!(faulted >= 0.0 && faulted <= used, "{err}");
        assert!(used > 64.0, "{err}");
        assert_eq!(
            ahead(&off),
            None,
            "{}",
            String::from_utf8_lossy(&off.stderr)
        );
    }
}

/// The command sets mimalloc's purge delay to 10 ms (`heap.rs`), as mimalloc itself names the
/// option when it lists them (so the option's number is the one meant), and leaves a delay
/// given in the environment as it is.
#[test]
fn the_allocator_gives_freed_memory_back_after_ten_milliseconds() {
    if !cfg!(target_os = "linux") {
        return;
    }
    let delay = |vars: &[(&str, &str)]| {
        let out = multipole_with(&["check", "specs/schemes/volume_discharge.spec"], vars);
        assert!(out.status.success());
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        err.lines()
            .find_map(|l| l.trim().strip_prefix("option 'purge_delay': "))
            .map(|v| v.trim().to_string())
    };
    let verbose = ("MIMALLOC_VERBOSE", "1");
    assert_eq!(delay(&[verbose]).as_deref(), Some("10"));
    let given = ("MIMALLOC_PURGE_DELAY", "250");
    assert_eq!(delay(&[verbose, given]).as_deref(), Some("250"));
    // Without the region (`MULTIPOLE_PRETOUCH=0`), mimalloc's own.
    let off = ("MULTIPOLE_PRETOUCH", "0");
    assert_eq!(delay(&[verbose, off]).as_deref(), Some("1000"));
}

/// A run whose dense matrices cannot fit is refused before it allocates them, with the size it
/// needs (issue 20): 100,000 states with `--jacobian dense` would need 240 GB.
#[test]
fn a_run_that_cannot_get_its_memory_says_how_much_it_needs() {
    let (dir, spec) = chain_100000("memory");
    let out = multipole(&[
        "run",
        spec.to_str().unwrap(),
        "--no-default-lib",
        "--jacobian",
        "dense",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("error[E0304]"), "{err}");
    assert!(
        err.contains("240.0 GB of memory for the dense Jacobian of 100000 states"),
        "{err}"
    );
    assert!(err.contains("--jacobian sparse"), "{err}");
}

/// A unit mismatch is a warning: `check` passes and shows it; `--deny-warnings` makes it an
/// error and the check fails. `--units` lists what could not be checked and the share checked.
#[test]
fn unit_warnings_can_be_denied_and_the_unchecked_listed() {
    let dir = outside("units");
    let spec = dir.join("r.spec");
    std::fs::write(
        &spec,
        "class R {\n    pole p1: Pa; pole p2: Pa; pole Q: m3/s;\n    param R: Pa*s/m3 = 1e9; param m: kg = 2; param k = 3;\n    p1 - p2 = R * Q * m;\n    p1 = k * p2;\n}\n",
    )
    .unwrap();
    let path = spec.to_str().unwrap();
    let out = multipole(&["check", "--no-default-lib", path]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("warning[W0136]"), "{err}");
    assert!(err.contains("`Pa` against `Pa*kg`"), "{err}");
    assert!(err.contains("r.spec:4:15"), "{err}");

    let out = multipole(&["check", "--deny-warnings", "--no-default-lib", path]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("error[W0136]"), "{err}");
    assert!(err.contains("--deny-warnings"), "{err}");

    let out = multipole(&["check", "--units", "--no-default-lib", path]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("r.spec:5:5: not fully checked: `k` has no unit"),
        "{text}"
    );
    assert!(
        text.contains("units: 1 of 2 statements fully checked (50.0 %)"),
        "{text}"
    );
}

/// `--engine jit` and `--engine interp` write the same bytes, and the run says which ran.
#[test]
fn the_jit_and_the_interpreter_write_the_same_files() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("engines");
    let _ = std::fs::remove_dir_all(&dir);
    let mut said = Vec::new();
    for engine in ["jit", "interp"] {
        let out = dir.join(engine).display().to_string();
        let o = multipole(&[
            "run",
            "specs/schemes/long_line.spec",
            "--engine",
            engine,
            "--out",
            &out,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        said.push(String::from_utf8_lossy(&o.stdout).to_string());
    }
    assert!(said[0].contains("engine: jit, "), "{}", said[0]);
    assert!(said[1].contains("engine: interpreter"), "{}", said[1]);
    for f in [
        "dynamic.csv",
        "dynamic_pressures.svg",
        "dynamic_pressures.png",
    ] {
        assert_eq!(
            std::fs::read(dir.join("jit").join(f)).unwrap(),
            std::fs::read(dir.join("interp").join(f)).unwrap(),
            "{f}"
        );
    }
    let bad = multipole(&["run", "specs/schemes/long_line.spec", "--engine", "llvm"]);
    assert_eq!(bad.status.code(), Some(2), "a usage error");
}

#[test]
fn a_large_file_released_once_parsed_still_shows_its_line_and_caret() {
    // Texts of 8 MiB or more are released after parsing and read again for the diagnostic.
    let dir = multipole_tests::out_path("large");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("large.spec");
    let mut text = String::new();
    let mut lines = 0;
    while text.len() < 8 << 20 {
        text.push_str("// a comment that makes the file large enough to be released\n");
        lines += 1;
    }
    text.push_str("class A { pole p: Pa; p = zz; }\n");
    std::fs::write(&path, &text).unwrap();
    let out = multipole(&["check", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error[E0106]"), "{stderr}");
    assert!(
        stderr.contains(&format!("large.spec:{}:27", lines + 1)),
        "{stderr}"
    );
    assert!(
        stderr.contains("class A { pole p: Pa; p = zz; }"),
        "{stderr}"
    );
    assert!(stderr.contains("^^"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A rustfmt that stops without an answer, killed by a signal (the real one overflows its
/// stack on the module of a 100 x 100 mesh): `gen` prints the module unformatted, with a
/// warning, and succeeds; it is not the generator's internal error. The module is the one
/// the real rustfmt formats, less its layout.
#[cfg(unix)]
#[test]
fn gen_prints_the_module_unformatted_where_rustfmt_stops_without_an_answer() {
    use std::os::unix::fs::PermissionsExt;
    let dir = multipole_tests::out_path("rustfmt");
    std::fs::create_dir_all(&dir).unwrap();
    let fake = dir.join("rustfmt");
    // It reads its input, as rustfmt does before it formats, then aborts.
    std::fs::write(&fake, "#!/bin/sh\ncat > /dev/null\nkill -ABRT $$\n").unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let spec = "specs/schemes/volume_discharge.spec";
    let path = format!(
        "{}:{}",
        dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let crashed = Command::new(env!("CARGO_BIN_EXE_multipole"))
        .args(["gen", spec])
        .current_dir(root())
        .env_remove("MULTIPOLE_LIB")
        .env("PATH", &path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&crashed.stderr);
    assert!(crashed.status.success(), "{err}");
    assert!(
        err.contains("warning: rustfmt stopped without formatting the code")
            && err.contains("it is written unformatted"),
        "{err}"
    );
    let formatted = multipole(&["gen", spec]);
    assert!(formatted.status.success());
    let words = |b: &[u8]| -> String {
        String::from_utf8_lossy(b)
            .chars()
            .filter(|c| !c.is_whitespace() && *c != ',')
            .collect()
    };
    assert_eq!(words(&crashed.stdout), words(&formatted.stdout));
    std::fs::remove_dir_all(&dir).ok();
}

/// A mistake on a line of thousands of characters (a generated sum) is shown around its place,
/// with the line's own line and column: the whole line was printed, 26 KB for 2,000 terms.
#[test]
fn a_mistake_on_a_very_long_line_is_shown_around_its_place() {
    let dir = multipole_tests::out_path("long");
    std::fs::create_dir_all(&dir).unwrap();
    let mut terms = vec!["1"; 300];
    terms[200] = "zzz";
    let line = format!("class A {{ pole p; p = {}; }}", terms.join(" + "));
    let column = line.find("zzz").unwrap() + 1;
    let spec = dir.join("long.spec");
    std::fs::write(
        &spec,
        format!("// a long line\n{line}\nscheme S {{ a: A; }}\n"),
    )
    .unwrap();
    let out = multipole(&["check", spec.to_str().unwrap(), "--no-default-lib"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("unknown name `zzz`"), "{stderr}");
    assert!(
        stderr.contains(&format!("long.spec:2:{column}")),
        "{stderr}"
    );
    // The excerpt, with the caret under the name, and `…` where the line goes on both ways.
    let lines: Vec<&str> = stderr.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("2 │ … "))
        .expect(&stderr);
    let (shown, caret) = (lines[at], lines[at + 1]);
    assert!(shown.ends_with(" …"), "{shown}");
    let name_at = shown[..shown.find("zzz").unwrap()].chars().count();
    let caret_at = caret[..caret.find('^').unwrap()].chars().count();
    assert_eq!(name_at, caret_at, "{shown}\n{caret}");
    assert!(stderr.len() < 2_000, "{} bytes", stderr.len());
    std::fs::remove_dir_all(&dir).ok();
}

/// A solver crate or an FMU that cannot be written where asked is an error that names the
/// place, found before anything is built (an FMU's build takes a minute the first time).
#[test]
fn an_output_that_cannot_be_written_is_named_before_the_build() {
    let scheme = "specs/schemes/volume_discharge.spec";
    let dir = multipole_tests::out_path("unwritable");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let inside = file.join("x");
    let out = multipole(&["gen", scheme, "--crate", inside.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the solver crate cannot be written into") && err.contains("a-file"),
        "{err}"
    );
    let fmu = file.join("x.fmu");
    let out = multipole(&["fmu", scheme, "--out", fmu.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("the FMU cannot be written to"), "{err}");
    assert!(!err.contains("building the FMU's crate"), "{err}");
}
