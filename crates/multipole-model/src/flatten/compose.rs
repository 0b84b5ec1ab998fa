//! Composition while a scheme is flattened: namespaces (the scheme, and each instance of a
//! composite class), arrays of instances, `for` loops, modifications, paths through the
//! hierarchy, ports and flow nodes.
//!
//! A namespace's body is expanded in four steps: its instances are named (array sizes are
//! evaluated from the parameters, which are known by then); its loops are unrolled into
//! concrete connections and modifications; its instances are placed, each with its arguments
//! and the modifications that name it (an outer namespace's after an inner one's, so the outer
//! wins), and each composite instance's body is expanded in turn; then its connections are
//! resolved, because they may name members of any instance placed inside it.

use std::borrow::Cow;
use std::collections::HashMap;
use std::rc::Rc;

use fnv::FnvHashMap;
use smallvec::SmallVec;

use multipole_syntax::ast::{self, FlowSign, Index};
use multipole_syntax::{Code, Diagnostic, FileId, Span};
use petgraph::unionfind::UnionFind;

use super::Flattener;
use super::instances::{Array, At, Element};
use crate::classes::Template;
use crate::eval;
use crate::flat::*;
use crate::lower::{Lowerer, Names, Scopes, did_you_mean};
use crate::units;
use crate::units::check::{Checker, KnownUnits, U};

/// The largest array, and the most iterations of one `for` loop: a typo such as `Tube[1e9]`
/// must not exhaust the memory.
pub(super) const MAX_ELEMENTS: f64 = 2e6;

/// The most instances a scheme may make, however arrays and loops nest (arrays of subsystems
/// holding arrays, loops in loops): five times the 10⁶-volume chain's 2,000,003 and more than
/// the 1,000 x 1,000 mesh's 3,000,002, while a mistake such as two nested loops of 10⁴ stops
/// at a few gigabytes.
pub(super) const MAX_INSTANCES: usize = 5_000_000;

/// The most levels of composition: an instance of a scheme is at level 1, an instance inside
/// it at level 2. Engineering models nest a few levels; a chain of classes each holding the
/// next, thousands deep, would make names as long as the chain for every instance (memory that
/// grows with the square of the depth) and recurse as deep in the flattener.
pub(super) const MAX_DEPTH: u32 = 100;

/// The most items a scheme's loops may unroll in all: a mesh written as loops unrolls about
/// four connections a volume.
pub(super) const MAX_UNROLLED: usize = 10_000_000;

/// What a namespace's own names are: the scheme's parameters, or an instance's members.
#[derive(Clone, Copy)]
pub(super) enum Own<'a> {
    Scheme,
    Class(&'a Template, u32),
}

/// A namespace: where its names live and what it shares with the instances inside.
#[derive(Clone)]
pub(super) struct Ns<'a> {
    /// `""` for the scheme, `"line."` inside instance `line`.
    pub prefix: String,
    pub own: Own<'a>,
    /// `shared` parameters visible here, by name (the innermost declaration of a name).
    pub shared: Rc<HashMap<String, VarId>>,
    /// 0 for the scheme, one more per level of composition.
    pub depth: u32,
    /// The composite instance this namespace is (none for the scheme), for messages.
    pub instance: Option<InstanceId>,
}

impl Ns<'_> {
    /// How messages name the namespace: "this scheme", "class `Line`" (one message for every
    /// instance of the class).
    fn what(&self, fl: &Flattener<'_>) -> String {
        match self.instance {
            None => "this scheme".to_string(),
            Some(i) => format!("class `{}`", fl.model.instances[i.0 as usize].class),
        }
    }
}

/// A declaration borrowed from where it is written, or owned: the items of the scheme flattened
/// last are taken out of the library ([`super::flatten_taking`]), so that each is freed once it
/// is placed or connected (a large scheme's declarations are most of its syntax tree).
///
/// A plain instance or connection of the scheme is read where its names are kept
/// ([`ast::SchemeItems`]), with nothing of its own to free.
pub(super) enum Held<'d, T> {
    Ref(&'d T),
    Own(Box<T>),
    Plain(&'d ast::PlainNames, ast::Plain),
}

impl<'d, T> Held<'d, T> {
    /// The declaration held, or the plain item's names and place.
    fn view(&self) -> Result<&T, (&'d ast::PlainNames, ast::Plain)> {
        match self {
            Held::Ref(t) => Ok(t),
            Held::Own(t) => Ok(t),
            Held::Plain(names, p) => Err((names, *p)),
        }
    }
}

impl Held<'_, ast::InstanceDecl> {
    /// The instance's name as written.
    #[inline]
    pub(super) fn name(&self) -> &str {
        match self.view() {
            Ok(d) => &d.name.name,
            Err((names, p)) => names.instance_name(p),
        }
    }

    /// Whether its name is `name` (compared as bytes: the test of every end of a scheme's
    /// connections against the children named last).
    #[inline]
    pub(super) fn is_named(&self, name: &str) -> bool {
        match self.view() {
            Ok(d) => d.name.name == name,
            Err((names, p)) => {
                let (mine, name) = (names.instance_name_bytes(p), name.as_bytes());
                // Names of a scheme mostly differ in their first byte or their length.
                mine.len() == name.len() && mine.first() == name.first() && mine == name
            }
        }
    }

    /// Where its name is written.
    pub(super) fn name_span(&self) -> Span {
        match self.view() {
            Ok(d) => d.name.span,
            Err((names, p)) => names.instance(p).name_span,
        }
    }

    /// Its array's size, if it is an array (a plain instance is none).
    pub(super) fn size(&self) -> Option<&ast::Expr> {
        self.view().ok().and_then(|d| d.size.as_deref())
    }

    /// The declaration: borrowed, or made for a plain instance.
    pub(super) fn decl(&self) -> Cow<'_, ast::InstanceDecl> {
        match self.view() {
            Ok(d) => Cow::Borrowed(d),
            Err((names, p)) => Cow::Owned(names.instance(p).to_decl()),
        }
    }
}

impl Held<'_, ast::ConnectDecl> {
    /// The number of ends.
    pub(super) fn len(&self) -> usize {
        match self.view() {
            Ok(c) => c.len(),
            Err((names, p)) => names.connect_len(p),
        }
    }

    /// The file the connection is written in.
    pub(super) fn file(&self) -> FileId {
        match self.view() {
            Ok(c) => c.span.file,
            Err((names, _)) => names.file(),
        }
    }

    /// The two ends' names and places, when it has two plain ends
    /// ([`ast::ConnectDecl::plain_pair`]).
    pub(super) fn plain_pair(&self) -> Option<[(&str, Span); 2]> {
        match self.view() {
            Ok(c) => c.plain_pair(),
            Err((names, p)) => names.connect(p).plain_pair(),
        }
    }

    /// Every end's name and place, when every end is plain ([`ast::ConnectDecl::plain_ends`]).
    pub(super) fn plain_ends(&self) -> Option<SmallVec<[(&str, Span); 3]>> {
        match self.view() {
            Ok(c) => c.plain_ends(),
            Err((names, p)) => Some(names.connect(p).plain_ends()),
        }
    }

    /// The declaration: borrowed, or made for a plain connection.
    pub(super) fn decl(&self) -> Cow<'_, ast::ConnectDecl> {
        match self.view() {
            Ok(c) => Cow::Borrowed(c),
            Err((names, p)) => Cow::Owned(names.connect(p).to_decl()),
        }
    }
}

