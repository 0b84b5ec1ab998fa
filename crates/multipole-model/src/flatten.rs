//! Instantiation of a scheme: instances from templates, parameter overrides, connections and
//! processes, into a [`FlatModel`].

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::rc::Rc;

use fnv::FnvHashMap;
use smallvec::SmallVec;

use multipole_syntax::ast::{self, FlowSign, SchemeItem};
use multipole_syntax::{Code, Diagnostic, Span};

use crate::classes::{EntryKind, Library, Template};
use crate::eval;
use crate::flat::*;
use crate::groups::Groups;
use crate::lower::{Lowerer, Names, Scopes, did_you_mean, did_you_mean_ranked};
use crate::units;
use petgraph::unionfind::UnionFind;

mod compose;
mod instances;
mod processes;

use compose::{Arg, ChildSpec, Held, Mods, Ns, Own, Wire};

/// Flattens the scheme named `scheme` (qualified, or simple when that is unique).
/// Returns the model when there were no errors, and every diagnostic found.
pub fn flatten(lib: &Library, scheme: &str) -> (Option<FlatModel>, Vec<Diagnostic>) {
    match find_scheme(lib, scheme) {
        Some(e) => flatten_entry(lib, e, None),
        None => (None, vec![unknown_scheme(lib, scheme)]),
    }
}

/// Flattens as [`flatten`] does, taking the scheme's own items out of the library as it goes:
/// each instance declaration is freed once placed and each connection once bound, so that a
/// large scheme's syntax tree is not held beside its whole flat model. The library keeps its
/// classes and its other schemes (a base scheme's items are borrowed), but no longer this
/// scheme's items: it is for the last use of the library, as `check`'s last scheme or a run's.
pub fn flatten_taking(lib: &mut Library, scheme: &str) -> (Option<FlatModel>, Vec<Diagnostic>) {
    match find_scheme(lib, scheme) {
        Some(e) => {
            let own = lib.take_scheme_items(e);
            flatten_entry(lib, e, Some(own))
        }
        None => (None, vec![unknown_scheme(lib, scheme)]),
    }
}

/// No scheme `scheme`: the diagnostic, with the schemes there are.
fn unknown_scheme(lib: &Library, scheme: &str) -> Diagnostic {
    let names: Vec<String> = lib
        .entries
        .iter()
        .filter(|e| e.kind == EntryKind::Scheme)
        .map(|e| e.qualified.to_string())
        .collect();
    Diagnostic::new(
        Code::UnknownScheme,
        Span::NONE,
        format!("no scheme `{scheme}`"),
    )
    .with_note(if names.is_empty() {
        "the files declare no scheme".to_string()
    } else {
        format!("schemes: {}", names.join(", "))
    })
}

/// Flattens scheme `e`, whose own items are `own` when they were taken out of the library.
fn flatten_entry(
    lib: &Library,
    e: usize,
    own: Option<ast::SchemeItems>,
) -> (Option<FlatModel>, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let decl = lib.scheme_decl(e);
    // The names of the scheme's own plain items, when they were taken: kept while it is
    // flattened, which reads them where they are.
    let mut taken_names = ast::PlainNames::default();
    let items = if decl.base.is_none() {
        match own {
            Some(own) => {
                let (list, names) = own.into_parts();
                taken_names = names;
                SchemeItems::Own(list, &taken_names)
            }
            None => {
                let (list, names) = decl.items.parts();
                SchemeItems::File(list, names)
            }
        }
    } else {
        match scheme_items(lib, e, own, &mut Vec::new(), &mut diags) {
            Some(items) => SchemeItems::Merged(items),
            None => return (None, diags),
        }
    };
    let mut cx = Flattener {
        lib,
        model: FlatModel {
            name: lib.entries[e].qualified.to_string(),
            instances: Vec::new(),
            vars: Vec::new(),
            members: Vec::new(),
            relations: Vec::new(),
            states: Vec::new(),
            splits: Vec::new(),
            modes: Vec::new(),
            bindings: Vec::new(),
            definitions: Vec::new(),
            static_process: None,
            dynamic_process: None,
            structural: Vec::new(),
        },
        diags: &mut diags,
        instances: instances::InstanceTable::default(),
        scratch: String::new(),
        mods: Mods::default(),
        loop_args: FnvHashMap::default(),
        unrolled: 0,
        reported_size: false,
        last_loops: None,
        at_place: AtPlace::default(),
        flow_links: Vec::new(),
        scheme_shared: Vec::new(),
        shared_used: HashSet::new(),
        second_ends: Vec::new(),
        scheme_params: FnvHashMap::default(),
        unresolved: HashMap::new(),
        unresolvable: FnvHashMap::default(),
        units_checked: HashSet::new(),
        instance_hints: MAX_INSTANCE_HINTS,
        members_of: vec![u32::MAX; lib.templates.len()],
        plain: vec![None; lib.templates.len()],
    };
    // Each item is seen from the scope of the scheme that declares it (a base scheme may be in
    // another file, with other imports).
    let mut scopes: FnvHashMap<usize, crate::classes::Scope> = FnvHashMap::default();
    let (mut instances, mut wires) = (0, 0);
    // The items of one scheme come one after another: its scope is made once a run, and looked
    // for again only by its `use` items, which are few.
    let mut last = None;
    let scope_of = |owner: usize| lib.scopes[lib.entries[owner].file].clone();
    for (item, owner) in items.each(e) {
        if last != Some(owner) {
            last = Some(owner);
            scopes.entry(owner).or_insert_with(|| scope_of(owner));
        }
        match item {
            Seen::Item(SchemeItem::Use(u)) => {
                let scope = scopes.entry(owner).or_insert_with(|| scope_of(owner));
                lib.add_use(scope, u, cx.diags);
            }
            Seen::Item(SchemeItem::Instance(_)) | Seen::Instance => instances += 1,
            Seen::Item(SchemeItem::Connect(_) | SchemeItem::For(_) | SchemeItem::Modify(_))
            | Seen::Connect => wires += 1,
            Seen::Item(SchemeItem::Param(_) | SchemeItem::Process(_)) => {}
        }
    }
    for (item, _) in items.each(e) {
        if let Seen::Item(SchemeItem::Param(m)) = item {
            cx.scheme_param(&decl.name, m);
        }
    }
    // The items taken apart: the instances to place, the wiring in the order written, the
    // processes for the end. An owned instance or connection moves to where it is used, and is
    // freed there; a plain one is read where its names are, which are freed once the scheme's
    // body is made; an owned loop or modification is kept aside and borrowed.
    let mut children = Vec::with_capacity(instances);
    let mut slots: Vec<Slot<'_>> = Vec::with_capacity(wires);
    let mut kept: Vec<SchemeItem> = Vec::new();
    let mut processes: Vec<ItemRef<'_>> = Vec::new();
    // The scope of the run of items before, kept.
    let mut run: Option<(usize, &crate::classes::Scope)> = None;
    let mut scope_of = |owner: usize| match run {
        Some((o, scope)) if o == owner => scope,
        _ => run.insert((owner, &scopes[&owner])).1,
    };
    for (item, owner) in items.into_each(e) {
        match item {
            Taken::Kept(ItemRef::File(item)) => match item {
                SchemeItem::Instance(i) => {
                    let class = cx.scheme_class(scope_of(owner), &i.class);
                    children.push(ChildSpec {
                        decl: Held::Ref(i),
                        class: class.map(|c| c as u32),
                    });
                }
                SchemeItem::Connect(c) => slots.push(Slot::Wire(Wire::Connect(Held::Ref(c)))),
                SchemeItem::For(f) => slots.push(Slot::Wire(Wire::For(f))),
                SchemeItem::Modify(m) => slots.push(Slot::Wire(Wire::Modify(m))),
                SchemeItem::Process(_) => processes.push(ItemRef::File(item)),
                SchemeItem::Use(_) | SchemeItem::Param(_) => {}
            },
            Taken::Kept(ItemRef::Owned(item)) => match item {
                SchemeItem::Instance(i) => {
                    let class = cx.scheme_class(scope_of(owner), &i.class);
                    children.push(ChildSpec {
                        decl: Held::Own(i),
                        class: class.map(|c| c as u32),
                    });
                }
                SchemeItem::Connect(c) => slots.push(Slot::Wire(Wire::Connect(Held::Own(c)))),
                SchemeItem::For(_) | SchemeItem::Modify(_) => {
                    slots.push(Slot::Kept(kept.len()));
                    kept.push(item);
                }
                SchemeItem::Process(_) => processes.push(ItemRef::Owned(item)),
                SchemeItem::Use(_) | SchemeItem::Param(_) => {}
            },
            Taken::Kept(item @ ItemRef::Amended(_)) => processes.push(item),
            Taken::Instance(names, p) => {
                let i = names.instance(p);
                let class =
                    cx.scheme_class(scope_of(owner), &ast::Path::written(i.class, i.class_span));
                children.push(ChildSpec {
                    decl: Held::Plain(names, p),
                    class: class.map(|c| c as u32),
                });
            }
            Taken::Connect(names, p) => {
                slots.push(Slot::Wire(Wire::Connect(Held::Plain(names, p))))
            }
        }
    }
    let wiring: Vec<Wire<'_>> = slots
        .into_iter()
        .map(|slot| match slot {
            Slot::Wire(w) => w,
            Slot::Kept(k) => match &kept[k] {
                SchemeItem::For(f) => Wire::For(f),
                SchemeItem::Modify(m) => Wire::Modify(m),
                _ => unreachable!("only loops and modifications are kept"),
            },
        })
        .collect();
    let shared: HashMap<String, VarId> = cx
        .scheme_shared
        .iter()
        .map(|&v| (cx.model.var_name(v).to_string(), v))
        .collect();
    let ns = Ns {
        prefix: String::new(),
        own: Own::Scheme,
        shared: Rc::new(shared),
        depth: 0,
        instance: None,
    };
    cx.body(&ns, children, wiring);
    // A class not found is reported once, at its first use, with the count of the others.
    let mut unresolved: Vec<(usize, u32)> = cx.unresolved.values().copied().collect();
    unresolved.sort_unstable();
    for (d, uses) in unresolved {
        if uses > 1 {
            cx.diags[d].notes.push(format!(
                "{} instances use this class; only the first is reported",
                uses
            ));
        }
    }
    cx.unused_modifications();
    cx.model.structural.sort_unstable();
    cx.model.structural.dedup();
    cx.flow_nodes();
    cx.check_bindings();
    let mut seen: HashMap<ast::ProcessKind, Span> = HashMap::new();
    for item in &processes {
        if let SchemeItem::Process(p) = item.get() {
            if let Some(prev) = seen.insert(p.kind, p.span) {
                cx.diags.push(
                    Diagnostic::new(
                        Code::ProcessSetting,
                        p.span,
                        format!("a second `{}` process", p.kind.keyword()),
                    )
                    .with_label(prev, "the first one")
                    .with_note("a scheme has at most one static and one dynamic process"),
                );
                continue;
            }
            cx.process(p);
        }
    }
    cx.note_repeats();
    drop(processes);
    // Nothing reads the plain items' names from here: their memory is there for what follows.
    drop(std::mem::take(&mut taken_names));
    let mut model = cx.model;
    // The vectors grew by doubling; what follows (planning, the run) keeps the model, and at a
    // million components the spare capacity is hundreds of MB.
    model.instances.shrink_to_fit();
    model.vars.shrink_to_fit();
    model.relations.shrink_to_fit();
    model.states.shrink_to_fit();
    model.bindings.shrink_to_fit();
    // Made as the variables are, in their order.
    debug_assert!(model.definitions.is_sorted_by_key(|d| d.0));
    dedup(&mut diags);
    let failed = diags.iter().any(Diagnostic::is_error);
    ((!failed).then_some(model), diags)
}

