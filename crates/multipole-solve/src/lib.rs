//! The numerical kernels, shared by the interpreter and by every generated solver, so the
//! numerics exist once: loop solvers (relaxed fixed point, damped Newton), the fixed-step RK4
//! integrator with hard stops, event location, signal sources, the CSV recorder, and the piecewise functions of
//! the language (`math`).
//!
//! Everything here is generic over small traits ([`LoopSystem`], [`OdeSystem`]) and knows
//! nothing of specs, models or plans.

mod band;
mod bdf;
mod event;
mod loops;
pub mod math;
mod ode;
mod record;
mod source;
mod sparse_lu;
mod symmetric_lu;

pub use bdf::{BdfError, BdfSettings, BdfStats, Events, Step, bdf};
pub use event::first_holding;
pub use loops::{LoopError, LoopMethod, LoopSettings, LoopSystem, LoopWork, solve_loop};
pub use ode::{OdeSystem, Rk4, Stop, apply_stops, cut_rates};
pub use record::Recorder;
pub use source::Source;