/// A connection, loop or modification of a namespace, borrowed from where it is written (the
/// scheme, or a class's template), or a connection taken out of the scheme flattened last.
pub(super) enum Wire<'d> {
    Connect(Held<'d, ast::ConnectDecl>),
    Modify(&'d ast::ModifyDecl),
    For(&'d ast::ForDecl),
}

impl<'d> From<&'d ast::ForItem> for Wire<'d> {
    fn from(item: &'d ast::ForItem) -> Wire<'d> {
        match item {
            ast::ForItem::Connect(c) => Wire::Connect(Held::Ref(c)),
            ast::ForItem::Modify(m) => Wire::Modify(m),
            ast::ForItem::For(f) => Wire::For(f),
        }
    }
}

/// The children a scheme's last connections named, each tried with the one declared after it
/// before the table of names: connections mostly name instances declared beside those named
/// just before, and at a million instances a look-up in the table is a miss of the cache or
/// two. Only a child that is not skipped is taken from here: a name declared twice is skipped
/// after its first, which is the one the table holds (and a skipped child's end would take the
/// general path anyway). Eight of them: a mesh's node and its two links name five instances
/// in their eight connections, four of them new; with four, one end in ten missed the table
/// of recent children (its child had been replaced the connection before), with eight none do.
#[derive(Default)]
struct Recent {
    at: [u32; 8],
    next: usize,
}

impl Recent {
    /// The child named `name` among those seen last and the one after each, the last seen
    /// first (which an end names most often). At most one child not skipped has a name, so the
    /// order changes only how soon it is found.
    fn find(&self, name: &str, children: &[ChildSpec<'_>], state: &[Child]) -> Option<u32> {
        let n = self.at.len();
        for back in 1..=n {
            let k = self.at[(self.next + n - back) % n];
            for j in [k, k + 1] {
                let found = children
                    .get(j as usize)
                    .is_some_and(|c| c.decl.is_named(name));
                if found && !matches!(state[j as usize], Child::Skipped) {
                    return Some(j);
                }
            }
        }
        None
    }

    fn saw(&mut self, i: u32) {
        if !self.at.contains(&i) {
            self.at[self.next] = i;
            self.next = (self.next + 1) % self.at.len();
        }
    }
}

/// A connection waiting for the instances it names to be placed (40 bytes: a large scheme has
/// millions).
pub(super) enum Pending<'d> {
    /// As written, with the variables of the loops it is inside (none outside loops: nothing is
    /// allocated for them).
    Decl(Held<'d, ast::ConnectDecl>, Option<Rc<Loops>>),
    /// Two ends `instance.member` of the scheme's own instances, found before they are placed:
    /// each the instance's place among the scheme's children, the member's id in its class,
    /// and where the end is written. The declaration is freed here, before the instances are
    /// placed: a large scheme's connections are most of its syntax tree (`docs/performance.md`).
    Pair(FileId, [PairEnd; 2]),
    /// Three or more such ends (`connect r0.p2 = v0.p = r1.p1;`), found as a pair's are.
    Ends(FileId, Box<[PairEnd]>),
}

/// An end of a [`Pending::Pair`] or [`Pending::Ends`], in the connection's file.
#[derive(Clone, Copy)]
pub(super) struct PairEnd {
    child: u32,
    local: u32,
    start: u32,
    end: u32,
}

/// The scheme's connections of plain ends, written at once where their bindings will be while
/// every connection before them was one too (at a million instances, a list of them waiting
/// for the instances, [`Pending::Pair`], was 320 MB written and read once). Each pair of ends
/// is a [`Binding`] whose ends hold the children's places, and its second end; what else it
/// needs once the instances are placed is here. A connection of more ends is written as the
/// bindings of each end with the next, and kept as one group: once placed, its ends are bound
/// as `bind_all` binds them (an end left out joins its neighbours). The first connection of
/// another kind ends the writing: those written become pending pairs and ends before it, so
/// that every connection is bound in the order written.
#[derive(Default)]
struct Written {
    direct: bool,
    rest: Vec<WrittenRest>,
    /// The connections of more than two ends: the first of their bindings, and how many.
    groups: Vec<(u32, u32)>,
}

/// What a written pair's binding does not hold: its ends' members, and where its first end
/// ends.
#[derive(Clone, Copy)]
struct WrittenRest {
    locals: [u32; 2],
    end: u32,
}

impl Written {
    /// The connections written, in order: each one's first binding and how many it has (one
    /// for a pair).
    fn connections(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let mut groups = self.groups.iter().peekable();
        let mut k = 0;
        std::iter::from_fn(move || {
            if k >= self.rest.len() {
                return None;
            }
            let m = match groups.peek() {
                Some(&&(first, m)) if first as usize == k => {
                    groups.next();
                    m as usize
                }
                _ => 1,
            };
            let first = k;
            k += m;
            Some((first, m))
        })
    }

    /// End `side` (0 or 1) of the written binding `k` (of `bindings`, with its `seconds`), as
    /// it was found.
    fn end(&self, bindings: &[Binding], seconds: &[Span], k: usize, side: usize) -> PairEnd {
        let (b, r) = (&bindings[k], &self.rest[k]);
        let (start, end) = match side {
            0 => (b.span.start, r.end),
            _ => (seconds[k].start, seconds[k].end),
        };
        PairEnd {
            child: [b.a, b.b][side].0,
            local: r.locals[side],
            start,
            end,
        }
    }
}

impl PairEnd {
    /// Where it is written, in `file`.
    fn at(self, file: FileId) -> Span {
        Span {
            file,
            start: self.start,
            end: self.end,
        }
    }
}

/// What the first step of [`Flattener::body`] made of each child.
#[derive(Clone, Copy)]
enum Child {
    /// A second instance of the name, or an array whose size is wrong: reported.
    Skipped,
    One,
    Array(u32),
}

/// An instance to place in a namespace, with its class resolved (none when it could not be:
/// already reported).
pub(super) struct ChildSpec<'d> {
    pub decl: Held<'d, ast::InstanceDecl>,
    pub class: Option<u32>,
}

/// The units of the names an instance argument reads: the scheme's parameters, or the
/// parameters of the composite class it is written in.
pub(super) struct ArgUnits<'a, 'b> {
    pub own: Own<'a>,
    pub scheme_params: &'b FnvHashMap<String, VarId>,
    pub model: &'b FlatModel,
}

impl KnownUnits for ArgUnits<'_, '_> {
    fn unit(&self, name: &str) -> Option<U> {
        match self.own {
            Own::Scheme => {
                let unit = self.model.var_unit(*self.scheme_params.get(name)?);
                Some(match unit.map(|u| crate::units::dimension(u)) {
                    Some(Ok(d)) => U::Known(d.into(), unit.cloned()),
                    _ => U::Unknown,
                })
            }
            Own::Class(t, _) => {
                let v = &t.vars[*t.by_name.get(name)? as usize];
                Some(match v.dim {
                    Some(d) => U::Known(d, v.unit.clone()),
                    None => U::Unknown,
                })
            }
        }
    }
}

impl<'a> Flattener<'a> {
    /// The units of an instance's arguments against its class's parameters: once for a
    /// declaration in the scheme, once per declaration inside a class (not per instance).
    fn check_arg_units(&mut self, ns: &Ns<'a>, decl: &ast::InstanceDecl, class: usize) {
        if decl.args.is_empty() {
            return;
        }
        if ns.instance.is_some()
            && !self
                .units_checked
                .insert((decl.span.file.0, decl.span.start))
        {
            return;
        }
        let Some(t) = &self.lib.templates[class] else {
            return;
        };
        let members = ArgUnits {
            own: ns.own,
            scheme_params: &self.scheme_params,
            model: &self.model,
        };
        let mut c = Checker::new(&members);
        for a in &decl.args {
            if matches!(a.value.kind, ast::ExprKind::Number { unit: None, .. }) {
                continue;
            }
            let Some(&id) = t.by_name.get(a.name.name.as_str()) else {
                continue;
            };
            let v = &t.vars[id as usize];
            let target = match v.dim {
                Some(d) => U::Known(d, v.unit.clone()),
                None => U::Unknown,
            };
            c.equation(
                "the parameter and its argument",
                (target, a.name.span),
                &a.value,
                a.span,
            );
        }
        self.diags.extend(c.diags);
    }
}

/// An instance argument lowered to the model's variables.
#[derive(Clone)]
pub(super) struct Arg {
    pub name: ast::Ident,
    pub value: Option<Expr>,
    pub span: Span,
}

/// A modification waiting for its instance.
struct Modification {
    depth: u32,
    order: usize,
    /// Shared by the targets of one written modification, and by the iterations of a loop
    /// whose arguments read no loop variable.
    args: Rc<[Arg]>,
    span: Span,
    used: bool,
}

/// The modifications waiting for their instances: an element of an array declared where the
/// modification is written (a loop's `t[i](R = 2)`, millions of them in a large scheme) by its
/// slot, any other instance by its full name. A map of the elements' names, a string and a
/// list each, cost a scheme of 2 × 10⁶ modified elements 750 MB and four times the flattening
/// time of the same values given as the array's arguments.
#[derive(Default)]
pub(super) struct Mods {
    by_name: FnvHashMap<String, Vec<Modification>>,
    /// For each slot, one more than the index in `of_slots` of its last modification (zero
    /// for none); empty until an element is modified.
    last: Vec<u32>,
    /// The elements' modifications, in the order recorded.
    of_slots: Vec<SlotMod>,
    /// How many were recorded: their order.
    count: usize,
}

/// A modification of the element in `slot`, with the index plus one in [`Mods::of_slots`] of
/// the one before it of the same slot (zero for none).
struct SlotMod {
    before: u32,
    slot: Element,
    m: Modification,
}

/// The order modifications apply in: an inner namespace's (deeper) first, then the text's.
type Order = (std::cmp::Reverse<u32>, usize);

/// Where a modification found for an instance is kept.
#[derive(Clone, Copy)]
enum Kept {
    /// Its index in its instance's list in [`Mods::by_name`].
    Named(usize),
    /// Its index in [`Mods::of_slots`].
    OfSlot(usize),
}

impl Mods {
    /// Records `args` for the instance `full`, or for the element in `slot` when there is one.
    fn add(
        &mut self,
        full: impl FnOnce() -> String,
        slot: Option<Element>,
        depth: u32,
        args: Rc<[Arg]>,
        span: Span,
    ) {
        let m = Modification {
            depth,
            order: self.count,
            args,
            span,
            used: false,
        };
        self.count += 1;
        match slot {
            Some(slot) => {
                let i = slot.index();
                if self.last.len() <= i {
                    self.last.resize(i + 1, 0);
                }
                let before = self.last[i];
                self.of_slots.push(SlotMod { before, slot, m });
                self.last[i] = self.of_slots.len() as u32;
            }
            None => self.by_name.entry(full()).or_default().push(m),
        }
    }

    /// The modifications of instance `full` (the element in `slot`, if it is one), in the
    /// order they apply: inner namespaces' first, then the text's.
    fn of(&self, full: &str, slot: Option<Element>) -> impl Iterator<Item = Kept> + use<> {
        let order = |m: &Modification| (std::cmp::Reverse(m.depth), m.order);
        let mut found: SmallVec<[(Order, Kept); 2]> = SmallVec::new();
        if let Some(ms) = self.by_name.get(full) {
            found.extend(
                ms.iter()
                    .enumerate()
                    .map(|(i, m)| (order(m), Kept::Named(i))),
            );
        }
        let mut next = slot
            .and_then(|e| self.last.get(e.index()))
            .map_or(0, |&k| k);
        while next > 0 {
            let k = next as usize - 1;
            found.push((order(&self.of_slots[k].m), Kept::OfSlot(k)));
            next = self.of_slots[k].before;
        }
        if found.len() > 1 {
            found.sort_by_key(|&(o, _)| o);
        }
        found.into_iter().map(|(_, at)| at)
    }

    fn get_mut(&mut self, full: &str, at: Kept) -> &mut Modification {
        match at {
            Kept::Named(i) => &mut self.by_name.get_mut(full).expect("found by `of`")[i],
            Kept::OfSlot(k) => &mut self.of_slots[k].m,
        }
    }

    /// `args` with the modifications of instance `full` (the element in `slot`, if it is
    /// one) applied, marked used: inner namespaces' first, so that an outer namespace's word
    /// is the last.
    fn apply(&mut self, full: &str, slot: Option<Element>, mut args: Vec<Arg>) -> Vec<Arg> {
        for at in self.of(full, slot) {
            let m = self.get_mut(full, at);
            m.used = true;
            for a in m.args.iter() {
                args.retain(|x| x.name.name != a.name.name);
                args.push(a.clone());
            }
        }
        args
    }

    /// Marks the modifications of `full` (the element in `slot`, if it is one) used without
    /// applying them: its instance is not placed, its class reported.
    fn skip(&mut self, full: &str, slot: Option<Element>) {
        for at in self.of(full, slot) {
            self.get_mut(full, at).used = true;
        }
    }

    /// The modifications that named no instance: where each is written and the instance's
    /// full name (an element's from `name_of`), in the order of the text.
    fn unused(&self, name_of: impl Fn(Element) -> Option<String>) -> Vec<(Span, String)> {
        let named = self.by_name.iter().flat_map(|(name, ms)| {
            ms.iter()
                .filter(|m| !m.used)
                .map(move |m| (m.span, name.clone()))
        });
        let of_slots = self.of_slots.iter().filter(|s| !s.m.used);
        let mut unused: Vec<(Span, String)> = named
            .chain(of_slots.map(|s| (s.m.span, name_of(s.slot).unwrap_or_default())))
            .collect();
        unused.sort_by(|(a, x), (b, y)| (a.file.0, a.start, x).cmp(&(b.file.0, b.start, y)));
        unused
    }
}

/// A path with its indices evaluated: `t[3].p1` is the names `t[3]`, `p1`.
#[derive(Clone, Debug)]
pub(super) struct CPath<'p> {
    pub names: SmallVec<[Cow<'p, str>; 4]>,
    pub spans: SmallVec<[Span; 4]>,
    pub span: Span,
    /// The last element the path goes through, found as its index was evaluated: the
    /// segment's place in `names` and the element's slot ([`InstanceTable::element`]).
    ///
    /// [`InstanceTable::element`]: super::instances::InstanceTable::element
    pub element: Option<(u32, Element)>,
}

impl CPath<'_> {
    fn dotted(&self) -> String {
        self.names.join(".")
    }
}

/// The paths one written path stands for: one, or several for `[*]` and ranges.
pub(super) type Paths<'p> = SmallVec<[CPath<'p>; 1]>;

