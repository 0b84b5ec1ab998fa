//! The class table: packages, imports, inheritance, and each class compiled once into a
//! [`Template`] that instantiation copies.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use multipole_syntax::ast::{self, DeclKind, Item, MemberKind};
use multipole_syntax::{Code, Diagnostic, FileId, Span};

use crate::flat::{Expr, RelKind, VarId, VarKind};
use crate::lower::{Lowerer, Names, Scopes, did_you_mean};
use crate::units;

/// A parsed file handed to the model.
#[derive(Clone, Debug)]
pub struct ParsedFile {
    pub file: FileId,
    pub ast: ast::SourceFile,
}

/// The names a file (or scheme) can see.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scope {
    pub package: String,
    /// `use a.b.C;`: the simple name and the qualified one.
    pub single: Vec<(String, String)>,
    /// `use a.b.*;`: the packages.
    pub globs: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EntryKind {
    Class,
    Scheme,
}

#[derive(Debug)]
pub(crate) struct Entry {
    /// The qualified name: `hydraulics.ResH` (shared with the flat model's instances of it).
    pub qualified: std::sync::Arc<str>,
    pub kind: EntryKind,
    pub file: usize,
    /// Index in the file's items.
    pub item: usize,
    pub name_span: Span,
}

/// A variable of a template.
#[derive(Clone, Debug)]
pub(crate) struct TVar {
    pub name: String,
    pub kind: VarKind,
    pub unit: Option<multipole_runtime::Unit>,
    /// The unit's dimension, where its names are known; for a `var x = e;` or `param k = e;`
    /// without a unit, `e`'s where that is known (`units::check`).
    pub dim: Option<units::check::Dim>,
    pub span: Span,
    /// Parameter definition, input default, state initial value, split start: over parameters.
    /// Shared by the instances' definitions (`flat::Shaped`).
    pub value: Option<Arc<Expr>>,
    /// A mode's initial value.
    pub initial_mode: bool,
}

/// A state of a class: its variable, its derivative (shared by the instances), the `der`'s
/// place and its limits.
pub(crate) type TState = (VarId, Arc<Expr>, Span, Option<(Expr, Expr)>);

/// An instance inside a composite class, with its class resolved.
#[derive(Clone, Debug)]
pub(crate) struct TChild {
    pub decl: Arc<ast::InstanceDecl>,
    pub class: usize,
}

/// A persistent map by name, hashed with FNV: a template's members are found by name at every
/// end of every connection (a million times in a large scheme), and the standard hasher (SipHash,
/// `imbl::HashMap`'s) took 160 instructions a name, twice the rest of the lookup.
pub(crate) type NameMap<V> =
    imbl::GenericHashMap<String, V, fnv::FnvBuildHasher, imbl::shared_ptr::DefaultSharedPtr>;

/// A class compiled: its variables (inherited first), relations and rules over local ids; for
/// a composite class also its instances, its connections (with `for` loops and modifications,
/// kept as written: they are expanded per instance, where the parameters are known) and its
/// ports.
/// Persistent collections: a class starts as a copy of its first base that shares the base's
/// members (a clone is O(1)), so a chain of N classes costs O(N log N), not O(N^2).
#[derive(Clone, Debug, Default)]
pub(crate) struct Template {
    /// Each member behind a pointer: a persistent vector keeps its elements in chunks of 64,
    /// and a chunk of members was 8 KB for the few members most classes have (a library of 10⁵
    /// classes took 1.5 GB).
    pub vars: imbl::Vector<Arc<TVar>>,
    pub by_name: NameMap<u32>,
    /// Shared by the instances (`flat::Shaped`).
    pub relations: imbl::Vector<(Arc<RelKind>, Span)>,
    pub states: imbl::Vector<TState>,
    pub splits: imbl::Vector<(VarId, VarId)>,
    pub modes: imbl::Vector<(VarId, Expr, Expr)>,
    pub children: imbl::Vector<TChild>,
    pub wiring: imbl::Vector<Arc<ast::ForItem>>,
    pub ports: NameMap<Arc<ast::PortDecl>>,
    /// The own parameters declared `shared`.
    pub shared: imbl::Vector<u32>,
}

/// All classes and schemes of the files given, by qualified name.
#[derive(Debug)]
pub struct Library {
    pub(crate) files: Vec<ParsedFile>,
    pub(crate) scopes: Vec<Scope>,
    pub(crate) entries: Vec<Entry>,
    pub(crate) by_name: BTreeMap<String, usize>,
    pub(crate) templates: Vec<Option<Template>>,
    /// How much of the classes' equations the dimensional analysis checked.
    pub coverage: units::check::Coverage,
}

