//! Design studies through the binary, as `docs/studies.md` runs them: the shards of a run
//! (`run --shard K/N`) merged (`merge`) are the whole run, byte for byte — CSVs, summaries,
//! sample statistics and figures — run one after the other, with `xargs -P`, and as a job
//! array on a real Slurm cluster that the test starts on this machine.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_multipole")
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("studies")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn multipole(dir: &Path, args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(dir)
        .env_remove("MULTIPOLE_LIB")
        .output()
        .expect("the binary runs")
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Every file of `whole` is in `merged` with the same bytes, and `merged` has no other.
fn assert_same_files(whole: &Path, merged: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap_or_else(|e| panic!("{}: {e}", d.display()))
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let (a, b) = (names(whole), names(merged));
    assert_eq!(a, b, "the merge writes the files the whole run writes");
    assert!(!a.is_empty());
    for name in &a {
        let (x, y) = (
            std::fs::read(whole.join(name)).unwrap(),
            std::fs::read(merged.join(name)).unwrap(),
        );
        assert!(
            x == y,
            "`{name}` differs between the whole run and the merge"
        );
    }
}

/// Runs `spec` (from the repository's root, or absolute) whole into `whole`, as `n` shards (in reverse order, each into `shards/K`),
/// and merges them (given out of order) into `merged`; returns the merge's output.
fn shard_and_merge(dir: &Path, spec: &str, extra: &[&str], n: usize) -> Output {
    let spec = root().join(spec).display().to_string();
    let mut args = vec!["run", spec.as_str(), "--out", "whole"];
    args.extend(extra);
    let whole = multipole(dir, &args);
    let mut dirs = Vec::new();
    let mut any_failed = false;
    for k in (0..n).rev() {
        let (shard, out) = (format!("{k}/{n}"), format!("shards/{k}"));
        let mut args = vec![
            "run",
            spec.as_str(),
            "--shard",
            &shard,
            "--out",
            &out,
            "--jobs",
            "1",
        ];
        args.extend(extra);
        let o = multipole(dir, &args);
        // A shard fails (exit 1) when one of its points does.
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
        any_failed |= !o.status.success();
        assert!(dir.join(&out).join("shard.ron").exists(), "{}", text(&o));
        dirs.push(out);
    }
    assert_eq!(any_failed, !whole.status.success(), "{}", text(&whole));
    dirs.rotate_left(1);
    let mut args = vec!["merge"];
    args.extend(dirs.iter().map(String::as_str));
    args.extend(["--out", "merged"]);
    let merged = multipole(dir, &args);
    assert_eq!(
        merged.status.code(),
        whole.status.code(),
        "{}\n{}",
        text(&whole),
        text(&merged)
    );
    assert_same_files(&dir.join("whole"), &dir.join("merged"));
    merged
}

#[test]
fn a_dynamic_sweep_merged_from_shards_is_the_whole_run() {
    // Curves per point, a surface, summaries and their figure.
    let dir = scratch("dynamic");
    shard_and_merge(&dir, "tests/cases/run/discharge_sweep.spec", &[], 3);
}

#[test]
fn a_static_sweep_merged_from_shards_is_the_whole_run() {
    // The transmission: 363 points in 33 lines of 11, families of curves, twelve figures.
    let dir = scratch("static");
    shard_and_merge(&dir, "specs/schemes/transmission_steady.spec", &[], 4);
}

#[test]
fn a_sample_merged_from_shards_has_the_whole_runs_statistics() {
    let dir = scratch("sample");
    let spec = "tests/cases/run/monte_carlo.spec";
    shard_and_merge(&dir, spec, &["--scheme", "MonteCarlo"], 3);
    assert!(dir.join("merged/sample.csv").exists());
    // More shards than lines: the shards without a line are empty, and merge takes them.
    let dir = scratch("hypercube");
    shard_and_merge(
        &dir,
        spec,
        &["--scheme", "Hypercube", "--set", "r.Qn=2e-4"],
        5,
    );
}

#[test]
fn a_transient_without_sweeps_runs_whole_in_the_first_shard() {
    let dir = scratch("whole");
    shard_and_merge(&dir, "specs/schemes/volume_discharge.spec", &[], 2);
}

#[test]
fn a_point_that_fails_in_a_shard_is_named_by_the_merge() {
    let dir = scratch("failing");
    // x = exp(k t) reaches 2, where ln(2 - x) fails, only for k = 2 (point 2 of 3).
    let merged = shard_and_merge(&dir, "tests/cases/run/failing_point.spec", &[], 2);
    let out = text(&merged);
    assert!(out.contains("sweep point 2 of 3"), "{out}");
    assert!(out.contains("v.k = 2e0"), "{out}");
    assert!(out.contains("1 of the sweep's points failed"), "{out}");
}

#[test]
fn merge_refuses_shards_that_are_not_one_whole_run() {
    let dir = scratch("refused");
    let spec = dir.join("mc.spec");
    std::fs::copy(root().join("tests/cases/run/monte_carlo.spec"), &spec).unwrap();
    let spec = spec.display().to_string();
    let shard = |k: usize, n: usize, extra: &[&str]| {
        let (s, out) = (format!("{k}/{n}"), format!("s{k}of{n}"));
        let mut args = vec![
            "run",
            &spec,
            "--scheme",
            "MonteCarlo",
            "--shard",
            &s,
            "--out",
        ];
        args.push(&out);
        args.extend(extra);
        let o = multipole(&dir, &args);
        assert!(o.status.success(), "{}", text(&o));
    };
    let merge = |dirs: &[&str], says: &str| {
        let mut args = vec!["merge"];
        args.extend(dirs);
        let o = multipole(&dir, &args);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(says), "{}", text(&o));
    };
    shard(0, 3, &[]);
    shard(1, 3, &[]);
    merge(&["s0of3", "s1of3"], "shard 2/3 is missing");
    merge(&["s0of3", "s0of3", "s1of3"], "is shard 0/3 a second time");
    merge(&["s0of3", "nowhere"], "is not a shard's folder");
    shard(2, 3, &["--set", "r.Qn=2e-4"]);
    merge(&["s0of3", "s1of3", "s2of3"], "is a shard of another run");
    shard(1, 2, &[]);
    merge(&["s0of3", "s1of2"], "but the first is of 3");
    // The spec changed after the shards ran: merge rebuilds another model.
    shard(2, 3, &[]);
    let changed = std::fs::read_to_string(&spec)
        .unwrap()
        .replacen("Qn = 1e-4", "Qn = 1.1e-4", 1);
    std::fs::write(&spec, changed).unwrap();
    merge(
        &["s0of3", "s1of3", "s2of3"],
        "was run from another model or other settings",
    );
    // A bad shard on the command line is a usage error, not a panic.
    for bad in ["3/3", "1", "a/b", "0/0"] {
        let o = multipole(
            &dir,
            &["run", &spec, "--scheme", "MonteCarlo", "--shard", bad],
        );
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains("is not `K/N`"), "{}", text(&o));
    }
}

