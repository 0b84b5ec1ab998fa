//! The semantic model: packages and imports, the class table, inheritance, and the flattening of a
//! scheme into a [`FlatModel`] with typed ids.
//!
//! Entry points: [`Library::new`] builds the class table from parsed files and checks every class;
//! [`flatten`] instantiates one scheme. Both collect diagnostics; neither prints or panics.

pub mod builtins;
mod classes;
mod display;
mod flat;
mod flatten;
mod lower;
pub mod process;
pub mod sample;
pub mod units;

pub use classes::{Library, ParsedFile};
pub use display::{expr_text, flat_text};
pub use flat::*;
pub use flatten::flatten;
pub use lower::eval;
