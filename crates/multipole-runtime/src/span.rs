//! Source positions: which file, and which bytes of it.

use serde::{Deserialize, Serialize};

/// An index into the caller's table of source files.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
pub struct FileId(pub u32);

/// A byte range `start..end` in one source file.
///
/// Spans never take part in equality or hashing of the trees that hold them: two trees are equal
/// when they say the same thing, wherever it was written (as `syn` does for identifiers).
/// Compare [`Span::range`] when the position itself matters.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Span {
    pub file: FileId,
    pub start: u32,
    pub end: u32,
}

impl Span {
    /// The span of a diagnostic that belongs to no file (a scheme asked for on the command line).
    pub const NONE: Span = Span {
        file: FileId(u32::MAX),
        start: 0,
        end: 0,
    };

    /// Whether this is [`Span::NONE`] (spans compare equal regardless of place, so `==` cannot
    /// tell).
    pub fn is_none(self) -> bool {
        self.file == Span::NONE.file
    }

    /// Whether two spans are the same place (`==` ignores places).
    pub fn same_place(self, other: Span) -> bool {
        (self.file, self.start, self.end) == (other.file, other.start, other.end)
    }

    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        Span {
            file,
            start: start as u32,
            end: end as u32,
        }
    }

    /// The byte range of this span.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }

    /// The smallest span that covers both.
    pub fn to(self, other: Span) -> Span {
        Span {
            file: self.file,
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
}

impl PartialEq for Span {
    fn eq(&self, _: &Span) -> bool {
        true
    }
}

impl Eq for Span {}

impl std::hash::Hash for Span {
    fn hash<H: std::hash::Hasher>(&self, _: &mut H) {}
}
