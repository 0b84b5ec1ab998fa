//! A list of strings in one word, none when empty: for what few of millions have (a
//! declaration's doc comments in the syntax tree, the branches a plan's step chose). Read as
//! the slice, compared, printed and serialised as the list.

use serde::{Deserialize, Serialize};

/// See the module's documentation.
#[derive(Clone, Default, PartialEq, Eq)]
#[expect(
    clippy::box_collection,
    reason = "one word where a vector is three: the extra allocation is only for the few with lines"
)]
pub struct Lines(Option<Box<Vec<String>>>);

impl From<Vec<String>> for Lines {
    fn from(lines: Vec<String>) -> Lines {
        Lines((!lines.is_empty()).then(|| Box::new(lines)))
    }
}

impl std::ops::Deref for Lines {
    type Target = [String];

    fn deref(&self) -> &[String] {
        self.0.as_deref().map_or(&[], Vec::as_slice)
    }
}

impl std::fmt::Debug for Lines {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Serialize for Lines {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (**self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Lines {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Lines, D::Error> {
        Vec::<String>::deserialize(d).map(Lines::from)
    }
}