/// A variable with its unit, for messages: `` `a.p` [Pa] ``.
fn named(v: &VarView) -> String {
    format!("`{}` [{}]", v.name, v.unit.as_deref().unwrap_or(""))
}

/// Two variables whose units cannot meet, each labelled where it is declared.
fn units_differ(at: Span, message: String, label: &str, a: &VarView, b: &VarView) -> Diagnostic {
    Diagnostic::new(Code::ConflictingConnection, at, message)
        .with_primary_label(label)
        .with_label(a.span, format!("`{}` declared here", a.name))
        .with_label(b.span, format!("`{}` declared here", b.name))
}

/// The same diagnostic once: a mistake in a composite class is found in each of its instances.
fn dedup(diags: &mut Vec<Diagnostic>) {
    let mut seen: HashSet<(Code, u32, u32, u32, String)> = HashSet::new();
    diags.retain(|d| {
        seen.insert((
            d.code,
            d.primary.file.0,
            d.primary.start,
            d.primary.end,
            d.message.clone(),
        ))
    });
}

/// A scheme's items with its base schemes' first (`scheme B extends A`), each with the scheme
/// that declares it. A derived scheme's instance or parameter replaces the base's of the same
/// name (in the base's place), a process replaces the base's of its kind (or amends it, written
/// `static extends { ... }`); connections, loops and modifications add to the base's.
/// The scheme's own items are `own` when they were taken out of the library.
fn scheme_items<'l>(
    lib: &'l Library,
    e: usize,
    own: Option<ast::SchemeItems>,
    stack: &mut Vec<usize>,
    diags: &mut Vec<Diagnostic>,
) -> Option<Vec<(ItemRef<'l>, usize)>> {
    let decl = lib.scheme_decl(e);
    let count = own.as_ref().map_or(decl.items.len(), ast::SchemeItems::len);
    let mut items: Vec<(ItemRef<'l>, usize)> = Vec::with_capacity(count);
    if let Some(base) = &decl.base {
        let scope = &lib.scopes[lib.entries[e].file];
        let b = match lib.resolve(scope, base) {
            Ok(b) if lib.entries[b].kind == EntryKind::Scheme => b,
            Ok(b) => {
                diags.push(
                    Diagnostic::new(
                        Code::NotAClass,
                        base.span,
                        format!("`{}` is a class, not a scheme", base.dotted()),
                    )
                    .with_label(lib.entries[b].name_span, "declared here")
                    .with_note("a scheme extends a scheme; a class extends classes"),
                );
                return None;
            }
            Err(_) => {
                let names: Vec<String> = lib
                    .entries
                    .iter()
                    .filter(|x| x.kind == EntryKind::Scheme)
                    .map(|x| x.qualified.rsplit('.').next().unwrap_or("").to_string())
                    .collect();
                let mut d = Diagnostic::new(
                    Code::UnknownScheme,
                    base.span,
                    format!("no scheme `{}` to extend", base.dotted()),
                )
                .with_primary_label("unknown base scheme");
                if let Some(note) = did_you_mean(&base.dotted(), &names) {
                    d = d.with_note(note);
                }
                diags.push(d);
                return None;
            }
        };
        if b == e || stack.contains(&b) {
            diags.push(
                Diagnostic::new(
                    Code::CyclicInheritance,
                    base.span,
                    format!("scheme `{}` extends itself", lib.entries[e].qualified),
                )
                .with_primary_label("through this base"),
            );
            return None;
        }
        stack.push(e);
        items = scheme_items(lib, b, None, stack, diags)?;
        stack.pop();
    }
    let key = |item: &SchemeItem| -> Option<(u8, String)> {
        match item {
            SchemeItem::Instance(i) => Some((0, i.name.name.to_string())),
            SchemeItem::Param(m) => match &m.kind {
                ast::MemberKind::Decl(d) => Some((1, d.name.name.to_string())),
                _ => None,
            },
            SchemeItem::Process(p) => Some((2, p.kind.keyword().to_string())),
            _ => None,
        }
    };
    // Where each of the bases' named items is (a map, not a search: a derived scheme of a large
    // base would be quadratic).
    let mut inherited: HashMap<(u8, String), usize> = HashMap::new();
    for (at, (x, _)) in items.iter().enumerate() {
        if let Some(k) = key(x.get()) {
            inherited.entry(k).or_insert(at);
        }
    }
    // A derived scheme's items are read as declarations, its plain ones made into them.
    let mine: Box<dyn Iterator<Item = ItemRef<'l>>> = match own {
        Some(own) => Box::new(own.into_full().map(ItemRef::Owned)),
        None => Box::new(decl.items.full().map(|item| match item {
            Cow::Borrowed(item) => ItemRef::File(item),
            Cow::Owned(item) => ItemRef::Owned(item),
        })),
    };
    for item in mine {
        let replaced = if inherited.is_empty() {
            None
        } else {
            key(item.get()).and_then(|k| inherited.get(&k).copied())
        };
        match (replaced, item.get()) {
            (Some(at), SchemeItem::Process(p)) if p.amend => {
                let SchemeItem::Process(base) = items[at].0.get() else {
                    unreachable!("the key of a process");
                };
                let merged = amend(base, p);
                items[at] = (
                    ItemRef::Amended(Box::new(SchemeItem::Process(Box::new(merged)))),
                    e,
                );
            }
            (Some(at), _) => items[at] = (item, e),
            (None, _) => items.push((item, e)),
        }
    }
    Some(items)
}

