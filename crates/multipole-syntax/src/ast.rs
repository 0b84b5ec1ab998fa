//! The syntax tree. Every node keeps the span it was parsed from; spans do not take part in equality
//! (see [`Span`]), so a tree printed and parsed again compares equal to the original.

use serde::{Deserialize, Serialize};

use crate::Span;

mod items;

pub use items::{Entry, Plain, PlainConnect, PlainInstance, PlainNames, SchemeItems, Stored};

/// A name in the tree: a string kept inline when it is short, as nearly every name is.
pub type Name = compact_str::CompactString;

/// One `.spec` file: an optional package declaration, then imports, classes and schemes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceFile {
    pub package: Option<PackageDecl>,
    pub items: Vec<Item>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PackageDecl {
    pub docs: Vec<String>,
    pub path: Path,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Item {
    Use(UseDecl),
    /// `use "other.spec";`: another file to load, its path relative to this file's folder.
    File(UseFile),
    Class(ClassDecl),
    Scheme(SchemeDecl),
}

#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Ident {
    /// Inline up to 24 bytes (no allocation of its own): a large scheme has millions of names.
    pub name: Name,
    pub span: Span,
}

/// A dotted name: `hydraulics.ResH`, `pv.Q1`; where it names an instance's member, its
/// segments may carry indices into arrays of instances: `t[i + 1].p1`.
///
/// Kept as its segments' names joined by dots, in one string inline when short, with the
/// segments' places and the indices boxed aside when there are any: a large scheme has millions
/// of paths, nearly all of one or two short segments written without space (the grammar's
/// `path` is compound-atomic), and a vector of segments each was a fifth of its syntax tree.
/// Equality compares the names and the indices (spans never take part in it).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Path {
    /// The segments' names joined by dots, without the indices (`t.p1` for `t[i + 1].p1`).
    names: Name,
    /// None when the segments follow one another from the path's start (each one after the
    /// previous and its dot) and have no index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    extra: Option<Box<PathExtra>>,
    pub span: Span,
}

/// `s.split_once(c)` for an ASCII `c`, by a plain scan of the bytes. The names split (a
/// path's segments, a connection's ends) are a few bytes each, and the general searcher's setup
/// cost more than the scan: 3 % of the 10⁶ chain's check, split at every end of every
/// connection.
pub fn split_once_ascii(s: &str, c: u8) -> Option<(&str, &str)> {
    debug_assert!(c.is_ascii());
    // An ASCII byte is a character of its own, so `i` and `i + 1` are boundaries.
    let i = s.bytes().position(|b| b == c)?;
    Some((&s[..i], &s[i + 1..]))
}

/// `s.split(c)` for an ASCII `c`, as [`split_once_ascii`] scans.
pub fn split_ascii(s: &str, c: u8) -> impl Iterator<Item = &str> {
    let mut rest = Some(s);
    std::iter::from_fn(move || {
        let s = rest?;
        Some(match split_once_ascii(s, c) {
            Some((first, after)) => {
                rest = Some(after);
                first
            }
            None => {
                rest = None;
                s
            }
        })
    })
}

/// What a path with indices, or one not read from a source as written, keeps aside.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct PathExtra {
    /// Where each segment starts in its file.
    starts: Box<[u32]>,
    /// None when no segment has an index; otherwise one entry per segment.
    indices: Option<Box<[Option<Index>]>>,
}

impl PartialEq for Path {
    fn eq(&self, other: &Path) -> bool {
        self.names == other.names
            && self.extra.as_ref().and_then(|x| x.indices.as_ref())
                == other.extra.as_ref().and_then(|x| x.indices.as_ref())
    }
}

/// An index into an array of instances.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Index {
    /// `t[3]`, `t[i + 1]`
    One(Expr),
    /// `t[*]`: every element
    All,
    /// `t[2..5]`: the elements from 2 to 5, both included
    Range(Expr, Expr),
}

impl Path {
    /// A path of plain names, without indices.
    pub fn plain(segments: &[Ident], span: Span) -> Path {
        Path::new(segments, None, span)
    }

