//! A scheme's items, its plain instances and connections kept as their names in one string.
//!
//! A large scheme is nearly all instances written `v12: Volume;` and connections written
//! `connect r12.p2 = v12.p;` (or with three ends), with no doc comment, argument, size or
//! index. Boxed, each was an allocation of its own (128 bytes an instance, 64 a connection):
//! at the 10⁶-volume mesh, 3 million instances and 8 million connections made 900 MB of the
//! tree, written by the parser and read once by the flattener. Here such an item is its slot
//! in the list and no box ([`Stored`], 16 bytes as a boxed item's slot is): where it starts,
//! and where it is in the scheme's string of names ([`PlainNames`]), which holds the lengths
//! and gaps that place each name in the file, then the names. Read
//! back ([`Entry`]), it gives the same names and places as the declaration it was made from;
//! compared, printed and serialised, it is that declaration.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use super::{ConnectDecl, Docs, Ends, Ident, InstanceDecl, NO_THIRD, Name, Path, SchemeItem};
use crate::{FileId, Span};

/// A scheme's items in the order written: see the module's documentation.
#[derive(Clone, Default)]
pub struct SchemeItems {
    list: Vec<Stored>,
    names: PlainNames,
}

/// An item as it is kept: boxed, or a plain instance or connection read through the scheme's
/// [`PlainNames`].
#[derive(Clone, Debug)]
pub enum Stored {
    Item(SchemeItem),
    Instance(Plain),
    Connect(Plain),
}

/// Where a plain item is written, and where what places its names is in the scheme's
/// [`PlainNames`]: a few bytes of lengths and gaps, each below 128 (so that they are ASCII in
/// the string), then the names.
///
/// An instance's bytes are its name's length, its class's, the gap from the name to the class
/// and from the class to the item's end; its names are its name then its class. A
/// connection's bytes are its ends' lengths (the third 0 when there are two), the gap from the
/// item's start to its first end, from the first end to the second, from the second to the
/// third, and from the last to the item's end; its names are its ends joined by `=`.
#[derive(Clone, Copy, Debug)]
pub struct Plain {
    start: u32,
    at: u32,
}

/// The names of a scheme's plain items, one after another, and the scheme's file, where each
/// is written.
#[derive(Clone, Debug, Default)]
pub struct PlainNames {
    text: String,
    /// The room to make once the string outgrows its first ([`SchemeItems::with_capacity`]).
    room: usize,
    file: FileId,
}

/// The names' first room, in bytes.
const FIRST_ROOM: usize = 4096;

/// An item read: one kept boxed, or a plain instance or connection.
#[derive(Clone, Copy, Debug)]
pub enum Entry<'a> {
    Item(&'a SchemeItem),
    Instance(PlainInstance<'a>),
    Connect(PlainConnect<'a>),
}

/// A plain instance, `v12: Volume;`, read back.
#[derive(Clone, Copy, Debug)]
pub struct PlainInstance<'a> {
    pub name: &'a str,
    pub name_span: Span,
    /// The class's path as written, dots and all (`hydraulics.ResH`).
    pub class: &'a str,
    pub class_span: Span,
    pub span: Span,
}

/// A plain connection, `connect r12.p2 = v12.p;`, read back: its ends joined by `=`, where
/// each starts (the third [`NO_THIRD`] for two ends) and how long each is.
#[derive(Clone, Copy, Debug)]
pub struct PlainConnect<'a> {
    joint: Joint<'a>,
    lens: [u32; 3],
}

/// The ends of a connection of plain paths, joined by `=` (which no name has), with where each
/// starts and the connection's span (whose file they are in).
#[derive(Clone, Copy, Debug)]
pub(super) struct Joint<'a> {
    pub names: &'a str,
    pub starts: [u32; 3],
    pub span: Span,
}

impl<'a> Joint<'a> {
    /// Each end's name and place.
    pub fn each(self) -> impl Iterator<Item = (&'a str, Span)> {
        let file = self.span.file;
        super::split_ascii(self.names, b'=')
            .zip(self.starts)
            .map(move |(name, start)| {
                let span = Span {
                    file,
                    start,
                    end: start + name.len() as u32,
                };
                (name, span)
            })
    }

