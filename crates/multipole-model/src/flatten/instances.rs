//! The flattener's table of instances by full name (`line.t[3]`), for the paths of
//! connections and processes.
//!
//! The names are the model's own ([`Instance::name`]): the table keeps, for each instance in
//! the order placed, its id with its template and first variable, and a hash table of those
//! entries' indices. A map keyed by a copy of each name was 164 MiB at the 10⁶ chain, held at
//! flattening's peak beside the model it copies; this is 16 bytes an instance and 5 a bucket.
//! An instance not placed (its class has errors, or it is one too many) keeps its name here,
//! so that paths through it are not reported again.
//!
//! The scheme's own instances are not hashed a second time: the scheme's body hashes its
//! children's names to find them before they are placed (step 1 of `body`), and at the top
//! level a child's name is its full name, so the table takes that table over ([`adopt`]) with
//! each child's entry once it is placed. At a million instances each of those probes is a
//! miss of the caches, and the two tables were where flattening grew faster than the scheme.
//! A child that is an array, or is not placed, has no entry of its own there: its name is not
//! matched; its elements are in their slots (below), its name as not placed in the hash table
//! like any other's.
//!
//! [`adopt`]: InstanceTable::adopt
//!
//! The arrays of instances are here too, by full name ([`Array`]: size, where declared, and
//! a run of slots, one an element, holding the elements' entries). An array's elements are
//! entered in their slots, not hashed ([`At::Element`]), and a path through an element found
//! when its index was evaluated carries its slot, so that it finds its instance with no name
//! at all ([`InstanceTable::element`]): a scheme written with arrays and loops names millions
//! of elements, and at a million each probe of a hash table of names was a miss of the caches
//! (the name, `r[123456]`, hashed, then its bucket, its entry and its name, each elsewhere),
//! where the slots are read one after another. An element's name given alone (`r[3]`, in a
//! process) is found from its array's name and its index (`k` from 1 without a leading zero,
//! as the flattener writes it).
//!
//! Beside the hash table, a small table of the names found last: connections written one after
//! another name the same few instances again and again (a resistor's four ends, a volume's
//! neighbours), and at a million instances every probe of the large table is a miss of the
//! caches, where the small table stays in them. An entry of the small table is checked against
//! the name like any other, so it only ever answers what the large table would.

use std::cell::Cell;
use std::hash::BuildHasher;

use fnv::FnvBuildHasher;
use hashbrown::{HashTable, hash_table};

use multipole_syntax::Span;
use multipole_syntax::ast::Name;

use super::Placed;
use crate::classes::Template;
use crate::flat::{Instance, InstanceId};

/// Instances by full name: see the module's documentation.
#[derive(Default)]
pub(super) struct InstanceTable<'a> {
    /// In the order entered.
    entries: Vec<Entry<'a>>,
    /// Indices into `entries`, hashed by name: all but the scheme's own instances.
    index: HashTable<u32>,
    /// The scheme's own instances ([`InstanceTable::adopt`]): its body's table of its
    /// children's places, hashed by name as `index` is.
    children: HashTable<u32>,
    /// Each of the scheme's children's index into `entries`, [`NONE`] until it is placed (and
    /// for ever for an array or a child not placed).
    entry_of: Vec<u32>,
    /// The names of the instances not placed.
    unplaced: Vec<Name>,
    /// The arrays of instances, by full name.
    arrays: hashbrown::HashMap<Box<str>, Array, FnvBuildHasher>,
    /// The arrays' elements' indices into `entries`, [`NONE`] for an element not (yet)
    /// entered.
    slots: Vec<u32>,
    /// The entries found last, by their names' keys ([`tag`]): in each, the key and the entry's
    /// index plus one (zero for none). Empty until the table is large enough to need it.
    recent: Box<[Cell<u64>]>,
}

/// The small table's size, in entries of 8 bytes: 128 KiB, within a core's second-level cache,
/// and more than the instances that a mesh's row of connections names between two mentions of
/// the same volume.
const RECENT: usize = 1 << 14;

