//! Scale through the real command: `multipole check` and `multipole run` (with `--timings`) on
//! generated chains (issue 20's shape: N volumes, N + 1 laminar resistors, BDF over 0.01 s)
//! and meshes (k x k volumes with four neighbours each), printing each phase's time, the peak
//! memory and the growth between sizes. The chain is written with two ends a connection
//! (`chain`) and, checked only, with three as the issue writes it (`chain3`) and with arrays
//! and a loop (`arrays`). `cargo bench -p multipole-cli --bench scale`; the
//! largest chain is `SCALE_MAX` volumes (100,000 by default; 1,000,000 adds the 10⁶ chain and
//! the 1,000 x 1,000 mesh), and sizes above `SCALE_RUN_MAX` are only checked, not run. Each
//! phase shows its time and, where the peak memory grew in it, the peak when it ended.
//! `SCALE_BIN=path` measures that build of `multipole` instead of the one built with the bench.
//! `SCALE_REPEAT=n` runs each command `n` times and shows the fastest run (this machine's noise
//! is a tenth of a run and more; the growth between sizes is then the fastest against the
//! fastest); the rounds take the sizes in turn (all of a shape's sizes, then all again), so that
//! each size's runs are spread over the same minutes as the others' and a slow stretch of the
//! machine does not fall on one size's runs alone. After each check, the bench writes as much fresh memory as the check's peak and
//! prints how fast that went: on a virtual machine the host backs a guest's fresh pages when
//! they are first touched, a few hundred MB fast and gigabytes at a speed that varies from
//! minute to minute, and a large check's time moves with it (`docs/performance.md`).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use multipole_tests::generate::{mesh, stiff_chain, stiff_chain_arrays, stiff_chain_joined};

/// (phase, a figure): its seconds, or the peak MB when it ended.
type Phases = Vec<(String, f64)>;

/// The binary measured: `SCALE_BIN` when given (another build of `multipole`, to compare two in
/// one run), else the one built with the bench.
fn binary() -> std::ffi::OsString {
    std::env::var_os("SCALE_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_multipole").into())
}