    /// The two ends, when there are two.
    pub fn pair(self) -> Option<[(&'a str, Span); 2]> {
        if self.starts[2] != NO_THIRD {
            return None;
        }
        let (a, b) = super::split_once_ascii(self.names, b'=')?;
        let at = |name: &str, start: u32| Span {
            file: self.span.file,
            start,
            end: start + name.len() as u32,
        };
        Some([(a, at(a, self.starts[0])), (b, at(b, self.starts[1]))])
    }
}

impl PlainInstance<'_> {
    /// The declaration it was made from.
    pub fn to_decl(&self) -> InstanceDecl {
        InstanceDecl {
            docs: Docs::default(),
            name: Ident {
                name: Name::from(self.name),
                span: self.name_span,
            },
            class: Path::written(self.class, self.class_span),
            size: None,
            args: thin_vec::ThinVec::new(),
            span: self.span,
        }
    }
}

impl<'a> PlainConnect<'a> {
    /// End `k`'s name and place.
    fn end(&self, k: usize) -> (&'a str, Span) {
        let from: u32 = self.lens[..k].iter().map(|n| n + 1).sum();
        let name = &self.joint.names[from as usize..(from + self.lens[k]) as usize];
        let start = self.joint.starts[k];
        let span = Span {
            file: self.joint.span.file,
            start,
            end: start + self.lens[k],
        };
        (name, span)
    }

    /// The two ends' names and places, when there are two (as [`ConnectDecl::plain_pair`]).
    pub fn plain_pair(&self) -> Option<[(&'a str, Span); 2]> {
        (self.lens[2] == 0).then(|| [self.end(0), self.end(1)])
    }

    /// Every end's name and place (as [`ConnectDecl::plain_ends`]).
    pub fn plain_ends(&self) -> smallvec::SmallVec<[(&'a str, Span); 3]> {
        (0..self.len()).map(|k| self.end(k)).collect()
    }

    /// The number of ends: two or three.
    pub fn len(&self) -> usize {
        2 + usize::from(self.lens[2] != 0)
    }

    /// Never empty.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Where the connection is written, from `connect` to its `;`.
    pub fn span(&self) -> Span {
        self.joint.span
    }

    /// The declaration it was made from.
    pub fn to_decl(&self) -> ConnectDecl {
        ConnectDecl {
            docs: Docs::default(),
            ends: Ends::Joined {
                names: Name::from(self.joint.names),
                starts: self.joint.starts,
            },
            span: self.joint.span,
        }
    }
}

impl<'a> Entry<'a> {
    /// The item as a declaration: borrowed when it is kept boxed, made for a plain one.
    pub fn item(self) -> Cow<'a, SchemeItem> {
        match self {
            Entry::Item(item) => Cow::Borrowed(item),
            Entry::Instance(i) => Cow::Owned(SchemeItem::Instance(Box::new(i.to_decl()))),
            Entry::Connect(c) => Cow::Owned(SchemeItem::Connect(Box::new(c.to_decl()))),
        }
    }
}

impl PlainNames {
    /// A plain item read back.
    pub fn entry<'a>(&'a self, stored: &'a Stored) -> Entry<'a> {
        match stored {
            Stored::Item(item) => Entry::Item(item),
            Stored::Instance(p) => Entry::Instance(self.instance(*p)),
            Stored::Connect(p) => Entry::Connect(self.connect(*p)),
        }
    }

    /// A plain instance read back.
    #[inline]
    pub fn instance(&self, p: Plain) -> PlainInstance<'_> {
        let at = p.at as usize;
        let [name_len, class_len, gap, tail] = self.bytes(at);
        let names = at + 4;
        let name = &self.text[names..names + name_len as usize];
        let class = &self.text[names + name_len as usize..names + (name_len + class_len) as usize];
        let span = |start: u32, len: u32| Span {
            file: self.file,
            start,
            end: start + len,
        };
        let class_start = p.start + name_len + gap;
        PlainInstance {
            name,
            name_span: span(p.start, name_len),
            class,
            class_span: span(class_start, class_len),
            span: span(p.start, name_len + gap + class_len + tail),
        }
    }

    /// The file the plain items are written in.
    pub fn file(&self) -> FileId {
        self.file
    }