/// What a path names.
pub(super) enum End {
    Var(VarId),
    /// A port's members in order, with their flow signs.
    Port(Members),
}

/// A port's members with their flow signs.
type Members = Vec<(VarId, Option<FlowSign>)>;

/// A loop variable's name (made once for its loop, not once an iteration) and its value.
pub(super) type LoopVar = (Rc<str>, f64);

/// The loop variables in scope, the innermost last.
pub(super) type Loops = [LoopVar];

/// The names an expression in a namespace may read: its parameters (the scheme's, or the
/// instance's own).
struct NsNames<'n, 'a> {
    own: Own<'a>,
    scheme_params: &'n fnv::FnvHashMap<String, VarId>,
}

impl Names for NsNames<'_, '_> {
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>> {
        match self.own {
            Own::Scheme => self.scheme_params.get(name).map(|v| Ok(*v)),
            Own::Class(t, base) => {
                let &local = t.by_name.get(name)?;
                let v = &t.vars[local as usize];
                Some(if v.kind == VarKind::Param {
                    Ok(VarId(base + local))
                } else {
                    Err((
                        Code::BadParameter,
                        format!(
                            "`{name}` is a {}; instance arguments, sizes and indices read only parameters",
                            v.kind.keyword()
                        ),
                    ))
                })
            }
        }
    }
    fn candidates(&self) -> Vec<String> {
        match self.own {
            Own::Scheme => self.scheme_params.keys().cloned().collect(),
            Own::Class(t, _) => t
                .vars
                .iter()
                .filter(|v| v.kind == VarKind::Param)
                .map(|v| v.name.clone())
                .collect(),
        }
    }
}

/// Whether `e` reads a loop variable.
fn reads(e: &ast::Expr, loops: &Loops) -> bool {
    use ast::ExprKind as K;
    if loops.is_empty() {
        return false;
    }
    match &e.kind {
        K::Path(p) => p.len() == 1 && loops.iter().any(|(n, _)| **n == *p.first_name()),
        K::Number { .. } | K::Bool(_) => false,
        K::Call { args, .. } | K::List(args) => args.iter().any(|a| reads(a, loops)),
        K::Unary { operand, .. } => reads(operand, loops),
        K::Binary { lhs, rhs, .. } => reads(lhs, loops) || reads(rhs, loops),
        K::If {
            cond,
            then,
            otherwise,
        } => reads(cond, loops) || reads(then, loops) || reads(otherwise, loops),
    }
}

/// `e` with every loop variable replaced by its value (borrowed where it reads none).
fn substitute<'e>(e: &'e ast::Expr, loops: &Loops) -> Cow<'e, ast::Expr> {
    use ast::ExprKind as K;
    if !reads(e, loops) {
        return Cow::Borrowed(e);
    }
    let mut e = e.clone();
    fn walk(e: &mut ast::Expr, loops: &Loops) {
        match &mut e.kind {
            K::Path(p) if p.len() == 1 => {
                if let Some((_, v)) = loops.iter().rev().find(|(n, _)| **n == *p.first_name()) {
                    e.kind = K::Number {
                        value: *v,
                        text: v.to_string(),
                        unit: None,
                    };
                }
            }
            K::Path(_) | K::Number { .. } | K::Bool(_) => {}
            K::Call { args, .. } | K::List(args) => args.iter_mut().for_each(|a| walk(a, loops)),
            K::Unary { operand, .. } => walk(operand, loops),
            K::Binary { lhs, rhs, .. } => {
                walk(lhs, loops);
                walk(rhs, loops);
            }
            K::If {
                cond,
                then,
                otherwise,
            } => {
                walk(cond, loops);
                walk(then, loops);
                walk(otherwise, loops);
            }
        }
    }
    walk(&mut e, loops);
    Cow::Owned(e)
}

impl<'a> Flattener<'a> {
    /// An expression of a namespace lowered to the model's variables (loop variables replaced
    /// by their values); none when it has errors (reported).
    pub(super) fn ns_expr(&mut self, own: Own<'a>, e: &ast::Expr, loops: &Loops) -> Option<Expr> {
        let e = substitute(e, loops);
        if matches!(own, Own::Scheme) {
            return self.scheme_expr(&e);
        }
        let names = NsNames {
            own,
            scheme_params: &self.scheme_params,
        };
        let mut found = Vec::new();
        let lowered = Lowerer { diags: &mut found }.expr(&e, &names, &Scopes::default());
        self.report_all(found).then_some(lowered)
    }

    /// The value of a lowered expression from the values known so far.
    pub(super) fn value_of(&self, e: &Expr) -> f64 {
        eval(
            e,
            &|v| self.model.vars[v.index()].value.get().unwrap_or(f64::NAN),
            &[],
        )
    }

    /// A whole number from a namespace's expression: an array size, an index, a loop bound.
    fn whole(&mut self, own: Own<'a>, e: &ast::Expr, loops: &Loops, what: &str) -> Option<i64> {
        // The common indices (`3`, `i`, `i + 1`) need no lowering.
        if let Some(x) = literal(e, loops)
            && x.fract() == 0.0
            && x.abs() <= MAX_ELEMENTS
        {
            return Some(x as i64);
        }
        let lowered = self.ns_expr(own, e, loops)?;
        // What it reads (and what those are defined from) makes the structure.
        let mut stack = Vec::new();
        lowered.visit_vars(&mut |v| stack.push(v));
        while let Some(v) = stack.pop() {
            if !self.model.structural.contains(&v) {
                self.model.structural.push(v);
                if let Some(d) = self.model.definition(v) {
                    d.visit_vars(&mut |w| stack.push(w));
                }
            }
        }
        let x = self.value_of(&lowered);
        if x.is_finite() && x.fract() == 0.0 && x.abs() <= MAX_ELEMENTS {
            return Some(x as i64);
        }
        let why = if !x.is_finite() {
            format!("it is {x}")
        } else if x.fract() != 0.0 {
            format!("it is {x}, not a whole number")
        } else {
            format!("it is {x}; at most {MAX_ELEMENTS:e} are allowed")
        };
        self.report(
            Diagnostic::new(
                Code::BadIndex,
                e.span,
                format!("{what} must be a whole number"),
            )
            .with_primary_label(why),
        );
        None
    }