impl Library {
    /// Builds the class table and compiles every class. Diagnostics cover imports, duplicate
    /// names, inheritance and every class body.
    pub fn new(files: Vec<ParsedFile>) -> (Library, Vec<Diagnostic>) {
        let mut diags = Vec::new();
        let mut lib = Library {
            files,
            scopes: Vec::new(),
            entries: Vec::new(),
            by_name: BTreeMap::new(),
            templates: Vec::new(),
            coverage: Default::default(),
        };
        lib.collect(&mut diags);
        for fi in 0..lib.files.len() {
            let scope = lib.file_scope(fi, &mut diags);
            lib.scopes.push(scope);
        }
        lib.templates = vec![None; lib.entries.len()];
        let mut state = vec![Visit::New; lib.entries.len()];
        for e in 0..lib.entries.len() {
            if lib.entries[e].kind == EntryKind::Class {
                lib.compile(e, &mut state, &mut Vec::new(), &mut diags);
            }
        }
        (lib, diags)
    }

    /// Qualified names of the schemes declared in `file`.
    pub fn schemes_in(&self, file: FileId) -> Vec<String> {
        self.entries
            .iter()
            .filter(|e| e.kind == EntryKind::Scheme && self.files[e.file].file == file)
            .map(|e| e.qualified.to_string())
            .collect()
    }

    /// Qualified names of every class.
    pub fn classes(&self) -> Vec<String> {
        self.entries
            .iter()
            .filter(|e| e.kind == EntryKind::Class)
            .map(|e| e.qualified.to_string())
            .collect()
    }

    fn collect(&mut self, diags: &mut Vec<Diagnostic>) {
        for (fi, f) in self.files.iter().enumerate() {
            let package = f
                .ast
                .package
                .as_ref()
                .map(|p| p.path.dotted())
                .unwrap_or_default();
            for (ii, item) in f.ast.items.iter().enumerate() {
                let (name, kind) = match item {
                    Item::Class(c) => (&c.name, EntryKind::Class),
                    Item::Scheme(s) => (&s.name, EntryKind::Scheme),
                    Item::Use(_) | Item::File(_) => continue,
                };
                let qualified = qualify(&package, &name.name);
                if let Some(&prev) = self.by_name.get(&qualified) {
                    diags.push(
                        Diagnostic::new(
                            Code::DuplicateClass,
                            name.span,
                            format!("`{qualified}` is declared twice"),
                        )
                        .with_primary_label("second declaration")
                        .with_label(self.entries[prev].name_span, "first declared here"),
                    );
                    continue;
                }
                self.by_name.insert(qualified.clone(), self.entries.len());
                self.entries.push(Entry {
                    qualified: qualified.as_str().into(),
                    kind,
                    file: fi,
                    item: ii,
                    name_span: name.span,
                });
            }
        }
    }