    /// A plain instance's name, read alone (as [`PlainNames::instance`] reads it).
    #[inline]
    pub fn instance_name(&self, p: Plain) -> &str {
        let at = p.at as usize;
        let [name_len] = self.bytes(at);
        &self.text[at + 4..at + 4 + name_len as usize]
    }

    /// A plain instance's name as bytes, read alone (without the checks of a string's
    /// boundaries, for comparing it).
    #[inline]
    pub fn instance_name_bytes(&self, p: Plain) -> &[u8] {
        let at = p.at as usize;
        let bytes = self.text.as_bytes();
        let len = bytes[at] as usize;
        &bytes[at + 4..at + 4 + len]
    }

    /// A plain connection read back.
    #[inline]
    pub fn connect(&self, p: Plain) -> PlainConnect<'_> {
        let at = p.at as usize;
        let [n0, n1, n2, g0, g1, g2, tail] = self.bytes(at);
        let len = n0 + 1 + n1 + if n2 > 0 { n2 + 1 } else { 0 };
        let names = &self.text[at + 7..at + 7 + len as usize];
        let s0 = p.start + g0;
        let s1 = s0 + n0 + g1;
        let (s2, last) = if n2 > 0 {
            let s2 = s1 + n1 + g2;
            (s2, s2 + n2)
        } else {
            (NO_THIRD, s1 + n1)
        };
        PlainConnect {
            joint: Joint {
                names,
                starts: [s0, s1, s2],
                span: Span {
                    file: self.file,
                    start: p.start,
                    end: last + tail,
                },
            },
            lens: [n0, n1, n2],
        }
    }

    /// A plain connection's number of ends, read alone.
    #[inline]
    pub fn connect_len(&self, p: Plain) -> usize {
        let [_, _, n2] = self.bytes(p.at as usize);
        2 + usize::from(n2 != 0)
    }

    /// The `N` bytes at `at`.
    #[inline]
    fn bytes<const N: usize>(&self, at: usize) -> [u32; N] {
        let mut out = [0; N];
        for (o, b) in out.iter_mut().zip(&self.text.as_bytes()[at..at + N]) {
            *o = u32::from(*b);
        }
        out
    }

    /// A plain item's bytes (each below 128) and names appended, the names with `sep` between
    /// them when there is one; where they start (none when a byte is 128 or more, or the
    /// string would pass `u32`'s offsets).
    #[inline]
    fn add<const N: usize>(
        &mut self,
        start: u32,
        bytes: [u32; N],
        names: &[&str],
        sep: Option<char>,
    ) -> Option<Plain> {
        if bytes.iter().any(|&b| b >= 128) {
            return None;
        }
        let at = u32::try_from(self.text.len()).ok()?;
        let len = N + names.iter().map(|n| n.len() + 1).sum::<usize>();
        u32::try_from(self.text.len() + len).ok()?;
        if self.text.len() + len > self.text.capacity() {
            // Outgrown: the room expected, or as a string grows when that is outgrown too.
            let room = std::mem::take(&mut self.room).saturating_sub(self.text.len());
            self.text.reserve(room.max(len));
        }
        // Bytes below 128 are ASCII characters of their own.
        for b in bytes {
            self.text.push(char::from(b as u8));
        }
        for (k, n) in names.iter().enumerate() {
            if let Some(sep) = sep.filter(|_| k > 0) {
                self.text.push(sep);
            }
            self.text.push_str(n);
        }
        Some(Plain { start, at })
    }

    /// `decl` kept plain, when it is one: no doc comment, size or argument, its class a plain
    /// path, every name in the scheme's file, and each length and gap below 128.
    fn plain_instance(&mut self, decl: &InstanceDecl) -> Option<Plain> {
        let (name, class) = (&decl.name, &decl.class);
        let in_file = [decl.span, name.span, class.span]
            .iter()
            .all(|s| s.file == self.file);
        if !(decl.docs.is_empty() && decl.size.is_none() && decl.args.is_empty())
            || class.extra.is_some()
            || !in_file
            || name.span.start != decl.span.start
            || name.span.end != name.span.start + name.name.len() as u32
            || class.span.end != class.span.start + class.names.len() as u32
        {
            return None;
        }
        let bytes = [
            name.name.len() as u32,
            class.names.len() as u32,
            class.span.start.checked_sub(name.span.end)?,
            decl.span.end.checked_sub(class.span.end)?,
        ];
        self.add(decl.span.start, bytes, &[&name.name, &class.names], None)
    }

    /// A connection of `ends` at `span` kept plain, when it is one: no doc comment, two or
    /// three ends that a [`ConnectDecl`] would keep joined, and each length and gap below 128.
    fn plain_connect(&mut self, docs: &Docs, ends: &[Path], span: Span) -> Option<Plain> {
        if !docs.is_empty()
            || span.file != self.file
            || !(2..=3).contains(&ends.len())
            || !ends.iter().all(|p| p.joinable(span))
        {
            return None;
        }
        let mut bytes = [0; 7];
        let mut end = span.start;
        for (k, p) in ends.iter().enumerate() {
            bytes[k] = p.names.len() as u32;
            bytes[3 + k] = p.span.start.checked_sub(end)?;
            end = p.span.end;
        }
        // A third end of no length would stand for none.
        if ends.len() == 3 && bytes[2] == 0 {
            return None;
        }
        bytes[6] = span.end.checked_sub(end)?;
        match ends {
            [a, b] => self.add(span.start, bytes, &[&a.names, &b.names], Some('=')),
            [a, b, c] => self.add(
                span.start,
                bytes,
                &[&a.names, &b.names, &c.names],
                Some('='),
            ),
            _ => None,
        }
    }
}

