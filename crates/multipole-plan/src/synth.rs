//! Synthesis: from the causal assignment to an ordered plan with loop blocks, pruned to a goal,
//! or the diagnostics that say why no plan exists.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, HashMap};

use multipole_model::process::{LoopMethod, LoopSettings};
use multipole_model::{Expr, FlatModel, VarId, VarKind, expr_text};
use multipole_syntax::ast::BinaryOp;
use multipole_syntax::{Code, Diagnostic, Span};
use nonmax::NonMaxU32;

use crate::invert::Direction;
use crate::matching::{Assignment, assign};
use crate::plan::*;
use crate::problem::{
    NodeKind, Problem, Renumbered, exactly, instance_of, over_classes, renumbered,
};
use fnv::FnvHashMap;
use multipole_model::groups::Groups;

/// What to plan for.
#[derive(Clone, Debug, PartialEq)]
pub enum Goal {
    /// What the process records and plots, and (dynamic) the state derivatives.
    Process,
    /// Every unknown that can be computed ("compute all").
    All,
    /// These variables.
    Vars(Vec<VarId>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct PlanOptions {
    pub process: PlanProcess,
    pub goal: Goal,
}

/// Plans `model` for a process and goal. Returns the plan when one exists, and the diagnostics
/// that explain why when not.
pub fn synthesize(model: &FlatModel, opts: &PlanOptions) -> (Option<Plan>, Vec<Diagnostic>) {
    synthesize_with(model, opts, true)
}

/// As [`synthesize`], without the steps' texts for people (`Assign::text`, `Call::text`,
/// `Residual::text` left empty) and without the variables' names (`Plan::vars` holds only their
/// count; the model has them): for what only checks or runs the plan, never prints it. The
/// texts left out took the 10⁶-volume chain's `check` from 2,422 to 2,312 MB, and the
/// 1,000 x 1,000 mesh's from 6,192 to 5,773 MB (`docs/performance.md`).
pub fn synthesize_without_texts(
    model: &FlatModel,
    opts: &PlanOptions,
) -> (Option<Plan>, Vec<Diagnostic>) {
    synthesize_with(model, opts, false)
}

fn synthesize_with(
    model: &FlatModel,
    opts: &PlanOptions,
    texts: bool,
) -> (Option<Plan>, Vec<Diagnostic>) {
    let p = Problem::new(model, opts.process);
    let a = assign(&p);
    let solver = match opts.process {
        PlanProcess::Static => model.static_process.as_ref().map(|s| s.iterate),
        _ => model.dynamic_process.as_ref().map(|d| d.iterate),
    }
    .unwrap_or_default();
    let mut reads = Groups::with_capacity(p.nodes.len(), 0);
    for n in 0..p.nodes.len() {
        reads.push(p.reads(n, a.outputs(n)));
    }
    let mut s = Synth {
        p: &p,
        a: &a,
        reads,
        solver,
        diags: Vec::new(),
        texts,
    };
    s.report_left_over();
    let goal: Vec<VarId> = match &opts.goal {
        Goal::Process => p.process_goal(),
        Goal::All => p.unknown_classes(),
        Goal::Vars(v) => v.clone(),
    };
    let needed = s.needed(&goal);
    let order = s.components(&needed, &Default::default());
    // Freed before the steps are made, whose allocations may then reuse its memory.
    drop(needed);
    // A step per component at most: room for them at once (a large model has millions).
    let mut steps = Vec::with_capacity(order.len());
    for comp in order.iter() {
        let step = if !s.is_loop(comp, &Default::default()) {
            s.node_step(comp[0])
        } else {
            Some(s.block(comp, &Default::default()))
        };
        steps.extend(step);
    }
    drop(order);
    let mut diags = std::mem::take(&mut s.diags);
    // The problem's and the matching's tables are freed before the plan's lists over every
    // class and the derivatives are made, which need only the representatives and what is
    // known: at the 10⁶ mesh the tables are about 400 MB, and they need not be held at once.
    drop(s);
    drop(a);
    let (rep, known) = p.into_classes();
    let aliases = exactly(|| {
        (0..rep.len())
            .filter(|&i| rep[i].index() != i)
            .map(|i| (VarId(i as u32), rep[i]))
    });
    let derivatives = if opts.process != PlanProcess::Static && !matches!(opts.goal, Goal::Vars(_))
    {
        // A class's derivative is one tree for all its instances, read over each one's classes.
        let mut shapes: FnvHashMap<usize, Renumbered> = FnvHashMap::default();
        model
            .states
            .iter()
            .map(|st| Derivative {
                state: rep[st.var.index()],
                expr: match st.der.shared_key() {
                    Some(key) => {
                        let (der, base) = st.der.shape();
                        let shape = shapes.entry(key).or_insert_with(|| renumbered(der.clone()));
                        instance_of(shape, &rep, base)
                    }
                    None => StepExpr::own(over_classes(&rep, st.der.shape())),
                },
            })
            .collect()
    } else {
        Vec::new()
    };
    drop(rep);
    let mut plan = Plan {
        scheme: model.name.clone(),
        process: opts.process,
        goal,
        vars: if texts {
            VarNames::new(model.var_names().collect())
        } else {
            VarNames::unnamed(model.vars.len())
        },
        known,
        aliases,
        steps,
        derivatives,
    };
    number_blocks(&mut plan.steps, &mut 0);
    // `iterate` where there is nothing to iterate changes nothing: say so.
    let iterate_span = match opts.process {
        PlanProcess::Static => model.static_process.as_ref().and_then(|s| s.iterate_span),
        _ => model.dynamic_process.as_ref().and_then(|d| d.iterate_span),
    };
    if let Some(span) = iterate_span
        && opts.goal == Goal::Process
        && !plan.steps.iter().any(|st| matches!(st, Step::Block(_)))
    {
        diags.push(
            Diagnostic::new(
                Code::IterateWithoutLoop,
                span,
                "`iterate` has nothing to iterate: the plan has no algebraic loop",
            )
            .with_primary_label("these settings change nothing")
            .with_note("every variable is computed directly from the ones before it; remove `iterate`, or check that the loop you meant to iterate is in the model"),
        );
    }
    if diags.iter().any(Diagnostic::is_error) {
        (None, diags)
    } else {
        (Some(plan), diags)
    }
}

fn number_blocks(steps: &mut [Step], next: &mut u32) {
    for s in steps {
        if let Step::Block(b) = s {
            *next += 1;
            b.id = *next;
            number_blocks(&mut b.steps, next);
        }
    }
}

/// What the reports of variables that nothing computes look up, made once for all of them (a
/// model with many such variables must not scan the whole model for each).
struct Unconnected<'m> {
    /// The first connection of each connected class, by representative.
    first_binding: HashMap<VarId, Span>,
    /// The poles connected to nothing, by unit, in model order.
    poles: HashMap<Option<&'m multipole_model::Unit>, Vec<VarId>>,
}

impl<'m> Unconnected<'m> {
    fn new(p: &Problem<'m>) -> Unconnected<'m> {
        let model: &'m FlatModel = p.model;
        let mut first_binding = HashMap::new();
        for b in &model.bindings {
            first_binding.entry(p.rep[b.a.index()]).or_insert(b.span);
        }
        let mut poles: HashMap<Option<&'m multipole_model::Unit>, Vec<VarId>> = HashMap::new();
        for (i, v) in model.vars.iter().enumerate() {
            if v.kind() == VarKind::Pole && p.members(p.rep[i]).len() == 1 {
                let id = VarId(i as u32);
                poles.entry(model.var_unit(id)).or_default().push(id);
            }
        }
        Unconnected {
            first_binding,
            poles,
        }
    }
}

struct Synth<'a, 'm> {
    p: &'a Problem<'m>,
    a: &'a Assignment,
    /// What each node reads, given what it computes.
    reads: Groups<VarId>,
    solver: LoopSettings,
    diags: Vec<Diagnostic>,
    /// Whether the steps get their texts for people.
    texts: bool,
}

impl Synth<'_, '_> {
    /// A step's text for people, made only where the plan has them.
    fn text(&self, make: impl FnOnce() -> String) -> Text {
        if self.texts {
            make().into()
        } else {
            Text::default()
        }
    }