    /// Expands a namespace's body: names its instances, unrolls its loops, places its instances
    /// and resolves its connections.
    pub(super) fn body<'d>(
        &mut self,
        ns: &Ns<'a>,
        children: Vec<ChildSpec<'d>>,
        wiring: Vec<Wire<'d>>,
    ) {
        // 1. Names and array sizes. The names are looked up in a table of the children's places
        // hashed by name, not a map of copies of them (at a million instances, 5 bytes a
        // bucket against 40).
        let hash_of = |i: u32| super::instances::hash(children[i as usize].decl.name());
        let mut names: hashbrown::HashTable<u32> =
            hashbrown::HashTable::with_capacity(children.len());
        let mut state: Vec<Child> = Vec::with_capacity(children.len());
        for (i, c) in children.iter().enumerate() {
            let name = c.decl.name();
            let hash = super::instances::hash(name);
            let named = |&j: &u32| children[j as usize].decl.is_named(name);
            // One probe of the table both finds a first of the name and makes room for it.
            match names.entry(hash, named, |&j| hash_of(j)) {
                hashbrown::hash_table::Entry::Vacant(e) => {
                    e.insert(i as u32);
                }
                hashbrown::hash_table::Entry::Occupied(e) => {
                    let prev = *e.get() as usize;
                    self.report(
                        Diagnostic::new(
                            Code::DuplicateInstance,
                            c.decl.name_span(),
                            format!("a second instance named `{}`", c.decl.name()),
                        )
                        .with_label(children[prev].decl.name_span(), "the first one"),
                    );
                    state.push(Child::Skipped);
                    continue;
                }
            }
            let size = match c.decl.size() {
                None => None,
                Some(e) => match self.whole(ns.own, e, &[], "an array's size") {
                    Some(n) if n >= 0 => Some(n as u32),
                    Some(n) => {
                        self.report(
                            Diagnostic::new(
                                Code::BadIndex,
                                e.span,
                                "an array's size must not be negative",
                            )
                            .with_primary_label(format!("it is {n}")),
                        );
                        None
                    }
                    None => None,
                },
            };
            if c.decl.size().is_some() && size.is_none() {
                // Reported; paths through it are not reported again.
                let full = format!("{}{}", ns.prefix, c.decl.name());
                self.instances
                    .not_placed(&self.model.instances, full.into(), At::Name);
                state.push(Child::Skipped);
                continue;
            }
            if let Some(n) = size {
                let full = format!("{}{}", ns.prefix, c.decl.name());
                self.instances.declare_array(&full, n, c.decl.name_span());
            }
            state.push(size.map_or(Child::One, Child::Array));
        }

        // Room for the scheme's own instances, its arrays' elements and their members at once: a
        // large scheme is mostly these, and growing by doubling moves every one of them several
        // times (and takes fresh pages for each copy).
        if matches!(ns.own, Own::Scheme) && ns.prefix.is_empty() {
            let (mut instances, mut vars, mut rels, mut states) = (0, 0, 0, 0);
            for (c, size) in children.iter().zip(&state) {
                let n = match size {
                    Child::Skipped => continue,
                    Child::One => 1,
                    Child::Array(n) => *n as usize,
                };
                instances += n;
                let Some(t) = c
                    .class
                    .and_then(|c| self.lib.templates.get(c as usize)?.as_ref())
                else {
                    continue;
                };
                vars += n * t.vars.len();
                rels += n * t.relations.len();
                states += n * t.states.len();
            }
            self.instances.reserve(instances);
            self.model.instances.reserve(instances);
            self.model.vars.reserve(vars);
            self.model.relations.reserve(rels);
            self.model.states.reserve(states);
        }

        // 2. Loops unrolled: modifications recorded by target, connections kept for step 4. A
        // scheme's connection of plain ends `instance.member` is found at once, and while every
        // connection before it was one too, it is written where its bindings will be (see
        // `Written`), room made for a binding per pair of ends written (more in loops, fewer for
        // repeats).
        let wires = wiring
            .iter()
            .map(|w| match w {
                Wire::Connect(c) => c.len().saturating_sub(1),
                _ => 0,
            })
            .sum();
        let scheme = matches!(ns.own, Own::Scheme) && ns.prefix.is_empty();
        let mut written = Written::default();
        let mut connects: Vec<Pending<'d>> = Vec::new();
        if scheme && self.model.bindings.is_empty() && self.second_ends.is_empty() {
            written.direct = true;
            self.model.bindings.reserve(wires);
            self.second_ends.reserve(wires);
            written.rest.reserve(wires);
        } else {
            connects.reserve(wires);
        }
        let mut loops: Vec<LoopVar> = Vec::new();
        self.loop_args.clear();
        let mut recent = Recent::default();
        for w in wiring {
            match w {
                Wire::Connect(c) if scheme => {
                    let mut end =
                        |(p, at)| self.pair_end(p, at, &names, &mut recent, &children, &state);
                    let file = c.file();
                    match c.plain_pair().map(|[a, b]| (end(a), end(b))) {
                        Some((Some(x), Some(y))) if written.direct => {
                            self.write_pair(file, [x, y], &mut written)
                        }
                        Some((Some(x), Some(y))) => connects.push(Pending::Pair(file, [x, y])),
                        Some(_) => {
                            self.stop_writing(&mut written, &mut connects, wires);
                            connects.push(Pending::Decl(c, None))
                        }
                        // More ends: found as a pair's are, or waiting as written.
                        None => {
                            let found: Option<SmallVec<[PairEnd; 3]>> = c
                                .plain_ends()
                                .and_then(|e| e.into_iter().map(end).collect());
                            match found {
                                Some(ends) if written.direct => {
                                    self.write_ends(file, &ends, &mut written)
                                }
                                Some(ends) => connects.push(Pending::Ends(file, ends[..].into())),
                                None => {
                                    self.stop_writing(&mut written, &mut connects, wires);
                                    connects.push(Pending::Decl(c, None))
                                }
                            }
                        }
                    }
                }
                w => {
                    self.unroll(ns, w, &mut loops, &mut connects);
                    // While pairs are written nothing waits: what the loop made goes after them.
                    if !connects.is_empty() {
                        self.stop_writing(&mut written, &mut connects, wires);
                    }
                }
            }
        }
        // A scheme whose loops unroll more than they may is rejected as a whole: what they made
        // before it was found is a part of the loops, and resolving it (10⁷ items, each
        // failing again where the loop's body has a mistake) would only delay that error.
        if self.reported_size {
            connects.retain(|p| !matches!(p, Pending::Decl(_, Some(_))));
        }
        // The scheme's own names are its instances' full names: the table of instances takes
        // them over, and finds each child by its place once placed.
        if scheme {
            self.instances.adopt(names, children.len());
        }

        // 3. The instances, each with its arguments and modifications; each declaration is freed
        // once placed, if it was taken out of the library.
        const NONE: u32 = u32::MAX;
        let mut base_of: Vec<u32> = Vec::new();
        if !written.rest.is_empty()
            || connects
                .iter()
                .any(|p| matches!(p, Pending::Pair(..) | Pending::Ends(..)))
        {
            base_of = vec![NONE; children.len()];
        }
        // The pairs written are set aside while the instances are placed: the bindings made
        // inside them come first, as they would have been made.
        let own = written.direct.then(|| {
            (
                std::mem::take(&mut self.model.bindings),
                std::mem::take(&mut self.second_ends),
            )
        });
        for (i, (c, size)) in children.into_iter().zip(state).enumerate() {
            let size = match size {
                Child::Skipped => continue,
                Child::One => None,
                Child::Array(n) => Some(n),
            };
            let full = format!("{}{}", ns.prefix, c.decl.name());
            let Some(class) = c.class.map(|c| c as usize) else {
                // Paths through it, or its elements, and its modifications are not reported
                // again.
                match size {
                    None => {
                        self.mods.skip(&full, None);
                        self.instances
                            .not_placed(&self.model.instances, full.into(), At::Name);
                    }
                    Some(n) => {
                        let array = self.instances.array(&full);
                        for k in 1..=n {
                            let at = element_at(array, k);
                            let name = format!("{full}[{k}]");
                            if let At::Element(e) = at {
                                self.mods.skip(&name, Some(e));
                            }
                            self.instances
                                .not_placed(&self.model.instances, name.into(), at);
                        }
                    }
                }
                continue;
            };
            let decl = c.decl.decl();
            self.check_arg_units(ns, &decl, class);
            let mut args = Vec::with_capacity(decl.args.len());
            for a in &decl.args {
                args.push(Arg {
                    name: a.name.clone(),
                    value: self.ns_expr(ns.own, &a.value, &[]),
                    span: a.span,
                });
            }
            match size {
                None => {
                    let args = self.modified(&full, None, args);
                    let at = if scheme {
                        At::Child(i as u32)
                    } else {
                        At::Name
                    };
                    if let Some(base) = self.place(ns, full, &decl, class, args, at)
                        && let Some(b) = base_of.get_mut(i)
                    {
                        *b = base;
                    }
                }
                Some(n) => {
                    let array = self.instances.array(&full);
                    for k in 1..=n {
                        let name = format!("{full}[{k}]");
                        let at = element_at(array, k);
                        let slot = match at {
                            At::Element(e) => Some(e),
                            _ => None,
                        };
                        let args = self.modified(&name, slot, args.clone());
                        self.place(ns, name, &decl, class, args, at);
                    }
                }
            }
        }

        // 4. The connections, now that every instance inside is placed. The pairs written are
        // bound where they are (as `bind_all` binds them: an end whose instance was not placed,
        // its class has errors or it is one too many, is left out, already reported), after the
        // bindings made inside the instances.
        if let Some((mut bindings, mut seconds)) = own {
            let mut kept = 0;
            // A connection of m + 1 ends is m bindings written, bound as one.
            for (k, m) in written.connections() {
                // End `side` of binding `j`: its variable, if its instance was placed, and where
                // it is written.
                let end = |j: usize, side: usize| {
                    let e = written.end(&bindings, &seconds, j, side);
                    let base = base_of[e.child as usize];
                    let var = (base != NONE).then(|| VarId(base + e.local));
                    (var, e.at(bindings[j].span.file))
                };
                let pole =
                    |v: &Option<VarId>| v.is_some_and(|v| self.model.var(v).kind().connectable());
                if m == 1 {
                    // A pair, nearly every one of a large scheme: bound without lists when its
                    // instances are placed and its ends are two poles, not the same one.
                    let ((x, first), (y, second)) = (end(k, 0), end(k, 1));
                    let bound = match (x, y) {
                        (Some(a), Some(b)) if a != b && pole(&x) && pole(&y) => Some((a, b)),
                        _ => {
                            let ends = [(x, first), (y, second)]
                                .into_iter()
                                .filter_map(|(v, at)| Some((v?, at)));
                            match self.bindable(ends)[..] {
                                [(a, _), (b, _)] => Some((a, b)),
                                _ => None,
                            }
                        }
                    };
                    if let Some((a, b)) = bound {
                        bindings[kept] = Binding {
                            a,
                            b,
                            span: first.to(second),
                        };
                        seconds[kept] = second;
                        kept += 1;
                    }
                    continue;
                }
                let ends: SmallVec<[(Option<VarId>, Span); 3]> = std::iter::once(end(k, 0))
                    .chain((k..k + m).map(|j| end(j, 1)))
                    .collect();
                // Nearly every group: its instances placed, its ends poles, no two the same.
                let plain = ends.iter().all(|(v, _)| pole(v))
                    && ends.len() <= 16
                    && (1..ends.len()).all(|i| ends[..i].iter().all(|e| e.0 != ends[i].0));
                let chosen: SmallVec<[(VarId, Span); 4]> = match plain {
                    true => ends.iter().filter_map(|&(v, at)| Some((v?, at))).collect(),
                    false => self.bindable(ends.iter().filter_map(|&(v, at)| Some((v?, at)))),
                };
                // Each end kept bound to the next (no more than were written).
                for w in chosen.windows(2) {
                    bindings[kept] = Binding {
                        a: w[0].0,
                        b: w[1].0,
                        span: w[0].1.to(w[1].1),
                    };
                    seconds[kept] = w[1].1;
                    kept += 1;
                }
            }
            bindings.truncate(kept);
            seconds.truncate(kept);
            drop(written);
            if self.model.bindings.is_empty() && self.second_ends.is_empty() {
                self.model.bindings = bindings;
                self.second_ends = seconds;
            } else {
                self.model.bindings.extend(bindings);
                self.second_ends.extend(seconds);
            }
        }
        // Room for a binding per pair of ends written (more for arrays, fewer for repeats):
        // doubling would copy them all.
        let pairs: usize = connects
            .iter()
            .map(|p| match p {
                Pending::Decl(c, _) => c.len().saturating_sub(1),
                Pending::Pair(..) => 1,
                Pending::Ends(_, ends) => ends.len() - 1,
            })
            .sum();
        self.model.bindings.reserve(pairs);
        self.second_ends.reserve(pairs);
        // Each is freed once connected, if it was taken out of the library. The ends found
        // before the instances were placed are bound as `connect_ends` binds them: an end whose
        // instance was not placed (its class has errors, or it is one too many) is left out,
        // already reported.
        let found = |file: FileId, ends: &[PairEnd]| -> SmallVec<[(VarId, Span); 4]> {
            ends.iter()
                .filter(|e| base_of[e.child as usize] != NONE)
                .map(|e| (VarId(base_of[e.child as usize] + e.local), e.at(file)))
                .collect()
        };
        for p in connects {
            match p {
                Pending::Decl(decl, loops) => {
                    self.connect_ends(ns, &decl.decl(), loops.as_deref().unwrap_or(&[]))
                }
                Pending::Pair(file, pair) => self.bind_all(found(file, &pair)),
                Pending::Ends(file, ends) => self.bind_all(found(file, &ends)),
            }
        }

        // A shared parameter of this namespace that nobody inside reads.
        let own_shared: Vec<VarId> = match ns.own {
            Own::Scheme => self.scheme_shared.clone(),
            Own::Class(t, base) => t.shared.iter().map(|&l| VarId(base + l)).collect(),
        };
        for v in own_shared {
            if !self.shared_used.contains(&v) {
                let hint = self.instance_hint();
                let var = self.model.view(v);
                let short = var.name.rsplit('.').next().unwrap_or(&var.name).to_string();
                let mut names = match hint {
                    true => self.param_names_inside(&ns.prefix),
                    false => Vec::new(),
                };
                names.sort();
                names.dedup();
                let mut d = Diagnostic::new(
                    Code::UnusedShared,
                    var.span,
                    format!("no instance in {} has a parameter `{short}`", ns.what(self)),
                )
                .with_primary_label("shared, but read by nobody");
                if let Some(note) = did_you_mean(&short, &names) {
                    d = d.with_note(note);
                }
                self.diags.push(d);
            }
        }
    }

    /// The parameter names of the instances placed under `prefix`, for hints.
    fn param_names_inside(&self, prefix: &str) -> Vec<String> {
        let mut names = Vec::new();
        for (name, placed) in self.instances.iter(&self.model.instances) {
            if let (true, Some((t, _))) = (name.starts_with(prefix), placed) {
                names.extend(
                    t.vars
                        .iter()
                        .filter(|v| v.kind == VarKind::Param)
                        .map(|v| v.name.clone()),
                );
            }
        }
        names
    }

    /// The arguments of instance `full` (the element in `slot`, if it is one): `args`, then
    /// the modifications that name it, inner namespaces' first, so that an outer namespace's
    /// word is the last.
    fn modified(&mut self, full: &str, slot: Option<Element>, args: Vec<Arg>) -> Vec<Arg> {
        self.mods.apply(full, slot, args)
    }

    /// Reports the modifications that named no instance.
    pub(super) fn unused_modifications(&mut self) {
        let unused = self.mods.unused(|e| self.instances.element_name(e));
        for (span, name) in unused {
            if self.at_place.repeated(Code::UnknownInstance, span) {
                continue;
            }
            let mut d = Diagnostic::new(
                Code::UnknownInstance,
                span,
                format!("no instance `{name}` to modify"),
            )
            .with_primary_label("unknown instance");
            let note = self.instance_hint().then(|| {
                let names: Vec<&str> = self
                    .instances
                    .iter(&self.model.instances)
                    .map(|(k, _)| k)
                    .collect();
                did_you_mean(&name, &names)
            });
            if let Some(note) = note.flatten() {
                d = d.with_note(note);
            }
            self.diags.push(d);
        }
    }

    /// An end `instance.member` of a scheme's connection, found among the scheme's `children`
    /// before they are placed, where `resolve` would find it once they are: a child of one
    /// instance (not an array, not skipped) whose class is found and has a variable `member`.
    /// `None` for any other end, which is resolved as written once the instances are placed.
    fn pair_end(
        &self,
        path: &str,
        at: Span,
        names: &hashbrown::HashTable<u32>,
        recent: &mut Recent,
        children: &[ChildSpec<'_>],
        state: &[Child],
    ) -> Option<PairEnd> {
        let (inst, member) = ast::split_once_ascii(path, b'.')?;
        if member.contains('.') {
            return None;
        }
        let i = match recent.find(inst, children, state) {
            Some(i) => i,
            None => *names.find(super::instances::hash(inst), |&j| {
                children[j as usize].decl.is_named(inst)
            })?,
        };
        recent.saw(i);
        let c = &children[i as usize];
        if !matches!(state[i as usize], Child::One) {
            return None;
        }
        let t = self.lib.templates.get(c.class? as usize)?.as_ref()?;
        let &local = t.by_name.get(member)?;
        Some(PairEnd {
            child: i,
            local,
            start: at.start,
            end: at.end,
        })
    }

    /// Writes a scheme's connection of two plain ends where its binding will be (`Written`).
    fn write_pair(&mut self, file: FileId, [x, y]: [PairEnd; 2], written: &mut Written) {
        self.model.bindings.push(Binding {
            a: VarId(x.child),
            b: VarId(y.child),
            span: Span {
                file,
                start: x.start,
                end: y.end,
            },
        });
        self.second_ends.push(Span {
            file,
            start: y.start,
            end: y.end,
        });
        written.rest.push(WrittenRest {
            locals: [x.local, y.local],
            end: x.end,
        });
    }

    /// Writes a scheme's connection of more than two plain ends found (`Written`): the binding
    /// of each end with the next, kept as one group.
    fn write_ends(&mut self, file: FileId, ends: &[PairEnd], written: &mut Written) {
        if let &[x, y] = ends {
            return self.write_pair(file, [x, y], written);
        }
        written
            .groups
            .push((written.rest.len() as u32, ends.len() as u32 - 1));
        for w in ends.windows(2) {
            self.write_pair(file, [w[0], w[1]], written);
        }
    }

    /// Ends the writing of pairs (`Written`): those written so far become the first of the
    /// connections waiting, before those in `connects`, room made for `wires` of them.
    fn stop_writing<'d>(
        &mut self,
        written: &mut Written,
        connects: &mut Vec<Pending<'d>>,
        wires: usize,
    ) {
        if !written.direct {
            return;
        }
        written.direct = false;
        let bindings = std::mem::take(&mut self.model.bindings);
        let seconds = std::mem::take(&mut self.second_ends);
        let mut pending = Vec::with_capacity(wires);
        for (k, m) in written.connections() {
            let file = bindings[k].span.file;
            let end = |j, side| written.end(&bindings, &seconds, j, side);
            pending.push(match m {
                1 => Pending::Pair(file, [end(k, 0), end(k, 1)]),
                _ => {
                    let ends = std::iter::once(end(k, 0)).chain((k..k + m).map(|j| end(j, 1)));
                    Pending::Ends(file, ends.collect())
                }
            });
        }
        written.rest = Vec::new();
        written.groups = Vec::new();
        pending.append(connects);
        *connects = pending;
    }

    /// One item of a body, with the loop variables in scope.
    fn unroll<'d>(
        &mut self,
        ns: &Ns<'a>,
        item: Wire<'d>,
        loops: &mut Vec<LoopVar>,
        connects: &mut Vec<Pending<'d>>,
    ) {
        match item {
            Wire::Connect(c) => {
                // The connections of one iteration share its loop variables: a loop of 10⁶
                // with three connections in its body made 3 × 10⁶ copies of them.
                let vars = (!loops.is_empty()).then(|| match &self.last_loops {
                    Some(shared) if **shared == *loops => shared.clone(),
                    _ => {
                        let shared: Rc<Loops> = Rc::from(&loops[..]);
                        self.last_loops = Some(shared.clone());
                        shared
                    }
                });
                connects.push(Pending::Decl(c, vars))
            }
            Wire::Modify(m) => {
                let Some(targets) = self.expand(&ns.prefix, ns.own, &m.target, loops) else {
                    return;
                };
                // The arguments of the loop's first iteration, when they read no loop
                // variable.
                let at = std::ptr::from_ref(m) as usize;
                let args = match self.loop_args.get(&at) {
                    Some(args) => args.clone(),
                    None => {
                        let mut args = Vec::with_capacity(m.args.len());
                        let mut given: FnvHashMap<&str, Span> = FnvHashMap::default();
                        for a in &m.args {
                            if !self.first_given(&mut given, &a.name.name, a.span) {
                                continue;
                            }
                            args.push(Arg {
                                name: a.name.clone(),
                                value: self.ns_expr(ns.own, &a.value, loops),
                                span: a.span,
                            });
                        }
                        let args: Rc<[Arg]> = args.into();
                        if !loops.is_empty() && !m.args.iter().any(|a| reads(&a.value, loops)) {
                            self.loop_args.insert(at, args.clone());
                        }
                        args
                    }
                };
                for t in targets {
                    // An element named alone, of an array declared here.
                    let slot = t
                        .element
                        .filter(|&(at, _)| at as usize + 1 == t.names.len())
                        .map(|(_, e)| e);
                    let full = || format!("{}{}", ns.prefix, t.dotted());
                    self.mods.add(full, slot, ns.depth, args.clone(), m.span);
                }
            }
            Wire::For(f) => {
                let (Some(from), Some(to)) = (
                    self.whole(ns.own, &f.from, loops, "a loop's start"),
                    self.whole(ns.own, &f.to, loops, "a loop's end"),
                ) else {
                    return;
                };
                let range = f.from.span.to(f.to.span);
                if to < from {
                    self.report(
                        Diagnostic::new(
                            Code::EmptyLoop,
                            range,
                            format!("the range {from}..{to} is empty"),
                        )
                        .with_primary_label("the end comes before the start")
                        .with_note(
                            "a range counts up and includes both ends; the loop makes nothing",
                        ),
                    );
                    return;
                }
                if (to - from) as f64 >= MAX_ELEMENTS {
                    self.report(
                        Diagnostic::new(
                            Code::BadIndex,
                            range,
                            format!("a loop of {} iterations", to - from + 1),
                        )
                        .with_primary_label(format!("at most {MAX_ELEMENTS:e} are allowed")),
                    );
                    return;
                }
                let var: Rc<str> = Rc::from(&*f.var.name);
                for i in from..=to {
                    self.unrolled += f.body.len();
                    if self.unrolled > MAX_UNROLLED {
                        self.too_big(f.span, "unrolls", MAX_UNROLLED, "loop items");
                        return;
                    }
                    loops.push((var.clone(), i as f64));
                    for item in &f.body {
                        self.unroll(ns, item.into(), loops, connects);
                    }
                    loops.pop();
                }
            }
        }
    }

    /// A path with its indices evaluated: one path, or several for `[*]` and ranges.
    pub(super) fn expand<'p>(
        &mut self,
        prefix: &str,
        own: Own<'a>,
        p: &'p ast::Path,
        loops: &Loops,
    ) -> Option<Paths<'p>> {
        let first = CPath {
            names: SmallVec::new(),
            spans: SmallVec::new(),
            span: p.span,
            element: None,
        };
        if !p.has_indices() {
            let mut c = first;
            for (name, span) in p.parts() {
                c.names.push(Cow::Borrowed(name));
                c.spans.push(span);
            }
            return Some(smallvec::smallvec![c]);
        }
        // Each path so far. An index names an element of the array the path has reached, whose
        // full name is `prefix`, the names so far and the segment's (`Flattener::array`).
        let mut out: Paths<'p> = smallvec::smallvec![first];
        for (i, (name, span)) in p.parts().enumerate() {
            let Some(index) = p.index(i) else {
                for c in &mut out {
                    c.names.push(Cow::Borrowed(name));
                    c.spans.push(span);
                }
                continue;
            };
            // One element, nearly every index (`r[i + 1].p1`): each path goes on through it.
            if let Index::One(e) = index {
                for c in &mut out {
                    let array = self.array(prefix, &c.names, name, span)?;
                    let k = self.whole(own, e, loops, "an index")?;
                    let slot = self.in_range(k, array, name, p.span)?;
                    c.element = slot.map(|e| (c.names.len() as u32, e));
                    c.names.push(Cow::Owned(element(name, k)));
                    c.spans.push(span);
                }
                continue;
            }
            // Several: each path becomes one through each.
            let mut next: Paths<'p> = SmallVec::new();
            for c in std::mem::take(&mut out) {
                let array = self.array(prefix, &c.names, name, span)?;
                let ks: Vec<i64> = match index {
                    Index::All => match array {
                        Some(a) => (1..=i64::from(a.n)).collect(),
                        None => return self.unknown_array(name, span, "[*]"),
                    },
                    Index::Range(a, b) => {
                        let a = self.whole(own, a, loops, "an index")?;
                        let b = self.whole(own, b, loops, "an index")?;
                        if array.is_none() {
                            return self.unknown_array(name, span, "a range");
                        }
                        (a..=b).collect()
                    }
                    Index::One(_) => unreachable!("one element is taken above"),
                };
                let slots = ks
                    .iter()
                    .map(|&k| self.in_range(k, array, name, p.span))
                    .collect::<Option<Vec<_>>>()?;
                for (k, slot) in ks.into_iter().zip(slots) {
                    let mut d = c.clone();
                    d.element = slot.map(|e| (d.names.len() as u32, e));
                    d.names.push(Cow::Owned(element(name, k)));
                    d.spans.push(span);
                    next.push(d);
                }
            }
            out = next;
        }
        Some(out)
    }

    /// The array `name` that a path reaches after `names`, under `prefix`: its size and where
    /// it is declared, `None` where there is no such array (the path is reported where it is
    /// resolved). A single instance of that name is reported here (`None` returned): it has no
    /// elements. The full name is made in `scratch`, not in a string of its own.
    fn array(
        &mut self,
        prefix: &str,
        names: &[Cow<'_, str>],
        name: &str,
        span: Span,
    ) -> Option<Option<Array>> {
        let mut full = std::mem::take(&mut self.scratch);
        full.clear();
        full.push_str(prefix);
        for n in names {
            full.push_str(n);
            full.push('.');
        }
        full.push_str(name);
        let array = self.instances.array(&full);
        let single = array.is_none() && self.instances.contains(&self.model.instances, &full);
        self.scratch = full;
        if single {
            self.report(
                Diagnostic::new(Code::BadIndex, span, format!("`{name}` is not an array"))
                    .with_primary_label("an index on a single instance"),
            );
            return None;
        }
        Some(array)
    }

    /// The slot of element `k` of `array`: `Some(None)` where the array was not found (any
    /// index passes here; the path is reported where it is resolved), `None` where `k` is not
    /// one of its elements (reported).
    fn in_range(
        &mut self,
        k: i64,
        array: Option<Array>,
        name: &str,
        at: Span,
    ) -> Option<Option<Element>> {
        let Some(a) = array else {
            return Some(None);
        };
        if let Some(e) = a.element(k) {
            return Some(Some(e));
        }
        let n = a.n;
        self.report(
            Diagnostic::new(Code::BadIndex, at, format!("index {k} is out of range"))
                .with_primary_label(format!("`{name}` has {n} elements, numbered from 1 to {n}"))
                .with_label(a.span, "declared here"),
        );
        None
    }

    /// Reports, once, a scheme that makes more than `most` of something ([`MAX_INSTANCES`],
    /// [`MAX_UNROLLED`]).
    pub(super) fn too_big(&mut self, at: Span, verb: &str, most: usize, what: &str) {
        if !std::mem::replace(&mut self.reported_size, true) {
            self.diags.push(
                Diagnostic::new(
                    Code::BadIndex,
                    at,
                    format!("the scheme {verb} more than {most} {what}"),
                )
                .with_primary_label("here, the scheme grows past what it may make")
                .with_note("arrays and loops multiply when they nest; check their sizes"),
            );
        }
    }

    fn unknown_array<T>(&mut self, name: &str, span: Span, what: &str) -> Option<T> {
        self.report(
            Diagnostic::new(
                Code::BadIndex,
                span,
                format!("`{name}` is not an array of this namespace"),
            )
            .with_primary_label(format!("{what} needs an array whose size is known here")),
        );
        None
    }

    /// What a concrete path names in a namespace: a variable or a port.
    pub(super) fn resolve(
        &mut self,
        ns_prefix: &str,
        own: Own<'a>,
        cp: &CPath<'_>,
        depth: u32,
    ) -> Option<End> {
        let last = cp.names.len().checked_sub(1)?;
        let (t, base, inst) = if last == 0 {
            match own {
                Own::Scheme => {
                    if let Some(&v) = self.scheme_params.get(cp.names[0].as_ref()) {
                        return Some(End::Var(v));
                    }
                    if self
                        .instances
                        .contains(&self.model.instances, cp.names[0].as_ref())
                    {
                        self.report(
                            Diagnostic::new(
                                Code::UnknownMember,
                                cp.span,
                                format!("`{}` is not of the form `instance.member`", cp.dotted()),
                            )
                            .with_primary_label("write an instance and one of its members"),
                        );
                        return None;
                    }
                    return self.unknown_instance(ns_prefix, cp, 0);
                }
                Own::Class(t, base) => (t, base, Cow::Borrowed(ns_prefix.trim_end_matches('.'))),
            }
        } else {
            // `inst.member` in the scheme, the common case, needs no new string.
            let inst: Cow<'_, str> = if ns_prefix.is_empty() && last == 1 {
                Cow::Borrowed(cp.names[0].as_ref())
            } else {
                Cow::Owned(format!("{ns_prefix}{}", cp.names[..last].join(".")))
            };
            // An instance reached through an element found as its index was evaluated needs
            // no name to be found.
            let found = match cp.element {
                Some((seg, e)) if seg as usize + 1 == last => self.instances.element(e),
                _ => self.instances.get(&self.model.instances, inst.as_ref()),
            };
            match found {
                Some(Some((t, base))) => (t, base, inst),
                // An instance whose class has errors: already reported.
                Some(None) => return None,
                None => {
                    // Name the first segment that is not an instance.
                    for k in 0..last {
                        let name = format!("{ns_prefix}{}", cp.names[..=k].join("."));
                        match self.instances.get(&self.model.instances, &name) {
                            None => return self.unknown_instance(ns_prefix, cp, k),
                            // Inside an instance whose class has errors: already reported.
                            Some(None) => return None,
                            Some(_) => {}
                        }
                    }
                    return None;
                }
            }
        };
        let member: &str = &cp.names[last];
        if let Some(&local) = t.by_name.get(member) {
            return Some(End::Var(VarId(base + local)));
        }
        if let Some(port) = t.ports.get(member) {
            let port = port.clone();
            return self.port_ends(&inst, t, base, &port, cp.spans[last], depth);
        }
        if self.at_place.repeated(Code::UnknownMember, cp.spans[last]) {
            return None;
        }
        let mut cands: Vec<String> = t.vars.iter().map(|v| v.name.clone()).collect();
        cands.extend(t.ports.keys().cloned());
        let class = self
            .instances
            .id(&self.model.instances, &inst)
            .map(|id| self.model.instances[id.0 as usize].class.clone())
            .unwrap_or_default();
        let mut d = Diagnostic::new(
            Code::UnknownMember,
            cp.spans[last],
            format!("`{inst}` ({class}) has no member `{member}`"),
        )
        .with_primary_label("unknown member");
        if let Some(note) = did_you_mean(member, &cands) {
            d = d.with_note(note);
        }
        self.diags.push(d);
        None
    }

    fn unknown_instance(&mut self, ns_prefix: &str, cp: &CPath<'_>, k: usize) -> Option<End> {
        let name = &cp.names[k];
        let within = format!("{ns_prefix}{}", prefix_of(&cp.names[..k]));
        if let Some(Array { n, .. }) = self.instances.array(&format!("{within}{name}")) {
            self.report(
                Diagnostic::new(
                    Code::BadIndex,
                    cp.spans[k],
                    format!("`{name}` is an array of {n} instances"),
                )
                .with_primary_label("an array used without an index")
                .with_note(format!(
                    "name one element, `{name}[1]`, or all of them, `{name}[*]`"
                )),
            );
            return None;
        }
        // The names in the namespace, the scheme's parameters too where a name alone is
        // written (the hint's order does not depend on theirs).
        if self.at_place.repeated(Code::UnknownInstance, cp.spans[k]) {
            return None;
        }
        let note = self.instance_hint().then(|| {
            let mut names: Vec<&str> = self
                .instances
                .iter(&self.model.instances)
                .map(|(n, _)| n)
                .chain(self.instances.array_names())
                .filter_map(|n| n.strip_prefix(&within))
                .filter(|n| !n.contains('.'))
                .collect();
            if k == 0 && cp.names.len() == 1 {
                names.extend(self.scheme_params.keys().map(String::as_str));
            }
            did_you_mean(name, &names)
        });
        let where_ = if within.is_empty() {
            "this scheme".to_string()
        } else {
            format!("`{}`", within.trim_end_matches('.'))
        };
        let mut d = Diagnostic::new(
            Code::UnknownInstance,
            cp.spans[k],
            format!("no instance `{name}` in {where_}"),
        )
        .with_primary_label("unknown instance");
        if let Some(note) = note.flatten() {
            d = d.with_note(note);
        }
        self.diags.push(d);
        None
    }

    /// A port's members, in order, with their flow signs; ports inside ports are spliced in.
    fn port_ends(
        &mut self,
        inst: &str,
        t: &'a Template,
        base: u32,
        port: &ast::PortDecl,
        at: Span,
        depth: u32,
    ) -> Option<End> {
        if depth > 32 {
            self.report(
                Diagnostic::new(
                    Code::PortMismatch,
                    at,
                    format!("port `{}` is made of itself", port.name.name),
                )
                .with_label(port.name.span, "declared here")
                .with_note("a port's members must end in poles"),
            );
            return None;
        }
        let prefix = format!("{inst}.");
        let own = Own::Class(t, base);
        let mut out = Vec::new();
        for m in &port.members {
            for cp in self.expand(&prefix, own, &m.path, &[])? {
                match self.resolve(&prefix, own, &cp, depth + 1)? {
                    End::Var(v) => {
                        if !self.model.var(v).kind().connectable() {
                            let var = self.model.view(v);
                            self.report(
                                Diagnostic::new(
                                    Code::NotAPole,
                                    m.span,
                                    format!(
                                        "port `{}`: `{}` is a {}, not a pole",
                                        port.name.name,
                                        var.name,
                                        var.kind.keyword()
                                    ),
                                )
                                .with_label(var.span, "declared here"),
                            );
                            return None;
                        }
                        out.push((v, m.flow));
                    }
                    End::Port(inner) => {
                        if m.flow.is_some() {
                            self.report(
                                Diagnostic::new(
                                    Code::PortMismatch,
                                    m.span,
                                    format!("`flow` on the port `{}`", m.path.dotted()),
                                )
                                .with_primary_label("only a pole can be a flow"),
                            );
                            return None;
                        }
                        out.extend(inner);
                    }
                }
            }
        }
        Some(End::Port(out))
    }

    /// A connection: single poles bound together, or ports bound member by member (flows
    /// joined into nodes that are closed at the end, see [`Flattener::flow_nodes`]).
    fn connect_ends(&mut self, ns: &Ns<'a>, decl: &ast::ConnectDecl, loops: &Loops) {
        let ends = decl.ends();
        let mut resolved: SmallVec<[(End, Span, &ast::Path); 4]> = SmallVec::new();
        for p in ends.iter() {
            // An end that does not resolve is reported, and the others are still checked.
            let Some(paths) = self.expand(&ns.prefix, ns.own, p, loops) else {
                continue;
            };
            for cp in paths {
                if let Some(e) = self.resolve(&ns.prefix, ns.own, &cp, 0) {
                    resolved.push((e, cp.span, p));
                }
            }
        }
        let ports = resolved
            .iter()
            .filter(|e| matches!(e.0, End::Port(_)))
            .count();
        if ports == 0 {
            let vars = resolved.into_iter().map(|(e, s, _)| match e {
                End::Var(v) => (v, s),
                End::Port(_) => unreachable!("counted no ports"),
            });
            self.bind_all(vars);
            return;
        }
        if ports != resolved.len() {
            let port = resolved.iter().find(|e| matches!(e.0, End::Port(_)));
            let pole = resolved.iter().find(|e| matches!(e.0, End::Var(_)));
            if let (Some(port), Some(pole)) = (port, pole) {
                self.report(
                    Diagnostic::new(
                        Code::PortMismatch,
                        pole.1,
                        format!("`{}` is a single pole, `{}` a port", pole.2.dotted(), port.2.dotted()),
                    )
                    .with_label(port.1, "a port")
                    .with_note("connect ports to ports and poles to poles; name a port's member to connect it alone"),
                );
            }
            return;
        }
        let lists: Vec<(Members, Span, &ast::Path)> = resolved
            .into_iter()
            .map(|(e, s, n)| match e {
                End::Port(list) => (list, s, n),
                End::Var(_) => unreachable!("all are ports"),
            })
            .collect();
        for w in lists.windows(2) {
            if w[0].0 == w[1].0 {
                self.report(
                    Diagnostic::new(
                        Code::SelfConnection,
                        w[1].1,
                        format!("port `{}` is connected to itself", w[1].2.dotted()),
                    )
                    .with_label(w[0].1, "the same port"),
                );
                return;
            }
            if w[0].0.len() != w[1].0.len() {
                self.report(
                    Diagnostic::new(
                        Code::PortMismatch,
                        w[1].1,
                        format!(
                            "port `{}` has {} members, `{}` has {}",
                            w[0].2.dotted(),
                            w[0].0.len(),
                            w[1].2.dotted(),
                            w[1].0.len()
                        ),
                    )
                    .with_label(w[0].1, format!("{} members", w[0].0.len()))
                    .with_note("ports are connected member by member, so they need the same shape"),
                );
                return;
            }
            for (j, (a, b)) in w[0].0.iter().zip(&w[1].0).enumerate() {
                let (ua, ub) = (self.model.var_unit(a.0), self.model.var_unit(b.0));
                let (va, vb) = (|| self.model.var_name(a.0), || self.model.var_name(b.0));
                let mismatch = if a.1.is_some() != b.1.is_some() {
                    Some(format!(
                        "member {} of `{}` (`{}`) is {}a flow, of `{}` (`{}`) {}",
                        j + 1,
                        w[0].2.dotted(),
                        va(),
                        if a.1.is_some() { "" } else { "not " },
                        w[1].2.dotted(),
                        vb(),
                        if b.1.is_some() { "is" } else { "is not" }
                    ))
                } else {
                    match (
                        ua.map(|u| units::dimension(u)),
                        ub.map(|u| units::dimension(u)),
                    ) {
                        (Some(Ok(da)), Some(Ok(db))) if !units::same(da, db) => Some(format!(
                            "member {} of `{}` is `{}` [{}], of `{}` `{}` [{}]",
                            j + 1,
                            w[0].2.dotted(),
                            va(),
                            ua.map_or("", |u| u),
                            w[1].2.dotted(),
                            vb(),
                            ub.map_or("", |u| u)
                        )),
                        _ => None,
                    }
                };
                if let Some(m) = mismatch {
                    self.report(
                        Diagnostic::new(
                            Code::PortMismatch,
                            w[1].1,
                            format!(
                                "ports `{}` and `{}` do not match",
                                w[0].2.dotted(),
                                w[1].2.dotted()
                            ),
                        )
                        .with_primary_label("the first mismatch is here")
                        .with_label(w[0].1, "connected to this")
                        .with_note(m),
                    );
                    return;
                }
            }
        }
        let width = lists[0].0.len();
        let span = decl.span;
        for j in 0..width {
            if lists[0].0[j].1.is_some() {
                for w in lists.windows(2) {
                    let (a, b) = (w[0].0[j], w[1].0[j]);
                    self.flow_links.push((
                        a.0,
                        a.1.unwrap_or(FlowSign::In),
                        b.0,
                        b.1.unwrap_or(FlowSign::In),
                        span,
                    ));
                }
            } else {
                self.bind_all(lists.iter().map(|l| (l.0[j].0, l.1)));
            }
        }
    }

    /// Closes the flow nodes: the flows joined at one node sum to zero. Two flows of opposite
    /// signs are one variable (a binding, as a pair of poles); otherwise the node gets the
    /// equation `sum of signed flows = 0`.
    pub(super) fn flow_nodes(&mut self) {
        if self.flow_links.is_empty() {
            return;
        }
        // A flow is one end of a node by its variable and its sign: a resistor's `Q` is the
        // inflow of its port `a` and the outflow of its port `b`, at two different nodes.
        let mut index: HashMap<(VarId, FlowSign), usize> = HashMap::new();
        let mut members: Vec<(VarId, FlowSign)> = Vec::new();
        let mut ix = |v: VarId, s: FlowSign, members: &mut Vec<(VarId, FlowSign)>| {
            *index.entry((v, s)).or_insert_with(|| {
                members.push((v, s));
                members.len() - 1
            })
        };
        let links = std::mem::take(&mut self.flow_links);
        let mut pairs = Vec::with_capacity(links.len());
        for &(a, sa, b, sb, span) in &links {
            let i = ix(a, sa, &mut members);
            let j = ix(b, sb, &mut members);
            pairs.push((i, j, span));
        }
        let mut sets = UnionFind::<usize>::new(members.len());
        for &(i, j, _) in &pairs {
            sets.union(i, j);
        }
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut group_of: HashMap<usize, usize> = HashMap::new();
        let mut first_span: Vec<Span> = Vec::new();
        let mut grouped = vec![false; members.len()];
        for &(i, j, span) in &pairs {
            let root = sets.find_mut(i);
            let g = *group_of.entry(root).or_insert_with(|| {
                groups.push(Vec::new());
                first_span.push(span);
                groups.len() - 1
            });
            for k in [i, j] {
                if !std::mem::replace(&mut grouped[k], true) {
                    groups[g].push(k);
                }
            }
        }
        for (g, node) in groups.iter().enumerate() {
            let span = first_span[g];
            let flows: Vec<(VarId, FlowSign)> = node.iter().map(|&k| members[k]).collect();
            // One unit at a node.
            let mut unit: Option<(VarId, units::Dimension)> = None;
            let mut bad = false;
            for &(v, _) in &flows {
                let Some(Ok(d)) = self.model.var_unit(v).map(|u| units::dimension(u)) else {
                    continue;
                };
                match unit {
                    None => unit = Some((v, d)),
                    Some((w, dw)) if !units::same(dw, d) => {
                        let (a, b) = (&self.model.view(w), &self.model.view(v));
                        let d = super::units_differ(
                            span,
                            format!(
                                "flows of different units meet: {} and {}",
                                super::named(a),
                                super::named(b)
                            ),
                            "at this node",
                            a,
                            b,
                        );
                        self.diags.push(d);
                        bad = true;
                        break;
                    }
                    Some(_) => {}
                }
            }
            if bad {
                continue;
            }
            if let [(a, sa), (b, sb)] = flows.as_slice()
                && sa != sb
            {
                self.bind_all([(*a, span), (*b, span)]);
                continue;
            }
            let term = |(v, s): (VarId, FlowSign)| match s {
                FlowSign::In => Expr::Var(v),
                FlowSign::Out => Expr::Unary(ast::UnaryOp::Neg, Box::new(Expr::Var(v))),
            };
            let sum = sum_of(flows.iter().map(|&f| term(f)).collect());
            let instance = self.model.var(flows[0].0).instance;
            self.model.relations.push(Relation {
                kind: Shaped::own(RelKind::Equation {
                    lhs: sum,
                    rhs: Expr::Num(0.0),
                }),
                instance,
                span,
            });
        }
    }
}

