//! Instantiation of a scheme: instances from templates, parameter overrides, connections and
//! processes, into a [`FlatModel`].

use std::collections::HashMap;

use multipole_syntax::ast::{self, SchemeItem};
use multipole_syntax::{Code, Diagnostic, Span};

use crate::classes::{EntryKind, Library, Template};
use crate::flat::*;
use crate::lower::{Lowerer, Names, Scopes, did_you_mean, did_you_mean_ranked, eval};
use crate::units;
use petgraph::unionfind::UnionFind;

mod processes;

/// Flattens the scheme named `scheme` (qualified, or simple when that is unique).
/// Returns the model when there were no errors, and every diagnostic found.
pub fn flatten(lib: &Library, scheme: &str) -> (Option<FlatModel>, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let Some(e) = find_scheme(lib, scheme) else {
        let names: Vec<String> = lib
            .entries
            .iter()
            .filter(|e| e.kind == EntryKind::Scheme)
            .map(|e| e.qualified.clone())
            .collect();
        let mut d = Diagnostic::new(
            Code::UnknownScheme,
            Span::NONE,
            format!("no scheme `{scheme}`"),
        );
        d = d.with_note(if names.is_empty() {
            "the files declare no scheme".to_string()
        } else {
            format!("schemes: {}", names.join(", "))
        });
        return (None, vec![d]);
    };
    let decl = lib.scheme_decl(e);
    let mut cx = Flattener {
        lib,
        model: FlatModel {
            name: lib.entries[e].qualified.clone(),
            instances: Vec::new(),
            vars: Vec::new(),
            relations: Vec::new(),
            states: Vec::new(),
            splits: Vec::new(),
            modes: Vec::new(),
            bindings: Vec::new(),
            static_process: None,
            dynamic_process: None,
        },
        diags: &mut diags,
        instances: HashMap::new(),
        bound: HashMap::new(),
        scheme_params: HashMap::new(),
        unresolved: HashMap::new(),
    };
    let mut scope = lib.scopes[lib.entries[e].file].clone();
    for item in &decl.items {
        if let SchemeItem::Use(u) = item {
            lib.add_use(&mut scope, u, cx.diags);
        }
    }
    for item in &decl.items {
        if let SchemeItem::Param(m) = item {
            cx.scheme_param(&decl.name, m);
        }
    }
    for item in &decl.items {
        if let SchemeItem::Instance(i) = item {
            cx.instance(&scope, i);
        }
    }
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
    for item in &decl.items {
        if let SchemeItem::Connect(c) = item {
            cx.connect(c);
        }
    }
    cx.check_bindings();
    let mut seen: HashMap<ast::ProcessKind, Span> = HashMap::new();
    for item in &decl.items {
        if let SchemeItem::Process(p) = item {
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
    let model = cx.model;
    let failed = diags.iter().any(Diagnostic::is_error);
    ((!failed).then_some(model), diags)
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
    /// Instance name to its declaration span, and its template with the id of its first
    /// variable; none when its class has errors (reported where the class is), so that paths
    /// through it are not reported again.
    instances: HashMap<String, (Span, Option<Placed<'a>>)>,
    /// Connected pairs (smaller id first) to their binding.
    bound: HashMap<(VarId, VarId), usize>,
    /// The scheme's own parameters, by name.
    scheme_params: HashMap<String, VarId>,
    /// Class names not found: the diagnostic of the first use and the number of uses.
    unresolved: HashMap<String, (usize, u32)>,
}

/// Names in a scheme's expressions (its parameters' values, instance arguments): the scheme's
/// parameters.
struct SchemeNames<'a>(&'a HashMap<String, VarId>);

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
        K::Path(p) => (p.segments.len() > 1).then_some(p),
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
            self.diags.push(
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
        let before = self.diags.len();
        let mut lw = Lowerer { diags: self.diags };
        let lowered = lw.expr(e, &SchemeNames(&self.scheme_params), &Scopes::default());
        (self.diags.len() == before).then_some(lowered)
    }

    /// The value of a scheme expression from the scheme's parameters.
    fn scheme_value(&self, e: &Expr) -> f64 {
        eval(
            e,
            &|v| self.model.vars[v.index()].value.unwrap_or(f64::NAN),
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
        if let Some(&prev) = self.scheme_params.get(&d.name.name) {
            let prev = self.model.vars[prev.index()].span;
            self.diags.push(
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
            self.diags.push(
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
        let v = self.scheme_value(&e);
        let mut reads = false;
        e.visit_vars(&mut |_| reads = true);
        if self.scheme_params.is_empty() {
            self.model.instances.push(Instance {
                name: scheme.name.clone(),
                class: self.model.name.clone(),
                span: scheme.span,
            });
        }
        let id = VarId(self.model.vars.len() as u32);
        self.model.vars.push(Var {
            name: d.name.name.clone(),
            kind: VarKind::Param,
            unit: d.unit.as_ref().map(|u| u.text.clone()),
            instance: InstanceId(self.model.instances.len() as u32 - 1),
            span: d.name.span,
            value: Some(v),
            definition: reads.then_some(e),
        });
        self.scheme_params.insert(d.name.name.clone(), id);
    }

    fn instance(&mut self, scope: &crate::classes::Scope, i: &ast::InstanceDecl) {
        if let Some((prev, _)) = self.instances.get(&i.name.name) {
            self.diags.push(
                Diagnostic::new(
                    Code::DuplicateInstance,
                    i.name.span,
                    format!("a second instance named `{}`", i.name.name),
                )
                .with_label(*prev, "the first one"),
            );
            return;
        }
        let class = match self.lib.resolve(scope, &i.class) {
            Ok(c) => c,
            Err(d) => {
                // Paths through this instance are not reported again: the class explains them.
                self.instances
                    .insert(i.name.name.clone(), (i.name.span, None));
                let n = self.diags.len();
                let seen = self.unresolved.entry(i.class.dotted()).or_insert((n, 0));
                seen.1 += 1;
                if seen.0 == n {
                    self.diags.push(d);
                }
                return;
            }
        };
        if self.lib.entries[class].kind == EntryKind::Scheme {
            self.diags.push(
                Diagnostic::new(
                    Code::NotAClass,
                    i.class.span,
                    format!("`{}` is a scheme, not a class", i.class.dotted()),
                )
                .with_label(self.lib.entries[class].name_span, "declared here")
                .with_note("schemes cannot be nested; use its components instead"),
            );
            self.instances
                .insert(i.name.name.clone(), (i.name.span, None));
            return;
        }
        // A class with errors was reported where it is declared.
        let Some(t) = &self.lib.templates[class] else {
            self.instances
                .insert(i.name.name.clone(), (i.name.span, None));
            return;
        };
        let id = InstanceId(self.model.instances.len() as u32);
        self.model.instances.push(Instance {
            name: i.name.name.clone(),
            class: self.lib.entries[class].qualified.clone(),
            span: i.name.span,
        });
        let base = self.model.vars.len() as u32;
        self.instances
            .insert(i.name.name.clone(), (i.name.span, Some((t, base))));
        let at = |v: VarId| VarId(v.0 + base);

        // Overrides, as constants; a parameter given by the scheme's parameters keeps that
        // definition too.
        let mut overrides: HashMap<u32, f64> = HashMap::new();
        let mut defined: HashMap<u32, Expr> = HashMap::new();
        let mut given: HashMap<&str, Span> = HashMap::new();
        for arg in &i.args {
            if let Some(prev) = given.insert(&arg.name.name, arg.span) {
                self.diags.push(
                    Diagnostic::new(
                        Code::DuplicateInstance,
                        arg.span,
                        format!("`{}` given twice", arg.name.name),
                    )
                    .with_label(prev, "first given here"),
                );
                continue;
            }
            let target = t.by_name.get(&arg.name.name).copied();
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
            if let Some(e) = self.scheme_expr(&arg.value) {
                let mut reads = false;
                e.visit_vars(&mut |_| reads = true);
                overrides.insert(target, self.scheme_value(&e));
                if reads && t.vars[target as usize].kind == VarKind::Param {
                    defined.insert(target, e);
                }
            }
        }

        // Values: parameters in dependency order, then the rest from them.
        let n = t.vars.len();
        let mut values: Vec<Option<f64>> = vec![None; n];
        let mut state = vec![0u8; n]; // 0 new, 1 active, 2 done
        for v in 0..n {
            if t.vars[v].kind == VarKind::Param {
                self.param_value(t, v, &overrides, &mut values, &mut state, i);
            }
        }
        for (v, tv) in t.vars.iter().enumerate() {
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
        for (v, tv) in t.vars.iter().enumerate() {
            let name = format!("{}.{}", i.name.name, tv.name);
            let definition = match (&tv.value, overrides.contains_key(&(v as u32))) {
                _ if defined.contains_key(&(v as u32)) => defined.remove(&(v as u32)),
                (Some(e), false) if tv.kind == VarKind::Param && !matches!(e, Expr::Num(_)) => {
                    let mut e = e.clone();
                    e.map_vars(&at);
                    let mut reads = false;
                    e.visit_vars(&mut |_| reads = true);
                    reads.then_some(e)
                }
                _ => None,
            };
            self.model.vars.push(Var {
                name,
                kind: tv.kind,
                unit: tv.unit.clone(),
                instance: id,
                span: tv.span,
                value: values[v],
                definition,
            });
        }
        for (kind, span) in &t.relations {
            let mut kind = kind.clone();
            match &mut kind {
                RelKind::Equation { lhs, rhs } => {
                    lhs.map_vars(&at);
                    rhs.map_vars(&at);
                }
                RelKind::Directed {
                    inputs,
                    outputs,
                    body,
                    ..
                } => {
                    inputs.iter_mut().for_each(|v| *v = at(*v));
                    outputs.iter_mut().for_each(|o| o.0 = at(o.0));
                    body.iter_mut().for_each(|s| s.map_vars(&at));
                }
            }
            self.model.relations.push(Relation {
                kind,
                instance: id,
                span: *span,
            });
        }
        for (v, der, span, limit) in &t.states {
            let mut der = der.clone();
            der.map_vars(&at);
            let limit = limit.clone().map(|(mut lo, mut hi)| {
                lo.map_vars(&at);
                hi.map_vars(&at);
                (lo, hi)
            });
            self.model.states.push(State {
                var: at(*v),
                der,
                der_span: *span,
                limit,
            });
        }
        for (s, p) in &t.splits {
            self.model.splits.push(Split {
                var: at(*s),
                partner: at(*p),
            });
        }
        for (m, on, off) in &t.modes {
            let (mut on, mut off) = (on.clone(), off.clone());
            on.map_vars(&at);
            off.map_vars(&at);
            self.model.modes.push(Mode {
                var: at(*m),
                on,
                off,
            });
        }
    }

    fn param_value(
        &mut self,
        t: &Template,
        v: usize,
        overrides: &HashMap<u32, f64>,
        values: &mut [Option<f64>],
        state: &mut [u8],
        inst: &ast::InstanceDecl,
    ) -> Option<f64> {
        if state[v] == 2 {
            return values[v];
        }
        if state[v] == 1 {
            self.diags.push(
                Diagnostic::new(
                    Code::BadParameter,
                    t.vars[v].span,
                    format!("parameter `{}` depends on itself", t.vars[v].name),
                )
                .with_label(inst.name.span, "in this instance"),
            );
            state[v] = 2;
            return None;
        }
        state[v] = 1;
        let value = if let Some(&o) = overrides.get(&(v as u32)) {
            Some(o)
        } else if let Some(e) = &t.vars[v].value {
            let mut deps = Vec::new();
            e.visit_vars(&mut |d| deps.push(d.index()));
            let mut ok = true;
            for d in deps {
                ok &= self
                    .param_value(t, d, overrides, values, state, inst)
                    .is_some();
            }
            ok.then(|| eval(e, &|p| values[p.index()].unwrap_or(f64::NAN), &[]))
        } else {
            self.diags.push(
                Diagnostic::new(
                    Code::BadParameter,
                    inst.name.span,
                    format!(
                        "parameter `{}` of `{}` has no value",
                        t.vars[v].name, inst.name.name
                    ),
                )
                .with_label(t.vars[v].span, "declared without a default")
                .with_note(format!(
                    "give it in the instance: `{}: {}({} = ...)`",
                    inst.name.name,
                    inst.class.dotted(),
                    t.vars[v].name
                )),
            );
            None
        };
        values[v] = value;
        state[v] = 2;
        value
    }

    /// Resolves `inst.member` to a variable.
    fn path(&mut self, p: &ast::Path) -> Option<VarId> {
        let segs = &p.segments;
        let first = segs.first()?;
        if segs.len() == 1
            && let Some(&v) = self.scheme_params.get(&first.name)
        {
            return Some(v);
        }
        let Some(&(_, t)) = self.instances.get(&first.name) else {
            let names: Vec<String> = self.instances.keys().cloned().collect();
            let mut d = Diagnostic::new(
                Code::UnknownInstance,
                first.span,
                format!("no instance `{}` in this scheme", first.name),
            )
            .with_primary_label("unknown instance");
            if let Some(note) = did_you_mean(&first.name, &names) {
                d = d.with_note(note);
            }
            self.diags.push(d);
            return None;
        };
        // An instance of a class with errors: already reported.
        let (t, base) = t?;
        if segs.len() != 2 {
            self.diags.push(
                Diagnostic::new(
                    Code::UnknownMember,
                    p.span,
                    format!("`{}` is not of the form `instance.member`", p.dotted()),
                )
                .with_primary_label("write an instance and one of its members"),
            );
            return None;
        }
        let member = &segs[1];
        match t.by_name.get(&member.name) {
            Some(&local) => Some(VarId(base + local)),
            None => {
                let cands: Vec<String> = t.vars.iter().map(|v| v.name.clone()).collect();
                let inst_class = self
                    .model
                    .instances
                    .iter()
                    .find(|i| i.name == first.name)
                    .map(|i| i.class.clone())
                    .unwrap_or_default();
                let mut d = Diagnostic::new(
                    Code::UnknownMember,
                    member.span,
                    format!(
                        "`{}` ({inst_class}) has no member `{}`",
                        first.name, member.name
                    ),
                )
                .with_primary_label("unknown member");
                if let Some(note) = did_you_mean(&member.name, &cands) {
                    d = d.with_note(note);
                }
                self.diags.push(d);
                None
            }
        }
    }

    fn connect(&mut self, c: &ast::ConnectDecl) {
        let mut ends: Vec<(VarId, Span)> = Vec::new();
        for p in &c.ends {
            let Some(v) = self.path(p) else { continue };
            let var = self.model.var(v);
            if !var.kind.connectable() {
                self.diags.push(
                    Diagnostic::new(
                        Code::NotAPole,
                        p.span,
                        format!("`{}` is a {}, not a pole", var.name, var.kind.keyword()),
                    )
                    .with_label(var.span, "declared here")
                    .with_note("only poles, states and splits can be connected"),
                );
                continue;
            }
            if let Some((_, prev)) = ends.iter().find(|(e, _)| *e == v) {
                self.diags.push(
                    Diagnostic::new(
                        Code::SelfConnection,
                        p.span,
                        format!("`{}` is connected to itself", var.name),
                    )
                    .with_label(*prev, "the same pole"),
                );
                continue;
            }
            ends.push((v, p.span));
        }
        for w in ends.windows(2) {
            let (a, b) = (w[0].0, w[1].0);
            let key = (a.min(b), a.max(b));
            if let Some(&prev) = self.bound.get(&key) {
                let prev = &self.model.bindings[prev];
                let d = Diagnostic::new(
                    Code::DuplicateConnection,
                    w[1].1,
                    format!(
                        "`{}` and `{}` are already connected",
                        self.model.var(a).name,
                        self.model.var(b).name
                    ),
                )
                .with_label(prev.span, "connected here");
                self.diags.push(d);
                continue;
            }
            self.bound.insert(key, self.model.bindings.len());
            self.model.bindings.push(Binding {
                a,
                b,
                span: w[0].1.to(w[1].1),
            });
        }
    }

    /// Checks each group of connected variables: at most one state, one unit.
    fn check_bindings(&mut self) {
        let n = self.model.vars.len();
        let mut sets = UnionFind::<u32>::new(n);
        let mut first_span: HashMap<u32, Span> = HashMap::new();
        for b in &self.model.bindings {
            sets.union(b.a.0, b.b.0);
            first_span.entry(b.a.0).or_insert(b.span);
            first_span.entry(b.b.0).or_insert(b.span);
        }
        // Each bound variable once in its group, in the order the bindings name them; the
        // groups in the order of their first binding.
        let mut seen = vec![false; n];
        let mut group_of: HashMap<u32, usize> = HashMap::new();
        let mut groups: Vec<Vec<VarId>> = Vec::new();
        for b in &self.model.bindings {
            for v in [b.a, b.b] {
                if !std::mem::replace(&mut seen[v.index()], true) {
                    let next = groups.len();
                    let g = *group_of.entry(sets.find_mut(v.0)).or_insert(next);
                    if g == next {
                        groups.push(Vec::new());
                    }
                    groups[g].push(v);
                }
            }
        }
        for g in &groups {
            let states: Vec<VarId> = g
                .iter()
                .copied()
                .filter(|v| self.model.var(*v).kind == VarKind::State)
                .collect();
            if states.len() > 1 {
                let (a, b) = (self.model.var(states[0]), self.model.var(states[1]));
                self.diags.push(
                    Diagnostic::new(
                        Code::ConflictingConnection,
                        first_span[&states[1].0],
                        format!("connections bind two states, `{}` and `{}`", a.name, b.name),
                    )
                    .with_label(first_span[&states[0].0], format!("`{}` is connected here", a.name))
                    .with_note("each state is integrated on its own; connect a state to poles that read it"),
                );
            }
            let mut unit_of: Option<(VarId, units::Dimension)> = None;
            for &v in g {
                let Some(u) = &self.model.var(v).unit else {
                    continue;
                };
                let Ok(d) = units::dimension(u) else { continue };
                match unit_of {
                    None => unit_of = Some((v, d)),
                    Some((w, dw)) if !units::same(dw, d) => {
                        let (a, b) = (self.model.var(w), self.model.var(v));
                        self.diags.push(
                            Diagnostic::new(
                                Code::ConflictingConnection,
                                first_span[&v.0],
                                format!(
                                    "`{}` [{}] is connected to `{}` [{}]",
                                    b.name,
                                    b.unit.as_deref().unwrap_or(""),
                                    a.name,
                                    a.unit.as_deref().unwrap_or("")
                                ),
                            )
                            .with_primary_label("different units")
                            .with_label(a.span, format!("`{}` declared here", a.name))
                            .with_label(b.span, format!("`{}` declared here", b.name)),
                        );
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }
}
