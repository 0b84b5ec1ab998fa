//! `--timings`: the wall time of each phase and the peak memory, on standard error, so that the
//! cost of a model can be measured through the real command (issue 20's scale benchmarks): a
//! line `timings: PHASE SECONDS s, …, peak memory MB` and a line `memory: PHASE MB, …`, the
//! peak resident memory when each phase (its last part) ended, so that what each phase adds
//! to the peak shows. A third line, `cpu: user SECONDS s, system SECONDS s, page faults N`, says
//! how much of the time was the kernel's (at a million components mostly its clearing of fresh
//! pages, `docs/performance.md`), where the system says it (Linux); a fourth, `thread: user
//! SECONDS s, system SECONDS s, page faults N; faulted in ahead MB of the allocator's MB`, the
//! same for the command's own thread, apart from the helper that faults memory in ahead of it,
//! and how much of the allocator's memory that helper faulted in (`heap.rs`).

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

static ON: AtomicBool = AtomicBool::new(false);
/// Each phase's time, and the peak memory (kB) when it last ended.
static PHASES: Mutex<Vec<(&'static str, Duration, Option<u64>)>> = Mutex::new(Vec::new());

/// Turns the report on.
pub fn enable() {
    ON.store(true, Ordering::Relaxed);
}

/// Runs `f` as (part of) phase `name`: its time adds to the phase's.
pub fn phase<T>(name: &'static str, f: impl FnOnce() -> T) -> T {
    if !ON.load(Ordering::Relaxed) {
        return f();
    }
    let started = Instant::now();
    let out = f();
    let took = started.elapsed();
    let peak = peak_kb();
    if let Ok(mut phases) = PHASES.lock() {
        match phases.iter_mut().find(|(n, _, _)| *n == name) {
            Some((_, d, p)) => {
                *d += took;
                *p = peak;
            }
            None => phases.push((name, took, peak)),
        }
    }
    out
}

/// The peak resident memory of this process in kB, where the system says it (Linux).
fn peak_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()
}

/// User and system time in seconds and page faults (minor and major) from `stat`, a process's or
/// a thread's `stat` file (`/proc/self/stat`, `/proc/thread-self/stat`; Linux), whose times are
/// in ticks of 1/100 s on every Linux the command runs on (`USER_HZ`).
fn cpu(stat: &str) -> Option<(f64, f64, u64)> {
    let stat = std::fs::read_to_string(stat).ok()?;
    // The fields after the command's name, which is in parentheses and may hold spaces: the
    // state is the 3rd field of the line, the faults the 10th and 12th, the times the 14th and
    // 15th.
    let rest: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let field = |n: usize| rest.get(n - 3)?.parse::<u64>().ok();
    let faults = field(10)? + field(12)?;
    let ticks = |n| field(n).map(|t| t as f64 / 100.0);
    Some((ticks(14)?, ticks(15)?, faults))
}

fn mb(kb: u64) -> String {
    format!("{:.1} MB", kb as f64 / 1024.0)
}

/// Writes the report, if it is on.
pub fn report() {
    if !ON.load(Ordering::Relaxed) {
        return;
    }
    let phases = PHASES.lock().map(|p| p.clone()).unwrap_or_default();
    let mut parts: Vec<String> = phases
        .iter()
        .map(|(n, d, _)| format!("{n} {:.3} s", d.as_secs_f64()))
        .collect();
    if let Some(kb) = peak_kb() {
        parts.push(format!("peak memory {}", mb(kb)));
    }
    eprintln!("timings: {}", parts.join(", "));
    let memory: Vec<String> = phases
        .iter()
        .filter_map(|(n, _, p)| Some(format!("{n} {}", mb((*p)?))))
        .collect();
    if !memory.is_empty() {
        eprintln!("memory: {}", memory.join(", "));
    }
    if let Some((user, system, faults)) = cpu("/proc/self/stat") {
        eprintln!("cpu: user {user:.2} s, system {system:.2} s, page faults {faults}");
    }
    // The command's own thread (this one), apart from the helper that faults memory in ahead
    // of it (`heap.rs`), and how much that helper did.
    if let Some((user, system, faults)) = cpu("/proc/thread-self/stat") {
        let ahead = crate::heap::progress()
            .map(|(used, faulted)| {
                format!(
                    "; faulted in ahead {} of the allocator's {}",
                    mb((faulted >> 10) as u64),
                    mb((used >> 10) as u64)
                )
            })
            .unwrap_or_default();
        eprintln!("thread: user {user:.2} s, system {system:.2} s, page faults {faults}{ahead}");
    }
}