/// A scheme's items as flattening reads them: its own when it has no base (taken out of the
/// library, or the file's, with the names their plain items are read through), else its
/// bases' merged with its own ([`scheme_items`]). Read in place, without a list of references
/// to them: a large scheme has tens of millions of items.
enum SchemeItems<'l> {
    Own(Vec<ast::Stored>, &'l ast::PlainNames),
    File(&'l [ast::Stored], &'l ast::PlainNames),
    Merged(Vec<(ItemRef<'l>, usize)>),
}

impl<'l> SchemeItems<'l> {
    /// Each item with the scheme that declares it (`e` for a scheme's own): a plain one only
    /// as what it is, not read.
    fn each(&self, e: usize) -> Box<dyn Iterator<Item = (Seen<'_>, usize)> + '_> {
        fn seen(i: &ast::Stored) -> Seen<'_> {
            match i {
                ast::Stored::Item(item) => Seen::Item(item),
                ast::Stored::Instance(_) => Seen::Instance,
                ast::Stored::Connect(_) => Seen::Connect,
            }
        }
        match self {
            SchemeItems::Own(items, _) => Box::new(items.iter().map(move |i| (seen(i), e))),
            SchemeItems::File(items, _) => Box::new(items.iter().map(move |i| (seen(i), e))),
            SchemeItems::Merged(items) => {
                Box::new(items.iter().map(|(i, o)| (Seen::Item(i.get()), *o)))
            }
        }
    }

    /// The items, taken.
    fn into_each(self, e: usize) -> Box<dyn Iterator<Item = (Taken<'l>, usize)> + 'l> {
        match self {
            SchemeItems::Own(items, names) => Box::new(items.into_iter().map(move |i| {
                let item = match i {
                    ast::Stored::Item(item) => Taken::Kept(ItemRef::Owned(item)),
                    ast::Stored::Instance(p) => Taken::Instance(names, p),
                    ast::Stored::Connect(p) => Taken::Connect(names, p),
                };
                (item, e)
            })),
            SchemeItems::File(items, names) => Box::new(items.iter().map(move |i| {
                let item = match i {
                    ast::Stored::Item(item) => Taken::Kept(ItemRef::File(item)),
                    ast::Stored::Instance(p) => Taken::Instance(names, *p),
                    ast::Stored::Connect(p) => Taken::Connect(names, *p),
                };
                (item, e)
            })),
            SchemeItems::Merged(items) => {
                Box::new(items.into_iter().map(|(i, o)| (Taken::Kept(i), o)))
            }
        }
    }
}

/// Where a scheme's wiring item is while its items are taken apart: ready, or kept aside (an
/// owned loop or modification, borrowed once every item is taken).
enum Slot<'l> {
    Wire(Wire<'l>),
    Kept(usize),
}

/// A scheme's item kept as a declaration, as flattening reads it: the file's own, one taken
/// out of the library, or a base's process amended by a derived scheme. Three words: a large
/// scheme has millions.
enum ItemRef<'l> {
    File(&'l SchemeItem),
    Owned(SchemeItem),
    Amended(Box<SchemeItem>),
}

impl ItemRef<'_> {
    fn get(&self) -> &SchemeItem {
        match self {
            ItemRef::File(item) => item,
            ItemRef::Owned(item) => item,
            ItemRef::Amended(item) => item,
        }
    }
}

/// A scheme's item as its items are counted: kept as a declaration, or a plain instance or
/// connection.
enum Seen<'l> {
    Item(&'l SchemeItem),
    Instance,
    Connect,
}

/// A scheme's item as its items are taken apart: kept as a declaration, or a plain instance or
/// connection read where its names are.
enum Taken<'l> {
    Kept(ItemRef<'l>),
    Instance(&'l ast::PlainNames, ast::Plain),
    Connect(&'l ast::PlainNames, ast::Plain),
}

/// A base scheme's process amended by a derived one's: a setting, a sweep or a source given
/// again replaces the base's; records, plots and summaries add to them.
fn amend(base: &ast::ProcessBlock, by: &ast::ProcessBlock) -> ast::ProcessBlock {
    use ast::ProcessItemKind as K;
    let key = |k: &K| -> Option<String> {
        Some(match k {
            K::Sweep { target, .. } => format!("sweep {}", target.dotted()),
            K::Input { target, .. } => format!("input {}", target.dotted()),
            K::Iterate(_) => "iterate".into(),
            K::Tolerance(_) => "tolerance".into(),
            K::Method(_) => "method".into(),
            K::Step(_) => "step".into(),
            K::Until(_) => "until".into(),
            K::Init(_) => "init".into(),
            K::Sample { .. } => "sample".into(),
            K::Record { .. } | K::Plot { .. } | K::Summary(_) | K::Surface { .. } => return None,
        })
    };
    let mut items = base.items.clone();
    for item in &by.items {
        match key(&item.kind)
            .and_then(|k| items.iter().position(|x| key(&x.kind) == Some(k.clone())))
        {
            Some(at) => items[at] = item.clone(),
            None => items.push(item.clone()),
        }
    }
    ast::ProcessBlock {
        docs: by.docs.clone(),
        kind: by.kind,
        amend: false,
        items,
        span: by.span,
    }
}

fn find_scheme(lib: &Library, name: &str) -> Option<usize> {
    if let Some(&e) = lib.by_name.get(name) {
        return (lib.entries[e].kind == EntryKind::Scheme).then_some(e);
    }
    let mut found = lib.entries.iter().enumerate().filter(|(_, e)| {
        e.kind == EntryKind::Scheme && e.qualified.rsplit('.').next() == Some(name)
    });
    let first = found.next()?;
    found.next().is_none().then_some(first.0)
}

/// An instance's template and the id of its first variable.
type Placed<'a> = (&'a Template, u32);

struct Flattener<'a> {
    lib: &'a Library,
    model: FlatModel,
    diags: &'a mut Vec<Diagnostic>,
    /// Instance full name (`line.t[3]`) to its template with the id of its first variable;
    /// none when its class has errors (reported where the class is), so that paths through it
    /// are not reported again. In the order placed.
    instances: instances::InstanceTable<'a>,
    /// Room for an array's full name while it is looked up in `instances` (a loop's connections
    /// look one up for each end, millions in a large scheme).
    scratch: String,
    /// The modifications waiting for their instances.
    mods: Mods,
    /// The arguments of each modification in a loop that reads no loop variable (by the
    /// address of its syntax), lowered in the namespace whose loops are being unrolled: the
    /// iterations after the first share them. Cleared as each namespace's loops are unrolled.
    loop_args: FnvHashMap<usize, Rc<[Arg]>>,
    /// How many items the loops have unrolled, for [`compose::MAX_UNROLLED`].
    unrolled: usize,
    /// Whether a scheme too big to make was reported.
    reported_size: bool,
    /// The loop variables the last connection made by a loop was given, shared with the next
    /// one while they are the same (the connections of one iteration).
    last_loops: Option<Rc<compose::Loops>>,
    /// How many diagnostics of a code each place of the text has had, where one item can fail
    /// many times over (see [`MAX_AT_ONE_PLACE`]).
    at_place: AtPlace,
    /// Flows joined by port connections (each pair with its signs), closed into nodes at the
    /// end.
    flow_links: Vec<(VarId, FlowSign, VarId, FlowSign, Span)>,
    /// The scheme's parameters declared `shared`.
    scheme_shared: Vec<VarId>,
    /// Shared parameters that some instance has a parameter of the name of.
    shared_used: HashSet<VarId>,
    /// Where each binding's second end is written, for the warning when the same two poles are
    /// connected again. Repeats are found once everything is bound, among the bindings that
    /// join what was already joined ([`Flattener::repeated_bindings`]): a hash map of the pairs
    /// bound so far was 100 MB at the 10⁶ chain's peak, while its connections' syntax was still
    /// held.
    second_ends: Vec<Span>,
    /// The scheme's own parameters, by name.
    scheme_params: FnvHashMap<String, VarId>,
    /// Class names not found: the diagnostic of the first use and the number of uses.
    unresolved: HashMap<String, (usize, u32)>,
    /// The class names not found in each scope (by its address), not looked for again.
    unresolvable: FnvHashMap<usize, HashSet<String>>,
    /// The instance declarations inside classes whose arguments' units have been checked
    /// (once per declaration, not per instance of the class), by where they start.
    units_checked: HashSet<(u32, u32)>,
    /// How many more diagnostics may look through every instance's name for a "did you mean"
    /// ([`MAX_INSTANCE_HINTS`]).
    instance_hints: u32,
    /// Each class's first member in `FlatModel::members`, once an instance of it is placed
    /// (`u32::MAX` before): the members are the class's, whatever its instances.
    members_of: Vec<u32>,
    /// Each class's variables, relations, states, splits and modes in plain lists, made when
    /// its first instance is placed: see [`Plain`].
    plain: Vec<Option<Rc<Plain<'a>>>>,
}

/// A template's variables, relations, states, splits and modes in plain lists, for placing its
/// instances. The template keeps them in persistent vectors (shared with the classes that
/// extend it), and each walk of one begins with an iterator of 136 bytes built and copied: at a
/// million instances and seven walks each, that was a tenth of placing them.
struct Plain<'a> {
    vars: Vec<&'a crate::classes::TVar>,
    relations: Vec<&'a (std::sync::Arc<RelKind>, Span)>,
    states: Vec<&'a crate::classes::TState>,
    splits: Vec<&'a (VarId, VarId)>,
    modes: Vec<&'a (VarId, Expr, Expr)>,
}

/// The diagnostics that look through every instance's name for a "did you mean" (an unknown
/// instance, a modification of none, a shared parameter nobody reads), at most: each such hint
/// costs the whole scheme, and a scheme of 10⁴ instances with 10⁴ unknown ones took 104 s to
/// check when each had its hint. The diagnostics after these are reported without one.
const MAX_INSTANCE_HINTS: u32 = 100;

/// The diagnostics of one code kept at one place of the text, at most. An item of a loop is
/// resolved once for each iteration, and an item of a class once for each of its instances, so a
/// mistake in one (`connect t[i].b = u.a;` with no `u`, an index past the end) fails as many
/// times over: a loop of 10⁶ iterations made 10⁶ diagnostics, 1.3 GB and 5 s at 2 × 10⁶, and
/// with a long name in each message more than the memory there is. The rest are counted, not
/// made, and the first one says how many there were.
const MAX_AT_ONE_PLACE: u32 = 3;

/// How many diagnostics of each code each place of the text has had ([`MAX_AT_ONE_PLACE`]).
#[derive(Default)]
struct AtPlace(FnvHashMap<(Code, u32, u32, u32), u32>);

impl AtPlace {
    /// Whether a diagnostic of `code` at `at` is one too many there: then it is only counted,
    /// and the caller makes nothing.
    fn repeated(&mut self, code: Code, at: Span) -> bool {
        let n = self
            .0
            .entry((code, at.file.0, at.start, at.end))
            .or_insert(0);
        *n += 1;
        *n > MAX_AT_ONE_PLACE
    }

    /// Keeps `d` in `diags`, unless it is one too many at its place ([`Self::repeated`]).
    fn keep(&mut self, diags: &mut Vec<Diagnostic>, d: Diagnostic) {
        if !self.repeated(d.code, d.primary) {
            diags.push(d);
        }
    }
}

impl Flattener<'_> {
    /// Keeps a diagnostic, unless its place has had [`MAX_AT_ONE_PLACE`] of its code already:
    /// then it is only counted. Where making one costs a search (a hint among every
    /// instance's name, or a member's), the place is asked first ([`AtPlace::repeated`]) and
    /// nothing is made.
    fn report(&mut self, d: Diagnostic) {
        self.at_place.keep(self.diags, d);
    }

    /// Keeps each of `found` as [`Self::report`] does (a lowered expression's, which a loop
    /// may make once an iteration); whether there were none.
    fn report_all(&mut self, found: Vec<Diagnostic>) -> bool {
        let none = found.is_empty();
        for d in found {
            self.report(d);
        }
        none
    }

    /// Tells, on the first diagnostic of each place that had more than it kept, how many it had.
    fn note_repeats(&mut self) {
        let mut over: FnvHashMap<(Code, u32, u32, u32), u32> = std::mem::take(&mut self.at_place.0)
            .into_iter()
            .filter(|&(_, n)| n > MAX_AT_ONE_PLACE)
            .collect();
        if over.is_empty() {
            return;
        }
        for d in self.diags.iter_mut() {
            let at = d.primary;
            if let Some(n) = over.remove(&(d.code, at.file.0, at.start, at.end)) {
                d.notes.push(format!(
                    "{n} like this one here in all, one each time a loop repeats the item or \
                     an instance of its class places it; only the first {MAX_AT_ONE_PLACE} are \
                     kept"
                ));
            }
        }
    }

    /// Whether one more diagnostic may look through every instance for its hint.
    fn instance_hint(&mut self) -> bool {
        let left = self.instance_hints > 0;
        self.instance_hints = self.instance_hints.saturating_sub(1);
        left
    }
}

