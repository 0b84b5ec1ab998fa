//! `--timings`: the wall time of each phase and the peak memory, on standard error, so that the
//! cost of a model can be measured through the real command (issue 20's scale benchmarks): a
//! line `timings: PHASE SECONDS s, …, peak memory MB` and a line `memory: PHASE MB, …`, the
//! peak resident memory when each phase (its last part) ended, so that what each phase adds
//! to the peak shows.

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
}
