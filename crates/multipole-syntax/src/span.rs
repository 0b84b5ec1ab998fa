//! Source positions: the runtime's (whose processes keep where they were written).

pub use multipole_runtime::span::{FileId, Span};
