//! The flattener's table of instances by full name (`line.t[3]`), for the paths of
//! connections and processes.
//!
//! The names are the model's own ([`Instance::name`]): the table keeps, for each instance in
//! the order placed, its id with its template and first variable, and a hash table of those
//! entries' indices. A map keyed by a copy of each name was 164 MiB at the 10⁶ chain, held at
//! flattening's peak beside the model it copies; this is 16 bytes an instance and 5 a bucket.
//! An instance not placed (its class has errors, or it is one too many) keeps its name here,
//! so that paths through it are not reported again.

use std::hash::BuildHasher;

use fnv::FnvBuildHasher;
use hashbrown::HashTable;

use multipole_syntax::ast::Name;

use super::Placed;
use crate::classes::Template;
use crate::flat::{Instance, InstanceId};

/// Instances by full name: see the module's documentation.
#[derive(Default)]
pub(super) struct InstanceTable<'a> {
    /// In the order entered.
    entries: Vec<Entry<'a>>,
    /// Indices into `entries`, hashed by name.
    index: HashTable<u32>,
    /// The names of the instances not placed.
    unplaced: Vec<Name>,
}

#[derive(Clone, Copy)]
struct Entry<'a> {
    /// None for an instance not placed.
    template: Option<&'a Template>,
    /// The model's id of a placed instance; an index into `unplaced` for the others.
    at: u32,
    /// A placed instance's first variable.
    base: u32,
}

impl<'a> Entry<'a> {
    /// A placed instance's template and first variable.
    fn placed(self) -> Option<Placed<'a>> {
        self.template.map(|t| (t, self.base))
    }
}

fn hash(name: &str) -> u64 {
    FnvBuildHasher::default().hash_one(name)
}

impl<'a> InstanceTable<'a> {
    /// Room for `n` more instances.
    pub(super) fn reserve(&mut self, n: usize, instances: &[Instance]) {
        self.entries.reserve(n);
        let (entries, unplaced) = (&self.entries, &self.unplaced);
        self.index
            .reserve(n, |&i| hash(name(entries[i as usize], instances, unplaced)));
    }

    /// Instance `id` of the model, placed from template `t` with its first variable at `base`.
    pub(super) fn placed(
        &mut self,
        instances: &[Instance],
        id: InstanceId,
        t: &'a Template,
        base: u32,
    ) {
        let entry = Entry {
            template: Some(t),
            at: id.0,
            base,
        };
        self.enter(instances, &instances[id.0 as usize].name, entry);
    }

    /// An instance named `full` that was not placed: paths through it are not reported again.
    pub(super) fn not_placed(&mut self, instances: &[Instance], full: Name) {
        let entry = Entry {
            template: None,
            at: self.unplaced.len() as u32,
            base: 0,
        };
        self.enter(instances, &full, entry);
        self.unplaced.push(full);
    }

    /// Enters `entry` under `full`, in the place of an entry of that name if there is one.
    fn enter(&mut self, instances: &[Instance], full: &str, entry: Entry<'a>) {
        match self.find(instances, full) {
            Some(i) => self.entries[i] = entry,
            None => {
                let i = self.entries.len() as u32;
                let (entries, unplaced) = (&self.entries, &self.unplaced);
                self.index.insert_unique(hash(full), i, |&i| {
                    hash(name(entries[i as usize], instances, unplaced))
                });
                self.entries.push(entry);
            }
        }
    }

    /// The index of the entry named `full`.
    fn find(&self, instances: &[Instance], full: &str) -> Option<usize> {
        let i = self.index.find(hash(full), |&i| {
            name(self.entries[i as usize], instances, &self.unplaced) == full
        })?;
        Some(*i as usize)
    }

    /// The instance named `full`: its template and first variable, or none when it was not
    /// placed; `None` when there is no instance of that name.
    pub(super) fn get(&self, instances: &[Instance], full: &str) -> Option<Option<Placed<'a>>> {
        Some(self.entries[self.find(instances, full)?].placed())
    }

    pub(super) fn contains(&self, instances: &[Instance], full: &str) -> bool {
        self.get(instances, full).is_some()
    }

    /// Every instance's full name, with its template and first variable if placed, in the
    /// order entered.
    pub(super) fn iter<'s>(
        &'s self,
        instances: &'s [Instance],
    ) -> impl Iterator<Item = (&'s str, Option<Placed<'a>>)> + 's {
        self.entries
            .iter()
            .map(move |&e| (name(e, instances, &self.unplaced), e.placed()))
    }
}

/// The full name of `e`.
fn name<'s>(e: Entry<'_>, instances: &'s [Instance], unplaced: &'s [Name]) -> &'s str {
    match e.template {
        Some(_) => &instances[e.at as usize].name,
        None => &unplaced[e.at as usize],
    }
}