    fn packages(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| package_of(&e.qualified))
    }

    fn file_scope(&self, fi: usize, diags: &mut Vec<Diagnostic>) -> Scope {
        let f = &self.files[fi];
        let mut scope = Scope {
            package: f
                .ast
                .package
                .as_ref()
                .map(|p| p.path.dotted())
                .unwrap_or_default(),
            ..Scope::default()
        };
        for item in &f.ast.items {
            if let Item::Use(u) = item {
                self.add_use(&mut scope, u, diags);
            }
        }
        scope
    }

    pub(crate) fn add_use(&self, scope: &mut Scope, u: &ast::UseDecl, diags: &mut Vec<Diagnostic>) {
        let path = u.path.dotted();
        if u.glob {
            if self.packages().any(|p| p == path) {
                scope.globs.push(path);
            } else {
                let mut d = Diagnostic::new(
                    Code::UnknownImport,
                    u.path.span,
                    format!("no package `{path}`"),
                )
                .with_primary_label("no file declares this package");
                let pkgs: Vec<String> = self.packages().map(str::to_string).collect();
                if let Some(note) = did_you_mean(&path, &pkgs) {
                    d = d.with_note(note);
                }
                diags.push(d);
            }
        } else if self.by_name.contains_key(&path) {
            let simple = u.path.last_name().to_string();
            scope.single.push((simple, path));
        } else {
            diags.push(
                Diagnostic::new(
                    Code::UnknownImport,
                    u.path.span,
                    format!("no class `{path}`"),
                )
                .with_primary_label("not declared in any file"),
            );
        }
    }

    /// Resolves a class name as seen from `scope`.
    pub(crate) fn resolve(&self, scope: &Scope, path: &ast::Path) -> Result<usize, Diagnostic> {
        let dotted = path.dotted();
        let mut found: Vec<usize> = Vec::new();
        if path.len() > 1 {
            if let Some(&e) = self.by_name.get(&dotted) {
                found.push(e);
            }
        } else {
            let local = qualify(&scope.package, &dotted);
            if let Some(&e) = self.by_name.get(&local) {
                found.push(e);
            } else if let Some((_, q)) = scope.single.iter().find(|(s, _)| *s == dotted) {
                found.extend(self.by_name.get(q));
            } else {
                for g in &scope.globs {
                    if let Some(&e) = self.by_name.get(&qualify(g, &dotted))
                        && !found.contains(&e)
                    {
                        found.push(e);
                    }
                }
            }
        }
        match found.as_slice() {
            [e] => Ok(*e),
            [] => {
                let mut d = Diagnostic::new(
                    Code::UnknownClass,
                    path.span,
                    format!("unknown class `{dotted}`"),
                )
                .with_primary_label("not declared here or in an imported package");
                let simple: Vec<String> = self
                    .entries
                    .iter()
                    .map(|e| e.qualified.rsplit('.').next().unwrap_or("").to_string())
                    .collect();
                if let Some(note) = did_you_mean(&dotted, &simple) {
                    d = d.with_note(note);
                }
                if let Some(e) = self
                    .entries
                    .iter()
                    .find(|e| e.qualified.ends_with(&format!(".{dotted}")))
                {
                    d = d.with_note(format!(
                        "`{}` exists: import it with `use {};`",
                        e.qualified, e.qualified
                    ));
                }
                Err(d)
            }
            many => {
                let names: Vec<&str> = many.iter().map(|&e| &*self.entries[e].qualified).collect();
                Err(Diagnostic::new(
                    Code::UnknownClass,
                    path.span,
                    format!("`{dotted}` is ambiguous: {}", names.join(", ")),
                )
                .with_primary_label("write the qualified name"))
            }
        }
    }

    pub(crate) fn class_decl(&self, e: usize) -> &ast::ClassDecl {
        let entry = &self.entries[e];
        match &self.files[entry.file].ast.items[entry.item] {
            Item::Class(c) => c,
            _ => unreachable!("entry {} is not a class", entry.qualified),
        }
    }

    pub(crate) fn scheme_decl(&self, e: usize) -> &ast::SchemeDecl {
        let entry = &self.entries[e];
        match &self.files[entry.file].ast.items[entry.item] {
            Item::Scheme(s) => s,
            _ => unreachable!("entry {} is not a scheme", entry.qualified),
        }
    }

    /// Takes scheme `e`'s own items out of its declaration, which is left without them.
    pub(crate) fn take_scheme_items(&mut self, e: usize) -> ast::SchemeItems {
        let entry = &self.entries[e];
        match &mut self.files[entry.file].ast.items[entry.item] {
            Item::Scheme(s) => std::mem::take(&mut s.items),
            _ => unreachable!("entry {} is not a scheme", entry.qualified),
        }
    }

    /// Compiles class `e` (and its bases first). Returns whether it compiled.
    fn compile(
        &mut self,
        e: usize,
        state: &mut [Visit],
        stack: &mut Vec<(usize, Span)>,
        diags: &mut Vec<Diagnostic>,
    ) -> bool {
        match state[e] {
            Visit::Done => return self.templates[e].is_some(),
            Visit::Active => return false,
            Visit::New => {}
        }
        state[e] = Visit::Active;
        let fi = self.entries[e].file;
        let decl = self.class_decl(e).clone();
        let mut bases = Vec::new();
        let mut ok = true;
        for base in &decl.extends {
            match self.resolve(&self.scopes[fi], base) {
                Ok(b) if self.entries[b].kind == EntryKind::Scheme => {
                    diags.push(
                        Diagnostic::new(
                            Code::NotAClass,
                            base.span,
                            format!("`{}` is a scheme, not a class", base.dotted()),
                        )
                        .with_label(self.entries[b].name_span, "declared here"),
                    );
                    ok = false;
                }
                Ok(b) if state[b] == Visit::Active => {
                    let mut d = Diagnostic::new(
                        Code::CyclicInheritance,
                        base.span,
                        format!("`{}` inherits from itself", self.entries[e].qualified),
                    )
                    .with_primary_label(format!("`{}` extends this", decl.name.name));
                    for (c, span) in stack.iter().rev() {
                        d = d.with_label(
                            *span,
                            format!("`{}` extends this", self.entries[*c].qualified),
                        );
                        if *c == b {
                            break;
                        }
                    }
                    diags.push(d);
                    ok = false;
                }
                Ok(b) => {
                    stack.push((e, base.span));
                    let compiled = self.compile(b, state, stack, diags);
                    stack.pop();
                    if compiled {
                        bases.push(b);
                    } else {
                        ok = false;
                    }
                }
                Err(d) => {
                    diags.push(d);
                    ok = false;
                }
            }
        }
        // The classes of the instances inside: compiled first; a class that contains itself,
        // directly or through others, is an error naming the cycle.
        let mut children = Vec::new();
        for m in &decl.members {
            let MemberKind::Instance(i) = &m.kind else {
                continue;
            };
            match self.resolve(&self.scopes[fi], &i.class) {
                Ok(c) if self.entries[c].kind == EntryKind::Scheme => {
                    diags.push(
                        Diagnostic::new(
                            Code::NotAClass,
                            i.class.span,
                            format!("`{}` is a scheme, not a class", i.class.dotted()),
                        )
                        .with_label(self.entries[c].name_span, "declared here")
                        .with_note("schemes cannot be nested; make the circuit a class"),
                    );
                    ok = false;
                }
                Ok(c) if state[c] == Visit::Active => {
                    let mut d = Diagnostic::new(
                        Code::CyclicComposition,
                        i.class.span,
                        format!("`{}` contains itself", self.entries[c].qualified),
                    )
                    .with_primary_label(format!(
                        "`{}` contains an instance of `{}`",
                        decl.name.name, self.entries[c].qualified
                    ));
                    // The classes being compiled from `c` down to this one: the cycle.
                    let mut cycle = vec![self.entries[e].qualified.to_string()];
                    if c != e {
                        for (outer, span) in stack.iter().rev() {
                            d = d.with_label(
                                *span,
                                format!("in `{}`", self.entries[*outer].qualified),
                            );
                            cycle.push(self.entries[*outer].qualified.to_string());
                            if *outer == c {
                                break;
                            }
                        }
                    }
                    cycle.reverse();
                    cycle.push(self.entries[c].qualified.to_string());
                    diags.push(d.with_note(format!("the cycle: {}", cycle.join(" -> "))));
                    ok = false;
                }
                Ok(c) => {
                    stack.push((e, i.class.span));
                    let compiled = self.compile(c, state, stack, diags);
                    stack.pop();
                    if compiled {
                        children.push(TChild {
                            decl: Arc::new(i.clone()),
                            class: c,
                        });
                    } else {
                        ok = false;
                    }
                }
                Err(d) => {
                    diags.push(d);
                    ok = false;
                }
            }
        }
        let template = if ok {
            let mut own = Vec::new();
            let mut t = self.build_template(&decl, &bases, &mut own);
            t.children.extend(children);
            if !own.iter().any(Diagnostic::is_error) {
                let (unit_diags, coverage) = units::check::class(&mut t, &decl);
                own.extend(unit_diags);
                self.coverage.merge(coverage);
            }
            let failed = own.iter().any(Diagnostic::is_error);
            diags.extend(own);
            (!failed).then_some(t)
        } else {
            None
        };
        self.templates[e] = template;
        state[e] = Visit::Done;
        self.templates[e].is_some()
    }

    fn build_template(
        &self,
        decl: &ast::ClassDecl,
        bases: &[usize],
        diags: &mut Vec<Diagnostic>,
    ) -> Template {
        let mut t = Template::default();
        // Inherited members first, each base once, in `extends` order. The first base is
        // taken whole (shared, not copied); the others are merged member by member.
        let mut rest = bases;
        if let Some((&first, others)) = bases.split_first()
            && let Some(bt) = &self.templates[first]
        {
            t = bt.clone();
            rest = others;
        }
        for &b in rest {
            let Some(bt) = &self.templates[b] else {
                continue;
            };
            let offset = t.vars.len() as u32;
            let mut remap: Vec<u32> = Vec::with_capacity(bt.vars.len());
            let mut fresh = 0u32;
            for v in &bt.vars {
                if let Some(&existing) = t.by_name.get(&v.name) {
                    // Diamond: the same member reached through two bases is one member; two
                    // different members of the same name are a conflict.
                    if !t.vars[existing as usize].span.same_place(v.span) {
                        diags.push(
                            Diagnostic::new(
                                Code::DuplicateMember,
                                decl.name.span,
                                format!("two inherited members are named `{}`", v.name),
                            )
                            .with_label(t.vars[existing as usize].span, "one is declared here")
                            .with_label(v.span, "the other here"),
                        );
                    }
                    remap.push(existing);
                } else {
                    remap.push(offset + fresh);
                    fresh += 1;
                }
            }
            let map = |id: VarId| VarId(remap[id.index()]);
            for (i, v) in bt.vars.iter().enumerate() {
                if remap[i] >= offset {
                    let mut v = TVar::clone(v);
                    if let Some(val) = &mut v.value {
                        Arc::make_mut(val).map_vars(&map);
                    }
                    t.by_name.insert(v.name.clone(), remap[i]);
                    t.vars.push_back(Arc::new(v));
                }
            }
            // Diamond: a relation, state or split reached through two bases is declared once.
            for (kind, span) in &bt.relations {
                if t.relations.iter().any(|(_, s)| s.same_place(*span)) {
                    continue;
                }
                let mut kind = RelKind::clone(kind);
                kind.map_vars(&map);
                t.relations.push_back((Arc::new(kind), *span));
            }
            for (v, der, span, limit) in &bt.states {
                if t.states.iter().any(|(_, _, s, _)| s.same_place(*span)) {
                    continue;
                }
                let mut der = Expr::clone(der);
                der.map_vars(&map);
                let limit = limit.clone().map(|(mut lo, mut hi)| {
                    lo.map_vars(&map);
                    hi.map_vars(&map);
                    (lo, hi)
                });
                t.states.push_back((map(*v), Arc::new(der), *span, limit));
            }
            for (s, p) in &bt.splits {
                let split = (map(*s), map(*p));
                if !t.splits.contains(&split) {
                    t.splits.push_back(split);
                }
            }
            for c in &bt.children {
                if !t
                    .children
                    .iter()
                    .any(|x| x.decl.span.same_place(c.decl.span))
                {
                    t.children.push_back(c.clone());
                }
            }
            for w in &bt.wiring {
                if !t
                    .wiring
                    .iter()
                    .any(|x| for_item_span(x).same_place(for_item_span(w)))
                {
                    t.wiring.push_back(w.clone());
                }
            }
            for (name, p) in &bt.ports {
                t.ports.entry(name.clone()).or_insert_with(|| p.clone());
            }
            for &sh in &bt.shared {
                if !t.shared.contains(&remap[sh as usize]) {
                    t.shared.push_back(remap[sh as usize]);
                }
            }
            for (m, on, off) in &bt.modes {
                if t.modes.iter().any(|(mm, _, _)| *mm == map(*m)) {
                    continue;
                }
                let (mut on, mut off) = (on.clone(), off.clone());
                on.map_vars(&map);
                off.map_vars(&map);
                t.modes.push_back((map(*m), on, off));
            }
        }

        // Everything so far is inherited.
        let n_inherited = t.vars.len() as u32;
        // Own declarations: the names, so that every expression can see every member.
        let mut redeclared_params: Vec<(u32, &ast::Expr)> = Vec::new();
        for m in &decl.members {
            let (name, kind, unit) = match &m.kind {
                MemberKind::Decl(d) => (&d.name, decl_kind(d.kind), d.unit.as_ref()),
                MemberKind::Split { name, unit, .. } => (name, VarKind::Split, unit.as_ref()),
                MemberKind::Mode { name, .. } => (name, VarKind::Mode, None),
                _ => continue,
            };
            if let Some(&existing) = t.by_name.get(name.name.as_str()) {
                let prev = &t.vars[existing as usize];
                let inherited = existing < n_inherited;
                if inherited && prev.kind == VarKind::Param && kind == VarKind::Param {
                    // A subclass may give an inherited parameter a new default.
                    if let MemberKind::Decl(d) = &m.kind
                        && let Some(v) = &d.value
                    {
                        redeclared_params.push((existing, v));
                    }
                    continue;
                }
                diags.push(
                    Diagnostic::new(
                        Code::DuplicateMember,
                        name.span,
                        format!("`{}` is declared twice", name.name),
                    )
                    .with_primary_label("second declaration")
                    .with_label(
                        prev.span,
                        if inherited {
                            "inherited from here"
                        } else {
                            "first declared here"
                        },
                    )
                    .with_note(if inherited {
                        "only an inherited `param` may be declared again, to change its default"
                    } else {
                        "each member needs its own name"
                    }),
                );
                continue;
            }
            if let Some(d) = unit.and_then(units::check_declared) {
                diags.push(d);
            }
            let id = t.vars.len() as u32;
            t.by_name.insert(name.name.to_string(), id);
            t.vars.push_back(Arc::new(TVar {
                name: name.name.to_string(),
                kind,
                unit: unit.map(|u| multipole_runtime::Unit::from(u.text.as_str())),
                dim: unit
                    .and_then(|u| units::dimension(&u.text).ok())
                    .map(Into::into),
                span: name.span,
                value: None,
                initial_mode: matches!(&m.kind, MemberKind::Mode { initial: true, .. }),
            }));
        }

        // Instances and ports: names of their own, distinct from the variables and each other.
        let mut structural: HashMap<String, Span> = HashMap::new();
        for c in &t.children {
            structural.insert(c.decl.name.name.to_string(), c.decl.name.span);
        }
        for (name, p) in &t.ports {
            structural.insert(name.clone(), p.name.span);
        }
        for m in &decl.members {
            let (name, what) = match &m.kind {
                MemberKind::Instance(i) => (&i.name, "an instance"),
                MemberKind::Port(p) => (&p.name, "a port"),
                MemberKind::Decl(d) if d.shared => {
                    if let Some(&id) = t.by_name.get(d.name.name.as_str())
                        && t.vars[id as usize].span.same_place(d.name.span)
                    {
                        t.shared.push_back(id);
                    }
                    continue;
                }
                _ => continue,
            };
            let prev = t
                .by_name
                .get(name.name.as_str())
                .map(|&v| t.vars[v as usize].span)
                .or_else(|| structural.get(name.name.as_str()).copied());
            if let Some(prev) = prev {
                diags.push(
                    Diagnostic::new(
                        Code::DuplicateMember,
                        name.span,
                        format!("`{}` is declared twice", name.name),
                    )
                    .with_primary_label(format!("second declaration, as {what}"))
                    .with_label(prev, "first declared here")
                    .with_note("each member, instance and port needs its own name"),
                );
                continue;
            }
            structural.insert(name.name.to_string(), name.span);
            if let MemberKind::Port(p) = &m.kind {
                check_port(&t, &decl.members, p, diags);
                t.ports.insert(name.name.to_string(), Arc::new(p.clone()));
            }
        }
        for m in &decl.members {
            let item = match &m.kind {
                MemberKind::Connect(c) => ast::ForItem::Connect(c.clone()),
                MemberKind::For(f) => ast::ForItem::For(f.clone()),
                MemberKind::Modify(x) => ast::ForItem::Modify(x.clone()),
                _ => continue,
            };
            t.wiring.push_back(Arc::new(item));
        }

        let mut lw = Lowerer { diags };
        let all = AllNames(&t);
        let params = ParamNames(&t);
        let mut values: Vec<(u32, Expr)> = Vec::new();
        let mut relations = Vec::new();
        let mut states: Vec<TState> = Vec::new();
        let mut der_spans: HashMap<u32, Span> = HashMap::new();
        let mut limits: HashMap<u32, (Expr, Expr, Span)> = HashMap::new();
        let mut splits = Vec::new();
        let mut modes = Vec::new();
        let scopes = Scopes::default();
        for (id, e) in redeclared_params {
            let v = lw.expr(e, &params, &scopes);
            values.push((id, v));
        }
        for m in &decl.members {
            match &m.kind {
                MemberKind::Decl(d) => {
                    let Some(&id) = t.by_name.get(d.name.name.as_str()) else {
                        continue;
                    };
                    if !t.vars[id as usize].span.same_place(d.name.span) {
                        continue; // a redeclared parameter, handled above
                    }
                    let Some(value) = &d.value else { continue };
                    match d.kind {
                        DeclKind::Var | DeclKind::Pole => {
                            // `var x = e;` is the equation `x = e`.
                            let rhs = lw.expr(value, &all, &scopes);
                            relations.push((
                                RelKind::Equation {
                                    lhs: Expr::Var(VarId(id)),
                                    rhs,
                                },
                                m.span,
                            ));
                        }
                        DeclKind::Param | DeclKind::Input | DeclKind::State => {
                            let v = lw.expr(value, &params, &scopes);
                            values.push((id, v));
                        }
                    }
                }
                MemberKind::Split {
                    name,
                    partner,
                    start,
                    ..
                } => {
                    let Some(&id) = t.by_name.get(name.name.as_str()) else {
                        continue;
                    };
                    match t.by_name.get(partner.name.as_str()) {
                        Some(&p) if t.vars[p as usize].kind != VarKind::Split && p != id => {
                            splits.push((VarId(id), VarId(p)));
                        }
                        found => {
                            let why = if found.is_some() {
                                "a split's partner must be a variable that is not itself a split"
                            } else {
                                "no member of the class has this name"
                            };
                            let mut d = Diagnostic::new(
                                Code::SplitWithoutPartner,
                                partner.span,
                                format!("split `{}` has no partner `{}`", name.name, partner.name),
                            )
                            .with_primary_label(why)
                            .with_label(name.span, "the split");
                            let cands: Vec<String> = t.by_name.keys().cloned().collect();
                            if let Some(note) = did_you_mean(&partner.name, &cands) {
                                d = d.with_note(note);
                            }
                            lw.diags.push(d);
                        }
                    }
                    if let Some(s) = start {
                        let v = lw.expr(s, &params, &scopes);
                        values.push((id, v));
                    }
                }
                MemberKind::Mode { name, on, off, .. } => {
                    let Some(&id) = t.by_name.get(name.name.as_str()) else {
                        continue;
                    };
                    let on = lw.expr(on, &all, &scopes);
                    let off = lw.expr(off, &all, &scopes);
                    modes.push((VarId(id), on, off));
                }
                MemberKind::Equation { lhs, rhs } => {
                    let lhs = lw.expr(lhs, &all, &scopes);
                    let rhs = lw.expr(rhs, &all, &scopes);
                    relations.push((RelKind::Equation { lhs, rhs }, m.span));
                }
                MemberKind::Der { name, rhs } => {
                    let Some(id) = state_of(&t, name, "der", lw.diags) else {
                        continue;
                    };
                    let der = lw.expr(rhs, &all, &scopes);
                    if let Some(prev) = der_spans.insert(id, m.span) {
                        lw.diags.push(
                            Diagnostic::new(
                                Code::StateDerivative,
                                m.span,
                                format!("state `{}` has two derivatives", name.name),
                            )
                            .with_primary_label("second `der`")
                            .with_label(prev, "first `der` here"),
                        );
                        continue;
                    }
                    states.push((VarId(id), Arc::new(der), m.span, None));
                }
                MemberKind::Limit { name, lo, hi } => {
                    let Some(id) = state_of(&t, name, "limit", lw.diags) else {
                        continue;
                    };
                    let lo = lw.expr(lo, &params, &scopes);
                    let hi = lw.expr(hi, &params, &scopes);
                    if let Some((_, _, prev)) = limits.get(&id) {
                        lw.diags.push(
                            Diagnostic::new(
                                Code::DuplicateMember,
                                m.span,
                                format!("state `{}` has two limits", name.name),
                            )
                            .with_label(*prev, "first `limit` here"),
                        );
                        continue;
                    }
                    limits.insert(id, (lo, hi, m.span));
                }
                MemberKind::Rel(r) => {
                    if let Some(rel) = lower_rel(&t, r, &mut lw) {
                        relations.push((rel, m.span));
                    }
                }
                // Composition: expanded where the class is instantiated.
                MemberKind::Port(_)
                | MemberKind::Instance(_)
                | MemberKind::Connect(_)
                | MemberKind::For(_)
                | MemberKind::Modify(_) => {}
            }
        }
        // Every own state needs exactly one derivative (inherited ones were checked in the base).
        for m in &decl.members {
            if let MemberKind::Decl(d) = &m.kind
                && d.kind == DeclKind::State
                && let Some(&id) = t.by_name.get(d.name.name.as_str())
            {
                let inherited = t.states.iter().any(|s| s.0 == VarId(id));
                if !inherited && !der_spans.contains_key(&id) {
                    lw.diags.push(
                        Diagnostic::new(
                            Code::StateDerivative,
                            d.name.span,
                            format!("state `{}` has no derivative", d.name.name),
                        )
                        .with_primary_label("declared here")
                        .with_note(format!("add `der {} = ...;`", d.name.name)),
                    );
                }
            }
        }
        for s in &mut states {
            if let Some((lo, hi, _)) = limits.remove(&s.0.0) {
                s.3 = Some((lo, hi));
            }
        }
        for (id, v) in values {
            Arc::make_mut(&mut t.vars[id as usize]).value = Some(Arc::new(v));
        }
        t.relations
            .extend(relations.into_iter().map(|(r, s)| (Arc::new(r), s)));
        t.states.extend(states);
        t.splits.extend(splits);
        t.modes.extend(modes);
        t
    }
}

