//! The planner: synthesises a computation plan for a flat model, with the algebraic loops split,
//! or explains why none exists.
//!
//! 1. Equations become directed assignments by symbolic inversion ([`invert`]).
//! 2. Causal assignment: relation blocks compute their outputs; equations are propagated, then
//!    matched (`matching.rs`).
//! 3. The goal is traced back and everything it does not need is dropped.
//! 4. The needed relations are ordered by the strongly connected components of their dependency
//!    graph; a component of more than one relation is an algebraic loop.
//! 5. Loops are torn, with the declared split variables first, else automatically, into
//!    iteration blocks.
//!
//! Entry points: [`synthesize`] and [`verify`].

pub mod invert;
mod matching;
mod plan;
mod problem;
mod synth;
mod verify;

pub use plan::*;
pub use synth::{Goal, PlanOptions, synthesize, synthesize_without_texts};
pub use verify::verify;

/// The unit tests' random numbers: Marsaglia's xorshift64 ("Xorshift RNGs", J. Stat. Softw.
/// 8(14), 2003) from `seed`, which must not be zero.
#[cfg(test)]
fn xorshift(mut seed: u64) -> impl FnMut() -> u64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    }
}