impl SchemeItems {
    /// No items yet, for a scheme in `file`, with room for `items` items and `names` bytes of
    /// plain items' names (room never written costs no memory).
    ///
    /// The names' room is made when the first few kilobytes are outgrown, at once: a large
    /// scheme's string is not grown by doubling (each time a copy, and twice the memory
    /// touched), and each of many small schemes in a large file does not reserve the rest of
    /// the file.
    pub fn with_capacity(file: FileId, items: usize, names: usize) -> SchemeItems {
        SchemeItems {
            list: Vec::with_capacity(items),
            names: PlainNames {
                text: String::with_capacity(names.min(FIRST_ROOM)),
                room: names,
                file,
            },
        }
    }

    /// An instance, kept plain when it is one.
    pub fn push_instance(&mut self, decl: InstanceDecl) {
        self.list.push(match self.names.plain_instance(&decl) {
            Some(p) => Stored::Instance(p),
            None => Stored::Item(SchemeItem::Instance(Box::new(decl))),
        });
    }

    /// A connection, kept plain when it is one.
    fn push_connect(&mut self, decl: ConnectDecl) {
        let ends = decl.ends();
        let plain = self.names.plain_connect(&decl.docs, &ends, decl.span);
        drop(ends);
        self.list.push(match plain {
            Some(p) => Stored::Connect(p),
            None => Stored::Item(SchemeItem::Connect(Box::new(decl))),
        });
    }

    /// A connection of `ends` written at `span`, kept plain when it is one (without making
    /// the [`ConnectDecl`] first).
    pub fn push_connect_ends(
        &mut self,
        docs: Docs,
        ends: smallvec::SmallVec<[Path; 2]>,
        span: Span,
    ) {
        match self.names.plain_connect(&docs, &ends, span) {
            Some(p) => self.list.push(Stored::Connect(p)),
            None => self.list.push(Stored::Item(SchemeItem::Connect(Box::new(
                ConnectDecl::new(docs, ends, span),
            )))),
        }
    }

    /// An item, an instance or connection kept plain when it is one.
    pub fn push(&mut self, item: SchemeItem) {
        match item {
            SchemeItem::Instance(decl) => self.push_instance(*decl),
            SchemeItem::Connect(decl) => self.push_connect(*decl),
            item => self.list.push(Stored::Item(item)),
        }
    }

    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Gives back the room beyond the items, and beyond the names, where it is most of it
    /// (a scheme followed by classes in its file).
    pub fn shrink_if_sparse(&mut self) {
        if self.list.capacity() > 2 * self.list.len() + 16 {
            self.list.shrink_to_fit();
        }
        let text = &mut self.names.text;
        if text.capacity() > 2 * text.len() + 16 {
            text.shrink_to_fit();
        }
    }