/// No entry: a scheme's child not (or not yet) placed as one instance.
const NONE: u32 = u32::MAX;

/// An array of instances: its size, where it is declared, and its elements' run of slots.
#[derive(Clone, Copy)]
pub(super) struct Array {
    pub n: u32,
    pub span: Span,
    first: u32,
}

impl Array {
    /// The slot of element `k` (from 1), if it is one.
    pub(super) fn element(self, k: i64) -> Option<Element> {
        (1..=i64::from(self.n))
            .contains(&k)
            .then(|| Element(self.first + k as u32 - 1))
    }
}

/// An array element's slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Element(u32);

impl Element {
    /// The slot's place among every array's elements, from 0.
    pub(super) fn index(self) -> usize {
        self.0 as usize
    }
}

/// Where an instance is entered: among the scheme's children (adopted) by its place, in its
/// array's slot, or by its name.
#[derive(Clone, Copy)]
pub(super) enum At {
    Child(u32),
    Element(Element),
    Name,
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

/// An instance name's hash, for the tables of names by place.
pub(super) fn hash(name: &str) -> u64 {
    FnvBuildHasher::default().hash_one(name)
}

impl<'a> InstanceTable<'a> {
    /// Room for `n` more instances, in the order entered (the scheme's own ones are hashed by
    /// its body, [`InstanceTable::adopt`], and its arrays' elements have their slots).
    pub(super) fn reserve(&mut self, n: usize) {
        if self.recent.is_empty() && self.entries.len() + n > RECENT {
            self.recent = (0..RECENT).map(|_| Cell::new(0)).collect();
        }
        self.entries.reserve(n);
    }

    /// Declares the array named `full` (a full name) with `n` elements, declared at `span`: a
    /// slot for each. A name is declared an array once (a second instance of a name is
    /// reported and skipped before).
    pub(super) fn declare_array(&mut self, full: &str, n: u32, span: Span) {
        debug_assert!(!self.arrays.contains_key(full), "declared once");
        let first = self.slots.len();
        self.slots.resize(first + n as usize, NONE);
        let array = Array {
            n,
            span,
            first: first as u32,
        };
        self.arrays.insert(full.into(), array);
    }

    /// The array named `full`, if there is one.
    pub(super) fn array(&self, full: &str) -> Option<Array> {
        self.arrays.get(full).copied()
    }

    /// The full name of the element in slot `e` (`line.t[3]`), found among the arrays: for a
    /// diagnostic, not for a scheme's every element.
    pub(super) fn element_name(&self, e: Element) -> Option<String> {
        self.arrays.iter().find_map(|(name, a)| {
            let k = e.0.checked_sub(a.first).filter(|&k| k < a.n)?;
            Some(format!("{name}[{}]", k + 1))
        })
    }

    /// The arrays' full names, in no particular order.
    pub(super) fn array_names(&self) -> impl Iterator<Item = &str> {
        self.arrays.keys().map(|name| &**name)
    }

    /// The element in slot `e`: its template and first variable, or none when it was not
    /// placed; `None` when it is not entered. What [`InstanceTable::get`] answers for its name.
    pub(super) fn element(&self, e: Element) -> Option<Option<Placed<'a>>> {
        Some(self.entries[self.in_slot(e)?].placed())
    }

    /// The index of the entry in slot `e`, if one is entered there.
    fn in_slot(&self, e: Element) -> Option<usize> {
        match self.slots[e.0 as usize] {
            NONE => None,
            i => Some(i as usize),
        }
    }

    /// The slot of `full` when it names an element of an array (`line.t[3]`).
    fn slot(&self, full: &str) -> Option<Element> {
        if self.arrays.is_empty() {
            return None;
        }
        let (array, k) = element_of(full)?;
        self.arrays.get(array)?.element(k)
    }

