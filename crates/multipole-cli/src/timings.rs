//! `--timings`: the wall time of each phase and the peak memory, on standard error, so that the
//! cost of a model can be measured through the real command (issue 20's scale benchmarks).

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

static ON: AtomicBool = AtomicBool::new(false);
static PHASES: Mutex<Vec<(&'static str, Duration)>> = Mutex::new(Vec::new());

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
    if let Ok(mut phases) = PHASES.lock() {
        match phases.iter_mut().find(|(n, _)| *n == name) {
            Some((_, d)) => *d += took,
            None => phases.push((name, took)),
        }
    }
    out
}

/// The peak resident memory of this process, where the system says it (Linux).
fn peak_memory() -> Option<String> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(format!("{:.1} MB", kb as f64 / 1024.0))
}

/// Writes the report, if it is on.
pub fn report() {
    if !ON.load(Ordering::Relaxed) {
        return;
    }
    let phases = PHASES.lock().map(|p| p.clone()).unwrap_or_default();
    let mut parts: Vec<String> = phases
        .iter()
        .map(|(n, d)| format!("{n} {:.3} s", d.as_secs_f64()))
        .collect();
    if let Some(m) = peak_memory() {
        parts.push(format!("peak memory {m}"));
    }
    eprintln!("timings: {}", parts.join(", "));
}