    /// A path of names without indices as written, one after another with a dot between
    /// (`text` is `h0_1.p2`, from `span.start`): the text is its names. A parser's path that
    /// was made of its segments would be this one.
    pub fn written(text: &str, span: Span) -> Path {
        debug_assert_eq!(span.end - span.start, text.len() as u32);
        Path {
            names: Name::from(text),
            extra: None,
            span,
        }
    }

    /// A path of `segments` with, when some segment has one, an index for each (`None` where
    /// a segment has none).
    pub fn new(segments: &[Ident], indices: Option<Box<[Option<Index>]>>, span: Span) -> Path {
        let mut names = Name::default();
        let mut contiguous = true;
        let mut at = span.start;
        for (i, s) in segments.iter().enumerate() {
            if i > 0 {
                names.push('.');
                at += 1;
            }
            names.push_str(&s.name);
            contiguous &= s.span.file == span.file && s.span.start == at;
            at += s.name.len() as u32;
            contiguous &= s.span.end == at;
        }
        let extra = (!contiguous || indices.is_some()).then(|| {
            Box::new(PathExtra {
                starts: segments.iter().map(|s| s.span.start).collect(),
                indices,
            })
        });
        Path { names, extra, span }
    }

    /// Whether it can be kept as its names and start in a connection written at `span`
    /// (joined with the connection's other ends by `=`): no index, its segments one after
    /// another, in the connection's file.
    pub(crate) fn joinable(&self, span: Span) -> bool {
        self.extra.is_none()
            && self.span.file == span.file
            && self.span.end == self.span.start + self.names.len() as u32
            && !self.names.contains('=')
    }

    /// The number of segments.
    pub fn len(&self) -> usize {
        if self.names.is_empty() {
            return 0;
        }
        1 + self.names.bytes().filter(|&c| c == b'.').count()
    }

    /// Whether the path has no segment (only a path made up in a recovery from an error).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The segments' names joined by dots, without indices: `t.p1` for `t[i + 1].p1`.
    pub fn names(&self) -> &str {
        &self.names
    }

    /// The segments' names, each with where it is written (borrowed: no name is copied).
    pub fn parts(&self) -> impl Iterator<Item = (&str, Span)> + '_ {
        let n = self.len();
        let mut from = self.span.start;
        split_ascii(&self.names, b'.')
            .take(n)
            .enumerate()
            .map(move |(i, name)| {
                let start = match &self.extra {
                    Some(x) => x.starts.get(i).copied().unwrap_or(from),
                    None => from,
                };
                from = start + name.len() as u32 + 1;
                let span = Span {
                    file: self.span.file,
                    start,
                    end: start + name.len() as u32,
                };
                (name, span)
            })
    }

    /// The segments, each with its name and where it is written.
    pub fn segments(&self) -> impl Iterator<Item = Ident> + '_ {
        self.parts().map(|(name, span)| Ident {
            name: Name::from(name),
            span,
        })
    }

    /// Segment `i` (`None` past the last).
    pub fn segment(&self, i: usize) -> Option<Ident> {
        self.segments().nth(i)
    }

    /// The first segment's name (empty for a path without segments).
    pub fn first_name(&self) -> &str {
        split_once_ascii(&self.names, b'.').map_or(&self.names, |(first, _)| first)
    }

    /// The last segment's name (empty for a path without segments).
    pub fn last_name(&self) -> &str {
        self.names.rsplit('.').next().unwrap_or("")
    }

    /// The index written on segment `i`, if any.
    pub fn index(&self, i: usize) -> Option<&Index> {
        self.extra
            .as_ref()?
            .indices
            .as_ref()?
            .get(i)
            .and_then(Option::as_ref)
    }

    /// Whether some segment has an index.
    pub fn has_indices(&self) -> bool {
        self.extra.as_ref().is_some_and(|x| x.indices.is_some())
    }

    /// The path as written, segments joined by dots, indices included.
    pub fn dotted(&self) -> String {
        if !self.has_indices() {
            return self.names.to_string();
        }
        let mut out = String::new();
        for (i, name) in self.names.split('.').enumerate() {
            if i > 0 {
                out.push('.');
            }
            out.push_str(name);
            match self.index(i) {
                None => {}
                Some(Index::All) => out.push_str("[*]"),
                Some(Index::One(e)) => {
                    out.push('[');
                    out.push_str(&crate::print::print_expr(e));
                    out.push(']');
                }
                Some(Index::Range(a, b)) => {
                    out.push('[');
                    out.push_str(&crate::print::print_expr(a));
                    out.push_str("..");
                    out.push_str(&crate::print::print_expr(b));
                    out.push(']');
                }
            }
        }
        out
    }
}