/// Names in a scheme's expressions (its parameters' values, instance arguments): the scheme's
/// parameters.
struct SchemeNames<'a>(&'a FnvHashMap<String, VarId>);

impl Names for SchemeNames<'_> {
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>> {
        self.0.get(name).map(|v| Ok(*v))
    }
    fn candidates(&self) -> Vec<String> {
        self.0.keys().cloned().collect()
    }
}

/// The first dotted name in an expression, if any.
fn dotted_name(e: &ast::Expr) -> Option<&ast::Path> {
    use ast::ExprKind as K;
    match &e.kind {
        K::Path(p) => (p.len() > 1).then_some(p),
        K::Number { .. } | K::Bool(_) => None,
        K::Call { args, .. } | K::List(args) => args.iter().find_map(dotted_name),
        K::Unary { operand, .. } => dotted_name(operand),
        K::Binary { lhs, rhs, .. } => dotted_name(lhs).or_else(|| dotted_name(rhs)),
        K::If {
            cond,
            then,
            otherwise,
        } => dotted_name(cond)
            .or_else(|| dotted_name(then))
            .or_else(|| dotted_name(otherwise)),
    }
}

impl<'a> Flattener<'a> {
    /// A scheme expression lowered: a constant, or one that reads the scheme's parameters.
    /// Reading another instance's member is an error (E0106).
    fn scheme_expr(&mut self, e: &ast::Expr) -> Option<Expr> {
        if let Some(p) = dotted_name(e) {
            self.report(
                Diagnostic::new(
                    Code::UnknownName,
                    p.span,
                    format!("`{}` cannot be read here", p.dotted()),
                )
                .with_primary_label("a member of an instance")
                .with_note(
                    "an argument or a scheme parameter may read the scheme's parameters only; \
                     connect poles to pass values between instances",
                ),
            );
            return None;
        }
        let mut found = Vec::new();
        let lowered = Lowerer { diags: &mut found }.expr(
            e,
            &SchemeNames(&self.scheme_params),
            &Scopes::default(),
        );
        self.report_all(found).then_some(lowered)
    }