    /// The items, read in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Entry<'_>> + '_ {
        self.list.iter().map(|s| self.names.entry(s))
    }

    /// The items as declarations, in order (the plain ones made).
    pub fn full(&self) -> impl Iterator<Item = Cow<'_, SchemeItem>> + '_ {
        self.iter().map(Entry::item)
    }

    /// The items as kept, and the names their plain ones are read through, borrowed.
    pub fn parts(&self) -> (&[Stored], &PlainNames) {
        (&self.list, &self.names)
    }

    /// The items as kept, and the names their plain ones are read through.
    pub fn into_parts(self) -> (Vec<Stored>, PlainNames) {
        (self.list, self.names)
    }

    /// The items as declarations, taken (the plain ones made).
    pub fn into_full(self) -> impl Iterator<Item = SchemeItem> {
        let (list, names) = self.into_parts();
        list.into_iter().map(move |s| match s {
            Stored::Item(item) => item,
            s => names.entry(&s).item().into_owned(),
        })
    }
}

impl From<Vec<SchemeItem>> for SchemeItems {
    /// The items, each kept as it is.
    fn from(items: Vec<SchemeItem>) -> SchemeItems {
        SchemeItems {
            list: items.into_iter().map(Stored::Item).collect(),
            names: PlainNames::default(),
        }
    }
}

impl PartialEq for SchemeItems {
    fn eq(&self, other: &SchemeItems) -> bool {
        self.len() == other.len() && self.full().zip(other.full()).all(|(a, b)| a == b)
    }
}

impl std::fmt::Debug for SchemeItems {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.full()).finish()
    }
}

impl Serialize for SchemeItems {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.full())
    }
}

impl<'de> Deserialize<'de> for SchemeItems {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<SchemeItems, D::Error> {
        Vec::<SchemeItem>::deserialize(d).map(SchemeItems::from)
    }
}

