//! The semantic model: packages and imports, the class table, inheritance, and the flattening of a
//! scheme into a [`FlatModel`] with typed ids.
//!
//! Entry points: [`Library::new`] builds the class table from parsed files and checks every class;
//! [`flatten`] instantiates one scheme. Both collect diagnostics; neither prints or panics.

mod classes;
mod display;
mod flat;
mod flatten;
pub mod groups;
mod lower;
pub mod sample;
pub mod units;

pub use classes::{Library, ParsedFile};
pub use display::{expr_text, flat_text};
pub use flat::*;
pub use flatten::{flatten, flatten_taking};
pub use multipole_runtime::{builtins, eval, lines, process};

/// The other files a file loads (`use "other.spec";`), in order: paths relative to its folder,
/// read by whoever reads files (the command line), so that their classes and schemes join the
/// library.
pub fn file_uses(
    file: &multipole_syntax::ast::SourceFile,
) -> impl Iterator<Item = &multipole_syntax::ast::UseFile> {
    file.items.iter().filter_map(|item| match item {
        multipole_syntax::ast::Item::File(u) => Some(u),
        _ => None,
    })
}

/// The diagnostic of a `use "other.spec";` whose file (`path`, as resolved) cannot be read.
pub fn file_not_found(
    u: &multipole_syntax::ast::UseFile,
    path: &std::path::Path,
    error: &std::io::Error,
) -> multipole_syntax::Diagnostic {
    multipole_syntax::Diagnostic::new(
        multipole_syntax::Code::FileNotFound,
        u.span,
        format!("cannot read `{}`: {error}", path.display()),
    )
    .with_primary_label("this file is not found")
    .with_note("the path is relative to the folder of the file that loads it")
}