    /// The value of a scheme expression from the scheme's parameters.
    fn scheme_value(&self, e: &Expr) -> f64 {
        eval(
            e,
            &|v| self.model.vars[v.index()].value.get().unwrap_or(f64::NAN),
            &[],
        )
    }

    /// `param temp: degC = 40;` in a scheme: a variable `temp` of the model, of a pseudo
    /// instance named after the scheme; a value that reads earlier scheme parameters keeps its
    /// definition, so that setting or sweeping those moves it.
    fn scheme_param(&mut self, scheme: &ast::Ident, m: &ast::Member) {
        let ast::MemberKind::Decl(d) = &m.kind else {
            return;
        };
        if let Some(&prev) = self.scheme_params.get(d.name.name.as_str()) {
            let prev = self.model.var_span(prev);
            self.report(
                Diagnostic::new(
                    Code::DuplicateMember,
                    d.name.span,
                    format!("a second scheme parameter named `{}`", d.name.name),
                )
                .with_label(prev, "the first one"),
            );
            return;
        }
        if let Some(bad) = d.unit.as_ref().and_then(units::check_declared) {
            self.diags.push(bad);
        }
        let Some(value) = &d.value else {
            self.report(
                Diagnostic::new(
                    Code::BadParameter,
                    d.name.span,
                    format!("scheme parameter `{}` has no value", d.name.name),
                )
                .with_primary_label("declared without a value")
                .with_note(format!("give it one: `param {} = ...;`", d.name.name)),
            );
            return;
        };
        let Some(e) = self.scheme_expr(value) else {
            return;
        };
        if !matches!(value.kind, ast::ExprKind::Number { unit: None, .. }) {
            let target = match d.unit.as_ref().map(|u| units::dimension(&u.text)) {
                Some(Ok(dim)) => units::check::U::Known(
                    dim.into(),
                    d.unit
                        .as_ref()
                        .map(|u| multipole_runtime::Unit::from(u.text.as_str())),
                ),
                _ => units::check::U::Unknown,
            };
            let members = compose::ArgUnits {
                own: compose::Own::Scheme,
                scheme_params: &self.scheme_params,
                model: &self.model,
            };
            let mut c = units::check::Checker::new(&members);
            c.equation(
                "the parameter and its value",
                (target, d.name.span),
                value,
                m.span,
            );
            self.diags.extend(c.diags);
        }
        let v = self.scheme_value(&e);
        let mut reads = false;
        e.visit_vars(&mut |_| reads = true);
        if self.scheme_params.is_empty() {
            self.model.instances.push(Instance {
                name: scheme.name.clone(),
                class: self.model.name.as_str().into(),
                span: scheme.span,
            });
        }
        let id = VarId(self.model.vars.len() as u32);
        self.model.members.push(Member {
            name: d.name.name.clone(),
            bare: true,
            unit: d
                .unit
                .as_ref()
                .map(|u| multipole_runtime::Unit::from(u.text.as_str())),
            span: d.name.span,
        });
        self.model.vars.push(Var::new(
            VarKind::Param,
            InstanceId(self.model.instances.len() as u32 - 1),
            self.model.members.len() as u32 - 1,
            v.into(),
        ));
        if reads {
            self.model.definitions.push((id, Shaped::own(e)));
        }
        self.scheme_params.insert(d.name.name.to_string(), id);
        if d.shared {
            self.scheme_shared.push(id);
        }
    }

    /// The class of a scheme's instance; none when it cannot be used (reported once per
    /// class name).
    fn scheme_class(&mut self, scope: &crate::classes::Scope, path: &ast::Path) -> Option<usize> {
        // A class not found in this scope is not looked for again: its diagnostic, with its
        // hints over every class, was 37 µs an instance (10⁵ instances of a misspelt class,
        // 3.7 s; with a library of 10⁵ classes, hours).
        let scope_at = std::ptr::from_ref(scope) as usize;
        if self
            .unresolvable
            .get(&scope_at)
            .is_some_and(|names| names.contains(path.names()))
        {
            if let Some(seen) = self.unresolved.get_mut(&path.dotted()) {
                seen.1 += 1;
            }
            return None;
        }
        let class = match self.lib.resolve(scope, path) {
            Ok(c) => c,
            Err(d) => {
                let n = self.diags.len();
                let seen = self.unresolved.entry(path.dotted()).or_insert((n, 0));
                seen.1 += 1;
                if seen.0 == n {
                    self.diags.push(d);
                }
                self.unresolvable
                    .entry(scope_at)
                    .or_default()
                    .insert(path.names().to_string());
                return None;
            }
        };
        if self.lib.entries[class].kind == EntryKind::Scheme {
            self.report(
                Diagnostic::new(
                    Code::NotAClass,
                    path.span,
                    format!("`{}` is a scheme, not a class", path.dotted()),
                )
                .with_label(self.lib.entries[class].name_span, "declared here")
                .with_note(
                    "schemes cannot be nested; make the circuit a class, or extend the scheme",
                ),
            );
            return None;
        }
        Some(class)
    }