/// `use hydraulics.*;` or `use hydraulics.ResH;`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UseDecl {
    pub docs: Vec<String>,
    pub path: Path,
    pub glob: bool,
    pub span: Span,
}

/// `use "transmission_dynamic.spec";`: loads another file (relative to this one's folder), so
/// that its classes and schemes are found as a library's are: a scheme of another file can be
/// extended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UseFile {
    pub docs: Vec<String>,
    /// The path as written, unescaped.
    pub path: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassDecl {
    pub docs: Vec<String>,
    pub name: Ident,
    pub extends: Vec<Path>,
    pub members: Vec<Member>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Member {
    pub docs: Vec<String>,
    pub kind: MemberKind,
    pub span: Span,
}

/// The kinds of declared variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum DeclKind {
    Param,
    Pole,
    Var,
    Input,
    State,
}

impl DeclKind {
    pub fn keyword(self) -> &'static str {
        match self {
            DeclKind::Param => "param",
            DeclKind::Pole => "pole",
            DeclKind::Var => "var",
            DeclKind::Input => "input",
            DeclKind::State => "state",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum MemberKind {
    /// `param`, `pole`, `var`, `input` or `state`, with an optional unit and value.
    Decl(Decl),
    /// `der x = expr;`
    Der { name: Ident, rhs: Expr },
    /// `limit x in [lo, hi];`
    Limit { name: Ident, lo: Expr, hi: Expr },
    /// `split p1e: Pa = p1 start 1e5;`
    Split {
        name: Ident,
        unit: Option<Unit>,
        partner: Ident,
        start: Option<Expr>,
    },
    /// `mode open = false { on cond; off cond; }`
    Mode {
        name: Ident,
        initial: bool,
        on: Expr,
        off: Expr,
    },
    /// `rel (outs) from (ins) { ... }`
    Rel(RelDecl),
    /// `lhs = rhs;`
    Equation { lhs: Expr, rhs: Expr },
    /// `port a = (p1, flow Q1);`
    Port(PortDecl),
    /// `t1: TubeG(l = len / 2);`: an instance inside a composite class.
    Instance(InstanceDecl),
    /// `connect pin = t1.p1;`
    Connect(ConnectDecl),
    /// `for i in 1..19 { ... }`
    For(ForDecl),
    /// `t[5](l = 0.7);`
    Modify(ModifyDecl),
}

/// `port a = (p1, flow Q1);` or `port a = t1.a;`: a named group of poles, connected in one
/// line, member by member.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PortDecl {
    pub name: Ident,
    pub members: Vec<PortMember>,
    /// Written as a parenthesised list (otherwise one member, which names another port).
    pub list: bool,
}

/// One member of a port: a pole, or a port whose members are taken in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PortMember {
    pub path: Path,
    /// `flow Q1` (positive into the component) or `flow -Q2` (positive out of it).
    pub flow: Option<FlowSign>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum FlowSign {
    /// `flow Q`: positive into the component.
    In,
    /// `flow -Q`: positive out of the component.
    Out,
}

/// `for i in 1..19 { connect t[i].b = t[i+1].a; }`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForDecl {
    pub docs: Vec<String>,
    pub var: Ident,
    pub from: Expr,
    pub to: Expr,
    pub body: Vec<ForItem>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ForItem {
    Connect(ConnectDecl),
    Modify(ModifyDecl),
    For(ForDecl),
}

/// `t[5](l = 0.7);`: arguments for an instance declared elsewhere (an element of an array, an
/// instance of a base scheme, an instance inside a subsystem).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModifyDecl {
    pub docs: Vec<String>,
    pub target: Path,
    pub args: Vec<NamedArg>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decl {
    /// `shared param rho = 870;`: every instance inside that has a parameter of this name and
    /// does not set it reads this one.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub shared: bool,
    pub kind: DeclKind,
    pub name: Ident,
    pub unit: Option<Unit>,
    pub value: Option<Expr>,
}

/// A variable as a `record`, `plot` or `summary` shows it: `pv.p1 in MPa`, `max pv.p1`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shown {
    pub path: Path,
    /// The unit it is shown in, when not its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<Unit>,
    /// A summary of its transient (`max`, `final`, ...): in `summary`, and in a plot of the
    /// summaries against a sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stat: Option<Stat>,
}

