//! Scale through the real command: `multipole check` and `multipole run` (with `--timings`) on
//! generated chains (issue 20's shape: N volumes, N + 1 laminar resistors, BDF over 0.01 s)
//! and meshes (k x k volumes with four neighbours each), printing each phase's time, the peak
//! memory and the growth between sizes. `cargo bench -p multipole-cli --bench scale`; the
//! largest chain is `SCALE_MAX` volumes (100,000 by default).

use std::path::Path;
use std::process::Command;

use multipole_tests::generate::{mesh, stiff_chain};

/// The `timings:` line of a command's standard error, as (phase, seconds) and the peak MB.
fn timings(args: &[&str]) -> (Vec<(String, f64)>, f64) {
    let out = Command::new(env!("CARGO_BIN_EXE_multipole"))
        .args(args)
        .arg("--timings")
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find_map(|l| l.strip_prefix("timings: "))
        .expect("a timings line");
    let mut phases = Vec::new();
    let mut peak = f64::NAN;
    for part in line.split(", ") {
        if let Some(m) = part.strip_prefix("peak memory ") {
            peak = m.trim_end_matches(" MB").parse().unwrap_or(f64::NAN);
        } else if let Some((name, secs)) = part.rsplit_once(' ').and_then(|(n, _)| {
            n.rsplit_once(' ')
                .map(|(name, x)| (name.to_string(), x.parse::<f64>().unwrap_or(f64::NAN)))
        }) {
            phases.push((name, secs));
        }
    }
    (phases, peak)
}

fn row(label: &str, size: usize, file: &Path, out: &Path, prev: &mut Option<(usize, f64, f64)>) {
    let file = file.to_str().unwrap();
    for cmd in ["check", "run"] {
        let mut args = vec![cmd, file, "--no-default-lib"];
        let out = out.to_str().unwrap();
        if cmd == "run" {
            args.extend(["--out", out]);
        }
        let (phases, peak) = timings(&args);
        let total: f64 = phases.iter().map(|(_, s)| s).sum();
        let text: Vec<String> = phases.iter().map(|(n, s)| format!("{n} {s:.3}")).collect();
        let growth = match prev {
            Some((n, t, m)) if cmd == "run" => format!(
                "  (x{:.1} size: x{:.1} time, x{:.1} memory)",
                size as f64 / *n as f64,
                total / *t,
                peak / *m
            ),
            _ => String::new(),
        };
        println!(
            "{label} {size:>7} {cmd:>5}: {total:7.3} s, {peak:7.1} MB  [{}]{growth}",
            text.join(", ")
        );
        if cmd == "run" {
            *prev = Some((size, total, peak));
        }
    }
}

fn main() {
    let max: usize = std::env::var("SCALE_MAX")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let dir = std::env::temp_dir().join("multipole-scale");
    std::fs::create_dir_all(&dir).unwrap();
    let mut prev = None;
    for n in [1_000usize, 10_000, 100_000, 1_000_000]
        .into_iter()
        .filter(|&n| n <= max)
    {
        let text = stiff_chain(n, "bdf", 1e-6, 0.01);
        let file = dir.join(format!("chain{n}.spec"));
        std::fs::write(&file, text).unwrap();
        row("chain", n, &file, &dir.join(format!("chain{n}")), &mut prev);
    }
    let mut prev = None;
    for k in [32usize, 100, 316].into_iter().filter(|&k| k * k <= max) {
        let file = dir.join(format!("mesh{k}.spec"));
        std::fs::write(&file, mesh(k, "bdf", 0.01)).unwrap();
        row(
            "mesh ",
            k * k,
            &file,
            &dir.join(format!("mesh{k}")),
            &mut prev,
        );
    }
}