    fn model(&self) -> &FlatModel {
        self.p.model
    }

    fn outputs(&self, n: usize) -> &[VarId] {
        self.a.outputs(n)
    }

    fn reads(&self, n: usize) -> &[VarId] {
        self.reads.get(n)
    }

    /// A place to point at for a class: its first declared member that is not a parameter.
    fn class_span(&self, v: VarId) -> Span {
        let members = self.p.members(v);
        members
            .iter()
            .find(|m| !matches!(self.model().var(**m).kind(), VarKind::Param))
            .or(members.first())
            .map_or(Span::NONE, |m| self.model().var_span(*m))
    }

    fn node_label(&self, n: usize) -> String {
        match self.outputs(n) {
            [] => "left over".to_string(),
            outs => {
                let names: Vec<_> = outs.iter().map(|o| self.p.name(*o)).collect();
                format!("computes `{}` here", names.join("`, `"))
            }
        }
    }

    fn report_left_over(&mut self) {
        for &(n, v, other) in &self.a.conflicts {
            let d = Diagnostic::new(
                Code::LeftOver,
                self.p.span(n),
                format!("`{}` is computed by two relation blocks", self.p.name(v)),
            )
            .with_primary_label("the second")
            .with_label(self.p.span(other), "the first")
            .with_note("a variable is computed by exactly one relation; remove one, or give one of them another output");
            self.diags.push(d);
        }
        for &n in &self.a.left_over {
            if self.a.conflicts.iter().any(|c| c.0 == n) {
                continue;
            }
            // Point first at the user's scheme (the instance), then at the relation in its
            // class.
            let mut d = match self.instance_span(n).filter(|s| !s.is_none()) {
                Some(span) => Diagnostic::new(
                    Code::LeftOver,
                    span,
                    "a relation of this instance is left over: every variable it could compute is computed by another",
                )
                .with_primary_label(format!("its relation is left over{}", self.in_instance(n)))
                .with_label(self.p.span(n), "the relation left over"),
                None => Diagnostic::new(
                    Code::LeftOver,
                    self.p.span(n),
                    "this relation is left over: every variable it could compute is computed by another",
                )
                .with_primary_label("left over"),
            };
            for u in self.p.unknowns(n) {
                if let Some(m) = self.a.computed_by(*u) {
                    d = d.with_label(
                        self.p.span(m),
                        format!(
                            "`{}` is computed here{}",
                            self.p.name(*u),
                            self.in_instance(m)
                        ),
                    );
                }
            }
            let known = self.known_vars_of(n);
            if self.p.unknowns(n).is_empty() {
                d = d.with_note(format!(
                    "all its variables are known before the run: {}",
                    known.join(", ")
                ));
            } else if !known.is_empty() {
                d = d.with_note(format!("known before the run: {}", known.join(", ")));
            }
            d = d.with_note(
                "the model has more relations than unknowns here: remove one, or connect or declare one of its variables so that it is unknown",
            );
            self.diags.push(d);
        }
    }