/// The `timings:` line of a command's standard error, as each phase's seconds and the peak
/// MB, its `memory:` line, as the peak MB when each phase ended, and its `cpu:` line, as the
/// user and system seconds and the page faults (empty where the system does not say them),
/// followed by its `thread:` line's system seconds and MB faulted in ahead, where it has one.
fn timings(args: &[&str]) -> (Phases, f64, Phases, Vec<f64>) {
    let out = Command::new(binary())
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
    let memory = err
        .lines()
        .find_map(|l| l.strip_prefix("memory: "))
        .map(|line| {
            line.split(", ")
                .filter_map(|part| {
                    let (name, mb) = part.strip_suffix(" MB")?.rsplit_once(' ')?;
                    Some((name.to_string(), mb.parse().ok()?))
                })
                .collect()
        })
        .unwrap_or_default();
    let mut cpu: Vec<f64> = err
        .lines()
        .find_map(|l| l.strip_prefix("cpu: "))
        .map(|line| {
            line.split(", ")
                .filter_map(|p| p.trim_end_matches(" s").rsplit_once(' ')?.1.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    // The command's own thread's system seconds, and what the helper faulted in ahead of it.
    if let Some(line) = err.lines().find_map(|l| l.strip_prefix("thread: ")) {
        let system = line.split(", ").find_map(|p| {
            p.strip_prefix("system ")?
                .strip_suffix(" s")?
                .parse::<f64>()
                .ok()
        });
        let ahead = line
            .split_once("; faulted in ahead ")
            .and_then(|(_, rest)| rest.split_once(" MB")?.0.parse::<f64>().ok());
        cpu.extend([system.unwrap_or(f64::NAN), ahead.unwrap_or(0.0)]);
    }
    (phases, peak, memory, cpu)
}

/// The command's allocator, so that the fresh pages below are taken as the command takes them
/// (mimalloc asks for huge pages).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The seconds a fresh process (this bench again, `SCALE_FRESH_PAGES=mb`) takes to write one
/// byte in each page of `mb` MB of fresh memory; NaN if it could not be run.
fn fresh_pages(mb: f64) -> f64 {
    let Ok(exe) = std::env::current_exe() else {
        return f64::NAN;
    };
    Command::new(exe)
        .env("SCALE_FRESH_PAGES", mb.to_string())
        .output()
        .ok()
        .and_then(|out| String::from_utf8(out.stdout).ok()?.trim().parse().ok())
        .unwrap_or(f64::NAN)
}

/// `SCALE_FRESH_PAGES=mb`: writes one byte in each page of `mb` MB of fresh memory and prints
/// the seconds it took.
fn write_fresh_pages(mb: &str) {
    let n = (mb.parse::<f64>().unwrap_or(0.0) * (1 << 20) as f64) as usize;
    let start = Instant::now();
    let mut pages = vec![0u8; n];
    for i in (0..n).step_by(4096) {
        pages[i] = 1;
    }
    std::hint::black_box(&pages);
    println!("{}", start.elapsed().as_secs_f64());
}

/// The growth of a command's time and memory from the previous size's (`prev`: size, time,
/// peak memory, user seconds).
type Prev = Option<(usize, f64, f64, f64)>;

/// One run of a command: its phases, its peak MB, the peak when each phase ended, its user and
/// system seconds and page faults, and the seconds a fresh process then took to write as much
/// fresh memory (NaN after a `run`).
type Sample = (Phases, f64, Phases, Vec<f64>, f64);

/// The commands measured at a size: `check`, and `run` up to `SCALE_RUN_MAX` (never when
/// `check_only`).
fn commands(size: usize, check_only: bool) -> Vec<&'static str> {
    let run_max: usize = std::env::var("SCALE_RUN_MAX")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(usize::MAX);
    let mut cmds = vec!["check"];
    if size <= run_max && !check_only {
        cmds.push("run");
    }
    cmds
}

/// Runs `cmd` once on `file`, and after a check measures the fresh pages.
fn sample(cmd: &str, file: &Path, out: &Path) -> Sample {
    let mut args = vec![cmd, file.to_str().unwrap(), "--no-default-lib"];
    if cmd == "run" {
        args.extend(["--out", out.to_str().unwrap()]);
    }
    let (phases, peak, memory, cpu) = timings(&args);
    let fresh = if cmd == "check" && peak.is_finite() {
        fresh_pages(peak)
    } else {
        f64::NAN
    };
    (phases, peak, memory, cpu, fresh)
}

/// The sum of a run's phases.
fn total(phases: &Phases) -> f64 {
    phases.iter().map(|(_, s)| s).sum()
}

/// Measures every size of a shape, `SCALE_REPEAT` times, the sizes taken in turn in each round
/// (the smallest to the largest, then again), so that the fastest run of each size comes from
/// the same stretch of the machine's time as the others' and their growth is a ratio within one
/// run; then prints a row for each size and command, its fastest run.
fn shape(label: &str, sizes: &[(usize, std::path::PathBuf, std::path::PathBuf)], check_only: bool) {
    let repeat: usize = std::env::var("SCALE_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);
    // For each size, each command with its fastest run so far.
    let mut best: Vec<Vec<(&str, Option<Sample>)>> = sizes
        .iter()
        .map(|(n, _, _)| {
            commands(*n, check_only)
                .into_iter()
                .map(|cmd| (cmd, None))
                .collect()
        })
        .collect();
    for _ in 0..repeat {
        for ((_, file, out), best) in sizes.iter().zip(&mut best) {
            for (cmd, best) in best {
                let s = sample(cmd, file, out);
                if best.as_ref().is_none_or(|b| total(&s.0) < total(&b.0)) {
                    *best = Some(s);
                }
            }
        }
    }
    let mut prev = [None, None];
    for ((size, _, _), best) in sizes.iter().zip(best) {
        for (k, (cmd, s)) in best.into_iter().enumerate() {
            if let Some(s) = s {
                row(label, *size, cmd, repeat, s, &mut prev[k]);
            }
        }
    }
}

/// Prints a command's run at a size (the fastest of `repeat`), with its growth from `prev`,
/// the previous size's, which it then becomes.
fn row(label: &str, size: usize, cmd: &str, repeat: usize, s: Sample, prev: &mut Prev) {
    let (phases, peak, memory, cpu, fresh) = s;
    let total = total(&phases);
    // Each phase's time, and the peak memory when it ended where that grew in it.
    let mut last = 0.0;
    let text: Vec<String> = phases
        .iter()
        .map(|(n, s)| {
            let m = memory.iter().find(|(p, _)| p == n).map(|(_, m)| *m);
            match m {
                Some(m) if m > last + 0.5 => {
                    last = m;
                    format!("{n} {s:.3} s to {m:.0} MB")
                }
                _ => format!("{n} {s:.3} s"),
            }
        })
        .collect();
    // The process's user seconds, where the system says them: their growth is the program's
    // own, without the kernel's clearing of fresh pages.
    let user = cpu.first().copied().unwrap_or(f64::NAN);
    let growth = match prev {
        Some((n, t, m, u)) => {
            let own = match user / *u {
                g if g.is_finite() => format!(" (user x{g:.1})"),
                _ => String::new(),
            };
            format!(
                "  (x{:.1} size: x{:.1} time{own}, x{:.1} memory)",
                size as f64 / *n as f64,
                total / *t,
                peak / *m
            )
        }
        _ => String::new(),
    };
    let best = match repeat {
        1 => String::new(),
        n => format!(" (fastest of {n})"),
    };
    // How much of the time was the kernel's: at 10⁶ mostly clearing fresh pages.
    let kernel = match cpu[..] {
        [user, system, faults] => {
            format!("  (user {user:.2} s, system {system:.2} s, {faults} page faults)")
        }
        [user, system, faults, own, ahead] => format!(
            "  (user {user:.2} s, system {system:.2} s, {faults} page faults; the command's thread's system {own:.2} s, {ahead:.0} MB faulted in ahead of it)"
        ),
        _ => String::new(),
    };
    println!(
        "{label:<6} {size:>7} {cmd:>5}: {total:7.3} s, {peak:7.1} MB{best}  [{}]{growth}{kernel}",
        text.join(", ")
    );
    if fresh.is_finite() {
        println!(
            "{label:<6} {size:>7} fresh pages: {peak:.0} MB written in {fresh:.3} s ({:.1} GB/s) just after",
            peak * (1 << 20) as f64 / 1e9 / fresh
        );
    }
    *prev = Some((size, total, peak, user));
}

/// A shape's specs, written in `dir` as `{name}{k}.spec` for each (volumes, k) of `sizes`
/// (`make` of k), each with its volumes and the folder for its run's results.
fn specs(
    dir: &Path,
    name: &str,
    sizes: impl IntoIterator<Item = (usize, usize)>,
    make: impl Fn(usize) -> String,
) -> Vec<(usize, std::path::PathBuf, std::path::PathBuf)> {
    sizes
        .into_iter()
        .map(|(n, k)| {
            let file = dir.join(format!("{name}{k}.spec"));
            write_synced(&file, &make(k));
            (n, file, dir.join(format!("{name}{k}")))
        })
        .collect()
}

/// Writes a generated spec and waits until it is on disk: the kernel would otherwise write
/// the 10⁶ mesh's 364 MB back about 30 s later, in the middle of the runs measured.
fn write_synced(file: &Path, text: &str) {
    use std::io::Write;
    let mut f = std::fs::File::create(file).unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f.sync_all().unwrap();
}

fn main() {
    if let Ok(mb) = std::env::var("SCALE_FRESH_PAGES") {
        return write_fresh_pages(&mb);
    }
    let max: usize = std::env::var("SCALE_MAX")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let dir = std::env::temp_dir().join("multipole-scale");
    std::fs::create_dir_all(&dir).unwrap();
    let chains = [1_000usize, 10_000, 100_000, 1_000_000].map(|n| (n, n));
    let chains = chains.into_iter().filter(|&(n, _)| n <= max);
    let written = specs(&dir, "chain", chains.clone(), |n| {
        stiff_chain(n, "bdf", 1e-6, 0.01)
    });
    shape("chain", &written, false);
    // The same chain written as the issue writes it, three ends a connection: the same model
    // and plan (a test says so), so only its check is measured.
    let joined = specs(&dir, "joined", chains.clone(), |n| {
        stiff_chain_joined(n, "bdf", 1e-6, 0.01)
    });
    shape("chain3", &joined, true);
    // The same chain written with arrays and a loop, as an engineer writes a large one: the same
    // model (a test says so), so only its check is measured.
    let arrays = specs(&dir, "arrays", chains, |n| {
        stiff_chain_arrays(n, "bdf", 1e-6, 0.01)
    });
    shape("arrays", &arrays, true);
    let meshes = [32usize, 100, 316, 1000].map(|k| (k * k, k));
    let meshes = meshes.into_iter().filter(|&(n, _)| n <= max);
    let meshes = specs(&dir, "mesh", meshes, |k| mesh(k, "bdf", 0.01));
    shape("mesh", &meshes, false);
}