    /// Places instance `name` of class `class` in namespace `ns`, with its arguments: its
    /// variables, relations and rules, and for a composite class everything inside it.
    /// Whether the argument `name` is the first of its name among `given` (an instance's, or a
    /// modification's); a second one is reported and is to be skipped.
    pub(super) fn first_given<'n>(
        &mut self,
        given: &mut FnvHashMap<&'n str, Span>,
        name: &'n str,
        span: Span,
    ) -> bool {
        let Some(prev) = given.insert(name, span) else {
            return true;
        };
        self.report(
            Diagnostic::new(
                Code::DuplicateInstance,
                span,
                format!("`{name}` given twice"),
            )
            .with_label(prev, "first given here"),
        );
        false
    }

    /// Places instance `name` of class `class`, declared by `i`, with `args`: its variables,
    /// relations, states and the like, then its own body if its class has one. It is `entered`
    /// by its place among the scheme's children when it is one of them
    /// ([`InstanceTable::adopt`](instances::InstanceTable::adopt)), in its slot when it is an
    /// array's element, by its name otherwise. Its first variable, or
    /// none when it is not placed (reported).
    fn place(
        &mut self,
        ns: &Ns<'a>,
        name: String,
        i: &ast::InstanceDecl,
        class: usize,
        args: Vec<Arg>,
        entered: instances::At,
    ) -> Option<u32> {
        // A class with errors was reported where it is declared.
        let Some(t) = &self.lib.templates[class] else {
            self.instances
                .not_placed(&self.model.instances, name.into(), entered);
            return None;
        };
        if ns.depth >= compose::MAX_DEPTH {
            self.report(
                Diagnostic::new(
                    Code::CyclicComposition,
                    i.name.span,
                    format!(
                        "`{}` would be nested {} levels deep, more than the {} there may be",
                        i.name.name,
                        ns.depth + 1,
                        compose::MAX_DEPTH
                    ),
                )
                .with_primary_label("one level of composition too many")
                .with_note("each class here holds an instance of the next: shorten the chain"),
            );
            self.instances
                .not_placed(&self.model.instances, name.into(), entered);
            return None;
        }
        if self.model.instances.len() >= compose::MAX_INSTANCES {
            self.too_big(i.span, "makes", compose::MAX_INSTANCES, "instances");
            self.instances
                .not_placed(&self.model.instances, name.into(), entered);
            return None;
        }
        let id = InstanceId(self.model.instances.len() as u32);
        let name = ast::Name::from(name);
        self.model.instances.push(Instance {
            name: name.clone(),
            class: self.lib.entries[class].qualified.clone(),
            span: i.name.span,
        });
        let base = self.model.vars.len() as u32;
        self.instances
            .placed(&self.model.instances, id, t, base, entered);
        let at = |v: VarId| VarId(v.0 + base);

        // Overrides, as constants; a parameter given by the scheme's parameters keeps that
        // definition too.
        let mut overrides: FnvHashMap<u32, f64> = FnvHashMap::default();
        let mut defined: FnvHashMap<u32, Expr> = FnvHashMap::default();
        let mut given: FnvHashMap<&str, Span> = FnvHashMap::default();
        for arg in &args {
            if !self.first_given(&mut given, &arg.name.name, arg.span) {
                continue;
            }
            let target = t.by_name.get(arg.name.name.as_str()).copied();
            let ok_kind = target
                .map(|v| t.vars[v as usize].kind)
                .filter(|k| k.settable());
            let Some(target) = target.filter(|_| ok_kind.is_some()) else {
                let settable: Vec<String> = t
                    .vars
                    .iter()
                    .filter(|v| v.kind.settable())
                    .map(|v| v.name.clone())
                    .collect();
                let mut d = Diagnostic::new(
                    Code::BadOverride,
                    arg.name.span,
                    match target {
                        Some(v) => format!(
                            "`{}` is a {} of `{}`; only parameters, inputs, states and splits take values",
                            arg.name.name,
                            t.vars[v as usize].kind.keyword(),
                            i.class.dotted()
                        ),
                        None => format!(
                            "`{}` has no parameter `{}`",
                            i.class.dotted(),
                            arg.name.name
                        ),
                    },
                );
                // A given parameter before one derived from others: likelier to be meant.
                let ranked: Vec<(String, u8)> = t
                    .vars
                    .iter()
                    .filter(|v| v.kind.settable())
                    .map(|v| {
                        let mut derived = false;
                        if let Some(e) = &v.value {
                            e.visit_vars(&mut |_| derived = true);
                        }
                        (v.name.clone(), u8::from(derived))
                    })
                    .collect();
                if let Some(note) = did_you_mean_ranked(&arg.name.name, &ranked) {
                    d = d.with_note(note);
                } else if !settable.is_empty() {
                    d = d.with_note(format!("it takes: {}", settable.join(", ")));
                }
                self.diags.push(d);
                continue;
            };
            if let Some(e) = &arg.value {
                let mut reads = false;
                e.visit_vars(&mut |_| reads = true);
                overrides.insert(target, self.value_of(e));
                if reads && t.vars[target as usize].kind == VarKind::Param {
                    defined.insert(target, e.clone());
                }
            }
        }
        let plain = self.plain[class]
            .get_or_insert_with(|| {
                Rc::new(Plain {
                    vars: t.vars.iter().map(|v| &**v).collect(),
                    relations: t.relations.iter().collect(),
                    states: t.states.iter().collect(),
                    splits: t.splits.iter().collect(),
                    modes: t.modes.iter().collect(),
                })
            })
            .clone();
        let tvars = &plain.vars;
        // A shared parameter reaches every parameter of its name that is not given.
        for (v, tv) in tvars
            .iter()
            .copied()
            .enumerate()
            .filter(|_| !ns.shared.is_empty())
        {
            if tv.kind != VarKind::Param {
                continue;
            }
            let Some(&sh) = ns.shared.get(&tv.name) else {
                continue;
            };
            self.shared_used.insert(sh);
            if overrides.contains_key(&(v as u32)) {
                continue;
            }
            if let (Some(Ok(a)), Some(Ok(b))) = (
                self.model.var_unit(sh).map(|u| units::dimension(u)),
                tv.unit.as_deref().map(units::dimension),
            ) && !units::same(a, b)
            {
                let shared = &self.model.view(sh);
                self.report(
                    Diagnostic::new(
                        Code::ConflictingConnection,
                        shared.span,
                        format!(
                            "shared {} cannot set `{name}.{}` [{}]",
                            named(shared),
                            tv.name,
                            tv.unit.as_deref().unwrap_or("")
                        ),
                    )
                    .with_primary_label("different units")
                    .with_label(tv.span, "the parameter it would set"),
                );
                continue;
            }
            let value = self.model.var(sh).value.get();
            overrides.insert(v as u32, value.unwrap_or(f64::NAN));
            defined.insert(v as u32, Expr::Var(sh));
        }

        // Values: parameters in dependency order, then the rest from them.
        let n = tvars.len();
        let mut values: Vec<Option<f64>> = vec![None; n];
        let mut state = vec![0u8; n]; // 0 new, 1 active, 2 done
        for (v, tv) in tvars.iter().enumerate() {
            if tv.kind == VarKind::Param {
                self.param_value(tvars, v, &overrides, &mut values, &mut state, i);
            }
        }
        for (v, tv) in tvars.iter().copied().enumerate() {
            if tv.kind == VarKind::Param {
                continue;
            }
            values[v] = if let Some(&o) = overrides.get(&(v as u32)) {
                Some(o)
            } else if tv.kind == VarKind::Mode {
                Some(if tv.initial_mode { 1.0 } else { 0.0 })
            } else if tv.kind == VarKind::State && tv.value.is_none() {
                // A state starts at 0 unless its declaration or the instance says otherwise.
                Some(0.0)
            } else {
                tv.value
                    .as_ref()
                    .map(|e| eval(e, &|p| values[p.index()].unwrap_or(f64::NAN), &[]))
            };
        }
        if self.members_of[class] == u32::MAX {
            self.members_of[class] = self.model.members.len() as u32;
            self.model.members.extend(tvars.iter().map(|tv| Member {
                name: tv.name.as_str().into(),
                bare: false,
                unit: tv.unit.clone(),
                span: tv.span,
            }));
        }
        let members = self.members_of[class];
        for (v, tv) in tvars.iter().copied().enumerate() {
            let definition = match (&tv.value, overrides.contains_key(&(v as u32))) {
                _ if defined.contains_key(&(v as u32)) => {
                    defined.remove(&(v as u32)).map(Shaped::own)
                }
                (Some(e), false) if tv.kind == VarKind::Param && !matches!(**e, Expr::Num(_)) => {
                    let mut reads = false;
                    e.visit_vars(&mut |_| reads = true);
                    reads.then(|| Shaped::of_class(e.clone(), base))
                }
                _ => None,
            };
            self.model
                .vars
                .push(Var::new(tv.kind, id, members + v as u32, values[v].into()));
            if let Some(d) = definition {
                let id = VarId(self.model.vars.len() as u32 - 1);
                self.model.definitions.push((id, d));
            }
        }
        for &(kind, span) in &plain.relations {
            self.model.relations.push(Relation {
                kind: Shaped::of_class(kind.clone(), base),
                instance: id,
                span: *span,
            });
        }
        for &(v, der, span, limit) in &plain.states {
            let limit = limit.clone().map(|(mut lo, mut hi)| {
                lo.map_vars(&at);
                hi.map_vars(&at);
                Box::new((lo, hi))
            });
            self.model.states.push(State {
                var: at(*v),
                der: Shaped::of_class(der.clone(), base),
                der_span: *span,
                limit,
            });
        }
        for &(s, p) in &plain.splits {
            self.model.splits.push(Split {
                var: at(*s),
                partner: at(*p),
            });
        }
        for &(m, on, off) in &plain.modes {
            let (mut on, mut off) = (on.clone(), off.clone());
            on.map_vars(&at);
            off.map_vars(&at);
            self.model.modes.push(Mode {
                var: at(*m),
                on,
                off,
            });
        }
        if t.children.is_empty() && t.wiring.is_empty() {
            return Some(base);
        }
        // A composite class: its own shared parameters join the ones from outside.
        let mut shared = ns.shared.clone();
        if !t.shared.is_empty() {
            let mut more = (*shared).clone();
            for &l in &t.shared {
                more.insert(t.vars[l as usize].name.clone(), at(VarId(l)));
            }
            shared = Rc::new(more);
        }
        let inner = Ns {
            prefix: format!("{name}."),
            own: Own::Class(t, base),
            shared,
            depth: ns.depth + 1,
            instance: Some(id),
        };
        let children = t
            .children
            .iter()
            .map(|c| ChildSpec {
                decl: Held::Ref(&c.decl),
                class: Some(c.class as u32),
            })
            .collect();
        let wiring = t.wiring.iter().map(|w| Wire::from(w.as_ref())).collect();
        self.body(&inner, children, wiring);
        Some(base)
    }

    fn param_value(
        &mut self,
        vars: &[&crate::classes::TVar],
        v: usize,
        overrides: &FnvHashMap<u32, f64>,
        values: &mut [Option<f64>],
        state: &mut [u8],
        inst: &ast::InstanceDecl,
    ) -> Option<f64> {
        if state[v] == 2 {
            return values[v];
        }
        if state[v] == 1 {
            self.report(
                Diagnostic::new(
                    Code::BadParameter,
                    vars[v].span,
                    format!("parameter `{}` depends on itself", vars[v].name),
                )
                .with_label(inst.name.span, "in this instance"),
            );
            state[v] = 2;
            return None;
        }
        state[v] = 1;
        let value = if let Some(&o) = overrides.get(&(v as u32)) {
            Some(o)
        } else if let Some(e) = &vars[v].value {
            let mut deps = Vec::new();
            e.visit_vars(&mut |d| deps.push(d.index()));
            let mut ok = true;
            for d in deps {
                ok &= self
                    .param_value(vars, d, overrides, values, state, inst)
                    .is_some();
            }
            ok.then(|| eval(e, &|p| values[p.index()].unwrap_or(f64::NAN), &[]))
        } else {
            self.report(
                Diagnostic::new(
                    Code::BadParameter,
                    inst.name.span,
                    format!(
                        "parameter `{}` of `{}` has no value",
                        vars[v].name, inst.name.name
                    ),
                )
                .with_label(vars[v].span, "declared without a default")
                .with_note(format!(
                    "give it in the instance: `{}: {}({} = ...)`",
                    inst.name.name,
                    inst.class.dotted(),
                    vars[v].name
                )),
            );
            None
        };
        values[v] = value;
        state[v] = 2;
        value
    }

    /// Resolves a scheme's path (a record, a plot, a sweep or a source) to one variable.
    fn path(&mut self, p: &ast::Path) -> Option<VarId> {
        let vars = self.paths(p)?;
        match vars.as_slice() {
            [v] => Some(*v),
            _ => {
                self.report(
                    Diagnostic::new(
                        Code::BadIndex,
                        p.span,
                        format!("`{}` names {} variables", p.dotted(), vars.len()),
                    )
                    .with_primary_label("one variable is needed here"),
                );
                None
            }
        }
    }

    /// Resolves a scheme's path to its variables: one, or several where it has `[*]` or a range.
    fn paths(&mut self, p: &ast::Path) -> Option<Vec<VarId>> {
        let mut out = Vec::new();
        for cp in self.expand("", Own::Scheme, p, &[])? {
            match self.resolve("", Own::Scheme, &cp, 0)? {
                compose::End::Var(v) => out.push(v),
                compose::End::Port(members) => {
                    let names: Vec<String> = members
                        .iter()
                        .map(|(v, _)| format!("`{}`", self.model.var_name(*v)))
                        .collect();
                    self.report(
                        Diagnostic::new(
                            Code::NotAPole,
                            p.span,
                            format!("`{}` is a port", p.dotted()),
                        )
                        .with_primary_label("a port, where a variable is needed")
                        .with_note(format!("its members are {}", names.join(", "))),
                    );
                    return None;
                }
            }
        }
        Some(out)
    }

    /// Binds the variables of one connection together (each to the next).
    fn bind_all(&mut self, given: impl IntoIterator<Item = (VarId, Span)>) {
        let ends = self.bindable(given);
        for w in ends.windows(2) {
            self.second_ends.push(w[1].1);
            self.model.bindings.push(Binding {
                a: w[0].0,
                b: w[1].0,
                span: w[0].1.to(w[1].1),
            });
        }
    }

    /// The ends of one connection that can be bound, in order: each that is not a pole, or
    /// that the connection has already, is reported and left out.
    fn bindable(
        &mut self,
        given: impl IntoIterator<Item = (VarId, Span)>,
    ) -> SmallVec<[(VarId, Span); 4]> {
        // Nearly every connection has two ends: none of these lists allocates for them.
        let given: SmallVec<[(VarId, Span); 4]> = given.into_iter().collect();
        let mut ends: SmallVec<[(VarId, Span); 4]> = SmallVec::with_capacity(given.len());
        // The ends seen, by variable, for a connection of many (`connect a = b = c = ...` over
        // a bus): a search of the ends before each was quadratic in them (10⁵ ends, 3 s).
        let mut seen: FnvHashMap<VarId, Span> = FnvHashMap::default();
        let many = given.len() > 16;
        for (v, span) in given {
            let prev = match many {
                true => seen.get(&v).copied(),
                false => ends.iter().find(|(e, _)| *e == v).map(|e| e.1),
            };
            if self.end_refused(v, span, prev) {
                continue;
            }
            if many {
                seen.insert(v, span);
            }
            ends.push((v, span));
        }
        ends
    }

    /// Whether the end `v` written at `span` cannot be bound, reported: it is not a pole, or
    /// the connection already has it (`prev`, where; only asked of an end that is a pole).
    /// Asked of every end of millions: the report is apart, out of the way.
    #[inline]
    fn end_refused(&mut self, v: VarId, span: Span, prev: Option<Span>) -> bool {
        if prev.is_none() && self.model.var(v).kind().connectable() {
            return false;
        }
        self.refuse_end(v, span, prev);
        true
    }

    /// Reports why the end `v` cannot be bound (`end_refused`).
    #[cold]
    #[inline(never)]
    fn refuse_end(&mut self, v: VarId, span: Span, prev: Option<Span>) {
        if !self.model.var(v).kind().connectable() {
            let var = self.model.view(v);
            self.report(
                Diagnostic::new(
                    Code::NotAPole,
                    span,
                    format!("`{}` is a {}, not a pole", var.name, var.kind.keyword()),
                )
                .with_label(var.span, "declared here")
                .with_note("only poles, states and splits can be connected"),
            );
        } else if let Some(prev) = prev {
            self.report(
                Diagnostic::new(
                    Code::SelfConnection,
                    span,
                    format!("`{}` is connected to itself", self.model.var_name(v)),
                )
                .with_label(prev, "the same pole"),
            );
        }
    }

    /// Warns of each binding of two poles already bound together, and drops it: the first
    /// binding of each pair stays. Only a binding whose ends an earlier one had already joined
    /// can repeat a pair: `closing` lists those, in order (the union-find of
    /// [`Flattener::check_bindings`] finds them, and a network of pipes has few or none).
    fn repeated_bindings(&mut self, closing: Vec<u32>) {
        let second_ends = std::mem::take(&mut self.second_ends);
        if closing.is_empty() {
            return;
        }
        let bindings = &self.model.bindings;
        let pair = |i: u32| {
            let b = &bindings[i as usize];
            (b.a.min(b.b), b.a.max(b.b))
        };
        // The first binding of each pair that a closing binding binds.
        let mut first: FnvHashMap<(VarId, VarId), u32> =
            closing.iter().map(|&i| (pair(i), u32::MAX)).collect();
        for i in 0..bindings.len() as u32 {
            if let Some(f) = first.get_mut(&pair(i))
                && *f == u32::MAX
            {
                *f = i;
            }
        }
        // Each repeat with the first binding of its pair.
        let repeats: Vec<(u32, u32)> = closing
            .iter()
            .map(|&i| (i, first[&pair(i)]))
            .filter(|&(i, f)| i != f)
            .collect();
        if repeats.is_empty() {
            return;
        }
        for &(i, first) in &repeats {
            let b = &bindings[i as usize];
            self.at_place.keep(
                self.diags,
                Diagnostic::new(
                    Code::DuplicateConnection,
                    second_ends[i as usize],
                    format!(
                        "`{}` and `{}` are already connected",
                        self.model.var_name(b.a),
                        self.model.var_name(b.b)
                    ),
                )
                .with_label(bindings[first as usize].span, "connected here"),
            );
        }
        let mut next = repeats.iter().map(|r| r.0 as usize).peekable();
        let mut i = 0;
        self.model.bindings.retain(|_| {
            let repeat = next.next_if_eq(&i).is_some();
            i += 1;
            !repeat
        });
    }

    /// Checks each group of connected variables: at most one state, one unit.
    fn check_bindings(&mut self) {
        const NONE: u32 = u32::MAX;
        let n = self.model.vars.len();
        let mut sets = UnionFind::<u32>::new(n);
        // Each variable's first binding (where a message about it points): never a repeated
        // one, which comes after the first of its pair.
        let mut first = vec![NONE; n];
        // The bindings whose ends were already joined: only these can repeat a pair.
        let mut closing = Vec::new();
        for (i, b) in self.model.bindings.iter().enumerate() {
            if !sets.union(b.a.0, b.b.0) {
                closing.push(i as u32);
            }
            for v in [b.a, b.b] {
                if first[v.index()] == NONE {
                    first[v.index()] = i as u32;
                }
            }
        }
        // Each member's dimension, once found (`member_dimension`).
        let mut dims: Vec<Option<Option<units::Dimension>>> = vec![None; self.model.members.len()];
        if bindings_agree(&self.model, &first, &mut sets, &mut dims) {
            self.repeated_bindings(closing);
            return;
        }
        // Some group has two states or two units: its messages name the variables in the order
        // the bindings name them.
        // Each bound variable once in its group, in the order the bindings name them; the
        // groups in the order of their first binding, in one table, not a vector each. A
        // variable is taken at its first binding, and its root is found there once (which
        // leaves it one step from its root for the table's two passes): no list of the pairs
        // and no marks beside the table (144 MB at the 10⁶ mesh, freed just before planning
        // starts, where the allocator still held them).
        let mut group_of_root = vec![NONE; n];
        let mut count = 0;
        for (i, b) in self.model.bindings.iter().enumerate() {
            for v in firsts(&first, i, b) {
                let root = sets.find_mut(v.0) as usize;
                if group_of_root[root] == NONE {
                    group_of_root[root] = count;
                    count += 1;
                }
            }
        }
        let groups = Groups::build(count as usize, || {
            self.model.bindings.iter().enumerate().flat_map(|(i, b)| {
                firsts(&first, i, b).map(|v| (group_of_root[sets.find(v.0) as usize] as usize, v))
            })
        });
        drop((group_of_root, sets));
        let first_span = |v: VarId| self.model.bindings[first[v.index()] as usize].span;
        for g in groups.iter() {
            let mut states = g
                .iter()
                .copied()
                .filter(|v| self.model.var(*v).kind() == VarKind::State);
            if let (Some(s0), Some(s1)) = (states.next(), states.next()) {
                let (a, b) = (self.model.view(s0), self.model.view(s1));
                self.at_place.keep(
                    self.diags,
                    Diagnostic::new(
                        Code::ConflictingConnection,
                        first_span(s1),
                        format!("connections bind two states, `{}` and `{}`", a.name, b.name),
                    )
                    .with_label(first_span(s0), format!("`{}` is connected here", a.name))
                    .with_note("each state is integrated on its own; connect a state to poles that read it"),
                );
            }
            let mut unit_of: Option<(VarId, units::Dimension)> = None;
            for &v in g {
                let Some(d) = member_dimension(&self.model, &mut dims, v) else {
                    continue;
                };
                match unit_of {
                    None => unit_of = Some((v, d)),
                    Some((w, dw)) if !units::same(dw, d) => {
                        let (a, b) = (&self.model.view(w), &self.model.view(v));
                        let d = units_differ(
                            first_span(v),
                            format!("{} is connected to {}", named(b), named(a)),
                            "different units",
                            a,
                            b,
                        );
                        self.diags.push(d);
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
        self.repeated_bindings(closing);
    }
}

/// Whether every group of bound variables has at most one state, and one dimension among the
/// variables with a unit, exactly equal (which [`units::same`] then finds the same too). The
/// variables are walked in the order of their ids, and each group's summary is one word at
/// its root: a single pass where the order of the bindings, which a message needs, takes
/// three passes across tables of millions (at the 10⁶ mesh, 0.15 s against 0.55–0.8 s).
/// Where it answers no, the caller finds which groups and reports them.
fn bindings_agree(
    model: &FlatModel,
    first: &[u32],
    sets: &mut UnionFind<u32>,
    dims: &mut [Option<Option<units::Dimension>>],
) -> bool {
    // A root's word: the states counted in the top two bits (up to two), and below them the
    // member (plus one) of the group's first variable with a dimension, or zero.
    const STATE: u32 = 1 << 30;
    const MEMBER: u32 = STATE - 1;
    if dims.len() >= MEMBER as usize {
        return false;
    }
    let exact = |a: &units::Dimension, b: &units::Dimension| {
        a.dims == b.dims && a.scale == b.scale && a.offset == b.offset
    };
    let mut summary = vec![0u32; first.len()];
    for (i, &f) in first.iter().enumerate() {
        if f == u32::MAX {
            continue;
        }
        let v = VarId(i as u32);
        let word = &mut summary[sets.find_mut(v.0) as usize];
        let var = model.var(v);
        if var.kind() == VarKind::State {
            if *word >= STATE {
                return false;
            }
            *word += STATE;
        }
        let member = var.member() as usize;
        let Some(d) = member_dimension(model, dims, v) else {
            continue;
        };
        match (*word & MEMBER) as usize {
            0 => *word |= member as u32 + 1,
            m => {
                // A member is summarised only with its dimension.
                let Some(Some(dm)) = dims[m - 1] else {
                    return false;
                };
                if !exact(&dm, &d) {
                    return false;
                }
            }
        }
    }
    true
}

/// The dimension of `v`'s unit, found once for its member in `dims` (a model has millions of
/// bound variables and a few members): none for a member without a unit, or whose unit is not
/// understood.
fn member_dimension(
    model: &FlatModel,
    dims: &mut [Option<Option<units::Dimension>>],
    v: VarId,
) -> Option<units::Dimension> {
    *dims[model.var(v).member() as usize].get_or_insert_with(|| {
        let u = model.var_unit(v)?;
        units::dimension(u).ok()
    })
}

/// The variables binding `i` names whose first binding it is (`first`), each once.
fn firsts(first: &[u32], i: usize, b: &Binding) -> impl Iterator<Item = VarId> + use<> {
    let take_a = first[b.a.index()] == i as u32;
    let take_b = first[b.b.index()] == i as u32 && b.b != b.a;
    [take_a.then_some(b.a), take_b.then_some(b.b)]
        .into_iter()
        .flatten()
}