    /// The instance a node belongs to, if it comes from a relation.
    fn instance_of(&self, n: usize) -> Option<&multipole_model::Instance> {
        let m = self.model();
        match &self.p.nodes[n].origin {
            Origin::Relation(r) => Some(&m.instances[m.relations[r.index()].instance.0 as usize]),
            Origin::Split(v) | Origin::Steady(v) | Origin::Definition(v) => {
                Some(&m.instances[m.var(*v).instance.0 as usize])
            }
        }
    }

    fn in_instance(&self, n: usize) -> String {
        self.instance_of(n)
            .map_or(String::new(), |i| format!(" (in `{}`)", i.name))
    }

    fn instance_span(&self, n: usize) -> Option<Span> {
        self.instance_of(n).map(|i| i.span)
    }

    fn known_vars_of(&self, n: usize) -> Vec<multipole_syntax::ast::Name> {
        self.p
            .vars(n)
            .into_iter()
            .filter(|v| self.p.known[v.index()].is_some())
            .map(|v| self.p.name(v))
            .collect()
    }

    /// The nodes the goal needs; reports each needed class that nothing computes.
    fn needed(&mut self, goal: &[VarId]) -> Vec<usize> {
        let n_vars = self.p.rep.len();
        // For each class, the class whose computation needs it (itself for a goal); four bytes
        // a class.
        let mut why: Vec<Option<NonMaxU32>> = vec![None; n_vars];
        let id = |v: VarId| NonMaxU32::new(v.0);
        let mut node_needed = vec![false; self.p.nodes.len()];
        let mut stack: Vec<VarId> = Vec::new();
        for g in goal {
            let r = self.p.rep[g.index()];
            if why[r.index()].is_none() {
                why[r.index()] = id(r);
                stack.push(r);
            }
        }
        let mut missing = Vec::new();
        while let Some(r) = stack.pop() {
            if self.p.known[r.index()].is_some() {
                continue;
            }
            let Some(n) = self.a.computed_by(r) else {
                missing.push(r);
                continue;
            };
            if node_needed[n] {
                continue;
            }
            node_needed[n] = true;
            let out = self.outputs(n).first().copied().unwrap_or(r);
            for &x in self.reads(n) {
                if why[x.index()].is_none() {
                    why[x.index()] = id(out);
                    stack.push(x);
                }
            }
        }
        missing.sort_unstable();
        if !missing.is_empty() {
            let unconnected = Unconnected::new(self.p);
            for r in missing {
                self.report_missing(r, &why, &unconnected);
            }
        }
        (0..self.p.nodes.len())
            .filter(|&n| node_needed[n])
            .collect()
    }