    /// Takes over the scheme's body's table of its `n` children's places hashed by name
    /// ([`hash`]), before any is placed: a child placed as one instance is then entered by its
    /// place ([`At::Child`]), not hashed again. Its names must be the
    /// children's full names (a scheme's, not a class's), and none entered yet.
    pub(super) fn adopt(&mut self, children: HashTable<u32>, n: usize) {
        debug_assert!(self.entry_of.is_empty(), "one scheme's children");
        self.children = children;
        self.entry_of = vec![NONE; n];
    }

    /// Instance `id` of the model, placed from template `t` with its first variable at `base`,
    /// entered `at`.
    pub(super) fn placed(
        &mut self,
        instances: &[Instance],
        id: InstanceId,
        t: &'a Template,
        base: u32,
        at: At,
    ) {
        let entry = Entry {
            template: Some(t),
            at: id.0,
            base,
        };
        self.enter(instances, &instances[id.0 as usize].name, entry, at);
    }

    /// An instance named `full` that was not placed, entered `at`, or by its name if `at` is
    /// among the scheme's children (those are entered by their place only once placed): paths
    /// through it are not reported again.
    pub(super) fn not_placed(&mut self, instances: &[Instance], full: Name, at: At) {
        let at = match at {
            At::Child(_) => At::Name,
            at => at,
        };
        let entry = Entry {
            template: None,
            at: self.unplaced.len() as u32,
            base: 0,
        };
        self.enter(instances, &full, entry, at);
        self.unplaced.push(full);
    }

    /// Enters `entry` under `full` `at` its place, in the place of an entry of that name if
    /// there is one. (None is one of the scheme's children: those are entered once, by their
    /// place, and a child's name, having neither dot nor index, is no other instance's. An
    /// element is entered in its slot alone.)
    fn enter(&mut self, instances: &[Instance], full: &str, entry: Entry<'a>, at: At) {
        let i = self.entries.len() as u32;
        match at {
            At::Child(c) => {
                debug_assert_eq!(self.entry_of[c as usize], NONE, "placed once");
                self.entry_of[c as usize] = i;
                self.entries.push(entry);
                return;
            }
            At::Element(e) => {
                debug_assert_eq!(self.slot(full), Some(e), "{full}");
                match self.slots[e.0 as usize] {
                    NONE => {
                        self.slots[e.0 as usize] = i;
                        self.entries.push(entry);
                    }
                    had => self.entries[had as usize] = entry,
                }
                return;
            }
            At::Name => {}
        }
        debug_assert!(self.child(instances, hash(full), full).is_none());
        debug_assert!(self.slot(full).is_none(), "{full} is an element");
        let (entries, unplaced) = (&self.entries, &self.unplaced);
        match self.index.entry(
            hash(full),
            |&i| name(entries[i as usize], instances, unplaced) == full,
            |&i| hash(name(entries[i as usize], instances, unplaced)),
        ) {
            hash_table::Entry::Occupied(e) => self.entries[*e.get() as usize] = entry,
            hash_table::Entry::Vacant(e) => {
                e.insert(i);
                self.entries.push(entry);
            }
        }
    }

    /// The index of the entry of the scheme's child named `full` (hashed `h`), if it is one
    /// placed as one instance.
    fn child(&self, instances: &[Instance], h: u64, full: &str) -> Option<usize> {
        // A child's name has neither a dot nor an index: no probe for the names inside.
        if self.entry_of.is_empty() || full.contains(['.', '[']) {
            return None;
        }
        let &c = self.children.find(h, |&c| {
            let e = self.entry_of[c as usize];
            e != NONE && self.is_named(e as usize, instances, full)
        })?;
        Some(self.entry_of[c as usize] as usize)
    }

    /// Whether entry `i` is named `full`.
    fn is_named(&self, i: usize, instances: &[Instance], full: &str) -> bool {
        name(self.entries[i], instances, &self.unplaced) == full
    }

