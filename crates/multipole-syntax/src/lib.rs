//! The multipole spec language: grammar, syntax tree with spans, parser, printer and the diagnostics
//! that every phase of the compiler reports.
//!
//! Entry points: [`parse_file`] turns text into a [`ast::SourceFile`] and diagnostics, and [`print_file`]
//! turns a tree back into text that parses to the same tree.
//! This crate knows nothing about graphs, numbers or files on disk.

pub mod ast;
mod codes;
mod diag;
mod doc;
mod fast;
mod parse;
mod print;
mod span;

pub use codes::Code;
pub use diag::{Diagnostic, Label, Severity};
pub use doc::library_markdown;
pub use parse::parse_file;
pub use print::{print_expr, print_file};
pub use span::{FileId, Span};