    fn report_missing(
        &mut self,
        r: VarId,
        why: &[Option<NonMaxU32>],
        unconnected: &Unconnected<'_>,
    ) {
        // The chain from the goal down to `r`.
        let mut chain = vec![r];
        let mut cur = r;
        while let Some(w) = why[cur.index()].map(|w| VarId(w.get())) {
            if w == cur || chain.len() > 50 {
                break;
            }
            chain.push(w);
            cur = w;
        }
        let name = self.p.name(r).to_string();
        // Point first at the user's scheme: the connection of its group, or the instance whose
        // pole is connected to nothing; the declaration in its class comes second.
        let model = self.model();
        let members = self.p.members(r);
        let pole = model.var(r).kind() == VarKind::Pole;
        let binding = unconnected.first_binding.get(&r).copied();
        let instance = model.instances[model.var(r).instance.0 as usize].span;
        let (primary, label) = match binding {
            Some(span) if !span.is_none() => (
                span,
                format!("connected here, and no relation computes `{name}`"),
            ),
            _ if pole && !instance.is_none() => {
                (instance, format!("`{name}` is connected to nothing"))
            }
            _ => (
                self.class_span(r),
                "no relation is left to compute it".to_string(),
            ),
        };
        let mut d = Diagnostic::new(
            Code::NotComputable,
            primary,
            format!("`{name}` cannot be computed"),
        )
        .with_primary_label(label);
        if !primary.same_place(self.class_span(r)) {
            d = d.with_label(self.class_span(r), "declared here, in its class");
        }
        // A pole connected to nothing: the poles of the same unit that are connected to nothing
        // either, in other instances, are what it was likely meant to meet.
        if pole && members.len() == 1 {
            let same: Vec<_> = unconnected
                .poles
                .get(&model.var_unit(r))
                .into_iter()
                .flatten()
                .filter(|v| model.var(**v).instance != model.var(r).instance)
                .map(|&v| model.var_name(v))
                .take(4)
                .collect();
            match same.as_slice() {
                [] => {}
                [one] => d = d.with_note(format!(
                    "`{one}` is connected to nothing too: did you forget `connect {name} = {one};`?"
                )),
                many => {
                    d = d.with_note(format!(
                        "poles of the same unit connected to nothing: {}",
                        many.iter()
                            .map(|m| format!("`{m}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                }
            }
        }
        for n in self.p.uses(r).take(4) {
            d = d.with_label(
                self.p.span(n),
                format!(
                    "mentions `{name}` but {}{}",
                    self.node_label(n),
                    self.in_instance(n)
                ),
            );
        }
        if chain.len() > 1 {
            let names: Vec<_> = chain.iter().rev().map(|v| self.p.name(*v)).collect();
            d = d.with_note(format!("needed for {}", names.join(" <- ")));
        } else {
            d = d.with_note("it is asked for by the goal");
        }
        // The members it is connected to, the first few of a bus of thousands.
        const NAMED: usize = 10;
        let members = self.p.members(r);
        let others: Vec<_> = members
            .iter()
            .filter(|m| **m != r)
            .take(NAMED)
            .map(|m| self.p.name(*m))
            .collect();
        if !others.is_empty() {
            let more = members.len() - 1 - others.len();
            d = d.with_note(match more {
                0 => format!("connected to: {}", others.join(", ")),
                _ => format!("connected to: {} and {more} more", others.join(", ")),
            });
        }
        d = d.with_note(if self.p.uses(r).next().is_none() {
            "no relation mentions it: connect it to a pole that is computed, give it a value, or add an equation"
        } else {
            "the model has fewer relations than unknowns here: connect it to a pole that is computed, give it a value, or add an equation"
        });
        self.diags.push(d);
    }

    /// Strongly connected components of `nodes` (ascending), in a topological order (producers
    /// first; among independent components, the one with the smallest node first), each
    /// component's nodes ascending. `torn` classes do not make edges.
    ///
    /// Every table is over positions in `nodes` and the components are one table, not a vector
    /// each: a large model's plan is millions of components of one node, and a graph library's
    /// vectors per component and per node were most of planning's memory.
    fn components(&self, nodes: &[usize], torn: &BTreeMap<VarId, TearOrigin>) -> Groups<usize> {
        debug_assert!(nodes.is_sorted());
        let index = NodeIndices::new(nodes);
        // Producer to consumer, by the producer's position.
        let succ: Groups<u32> = Groups::build(nodes.len(), || {
            nodes.iter().enumerate().flat_map(|(ni, &n)| {
                let index = &index;
                self.reads(n).iter().filter_map(move |r| {
                    if torn.contains_key(r) {
                        return None;
                    }
                    let m = self.a.computed_by(*r).filter(|&m| m != n)?;
                    Some((index.get(m)? as usize, ni as u32))
                })
            })
        });
        let (comp_of, count) = strong_components(&succ);
        let members: Groups<usize> = Groups::build(count, || {
            comp_of.iter().zip(nodes).map(|(&c, &n)| (c as usize, n))
        });
        // Kahn's algorithm on the condensation, smallest first.
        let cross = || {
            (0..succ.len()).flat_map(|v| {
                let comp_of = &comp_of;
                succ.get(v).iter().filter_map(move |&w| {
                    let (a, b) = (comp_of[v], comp_of[w as usize]);
                    (a != b).then_some((a as usize, b))
                })
            })
        };
        let mut indegree = vec![0u32; count];
        for (_, b) in cross() {
            indegree[b as usize] += 1;
        }
        let next: Groups<u32> = Groups::build(count, cross);
        drop(succ);
        // The components by their first node: each where the nodes, which are sorted, reach
        // its first member.
        let mut by_first: Vec<u32> = Vec::with_capacity(count);
        by_first.extend(
            comp_of
                .iter()
                .zip(nodes)
                .filter(|&(&c, &n)| members.get(c as usize)[0] == n)
                .map(|(&c, _)| c),
        );
        let mut order = Groups::with_capacity(count, nodes.len());
        drop(comp_of);
        smallest_first(&by_first, &next, indegree, |c| {
            order.push(members.get(c as usize).iter().copied())
        });
        order
    }

    /// Whether a component is a loop: more than one node, or one node that reads what it
    /// computes (a relation whose output is connected to its own input: a fixed point), both
    /// through classes that are not `torn`.
    fn is_loop(&self, comp: &[usize], torn: &BTreeMap<VarId, TearOrigin>) -> bool {
        match comp {
            [n] => {
                let outs = self.outputs(*n);
                self.reads(*n)
                    .iter()
                    .any(|r| outs.contains(r) && !torn.contains_key(r))
            }
            _ => true,
        }
    }

    fn rel_name(&self, n: usize) -> String {
        let node = &self.p.nodes[n];
        let m = self.model();
        match &node.origin {
            Origin::Relation(r) => {
                let inst = &m.instances[m.relations[r.index()].instance.0 as usize].name;
                format!("r{} ({inst})", r.0)
            }
            Origin::Split(v) => format!("split {}", m.var_name(*v)),
            Origin::Steady(v) => format!("steady der {} = 0", m.var_name(*v)),
            Origin::Definition(v) => format!("definition of {}", m.var_name(*v)),
        }
    }

    fn zero_expr(&self, n: usize) -> Expr {
        match &self.p.nodes[n].kind {
            NodeKind::Equation(sides) => {
                let (lhs, rhs) = self.p.sides(*sides);
                Expr::Binary(BinaryOp::Sub, Box::new(lhs), Box::new(rhs))
            }
            NodeKind::Fixed { var } => Expr::Binary(
                BinaryOp::Sub,
                Box::new(Expr::Var(*var)),
                Box::new(self.p.definition_expr(n)),
            ),
            NodeKind::Directed(_) => Expr::Num(0.0),
        }
    }

    /// The step of a node outside any loop.
    fn node_step(&mut self, n: usize) -> Option<Step> {
        let node = &self.p.nodes[n];
        if let NodeKind::Directed(d) = &node.kind {
            return Some(Step::Call(self.call(n, d.rel)));
        }
        let v = *self.outputs(n).first()?;
        match self.p.direction(n, v) {
            Direction::Explicit(s) => Some(Step::Assign(self.assign_step(n, v, s))),
            Direction::Implicit => {
                // Solved numerically on its own: a block of one tear.
                let tears = BTreeMap::from([(v, TearOrigin::Implicit)]);
                Some(Step::Block(Box::new(self.make_block(&tears, vec![]))))
            }
            Direction::Lossy(f) => {
                let d = Diagnostic::new(
                    Code::NotInvertible,
                    self.p.span(n),
                    format!("`{}` cannot be computed from this relation: it sits under `{f}`", self.p.name(v)),
                )
                .with_primary_label(format!("needed to compute `{}`", self.p.name(v)))
                .with_note("no other relation is left to compute it; write a relation block (`rel`) for this direction, or rearrange the equation");
                self.diags.push(d);
                None
            }
        }
    }

    fn call(&self, n: usize, rel: multipole_model::RelId) -> Call {
        let outputs = self.outputs(n).to_vec();
        let inputs = self.reads(n);
        let names = |vs: &[VarId]| vs.iter().map(|v| self.p.name(*v)).collect::<Vec<_>>();
        Call {
            rel,
            text: self.text(|| {
                format!(
                    "({}) := {} from ({})",
                    names(&outputs).join(", "),
                    self.rel_name(n),
                    names(inputs).join(", ")
                )
            }),
            inputs: inputs.into(),
            outputs: outputs.into(),
        }
    }

    fn assign_step(&self, n: usize, v: VarId, s: crate::invert::Solved<StepExpr>) -> Assign {
        let text = self.text(|| {
            format!(
                "{} := {}    [{}]",
                self.p.name(v),
                expr_text(self.model(), &s.expr.get()),
                self.rel_name(n)
            )
        });
        Assign {
            var: v,
            expr: s.expr,
            origin: self.p.nodes[n].origin,
            inverted: s.inverted,
            branches: s
                .branches
                .iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .into(),
            text,
        }
    }

    /// A loop: tears chosen, the rest ordered, inner loops nested.
    fn block(&mut self, comp: &[usize], outer: &BTreeMap<VarId, TearOrigin>) -> Step {
        let mut tears: BTreeMap<VarId, TearOrigin> = BTreeMap::new();
        // Relations that cannot be solved explicitly for their variable make it a tear.
        for &n in comp {
            if matches!(self.p.nodes[n].kind, NodeKind::Directed(_)) {
                continue;
            }
            if let Some(&v) = self.outputs(n).first()
                && !matches!(self.p.direction(n, v), Direction::Explicit(_))
            {
                tears.insert(v, TearOrigin::Implicit);
            }
        }
        // The split variables the classes declare.
        for &n in comp {
            for &v in self.outputs(n) {
                if self.p.is_split(v) && !outer.contains_key(&v) {
                    tears.entry(v).or_insert(TearOrigin::Split);
                }
            }
        }
        let by_splits = tears.values().any(|o| *o == TearOrigin::Split);
        let mut all_torn = outer.clone();
        all_torn.extend(tears.iter().map(|(k, v)| (*k, *v)));
        let mut inner = self.components(comp, &all_torn);
        // Tear automatically until no loop is left: each time the variable read by the most
        // relations of its loop (the smallest id among equals). Where the declared splits
        // leave loops, Newton takes the extra tears into the same block (one Jacobian over
        // all of them: an inner loop solved to a tolerance would make the outer differences
        // noisy); the relaxed fixed point nests them as inner blocks, as the authors' process
        // managers do.
        let flat = self.solver.method == LoopMethod::Newton;
        while (!by_splits || flat) && inner.iter().any(|c| self.is_loop(c, &all_torn)) {
            let mut best: Option<(usize, Reverse<VarId>)> = None;
            for c in inner.iter().filter(|c| self.is_loop(c, &all_torn)) {
                // Each untorn output of the loop with its node and how many of the loop's
                // other nodes read it: one pass over what the loop's nodes read, not one for
                // each output (that was cubic in a large loop: a 32 x 32 mesh at steady state
                // took 14 s to plan).
                let mut readers: HashMap<VarId, (usize, usize)> = HashMap::new();
                for &n in c {
                    for &v in self.outputs(n) {
                        if !all_torn.contains_key(&v) {
                            readers.insert(v, (n, 0));
                        }
                    }
                }
                for &m in c {
                    for v in self.reads(m) {
                        if let Some((n, count)) = readers.get_mut(v)
                            && *n != m
                        {
                            *count += 1;
                        }
                    }
                }
                for (&v, &(_, count)) in &readers {
                    let key = (count, Reverse(v));
                    if best.is_none_or(|b| key > b) {
                        best = Some(key);
                    }
                }
            }
            let Some((_, Reverse(v))) = best else { break };
            tears.insert(v, TearOrigin::Auto);
            all_torn.insert(v, TearOrigin::Auto);
            inner = self.components(comp, &all_torn);
        }
        let mut steps = Vec::new();
        let mut last = Vec::new();
        for c in inner.iter() {
            if self.is_loop(c, &all_torn) {
                steps.push(self.block(c, &all_torn));
                continue;
            }
            let n = c[0];
            let outs = self.outputs(n).to_vec();
            let torn = outs.iter().any(|v| tears.contains_key(v));
            let implicit = outs
                .first()
                .is_some_and(|v| tears.get(v) == Some(&TearOrigin::Implicit));
            if implicit && !matches!(self.p.nodes[n].kind, NodeKind::Directed(_)) {
                continue; // only a residual
            }
            let step = self.node_step(n);
            if torn && outs.len() == 1 {
                last.extend(step);
            } else {
                steps.extend(step);
            }
        }
        steps.extend(last);
        Step::Block(Box::new(self.make_block(&tears, steps)))
    }

    fn make_block(&mut self, tears: &BTreeMap<VarId, TearOrigin>, steps: Vec<Step>) -> Block {
        let mut residuals = Vec::new();
        for (&t, &origin) in tears {
            // Every tear is computed by a node of its loop; one that is not would leave its
            // tear without a residual, which `verify` reports (the residuals no longer pair
            // with the tears), so the plan is refused rather than solved wrongly.
            let Some(n) = self.a.computed_by(t) else {
                continue;
            };
            let (form, text) = if origin == TearOrigin::Implicit {
                let z = self.zero_expr(n);
                let text = self.text(|| {
                    format!(
                        "0 = {}    (for {}) [{}]",
                        expr_text(self.model(), &z),
                        self.p.name(t),
                        self.rel_name(n)
                    )
                });
                if self.solver.method == LoopMethod::Fixed {
                    self.diags.push(
                        Diagnostic::new(
                            Code::Untearable,
                            self.p.span(n),
                            format!(
                                "the relaxed fixed point cannot iterate this loop: this relation cannot be solved for `{}`",
                                self.p.name(t)
                            ),
                        )
                        .with_primary_label(format!("`{}` occurs more than once, or under a function that cannot be inverted", self.p.name(t)))
                        .with_note("use `iterate method newton;`, which needs only the residual"),
                    );
                }
                (ResidualForm::Zero(z), text)
            } else {
                let text = self.text(|| format!("{} <- [{}]", self.p.name(t), self.rel_name(n)));
                (ResidualForm::Update, text)
            };
            residuals.push(Residual {
                tear: t,
                origin: self.p.nodes[n].origin,
                form,
                text: text.to_string(),
            });
        }
        Block {
            id: 0,
            tears: tears
                .iter()
                .map(|(&var, &origin)| Tear {
                    var,
                    start: self.p.start_value(var),
                    origin,
                })
                .collect(),
            steps,
            residuals,
            solver: self.solver,
        }
    }
}

/// The position of each plan node in a list of them: by position in a table where the nodes
/// are most of those up to the largest (the whole plan's components: no hashing of a million
/// nodes), else in a hash map (a component's own).
enum NodeIndices {
    Dense(Vec<u32>),
    Sparse(HashMap<usize, u32>),
}

impl NodeIndices {
    const NONE: u32 = u32::MAX;

    fn new(nodes: &[usize]) -> NodeIndices {
        let end = nodes.iter().max().map_or(0, |m| m + 1);
        if end <= 4 * nodes.len() {
            let mut table = vec![NodeIndices::NONE; end];
            for (i, &n) in nodes.iter().enumerate() {
                table[n] = i as u32;
            }
            NodeIndices::Dense(table)
        } else {
            NodeIndices::Sparse(
                nodes
                    .iter()
                    .enumerate()
                    .map(|(i, &n)| (n, i as u32))
                    .collect(),
            )
        }
    }

    fn get(&self, n: usize) -> Option<u32> {
        match self {
            NodeIndices::Dense(t) => t.get(n).copied().filter(|&i| i != NodeIndices::NONE),
            NodeIndices::Sparse(m) => m.get(&n).copied(),
        }
    }
}

/// A topological order of a directed acyclic graph that always takes the first vertex ready
/// (Kahn's algorithm, A. B. Kahn, "Topological sorting of large networks", Comm. ACM 5(11),
/// 1962), given to `emit` one by one, where `by_rank` lists the vertices from first to last
/// and `indegree` counts each vertex's predecessors in `next`.
///
/// A cursor walks `by_rank`, taking each vertex ready when it comes to it and stepping over
/// the others; only a vertex that becomes ready after the cursor has passed it waits in a
/// heap, and it ranks before the cursor's. It is the order that a heap of every ready vertex
/// gives, without the heap's cost for the vertices that come ready in their rank's order: in
/// a large network nearly all of them. There a heap of millions, each pop a walk through
/// memory, made the components' order 0.67-0.73 s of the 10⁶ mesh's planning (0.24-0.31 s
/// now).
fn smallest_first(
    by_rank: &[u32],
    next: &Groups<u32>,
    mut indegree: Vec<u32>,
    mut emit: impl FnMut(u32),
) {
    let mut rank = vec![0u32; by_rank.len()];
    for (r, &v) in by_rank.iter().enumerate() {
        rank[v as usize] = r as u32;
    }
    let mut late: BinaryHeap<Reverse<u32>> = BinaryHeap::new();
    let mut cursor = 0;
    loop {
        while cursor < by_rank.len() && indegree[by_rank[cursor] as usize] != 0 {
            cursor += 1;
        }
        // Every waiting vertex ranks before the cursor, so before the cursor's vertex.
        let v = if let Some(Reverse(r)) = late.pop() {
            by_rank[r as usize]
        } else if let Some(&v) = by_rank.get(cursor) {
            cursor += 1;
            v
        } else {
            break;
        };
        emit(v);
        for &w in next.get(v as usize) {
            let d = &mut indegree[w as usize];
            *d -= 1;
            if *d == 0 && (rank[w as usize] as usize) < cursor {
                late.push(Reverse(rank[w as usize]));
            }
        }
    }
}

/// The strongly connected components of the graph whose edges from `v` go to `succ.get(v)`:
/// each vertex's component, numbered from 0 in the order they are found, and their number.
///
/// Tarjan's algorithm (R. Tarjan, "Depth-first search and linear graph algorithms", SIAM J.
/// Comput. 1(2), 1972), with the depth-first search's own stack kept in a vector: a chain of a
/// million relations is a path a million deep.
fn strong_components(succ: &Groups<u32>) -> (Vec<u32>, usize) {
    const UNSEEN: u32 = u32::MAX;
    let n = succ.len();
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut comp = vec![UNSEEN; n];
    // Vertices visited and not yet in a component, in the order visited.
    let mut open: Vec<u32> = Vec::new();
    // The search's path: each vertex with the next of its edges to follow.
    let mut path: Vec<(u32, u32)> = Vec::new();
    let (mut visited, mut count) = (0u32, 0u32);
    for root in 0..n as u32 {
        if index[root as usize] != UNSEEN {
            continue;
        }
        index[root as usize] = visited;
        low[root as usize] = visited;
        visited += 1;
        open.push(root);
        path.push((root, 0));
        while let Some((v, e)) = path.last_mut() {
            let (v, out) = (*v as usize, succ.get(*v as usize));
            if let Some(&w) = out.get(*e as usize) {
                *e += 1;
                let w = w as usize;
                if index[w] == UNSEEN {
                    index[w] = visited;
                    low[w] = visited;
                    visited += 1;
                    open.push(w as u32);
                    path.push((w as u32, 0));
                } else if comp[w] == UNSEEN {
                    // Still open: on the path's side of the search.
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            path.pop();
            if let Some(&(u, _)) = path.last() {
                low[u as usize] = low[u as usize].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = open.pop() {
                    comp[w as usize] = count;
                    if w as usize == v {
                        break;
                    }
                }
                count += 1;
            }
        }
    }
    (comp, count as usize)
}

#[cfg(test)]
mod tests {
    use super::{smallest_first, strong_components};
    use multipole_model::groups::Groups;
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    /// The cursor's order against a heap of every ready vertex, on random acyclic graphs of up
    /// to 40 vertices, ranked at random or in topological order.
    #[test]
    fn the_first_ready_order_is_that_of_a_heap_of_every_ready_vertex() {
        let mut next = crate::xorshift(0x9e37_79b9_7f4a_7c15_u64);
        for round in 0..2000 {
            let n = (next() % 40) as usize;
            // Edges go forward in a random topological numbering; the ranks are another random
            // order, and in every fourth round the numbering itself, as in a large network.
            let shuffled = |next: &mut dyn FnMut() -> u64| {
                let mut p: Vec<u32> = (0..n as u32).collect();
                for i in (1..n).rev() {
                    p.swap(i, (next() % (i as u64 + 1)) as usize);
                }
                p
            };
            let topo = shuffled(&mut next);
            let by_rank = if round % 4 == 0 {
                topo.clone()
            } else {
                shuffled(&mut next)
            };
            let density = next() % 30 + 1;
            let edges: Vec<(usize, u32)> = (0..n * n)
                .filter(|k| k / n < k % n && next() % 100 < density)
                .map(|k| (topo[k / n] as usize, topo[k % n]))
                .collect();
            let succ = Groups::build(n, || edges.iter().copied());
            let mut indegree = vec![0u32; n];
            for &(_, w) in &edges {
                indegree[w as usize] += 1;
            }
            let mut rank = vec![0u32; n];
            for (r, &v) in by_rank.iter().enumerate() {
                rank[v as usize] = r as u32;
            }
            let mut expected = Vec::new();
            let mut left = indegree.clone();
            let mut heap: BinaryHeap<Reverse<(u32, u32)>> = (0..n as u32)
                .filter(|&v| left[v as usize] == 0)
                .map(|v| Reverse((rank[v as usize], v)))
                .collect();
            while let Some(Reverse((_, v))) = heap.pop() {
                expected.push(v);
                for &w in succ.get(v as usize) {
                    left[w as usize] -= 1;
                    if left[w as usize] == 0 {
                        heap.push(Reverse((rank[w as usize], w)));
                    }
                }
            }
            assert_eq!(expected.len(), n);
            let mut order = Vec::new();
            smallest_first(&by_rank, &succ, indegree, |v| order.push(v));
            assert_eq!(order, expected, "{edges:?}");
        }
    }

    /// Components against mutual reachability by the transitive closure (Warshall's
    /// algorithm), on random graphs of up to 12 vertices; an edge never goes to a component
    /// found later (they are found sinks first).
    #[test]
    fn components_are_the_mutually_reachable_vertices() {
        let mut next = crate::xorshift(0x2545_f491_4f6c_dd1d_u64);
        for _ in 0..500 {
            let n = (next() % 12 + 1) as usize;
            let density = next() % 4 + 1;
            let edges: Vec<(usize, u32)> = (0..n * n)
                .filter(|_| next() % 10 < density)
                .map(|k| (k / n, (k % n) as u32))
                .collect();
            let succ = Groups::build(n, || edges.iter().copied());
            let (comp, count) = strong_components(&succ);
            let mut reach = vec![vec![false; n]; n];
            for (v, row) in reach.iter_mut().enumerate() {
                row[v] = true;
            }
            for &(v, w) in &edges {
                reach[v][w as usize] = true;
            }
            for k in 0..n {
                for i in 0..n {
                    for j in 0..n {
                        if reach[i][k] && reach[k][j] {
                            reach[i][j] = true;
                        }
                    }
                }
            }
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(comp[i] == comp[j], reach[i][j] && reach[j][i], "{edges:?}");
                }
            }
            assert!(comp.iter().all(|&c| (c as usize) < count));
            let mut seen = vec![false; count];
            comp.iter().for_each(|&c| seen[c as usize] = true);
            assert!(seen.iter().all(|&s| s), "components numbered without gaps");
            for &(v, w) in &edges {
                assert!(comp[v] >= comp[w as usize], "{edges:?}");
            }
        }
    }

    /// A path of a million vertices, and the same path closed into one cycle, on the test's
    /// own (default-sized) thread: the search keeps its path in a vector, not on the stack.
    #[test]
    fn a_path_a_million_deep_is_searched_without_recursion() {
        let n = 1_000_000;
        let path = Groups::build(n, || (0..n - 1).map(|v| (v, v as u32 + 1)));
        let (comp, count) = strong_components(&path);
        assert_eq!(count, n);
        assert!(comp.windows(2).all(|w| w[0] == w[1] + 1), "sinks first");
        let cycle = Groups::build(n, || (0..n).map(|v| (v, ((v + 1) % n) as u32)));
        let (comp, count) = strong_components(&cycle);
        assert_eq!(count, 1);
        assert!(comp.iter().all(|&c| c == 0));
    }
}
