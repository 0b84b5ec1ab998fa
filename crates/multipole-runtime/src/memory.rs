//! What a run will need in memory, checked before it is allocated: a run that cannot get its
//! memory is refused with the size it needs, instead of being killed by the system half-way
//! (an allocation that fails aborts a Rust program; on Linux the kernel's out-of-memory killer
//! usually strikes first).
//!
//! Only what grows faster than the model does is estimated: the dense matrices, the square of a
//! size. A loop block's Newton solver holds its Jacobian and its LU factors (two matrices of its
//! tears); a dense BDF holds the Jacobian, its factors and the iteration matrix (three of its
//! states). Everything else grows with the model and was already allocated to build it.

use crate::error::RunError;
use crate::program::Program;

/// Bytes of the dense matrices a run of `prog` holds: every loop block's (two matrices of its
/// tears), and a dense BDF's (three of the states) when `dense_states` is given.
pub fn dense_bytes(prog: &Program, dense_states: Option<usize>) -> u128 {
    let square = |n: usize| (n as u128) * (n as u128) * 8;
    let blocks: u128 = prog.blocks.iter().map(|b| 2 * square(b.tears.len())).sum();
    blocks + dense_states.map_or(0, |n| 3 * square(n))
}

/// The memory the system can give now (Linux's `MemAvailable`, in bytes); none where it cannot
/// be read.
pub fn available_bytes() -> Option<u128> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuses a run whose dense matrices would not fit in `available` bytes (none: not checked).
pub fn check(
    prog: &Program,
    dense_states: Option<usize>,
    available: Option<u128>,
) -> Result<(), RunError> {
    let needed = dense_bytes(prog, dense_states);
    let Some(available) = available else {
        return Ok(());
    };
    if needed <= available {
        return Ok(());
    }
    let largest = prog.blocks.iter().map(|b| b.tears.len()).max().unwrap_or(0);
    let (what, hint) = match dense_states {
        Some(n) if 3 * (n as u128).pow(2) * 8 >= needed / 2 => (
            format!("the dense Jacobian of {n} states"),
            "`--jacobian sparse` holds only its non-zeros".to_string(),
        ),
        _ => (
            format!("the Newton matrices of the algebraic loops (the largest has {largest} tears)"),
            "split the loops (`split` variables) so that each has fewer tears".to_string(),
        ),
    };
    Err(RunError::Setup(format!(
        "the run needs {} of memory for {what}, and {} are available: {hint}",
        size(needed),
        size(available)
    )))
}

/// A size in readable units: `86.4 GB`.
fn size(bytes: u128) -> String {
    let b = bytes as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{bytes} bytes")
    }
}