// A plain item in the list is no larger than a boxed one.
#[cfg(target_pointer_width = "64")]
const _: () = assert!(std::mem::size_of::<Stored>() <= 16);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ast::Item;

    /// The scheme of `src`, from both parsers.
    fn schemes(src: &str) -> Vec<crate::ast::SchemeDecl> {
        let fast = crate::fast::parse(FileId(3), src).expect("the fast parser takes it");
        let (pest, diags) = crate::parse::parse_with_pest(FileId(3), src);
        assert!(diags.is_empty(), "{diags:?}");
        [fast, pest.expect("pest parses it")]
            .into_iter()
            .map(|tree| match tree.items.into_iter().next() {
                Some(Item::Scheme(s)) => s,
                _ => panic!("a scheme first"),
            })
            .collect()
    }

    /// Plain instances and connections are kept plain, every other one boxed, and each reads
    /// back as the text it was parsed from: its names where they are written, its span from
    /// its first name (or `connect`) to its `;`, in its file.
    #[test]
    fn plain_items_read_back_as_written() {
        let long = "x".repeat(130);
        let src = format!(
            "scheme S {{\n    v12: Volume;\n    r1 :  hydraulics.ResL ;\n    /// documented\n    d: Volume;\n    t: TubeG[3];\n    a: ResL(R = 2);\n    {long}: Volume;\n    w:{gap}Volume;\n    connect r1.p2 = v12.p;\n    connect r1.p2=v12.p=d.p ;\n    connect  t[1].p1 = d.p;\n    connect a.p = /* here */ d.p;\n    /// joined\n    connect a.q = d.q;\n    connect a.q = {long}.p;\n    connect a.q = b.q = c.q = d.q;\n    param k: Pa = 1;\n}}\n",
            gap = " ".repeat(200),
        );
        for scheme in schemes(&src) {
            let (list, _) = scheme.items.parts();
            let kinds: String = list
                .iter()
                .map(|s| match s {
                    Stored::Instance(_) => 'i',
                    Stored::Connect(_) => 'c',
                    Stored::Item(_) => '-',
                })
                .collect();
            // A comment between two ends is only a wider gap.
            assert_eq!(kinds, "ii-----cc-c----");
            let text = |span: Span| {
                assert_eq!(span.file, FileId(3));
                &src[span.range()]
            };
            for entry in scheme.items.iter() {
                match entry {
                    Entry::Instance(i) => {
                        assert_eq!(text(i.name_span), i.name);
                        assert_eq!(text(i.class_span), i.class);
                        let whole = text(i.span);
                        assert!(whole.starts_with(i.name) && whole.ends_with(';'), "{whole}");
                        let decl = i.to_decl();
                        assert_eq!(decl.span.range(), i.span.range());
                        assert_eq!(decl.class.dotted(), i.class);
                    }
                    Entry::Connect(c) => {
                        let whole = text(c.span());
                        assert!(whole.starts_with("connect ") && whole.ends_with(';'));
                        let ends = c.plain_ends();
                        assert_eq!(ends.len(), c.len());
                        for (name, span) in &ends {
                            assert_eq!(text(*span), *name);
                        }
                        assert_eq!(c.plain_pair().is_some(), c.len() == 2);
                        let decl = c.to_decl();
                        assert_eq!(decl.span.range(), c.span().range());
                        let made: Vec<_> = decl.ends().iter().map(|p| p.span.range()).collect();
                        let read: Vec<_> = ends.iter().map(|e| e.1.range()).collect();
                        assert_eq!(made, read);
                        let names = |e: &[(&str, Span)]| -> Vec<String> {
                            e.iter().map(|(n, _)| n.to_string()).collect()
                        };
                        let again = decl.plain_ends().expect("plain ends");
                        assert_eq!(names(&again), names(&ends));
                    }
                    Entry::Item(_) => {}
                }
            }
        }
        // Read back as declarations, the two parsers' trees are the same, and so are their
        // items' places.
        let [fast, pest] = &schemes(&src)[..] else {
            unreachable!()
        };
        assert_eq!(fast, pest);
        let places = |s: &crate::ast::SchemeDecl| -> Vec<(usize, usize)> {
            s.items
                .full()
                .map(|i| match &*i {
                    SchemeItem::Instance(d) => d.span.range(),
                    SchemeItem::Connect(c) => c.span.range(),
                    _ => 0..0,
                })
                .map(|r| (r.start, r.end))
                .collect()
        };
        assert_eq!(places(fast), places(pest));
    }

    /// A small scheme early in a large file keeps room for its own names only, and a large
    /// scheme's string is made room for once, not grown by doubling.
    #[test]
    fn the_names_room_is_the_schemes() {
        let class = "class V {\n    pole p: Pa;\n}\n".repeat(20_000);
        let small = format!("scheme A {{\n    a: V;\n    connect a.p = a.p;\n}}\n{class}");
        let scheme = schemes(&small).remove(0);
        let names = &scheme.items.names.text;
        assert!(!names.is_empty() && names.capacity() <= 2 * names.len() + 16);
        let body: String = (0..20_000)
            .map(|k| format!("    v{k}: V;\n    connect v{k}.p = v{k}.p;\n"))
            .collect();
        let large = format!("scheme B {{\n{body}}}\n");
        let scheme = schemes(&large).remove(0);
        let names = &scheme.items.names.text;
        assert!(names.len() > 400_000, "{}", names.len());
        // Made once from the room expected (the rest of the file), which the names do not fill.
        let (cap, len) = (names.capacity(), large.len());
        assert!((len - 16..=len).contains(&cap), "{cap} for {len}");
    }

    /// Serialised, a scheme's items are its declarations, and read back they compare equal.
    #[test]
    fn items_serialise_as_their_declarations() {
        let src = "scheme S {\n    v: Volume;\n    connect v.p = w.p;\n    w: Volume(C = 1);\n}\n";
        let scheme = schemes(src).remove(0);
        let text = ron::to_string(&scheme.items).expect("serialised");
        let boxed: Vec<SchemeItem> = ron::from_str(&text).expect("as declarations");
        assert_eq!(boxed.len(), 3);
        let back: SchemeItems = ron::from_str(&text).expect("read back");
        assert_eq!(back, scheme.items);
        assert_eq!(format!("{back:?}"), format!("{:?}", scheme.items));
    }
}