pub use multipole_runtime::process::Stat;

/// A unit as written, kept as canonical text without spaces (`Pa*s/m3`).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Unit {
    pub text: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RelDecl {
    pub outputs: Vec<Ident>,
    pub inputs: Vec<Ident>,
    pub body: Block,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Block {
    pub stmts: Vec<Stmt>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stmt {
    pub kind: StmtKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum StmtKind {
    Let {
        name: Ident,
        value: Expr,
    },
    Assign {
        name: Ident,
        value: Expr,
    },
    If {
        cond: Expr,
        then: Block,
        otherwise: Option<Box<Else>>,
    },
    Repeat {
        count: u32,
        body: Block,
    },
    Break,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Else {
    If(Stmt),
    Block(Block),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

pub use multipole_runtime::ops::{BinaryOp, UnaryOp};

/// Precedence of unary minus and `!`: below `^` (so `-x^2` is `-(x^2)`), above `*`.
pub const UNARY_PRECEDENCE: u8 = 7;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ExprKind {
    /// A number, with the text it was written as (printing keeps it), and the unit written
    /// after it in brackets (`1.5e-9 [m3/(s*Pa)]`), if any.
    Number {
        value: f64,
        text: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        unit: Option<Box<Unit>>,
    },
    Bool(bool),
    /// A name (`p1`) or a dotted name (`pv.Q1`).
    Path(Path),
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    Unary {
        op: UnaryOp,
        operand: Box<Expr>,
    },
    Binary {
        op: BinaryOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    If {
        cond: Box<Expr>,
        then: Box<Expr>,
        otherwise: Box<Expr>,
    },
    /// `[a, b, c]`, for table arguments.
    List(Vec<Expr>),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SchemeDecl {
    pub docs: Vec<String>,
    pub name: Ident,
    /// `scheme B extends A { ... }`
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Path>,
    pub items: SchemeItems,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
///
/// The rarer and larger items are boxed, so that a scheme of a million connections keeps each
/// in 16 bytes and its box; the plain instances and connections that a large scheme is made of
/// are kept without a box ([`SchemeItems`]).
pub enum SchemeItem {
    Use(Box<UseDecl>),
    /// `param temp: degC = 40;`: a parameter of the scheme, which instance arguments may read.
    Param(Box<Member>),
    Instance(Box<InstanceDecl>),
    Connect(Box<ConnectDecl>),
    Process(Box<ProcessBlock>),
    For(Box<ForDecl>),
    Modify(Box<ModifyDecl>),
}

/// `md: MD(n = 1500);`
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InstanceDecl {
    pub docs: Docs,
    pub name: Ident,
    pub class: Path,
    /// `t: TubeG[20];`: an array of instances `t[1]` ... `t[20]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<Box<Expr>>,
    /// One pointer, not three: a large scheme's millions of instances mostly have none, and
    /// with it a declaration is 128 bytes, not 144 (a 160-byte allocation).
    pub args: thin_vec::ThinVec<NamedArg>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NamedArg {
    pub name: Ident,
    pub value: Expr,
    pub span: Span,
}

/// `connect a.p2 = b.p1;` (two or more ends, all bound together).
///
/// A large scheme has millions, nearly all of two or three plain ends (`a.p2 = b.p1`, no index,
/// each written without space). Those keep their names in one string, inline when short, and
/// where each starts: 64 bytes and no allocation of their own for two (against 128 for two
/// [`Path`]s), 64 and the string for three (against 144 for three paths). The ends are read
/// through [`ConnectDecl::ends`], as paths either way. Compared, printed and serialised as the
/// paths they stand for.
#[derive(Clone, Serialize, Deserialize)]
#[serde(from = "ConnectText", into = "ConnectText")]
pub struct ConnectDecl {
    pub docs: Docs,
    ends: Ends,
    pub span: Span,
}

#[derive(Clone)]
enum Ends {
    /// Two or three plain paths in the connection's file: their names joined by `=` (which no
    /// name has), and where each starts (the third [`NO_THIRD`] for two).
    Joined { names: Name, starts: [u32; 3] },
    /// Any other: exactly as many paths as written.
    Many(Box<[Path]>),
}

/// The third start of two joined ends: no end starts there (it would end past the largest
/// offset).
const NO_THIRD: u32 = u32::MAX;

/// The ends of a [`ConnectDecl`], as paths: made for a compact pair, borrowed otherwise.
#[derive(Debug)]
pub enum ConnectEnds<'a> {
    Made(smallvec::SmallVec<[Path; 3]>),
    Many(&'a [Path]),
}

impl std::ops::Deref for ConnectEnds<'_> {
    type Target = [Path];

    fn deref(&self) -> &[Path] {
        match self {
            ConnectEnds::Made(made) => made,
            ConnectEnds::Many(many) => many,
        }
    }
}

impl ConnectDecl {
    /// A connection of `ends` (two or more), kept compact where it can be.
    pub fn new(docs: Docs, ends: smallvec::SmallVec<[Path; 2]>, span: Span) -> ConnectDecl {
        let plain = |p: &Path| p.joinable(span);
        let ends = match &ends[..] {
            [a, b] if plain(a) && plain(b) => Ends::Joined {
                names: joined([&a.names, &b.names]),
                starts: [a.span.start, b.span.start, NO_THIRD],
            },
            [a, b, c] if plain(a) && plain(b) && plain(c) => Ends::Joined {
                names: joined([&a.names, &b.names, &c.names]),
                starts: [a.span.start, b.span.start, c.span.start],
            },
            _ => Ends::Many(ends.into_vec().into_boxed_slice()),
        };
        ConnectDecl { docs, ends, span }
    }

    /// The ends, in the order written.
    pub fn ends(&self) -> ConnectEnds<'_> {
        match &self.ends {
            Ends::Many(many) => ConnectEnds::Many(many),
            Ends::Joined { .. } => ConnectEnds::Made(
                self.joined()
                    .map(|(names, span)| Path {
                        names: Name::from(names),
                        extra: None,
                        span,
                    })
                    .collect(),
            ),
        }
    }

    /// The joined ends, when they are.
    fn joint(&self) -> Option<items::Joint<'_>> {
        match &self.ends {
            Ends::Joined { names, starts } => Some(items::Joint {
                names,
                starts: *starts,
                span: self.span,
            }),
            Ends::Many(_) => None,
        }
    }

    /// The names and places of joined ends (none for others).
    fn joined(&self) -> impl Iterator<Item = (&str, Span)> + '_ {
        self.joint().into_iter().flat_map(items::Joint::each)
    }

    /// The two ends' names and places, borrowed, when the connection is of two plain paths in
    /// its own file (what a large scheme's connections nearly all are).
    pub fn plain_pair(&self) -> Option<[(&str, Span); 2]> {
        self.joint()?.pair()
    }

    /// The ends' names and places, borrowed, when every end is a plain path (no index, its
    /// segments one after another): a pair as [`ConnectDecl::plain_pair`] gives it, or each of
    /// more ends (`connect r0.p2 = v0.p = r1.p1;`).
    pub fn plain_ends(&self) -> Option<smallvec::SmallVec<[(&str, Span); 3]>> {
        let Ends::Many(many) = &self.ends else {
            return Some(self.joined().collect());
        };
        many.iter()
            .map(|p| p.extra.is_none().then_some((p.names(), p.span)))
            .collect()
    }

    /// The number of ends.
    pub fn len(&self) -> usize {
        match &self.ends {
            Ends::Joined { starts, .. } => 2 + usize::from(starts[2] != NO_THIRD),
            Ends::Many(many) => many.len(),
        }
    }

    /// Whether it has no end (never, as parsed).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// `a=b` or `a=b=c`, made inline where it fits, or at once in a string of its length, without
/// growing a string piece by piece (a large scheme has millions).
#[inline]
fn joined<const N: usize>(parts: [&str; N]) -> Name {
    const INLINE: usize = std::mem::size_of::<Name>();
    let n = parts.iter().map(|p| p.len() + 1).sum::<usize>() - 1;
    if n <= INLINE {
        let mut buf = [0u8; INLINE];
        let mut at = 0;
        for (i, p) in parts.iter().enumerate() {
            if i > 0 {
                buf[at] = b'=';
                at += 1;
            }
            buf[at..at + p.len()].copy_from_slice(p.as_bytes());
            at += p.len();
        }
        if let Ok(text) = std::str::from_utf8(&buf[..n]) {
            return Name::from(text);
        }
    }
    let mut names = Name::with_capacity(n);
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            names.push('=');
        }
        names.push_str(p);
    }
    names
}

impl PartialEq for ConnectDecl {
    fn eq(&self, other: &ConnectDecl) -> bool {
        self.docs == other.docs && *self.ends() == *other.ends()
    }
}

impl std::fmt::Debug for ConnectDecl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConnectDecl")
            .field("docs", &self.docs)
            .field("ends", &&*self.ends())
            .field("span", &self.span)
            .finish()
    }
}

/// A [`ConnectDecl`] as serialised: its docs, its ends and its span.
#[derive(Serialize, Deserialize)]
#[serde(rename = "ConnectDecl")]
struct ConnectText {
    docs: Docs,
    ends: Vec<Path>,
    span: Span,
}

impl From<ConnectText> for ConnectDecl {
    fn from(t: ConnectText) -> ConnectDecl {
        ConnectDecl::new(t.docs, t.ends.into(), t.span)
    }
}

impl From<ConnectDecl> for ConnectText {
    fn from(c: ConnectDecl) -> ConnectText {
        let ends = c.ends().to_vec();
        ConnectText {
            docs: c.docs,
            ends,
            span: c.span,
        }
    }
}

/// Doc comments where few declarations have any: one word, boxed when there are some
/// ([`multipole_runtime::lines::Lines`]). Read, printed and serialised as the list of lines.
pub type Docs = multipole_runtime::lines::Lines;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ProcessKind {
    Static,
    Dynamic,
}

impl ProcessKind {
    pub fn keyword(self) -> &'static str {
        match self {
            ProcessKind::Static => "static",
            ProcessKind::Dynamic => "dynamic",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProcessBlock {
    pub docs: Vec<String>,
    pub kind: ProcessKind,
    /// `dynamic extends { ... }` in a derived scheme: amends the base scheme's process instead
    /// of replacing it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub amend: bool,
    pub items: Vec<ProcessItem>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProcessItem {
    pub docs: Vec<String>,
    pub kind: ProcessItemKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ProcessItemKind {
    /// `sweep acr.M2 from 0 to 1200 points 121;` or `sweep md.n over [1000, 1500];`
    Sweep { target: Path, range: SweepRange },
    /// `iterate max 100 adjust 0.8 abs 1e-9 rel 1e-9 method newton;`
    Iterate(Vec<IterSetting>),
    /// `record a.x, b.y every 1e-3;`
    Record {
        vars: Vec<Shown>,
        rate: Option<RecordRate>,
    },
    /// `summary max a.p, final b.Q in l/min;`
    Summary(Vec<Shown>),
    /// `sample lhs points 100 seed 1 { a.x in [1, 2]; }`
    Sample {
        method: Ident,
        points: u32,
        seed: u32,
        vars: Vec<SampleVar>,
    },
    /// `surface "title" z against time, x;`: `z` over time and the sweep of `x`.
    Surface {
        title: String,
        z: Shown,
        time: Shown,
        x: Shown,
    },
    /// `plot "title" a.x, b.y against c.z;`
    Plot {
        title: String,
        ys: Vec<Shown>,
        x: Shown,
    },
    /// `method rk4;`
    Method(Ident),
    /// `step 1e-6;`
    Step(Expr),
    /// `until 3;`
    Until(Expr),
    /// `init steady;`
    Init(Ident),
    /// `tolerance rel 1e-6 abs 1e-9;`: the adaptive methods' tolerances (the settings are
    /// `Rel` and `Abs`).
    Tolerance(Vec<IterSetting>),
    /// `input acr.M2 = pulse(base = 100, height = 200, ...);`
    Input {
        target: Path,
        source: Ident,
        args: Vec<NamedArg>,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SweepRange {
    Points {
        from: Expr,
        to: Expr,
        points: u32,
    },
    List(Vec<Expr>),
    /// `random normal(mean, sd) points 1000 seed 7`.
    Random {
        dist: Ident,
        a: Expr,
        b: Expr,
        points: u32,
        seed: u32,
    },
}

/// `a.x in [1, 2];` in a `sample` block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleVar {
    pub target: Path,
    pub lo: Expr,
    pub hi: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterSetting {
    pub kind: IterSettingKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum IterSettingKind {
    Max(u32),
    Adjust(Expr),
    Abs(Expr),
    Rel(Expr),
    Method(Ident),
}

impl IterSettingKind {
    pub fn keyword(&self) -> &'static str {
        match self {
            IterSettingKind::Max(_) => "max",
            IterSettingKind::Adjust(_) => "adjust",
            IterSettingKind::Abs(_) => "abs",
            IterSettingKind::Rel(_) => "rel",
            IterSettingKind::Method(_) => "method",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum RecordRate {
    Every(Expr),
    Each(u32),
}

// A large scheme is mostly connections and instances: keep their items small (as rustc's AST
// does with `static_assert_size!`; `docs/architecture.md`).
#[cfg(target_pointer_width = "64")]
const _: () = {
    assert!(std::mem::size_of::<SchemeItem>() <= 16);
    // Five to eight words take one 64-byte block of the allocator alike.
    assert!(std::mem::size_of::<ConnectDecl>() <= 64);
    assert!(std::mem::size_of::<InstanceDecl>() <= 128);
    assert!(std::mem::size_of::<Docs>() <= 8);
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FileId;

    /// The plain scans split as `str::split` and `str::split_once` do, on every shape of
    /// separators and on characters of more than one byte.
    #[test]
    fn the_plain_scans_split_as_the_standard_ones() {
        for s in [
            "", ".", "..", "a", "a.b", "a..b", "a.", ".a", "t[3].p1", "é.ü.ß", "ü", "=", "a=b=c",
        ] {
            for c in [b'.', b'='] {
                let ch = c as char;
                let ours: Vec<&str> = split_ascii(s, c).collect();
                let theirs: Vec<&str> = s.split(ch).collect();
                assert_eq!(ours, theirs, "{s:?} by {ch:?}");
                assert_eq!(split_once_ascii(s, c), s.split_once(ch), "{s:?} by {ch:?}");
            }
        }
    }

    /// A connection's ends and docs, from both parsers: two ends inline, more kept exactly, the
    /// docs as written, printed as their lines.
    #[test]
    fn a_connections_ends_and_docs_are_as_written() {
        let src = "scheme S {\n    /// joins\n    ///\n    /// three\n    connect a.p = b.p = c.p;\n    connect a.q = b.q;\n}\n";
        let fast = crate::fast::parse(FileId(0), src).expect("the fast parser takes it");
        let (pest, diags) = crate::parse::parse_with_pest(FileId(0), src);
        assert!(diags.is_empty(), "{diags:?}");
        for tree in [fast, pest.expect("pest parses it")] {
            let Some(Item::Scheme(s)) = tree.items.into_iter().next() else {
                panic!("a scheme first");
            };
            let connects: Vec<ConnectDecl> = s
                .items
                .into_full()
                .filter_map(|i| match i {
                    SchemeItem::Connect(c) => Some(*c),
                    _ => None,
                })
                .collect();
            assert_eq!(connects.len(), 2);
            let (three, two) = (&connects[0], &connects[1]);
            assert_eq!(&*three.docs, ["joins", "", "three"]);
            assert_eq!(format!("{:?}", three.docs), r#"["joins", "", "three"]"#);
            assert!(two.docs.is_empty());
            assert_eq!(format!("{:?}", two.docs), "[]");
            let names = |c: &ConnectDecl| c.ends().iter().map(Path::dotted).collect::<Vec<_>>();
            assert_eq!(names(three), ["a.p", "b.p", "c.p"]);
            assert!(matches!(three.ends, Ends::Joined { .. }));
            assert_eq!(three.len(), 3);
            assert!(three.plain_pair().is_none());
            let plain = three.plain_ends().expect("three plain ends");
            fn at((name, span): (&str, Span), src: &str) -> String {
                assert_eq!(&src[span.start as usize..span.end as usize], name);
                name.to_string()
            }
            let plain: Vec<String> = plain.into_iter().map(|e| at(e, src)).collect();
            assert_eq!(plain, ["a.p", "b.p", "c.p"]);
            assert_eq!(names(two), ["a.q", "b.q"]);
            assert!(matches!(two.ends, Ends::Joined { .. }));
            assert_eq!(two.len(), 2);
            let pair = two.plain_pair().expect("a plain pair");
            assert_eq!(pair.map(|e| at(e, src)), ["a.q", "b.q"]);
        }
    }

    /// Every path of `src`'s scheme (its connections' ends), from both parsers.
    fn ends(src: &str) -> Vec<Vec<Path>> {
        let fast = crate::fast::parse(FileId(0), src).expect("the fast parser takes it");
        let (pest, diags) = crate::parse::parse_with_pest(FileId(0), src);
        assert!(diags.is_empty(), "{diags:?}");
        [fast, pest.expect("pest parses it")]
            .into_iter()
            .map(|tree| {
                let Some(Item::Scheme(s)) = tree.items.into_iter().next() else {
                    panic!("a scheme first");
                };
                s.items
                    .into_full()
                    .flat_map(|i| match i {
                        SchemeItem::Connect(c) => c.ends().to_vec(),
                        _ => Vec::new(),
                    })
                    .collect()
            })
            .collect()
    }

    /// A path's segments name the text they are read from, with or without indices, and the
    /// count, the names and the printed form follow the text.
    #[test]
    fn a_paths_segments_are_where_they_are_written() {
        let src =
            "scheme S {\n    connect t[i + 1].p1 = a.b;\n    connect line.t[*].q = x.y.z;\n}\n";
        for paths in ends(src) {
            let written: Vec<(&str, Vec<&str>, usize)> = vec![
                ("t[i + 1].p1", vec!["t", "p1"], 1),
                ("a.b", vec!["a", "b"], 0),
                ("line.t[*].q", vec!["line", "t", "q"], 1),
                ("x.y.z", vec!["x", "y", "z"], 0),
            ];
            assert_eq!(paths.len(), written.len());
            for (p, (text, names, indexed)) in paths.iter().zip(written) {
                assert_eq!(&src[p.span.start as usize..p.span.end as usize], text);
                assert_eq!(p.len(), names.len());
                assert_eq!(p.names(), names.join("."));
                assert_eq!(p.dotted(), text);
                assert_eq!(p.first_name(), names[0]);
                assert_eq!(p.last_name(), *names.last().unwrap());
                assert_eq!(p.has_indices(), indexed > 0);
                let segs: Vec<Ident> = p.segments().collect();
                assert_eq!(segs.len(), names.len());
                for (s, name) in segs.iter().zip(&names) {
                    assert_eq!(s.name, *name);
                    assert_eq!(&src[s.span.start as usize..s.span.end as usize], *name);
                }
                assert_eq!(
                    p.segment(names.len() - 1).map(|s| s.name),
                    Some(Name::from(*names.last().unwrap()))
                );
                assert!(p.segment(names.len()).is_none());
            }
        }
    }

    /// Paths compare by names and indices, not by where they are written.
    #[test]
    fn paths_equal_by_names_and_indices() {
        let span = |start: usize, end: usize| Span::new(FileId(0), start, end);
        let at = |start: usize, name: &str| Ident {
            name: name.into(),
            span: span(start, start + name.len()),
        };
        let a = Path::plain(&[at(0, "v"), at(2, "p")], span(0, 3));
        let b = Path::plain(&[at(10, "v"), at(20, "p")], span(10, 21));
        assert_eq!(a, b);
        assert_eq!(b.segment(1).map(|s| s.span.start), Some(20));
        let indexed = Path::new(
            &[at(0, "v"), at(2, "p")],
            Some(vec![Some(Index::All), None].into()),
            a.span,
        );
        assert_ne!(a, indexed);
        assert_ne!(a, Path::plain(&[at(0, "v"), at(2, "q")], a.span));
    }
}