/// Where a connection, loop or modification is written.
pub(crate) fn for_item_span(item: &ast::ForItem) -> Span {
    match item {
        ast::ForItem::Connect(c) => c.span,
        ast::ForItem::Modify(m) => m.span,
        ast::ForItem::For(f) => f.span,
    }
}

/// Checks what a port can check in its class: a single-name member is a pole, a state, a split
/// or another port of the class, and only a pole (or state, split) may be a flow. Members inside
/// instances are checked where the class is instantiated.
fn check_port(
    t: &Template,
    members: &[ast::Member],
    p: &ast::PortDecl,
    diags: &mut Vec<Diagnostic>,
) {
    let is_port = |name: &str| {
        t.ports.contains_key(name)
            || members
                .iter()
                .any(|m| matches!(&m.kind, MemberKind::Port(q) if q.name.name == name))
    };
    let is_child = |name: &str| {
        t.children.iter().any(|c| c.decl.name.name == name)
            || members
                .iter()
                .any(|m| matches!(&m.kind, MemberKind::Instance(i) if i.name.name == name))
    };
    for m in &p.members {
        // The first segment: an instance when there are more, else the port's member.
        let seg = m.path.segment(0).unwrap_or_else(|| ast::Ident {
            name: Default::default(),
            span: m.path.span,
        });
        if m.path.len() != 1 {
            if !is_child(&seg.name) {
                diags.push(
                    Diagnostic::new(
                        Code::UnknownInstance,
                        seg.span,
                        format!(
                            "port `{}`: no instance `{}` in this class",
                            p.name.name, seg.name
                        ),
                    )
                    .with_primary_label("unknown instance"),
                );
            }
            continue;
        }
        if m.path.has_indices() {
            continue;
        }
        match t.by_name.get(seg.name.as_str()) {
            Some(&v) if t.vars[v as usize].kind.connectable() => {}
            Some(&v) => diags.push(
                Diagnostic::new(
                    Code::NotAPole,
                    seg.span,
                    format!(
                        "port `{}`: `{}` is a {}, not a pole",
                        p.name.name,
                        seg.name,
                        t.vars[v as usize].kind.keyword()
                    ),
                )
                .with_label(t.vars[v as usize].span, "declared here")
                .with_note("a port is made of poles, states, splits and other ports"),
            ),
            None if is_port(&seg.name) => {
                if m.flow.is_some() {
                    diags.push(
                        Diagnostic::new(
                            Code::PortMismatch,
                            m.span,
                            format!("`flow` on the port `{}`", seg.name),
                        )
                        .with_primary_label("only a pole can be a flow")
                        .with_note("the port's own members say which of them are flows"),
                    );
                }
            }
            None => {
                let mut d = Diagnostic::new(
                    Code::UnknownMember,
                    seg.span,
                    format!("port `{}`: no member `{}`", p.name.name, seg.name),
                )
                .with_primary_label("not a pole or port of the class");
                let cands: Vec<String> = t.by_name.keys().cloned().collect();
                if let Some(note) = did_you_mean(&seg.name, &cands) {
                    d = d.with_note(note);
                }
                diags.push(d);
            }
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Visit {
    New,
    Active,
    Done,
}

pub(crate) fn qualify(package: &str, name: &str) -> String {
    if package.is_empty() {
        name.to_string()
    } else {
        format!("{package}.{name}")
    }
}

fn package_of(qualified: &str) -> &str {
    qualified.rsplit_once('.').map_or("", |(p, _)| p)
}

fn decl_kind(k: DeclKind) -> VarKind {
    match k {
        DeclKind::Param => VarKind::Param,
        DeclKind::Pole => VarKind::Pole,
        DeclKind::Var => VarKind::Inner,
        DeclKind::Input => VarKind::Input,
        DeclKind::State => VarKind::State,
    }
}

fn state_of(
    t: &Template,
    name: &ast::Ident,
    what: &str,
    diags: &mut Vec<Diagnostic>,
) -> Option<u32> {
    match t.by_name.get(name.name.as_str()) {
        Some(&id) if t.vars[id as usize].kind == VarKind::State => Some(id),
        Some(&id) => {
            let v = &t.vars[id as usize];
            diags.push(
                Diagnostic::new(
                    Code::NotAState,
                    name.span,
                    format!(
                        "`{what} {}`: `{}` is a {}, not a state",
                        name.name,
                        name.name,
                        v.kind.keyword()
                    ),
                )
                .with_label(v.span, "declared here")
                .with_note(format!("declare it with `state {}`", name.name)),
            );
            None
        }
        None => {
            diags.push(
                Diagnostic::new(
                    Code::NotAState,
                    name.span,
                    format!("`{what} {}`: no state `{}`", name.name, name.name),
                )
                .with_primary_label("not declared in this class"),
            );
            None
        }
    }
}

fn lower_rel(t: &Template, r: &ast::RelDecl, lw: &mut Lowerer<'_>) -> Option<RelKind> {
    let mut ok = true;
    let lookup = |id: &ast::Ident, role: &str, diags: &mut Vec<Diagnostic>| -> Option<VarId> {
        match t.by_name.get(id.name.as_str()) {
            Some(&v) => Some(VarId(v)),
            None => {
                let mut d = Diagnostic::new(
                    Code::UnknownName,
                    id.span,
                    format!("unknown {role} `{}` of a relation", id.name),
                )
                .with_primary_label("not a member of the class");
                let cands: Vec<String> = t.by_name.keys().cloned().collect();
                if let Some(note) = did_you_mean(&id.name, &cands) {
                    d = d.with_note(note);
                }
                diags.push(d);
                None
            }
        }
    };
    let mut inputs = HashMap::new();
    let mut input_ids = Vec::new();
    for i in &r.inputs {
        let found = lookup(i, "input", lw.diags);
        ok &= found.is_some();
        if let Some(v) = found {
            if inputs.insert(i.name.to_string(), v).is_some() {
                lw.diags.push(Diagnostic::new(
                    Code::RelScope,
                    i.span,
                    format!("input `{}` listed twice", i.name),
                ));
            } else {
                input_ids.push(v);
            }
        }
    }
    let mut outputs = Vec::new();
    let mut output_ids: Vec<(VarId, u32)> = Vec::new();
    for o in &r.outputs {
        let found = lookup(o, "output", lw.diags);
        ok &= found.is_some();
        if let Some(v) = found {
            if inputs.contains_key(o.name.as_str()) || output_ids.iter().any(|x| x.0 == v) {
                lw.diags.push(
                    Diagnostic::new(
                        Code::RelScope,
                        o.span,
                        format!("`{}` is listed twice among the inputs and outputs", o.name),
                    )
                    .with_primary_label("a relation computes each output once from its inputs"),
                );
                ok = false;
                continue;
            }
            let kind = t.vars[v.index()].kind;
            if matches!(kind, VarKind::Param | VarKind::Input | VarKind::State) {
                lw.diags.push(
                    Diagnostic::new(
                        Code::RelScope,
                        o.span,
                        format!(
                            "a relation cannot compute the {} `{}`",
                            kind.keyword(),
                            o.name
                        ),
                    )
                    .with_primary_label("known before the relation runs"),
                );
                ok = false;
                continue;
            }
            output_ids.push((v, outputs.len() as u32));
            outputs.push((o.name.to_string(), o.span));
        }
    }
    if r.outputs.is_empty() {
        lw.diags.push(
            Diagnostic::new(Code::RelScope, r.body.span, "a relation without outputs")
                .with_primary_label("nothing to compute"),
        );
        ok = false;
    }
    let all = AllNames(t);
    let params = |name: &str| {
        t.by_name
            .get(name)
            .filter(|&&id| t.vars[id as usize].kind == VarKind::Param)
            .map(|&id| VarId(id))
    };
    let (body, locals) = lw.rel_body(&r.body, &all, &outputs, &inputs, &params);
    // The parameters the body reads are inputs of the relation too.
    let mut read = Vec::new();
    body.iter()
        .for_each(|s| s.visit_vars(&mut |v| read.push(v)));
    for v in read {
        if !input_ids.contains(&v) {
            input_ids.push(v);
        }
    }
    ok.then_some(RelKind::Directed {
        inputs: input_ids,
        outputs: output_ids,
        locals,
        body,
    })
}

/// Every member of the class.
struct AllNames<'a>(&'a Template);

impl Names for AllNames<'_> {
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>> {
        self.0.by_name.get(name).map(|&id| Ok(VarId(id)))
    }
    fn candidates(&self) -> Vec<String> {
        self.0.by_name.keys().cloned().collect()
    }
}

/// Only parameters: for defaults, initial values and limits, known before the run.
struct ParamNames<'a>(&'a Template);

impl Names for ParamNames<'_> {
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>> {
        let &id = self.0.by_name.get(name)?;
        let v = &self.0.vars[id as usize];
        Some(if v.kind == VarKind::Param {
            Ok(VarId(id))
        } else {
            Err((
                Code::BadParameter,
                format!(
                    "`{name}` is a {}; values known before the run may use only parameters",
                    v.kind.keyword()
                ),
            ))
        })
    }
    fn candidates(&self) -> Vec<String> {
        self.0
            .vars
            .iter()
            .filter(|v| v.kind == VarKind::Param)
            .map(|v| v.name.clone())
            .collect()
    }
}