/// The sum of a node's flows, as written for a few (`a + b + c`, left to right) and as two
/// halves added for more than `SUM_RUN`: every walk of an expression recurses as deep as it
/// nests, and a node where 10⁵ flows meet would nest as deep (a stack overflow in a thread of
/// the default size at 20,000), where halves nest `SUM_RUN + log2(n / SUM_RUN)` deep.
fn sum_of(mut terms: Vec<Expr>) -> Expr {
    const SUM_RUN: usize = 64;
    if terms.len() <= SUM_RUN {
        let mut terms = terms.into_iter();
        let first = terms.next().unwrap_or(Expr::Num(0.0));
        return terms.fold(first, |sum, t| {
            Expr::Binary(ast::BinaryOp::Add, Box::new(sum), Box::new(t))
        });
    }
    let right = terms.split_off(terms.len() / 2);
    Expr::Binary(
        ast::BinaryOp::Add,
        Box::new(sum_of(terms)),
        Box::new(sum_of(right)),
    )
}

/// The value of an expression of numbers and loop variables joined by `+ - * /` and unary
/// minus; none for anything else (a parameter, a call), which is lowered instead.
fn literal(e: &ast::Expr, loops: &Loops) -> Option<f64> {
    use ast::ExprKind as K;
    match &e.kind {
        K::Number { value, .. } => Some(*value),
        K::Path(p) if p.len() == 1 && !p.has_indices() => loops
            .iter()
            .rev()
            .find(|(n, _)| **n == *p.first_name())
            .map(|(_, v)| *v),
        K::Unary {
            op: ast::UnaryOp::Neg,
            operand,
        } => literal(operand, loops).map(|x| -x),
        K::Binary { op, lhs, rhs } => {
            let (a, b) = (literal(lhs, loops)?, literal(rhs, loops)?);
            match op {
                ast::BinaryOp::Add => Some(a + b),
                ast::BinaryOp::Sub => Some(a - b),
                ast::BinaryOp::Mul => Some(a * b),
                ast::BinaryOp::Div => Some(a / b),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Where element `k` of `array` is entered: in its slot (by its name if, as cannot be, its
/// array was not declared).
fn element_at(array: Option<Array>, k: u32) -> At {
    array
        .and_then(|a| a.element(i64::from(k)))
        .map_or(At::Name, At::Element)
}

/// `name[k]`, an element's segment, as `format!("{name}[{k}]")` writes it, without the
/// formatting machinery (a scheme written with loops names millions).
fn element(name: &str, k: i64) -> String {
    let mut digits = itoa::Buffer::new();
    let digits = digits.format(k);
    let mut s = String::with_capacity(name.len() + digits.len() + 2);
    s.push_str(name);
    s.push('[');
    s.push_str(digits);
    s.push(']');
    s
}

/// `a.b[2].` for the names `a`, `b[2]`: the start of a full name.
fn prefix_of(names: &[Cow<'_, str>]) -> String {
    let mut s = String::new();
    for n in names {
        s.push_str(n);
        s.push('.');
    }
    s
}