    /// The index of the entry named `full`, looked up in the large tables.
    fn lookup(&self, instances: &[Instance], h: u64, full: &str) -> Option<usize> {
        self.child(instances, h, full).or_else(|| {
            self.index
                .find(h, |&i| self.is_named(i as usize, instances, full))
                .map(|&i| i as usize)
        })
    }

    /// The index of the entry named `full`.
    fn find(&self, instances: &[Instance], full: &str) -> Option<usize> {
        if let Some(e) = self.slot(full) {
            return self.in_slot(e);
        }
        let h = hash(full);
        if self.recent.is_empty() {
            return self.lookup(instances, h, full);
        }
        let tag = tag(h);
        let slot = &self.recent[tag as usize % RECENT];
        let seen = slot.get();
        if seen >> 32 == tag
            && seen as u32 != 0
            && self.is_named(seen as u32 as usize - 1, instances, full)
        {
            return Some(seen as u32 as usize - 1);
        }
        let i = self.lookup(instances, h, full)?;
        slot.set(tag << 32 | (i as u64 + 1));
        Some(i)
    }

    /// The instance named `full`: its template and first variable, or none when it was not
    /// placed; `None` when there is no instance of that name.
    pub(super) fn get(&self, instances: &[Instance], full: &str) -> Option<Option<Placed<'a>>> {
        Some(self.entries[self.find(instances, full)?].placed())
    }

    /// The model's id of the placed instance named `full`.
    pub(super) fn id(&self, instances: &[Instance], full: &str) -> Option<InstanceId> {
        let e = self.entries[self.find(instances, full)?];
        e.template.map(|_| InstanceId(e.at))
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

/// The small table's key of a name's hash: FNV's middle bits are poorly spread over names that
/// differ in their last characters (`n3_14`, `n3_15`), and a multiplication spreads every bit
/// into the upper half.
fn tag(h: u64) -> u64 {
    h.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 32
}

/// The array's full name and the index `k` of an element's full name (`line.t[3]`: `line.t`,
/// 3), when its index is written as the flattener writes an element's (`compose`'s `element`):
/// digits from 1, no leading zero, within `u32`. Any other name is none.
fn element_of(full: &str) -> Option<(&str, i64)> {
    // Read from the end as bytes (digits are ASCII, so the array's name ends on a
    // character's boundary).
    let bytes = full.as_bytes();
    let inside = bytes.strip_suffix(b"]")?;
    let mut start = inside.len();
    let mut k: i64 = 0;
    let mut scale: i64 = 1;
    while start > 0 && inside[start - 1].is_ascii_digit() {
        // Past ten digits is past `u32`, and no element.
        if inside.len() - start == 10 {
            return None;
        }
        start -= 1;
        k += i64::from(inside[start] - b'0') * scale;
        scale *= 10;
    }
    if start == inside.len() || inside[start] == b'0' || start == 0 || inside[start - 1] != b'[' {
        return None;
    }
    Some((&full[..start - 1], k))
}

/// The full name of `e`.
fn name<'s>(e: Entry<'_>, instances: &'s [Instance], unplaced: &'s [Name]) -> &'s str {
    match e.template {
        Some(_) => &instances[e.at as usize].name,
        None => &unplaced[e.at as usize],
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::sync::Arc;

    use super::*;
    use multipole_syntax::Span;

    /// A table of `n` placed instances named as a mesh's are, with its model's instances.
    fn mesh(n: usize) -> Vec<Instance> {
        (0..n)
            .map(|i| Instance {
                name: format!("n{}_{}", i / 100, i % 100).as_str().into(),
                class: Arc::from("Node"),
                span: Span::NONE,
            })
            .collect()
    }

    /// Every lookup of a large table (one with the small table of names found last) answers
    /// what a map by name answers, whether the names come again soon after (a row of
    /// connections), in a stride that makes the small table's entries collide, or not at all;
    /// an entry entered again under its name is replaced in place, and a name never entered is
    /// none.
    #[test]
    fn lookups_answer_what_a_map_by_name_answers() {
        let t = Template::default();
        let n = 3 * RECENT;
        let instances = mesh(n);
        let mut table = InstanceTable::default();
        let mut expected = HashMap::new();
        // Some entered before room is made for the rest.
        for (i, inst) in instances.iter().enumerate() {
            if i == 100 {
                table.reserve(n - i);
                assert!(!table.recent.is_empty());
            }
            table.placed(&instances, InstanceId(i as u32), &t, 7 * i as u32, At::Name);
            expected.insert(inst.name.to_string(), 7 * i as u32);
        }
        // Replaced in place: the same index, the new first variable.
        table.placed(&instances, InstanceId(5), &t, 1, At::Name);
        expected.insert(instances[5].name.to_string(), 1);
        table.not_placed(&instances, "broken".into(), At::Name);

        let check = |name: &str| {
            let got = table.get(&instances, name).map(|p| p.map(|(_, base)| base));
            let want = match name {
                "broken" => Some(None),
                _ => expected.get(name).map(|&b| Some(b)),
            };
            assert_eq!(got, want, "{name}");
        };
        for round in 0..3 {
            for i in 0..n {
                // Each name a few times in a row, then its neighbour's, then one far away.
                for j in [i, i, (i + 1) % n, (i * 7919 + round) % n, (i + RECENT) % n] {
                    check(&instances[j].name);
                }
            }
        }
        for name in ["broken", "n0_100", "n", "", "n1_1.p"] {
            check(name);
        }
        // Two names of one key, only the first entered: the second is none, though the small
        // table holds the first under that key.
        let mut by_tag = HashMap::new();
        let (a, b) = (0u32..)
            .map(|i| format!("x{i}"))
            .find_map(|name| {
                let earlier = by_tag.insert(tag(hash(&name)), name.clone());
                earlier.map(|e| (e, name))
            })
            .expect("two names of one key");
        let mut with_a = instances.clone();
        with_a.push(Instance {
            name: a.as_str().into(),
            class: Arc::from("Node"),
            span: Span::NONE,
        });
        table.placed(&with_a, InstanceId(n as u32), &t, 3, At::Name);
        assert_eq!(
            table.get(&with_a, &a).map(|p| p.map(|p| p.1)),
            Some(Some(3))
        );
        assert_eq!(table.get(&with_a, &b).map(|p| p.map(|p| p.1)), None, "{b}");
        let instances = with_a;
        assert_eq!(table.iter(&instances).count(), n + 2);
        assert_eq!(
            table
                .iter(&instances)
                .nth(5)
                .map(|(name, p)| (name, p.map(|p| p.1))),
            Some(("n0_5", Some(1)))
        );
    }

    /// A scheme's children adopted from its body's table answer what a map by name answers:
    /// each placed child by its place, an array's elements by their slots (or by the hash
    /// table, for an array not declared, or past the slots declared), the instances inside by
    /// the hash table, a child not placed as not placed, and an array's own name as none; in
    /// the order entered, with the small table of names found last in front of all.
    #[test]
    fn adopted_children_answer_what_a_map_by_name_answers() {
        let t = Template::default();
        for n in [10, 3 * RECENT] {
            // The scheme's children: `c{i}`; every seventh an array of two (every fourteenth
            // with its second element not placed), every eleventh not placed, every thirteenth
            // a composite with one instance and an array of one inside.
            let names: Vec<String> = (0..n).map(|i| format!("c{i}")).collect();
            let mut children = HashTable::new();
            for (i, name) in names.iter().enumerate() {
                children.insert_unique(hash(name), i as u32, |&j| hash(&names[j as usize]));
            }
            let mut table = InstanceTable::default();
            table.reserve(n);
            table.adopt(children, n);
            let mut instances: Vec<Instance> = Vec::new();
            let mut expected: HashMap<String, Option<u32>> = HashMap::new();
            let mut order = Vec::new();
            let mut elements = Vec::new();
            // Places `name` entered `at`, as the flattener does.
            fn place<'a>(
                table: &mut InstanceTable<'a>,
                instances: &mut Vec<Instance>,
                t: &'a Template,
                name: &str,
                at: At,
            ) -> u32 {
                let id = InstanceId(instances.len() as u32);
                instances.push(Instance {
                    name: name.into(),
                    class: Arc::from("Node"),
                    span: Span::NONE,
                });
                table.placed(instances, id, t, 3 * id.0, at);
                3 * id.0
            }
            let slot = |table: &InstanceTable<'_>, array: &str, k: i64| {
                table
                    .array(array)
                    .and_then(|a| a.element(k))
                    .map(At::Element)
            };
            for (i, name) in names.iter().enumerate() {
                let mut entered = vec![];
                if i % 7 == 3 {
                    table.declare_array(name, 2, Span::NONE);
                    for k in 1..=2 {
                        let element = format!("{name}[{k}]");
                        let at = slot(&table, name, k).expect("an element");
                        if k == 2 && i % 14 == 3 {
                            table.not_placed(&instances, element.as_str().into(), at);
                            expected.insert(element.clone(), None);
                            order.push(element.clone());
                        } else {
                            entered.push((element.clone(), at));
                        }
                        elements.push((element, at));
                    }
                } else if i % 11 == 5 {
                    table.not_placed(&instances, name.as_str().into(), At::Name);
                    expected.insert(name.clone(), None);
                    order.push(name.clone());
                } else {
                    entered.push((name.clone(), At::Child(i as u32)));
                    if i % 13 == 0 {
                        entered.push((format!("{name}.inner"), At::Name));
                        let array = format!("{name}.t");
                        table.declare_array(&array, 1, Span::NONE);
                        let at = slot(&table, &array, 1).expect("an element");
                        entered.push((format!("{array}[1]"), at));
                        elements.push((format!("{array}[1]"), at));
                    }
                }
                for (name, at) in entered {
                    let base = place(&mut table, &mut instances, &t, &name, at);
                    expected.insert(name.clone(), Some(base));
                    order.push(name);
                }
            }
            // An element entered again is replaced in place: the same order, its new place.
            let again = "c3[2]".to_string();
            let at = slot(&table, "c3", 2).expect("an element");
            let base = place(&mut table, &mut instances, &t, &again, at);
            expected.insert(again, Some(base));
            // An element found by its slot is what its name finds.
            for (name, at) in &elements {
                let At::Element(e) = *at else { unreachable!() };
                let by_slot = table.element(e).map(|p| p.map(|(_, base)| base));
                assert_eq!(by_slot, expected.get(name).copied(), "{name}");
            }
            assert!(slot(&table, "c3", 0).is_none());
            assert!(slot(&table, "c3", 3).is_none());
            assert!(slot(&table, "c4", 1).is_none());
            let check = |name: &str| {
                let got = table.get(&instances, name).map(|p| p.map(|(_, base)| base));
                assert_eq!(got, expected.get(name).copied(), "{name}");
            };
            for _ in 0..2 {
                for name in &names {
                    check(name);
                    check(&format!("{name}[1]"));
                    check(&format!("{name}.inner"));
                    check(&format!("{name}.t[1]"));
                }
            }
            for name in [
                "c3", "c", "", "c0.", "c1[3]", "inner", "c0.t[1]", "c13.t", "c13.t[2]",
            ] {
                check(name);
            }
            // Indices not written as an element's are no element (a map by name has none).
            for k in [
                "0",
                "01",
                "3",
                "",
                "-1",
                "+1",
                "1 ",
                "4294967297",
                "99999999999999999999",
            ] {
                check(&format!("c3[{k}]"));
                check(&format!("c10[{k}]"));
            }
            check("c3[1]]");
            check("c3[[1]");
            check("[1]");
            let entered: Vec<&str> = table.iter(&instances).map(|(name, _)| name).collect();
            assert_eq!(entered, order);
        }
    }
}