/// `docs/studies.md`'s one-machine recipe: the shards through `xargs -P`.
#[test]
fn a_study_runs_its_shards_through_xargs() {
    let dir = scratch("xargs");
    let spec = root().join("specs/schemes/tube_pulse_sweep.spec");
    let whole = multipole(
        &dir,
        &["run", &spec.display().to_string(), "--out", "whole"],
    );
    assert!(whole.status.success(), "{}", text(&whole));
    let script = format!(
        "seq 0 3 | xargs -P 2 -I{{}} \"$MULTIPOLE\" run {spec} --jobs 1 --shard {{}}/4 --out shards/{{}} \
         && \"$MULTIPOLE\" merge shards/* --out merged",
        spec = spec.display()
    );
    let o = Command::new("sh")
        .args(["-c", &script])
        .current_dir(&dir)
        .env("MULTIPOLE", bin())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_same_files(&dir.join("whole"), &dir.join("merged"));
}

/// Whether a command is on the PATH.
fn have(cmd: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {cmd}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Installs Debian's Slurm and munge when they are missing (the test needs root, as slurmd
/// does).
fn ensure_slurm() {
    let ready = || {
        ["munged", "slurmctld", "slurmd", "sbatch", "sinfo"]
            .iter()
            .all(|c| have(c))
    };
    if ready() {
        return;
    }
    let install = || {
        Command::new("apt-get")
            .args([
                "install",
                "-y",
                "--no-install-recommends",
                "slurm-wlm",
                "munge",
            ])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !install() {
        let _ = Command::new("apt-get").arg("update").output();
        install();
    }
    assert!(
        ready(),
        "the Slurm test needs Debian's `slurm-wlm` and `munge` and root: \
         `apt-get install slurm-wlm munge` (`.ci/run` does)"
    );
}

/// A single-node cluster, stopped when dropped (a failed test too).
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let o = Command::new(root().join("tests/slurm/local-cluster.sh"))
            .arg("start")
            .arg(dir)
            .output()
            .unwrap();
        let cluster = Cluster {
            dir: dir.to_path_buf(),
        };
        assert!(o.status.success(), "{}", text(&o));
        cluster
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(root().join("tests/slurm/local-cluster.sh"))
            .arg("stop")
            .arg(&self.dir)
            .output();
    }
}

/// `docs/studies.md`'s cluster recipe on a real scheduler: `examples/studies/submit.sh` submits
/// the shards as a Slurm job array and the merge as a job that waits for them.
#[test]
fn a_study_runs_as_a_slurm_job_array() {
    ensure_slurm();
    let dir = scratch("slurm");
    let cluster = Cluster::start(&dir.join("cluster"));
    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    let spec = root().join("tests/cases/run/discharge_sweep.spec");
    let whole = multipole(
        &work,
        &["run", &spec.display().to_string(), "--out", "whole"],
    );
    assert!(whole.status.success(), "{}", text(&whole));
    let o = Command::new(root().join("examples/studies/submit.sh"))
        .arg(&spec)
        .args(["4", "Study"])
        .current_dir(&work)
        .env("SLURM_CONF", cluster.conf())
        .env("MULTIPOLE", bin())
        .env("WAIT", "1")
        .output()
        .unwrap();
    let logs = || {
        let mut all = text(&o);
        for f in ["merge.log", "shards/0.log", "shards/3.log"] {
            all += &format!(
                "\n--- {f}\n{}",
                std::fs::read_to_string(work.join(f)).unwrap_or_default()
            );
        }
        all
    };
    assert!(o.status.success(), "{}", logs());
    // Four array tasks ran, each its shard.
    for k in 0..4 {
        let manifest = std::fs::read_to_string(work.join(format!("shards/{k}/shard.ron")))
            .unwrap_or_else(|e| panic!("shard {k}: {e}\n{}", logs()));
        assert!(manifest.contains(&format!("index: {k}")), "{manifest}");
    }
    assert_same_files(&work.join("whole"), &work.join("Study"));
    drop(cluster);
}
