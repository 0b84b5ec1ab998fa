//! The causal problem of a flat model for one process: classes of connected variables, what is
//! known, and the nodes (equations, relation blocks, split and steady-state equations, parameter
//! definitions) that may compute the rest.

use multipole_model::process::PlotAxis;
use multipole_model::{Expr, FlatModel, RelKind, VarId, VarKind};
use multipole_syntax::Span;

use std::cell::{OnceCell, RefCell};
use std::sync::Arc;

use fnv::FnvHashMap;
use nonmax::NonMaxU32;
use smallvec::SmallVec;

use crate::invert::{self, Direction};
use crate::plan::{Known, KnownKind, Origin, PlanProcess, StepExpr};
use multipole_model::groups::Groups;

/// What a node is. An equation's sides and a definition's expression are not copied into the
/// node: they are the model's, read through [`Problem::sides`] with each variable replaced by
/// its class's representative (a large model has millions of nodes, and the copies were a
/// tenth of its planning's memory).
#[derive(Clone, Debug)]
pub(crate) enum NodeKind {
    /// `lhs = rhs`: may compute any one of its unknowns. The sides are the relation's of the
    /// node's origin, `split = partner` for a split, `0 = der` for a steady state (the state's
    /// index in the model).
    Equation(Sides),
    /// `var := expr` only (a parameter definition: `var` is the class of the parameter of the
    /// node's origin).
    Fixed { var: VarId },
    /// A relation block: computes all its outputs from its inputs.
    Directed(Box<Directed>),
}

/// Where an equation's sides are in the model.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Sides {
    Relation(multipole_model::RelId),
    Split { var: VarId, partner: VarId },
    Steady(u32),
}

/// A relation block's classes.
#[derive(Clone, Debug)]
pub(crate) struct Directed {
    pub rel: multipole_model::RelId,
    pub inputs: Vec<VarId>,
    pub outputs: Vec<VarId>,
}

/// A node; the unknown classes it mentions are [`Problem::unknowns`], and where it is written
/// [`Problem::span`] (the model's, by its origin: a large model has millions of nodes).
#[derive(Clone, Debug)]
pub(crate) struct Node {
    pub kind: NodeKind,
    pub origin: Origin,
}

pub(crate) struct Problem<'m> {
    pub model: &'m FlatModel,
    pub process: PlanProcess,
    /// The representative of each variable's class: its state if it has one, else the smallest
    /// id in it.
    pub rep: Vec<VarId>,
    /// Members of each class, by representative (empty for non-representatives), in id order:
    /// see [`Problem::members`]. Made when first asked for: only messages and loops need them,
    /// and the table is 128 MB at the 10⁶ mesh, which has neither.
    members: OnceCell<Groups<VarId>>,
    /// Known classes, by representative.
    pub known: Vec<Option<KnownKind>>,
    pub nodes: Vec<Node>,
    /// Nodes that mention each class as an unknown, by representative, in node order: see
    /// [`Problem::uses`].
    uses: Groups<u32>,
    /// The unknown classes each node mentions, sorted, without repeats: see
    /// [`Problem::unknowns`].
    unknowns: Groups<VarId>,
    /// A class's equation solved for one of its variables, by the shape's key and the
    /// variable's id in the class: see [`Problem::class_direction`].
    solved: RefCell<FnvHashMap<(usize, u32), Direction<Renumbered>>>,
}

/// An expression whose `Var(i)` is the class's variable `reads[i]` (its id in the class), each
/// read once or more: what an instance maps to its classes (`StepExpr::shared`).
pub(crate) type Renumbered = (Arc<Expr>, Arc<[u32]>);

/// `e` over the class's variables, renumbered in the order they are first read.
pub(crate) fn renumbered(mut e: Expr) -> Renumbered {
    let mut reads: Vec<u32> = Vec::new();
    e.visit_vars(&mut |v| {
        if !reads.contains(&v.0) {
            reads.push(v.0);
        }
    });
    e.map_vars(&|v| {
        let i = reads.iter().position(|&r| r == v.0);
        VarId(i.expect("every variable was seen") as u32)
    });
    (Arc::new(e), reads.into())
}

/// A renumbered expression read by the instance whose first variable is `base`, over the
/// classes of `rep`.
pub(crate) fn instance_of((shape, reads): &Renumbered, rep: &[VarId], base: u32) -> StepExpr {
    StepExpr::shared(
        shape.clone(),
        reads.iter().map(|&l| rep[(l + base) as usize]),
    )
}

/// For each of `n` variables, the least variable joined to it by `pairs`.
///
/// A union-find whose root is always its set's least member (a union hangs the larger root
/// under the smaller; a find halves its path, R. E. Tarjan and J. van Leeuwen, "Worst-case
/// analysis of set union algorithms", J. ACM 31(2), 1984). So a variable's parent is never
/// above it, and one pass in ascending order, each variable reading its parent's root found
/// just before, makes the table of parents the table of representatives: one table of four
/// bytes a variable, where a union by rank needs its ranks beside and a table from each root
/// to its least member (at the 10⁶ mesh, 16 million variables: 144 MB less, freed or not).
fn least_of_classes(n: usize, pairs: impl Iterator<Item = (VarId, VarId)>) -> Vec<VarId> {
    let mut parent: Vec<VarId> = (0..n as u32).map(VarId).collect();
    let find = |parent: &mut [VarId], mut v: VarId| {
        while parent[v.index()] != v {
            let up = parent[parent[v.index()].index()];
            parent[v.index()] = up;
            v = up;
        }
        v
    };
    for (a, b) in pairs {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        parent[ra.max(rb).index()] = ra.min(rb);
    }
    for v in 0..n {
        parent[v] = parent[parent[v].index()];
    }
    parent
}

impl<'m> Problem<'m> {
    pub fn new(model: &'m FlatModel, process: PlanProcess) -> Problem<'m> {
        let n = model.vars.len();
        // The smallest id represents its class.
        let mut rep = least_of_classes(n, model.bindings.iter().map(|b| (b.a, b.b)));
        // A class with a state is represented by the state: it is what is integrated.
        let mut state_of_class: Vec<Option<NonMaxU32>> = vec![None; n];
        for st in &model.states {
            state_of_class[rep[st.var.index()].index()]
                .get_or_insert(NonMaxU32::new(st.var.0).expect("an id"));
        }
        for r in rep.iter_mut() {
            if let Some(s) = state_of_class[r.index()] {
                *r = VarId(s.get());
            }
        }
        drop(state_of_class);

        // What the process sets from outside.
        let (sweeps, sources): (Vec<VarId>, Vec<VarId>) = match process {
            PlanProcess::Static => model.static_process.as_ref().map_or((vec![], vec![]), |p| {
                (
                    p.sweeps.iter().map(|s| s.var).collect(),
                    p.inputs.iter().map(|s| s.var).collect(),
                )
            }),
            PlanProcess::Dynamic => model
                .dynamic_process
                .as_ref()
                .map_or((vec![], vec![]), |p| {
                    (vec![], p.inputs.iter().map(|s| s.var).collect())
                }),
            PlanProcess::None => (vec![], vec![]),
        };
        // In a steady state, a state that nothing reads (a meter: `der V = Q`) keeps its given
        // value: its derivative set to zero would only constrain what it integrates.
        // (Only a steady state asks: a dynamic process's tables of every class are not made.)
        let unread: Vec<bool> = if process == PlanProcess::Static {
            let mut read = vec![false; n];
            let mut mark = |v: VarId| read[rep[v.index()].index()] = true;
            for rel in &model.relations {
                let (kind, base) = rel.kind.shape();
                let mut mark = |v: VarId| mark(VarId(v.0 + base));
                match kind {
                    RelKind::Equation { lhs, rhs } => {
                        lhs.visit_vars(&mut mark);
                        rhs.visit_vars(&mut mark);
                    }
                    RelKind::Directed { inputs, .. } => inputs.iter().copied().for_each(&mut mark),
                }
            }
            for st in &model.states {
                st.der.visit_vars(&mut mark);
            }
            for sp in &model.splits {
                mark(sp.partner);
            }
            for (_, d) in &model.definitions {
                d.visit_vars(&mut mark);
            }
            (0..n)
                .map(|i| model.vars[i].kind() == VarKind::State && !read[rep[i].index()])
                .collect()
        } else {
            Vec::new()
        };
        let mut known = vec![None; n];
        let vars = model.vars.iter().zip(model.definition_of_each());
        for (i, (v, definition)) in vars.enumerate() {
            let id = VarId(i as u32);
            let kind = if sweeps.contains(&id) {
                Some(KnownKind::Sweep)
            } else if sources.contains(&id) {
                Some(KnownKind::Source)
            } else {
                match v.kind() {
                    VarKind::Param if definition.is_none() => Some(KnownKind::Param),
                    VarKind::Input => Some(KnownKind::Input),
                    VarKind::State if process != PlanProcess::Static || unread[i] => {
                        Some(KnownKind::State)
                    }
                    VarKind::Mode => Some(KnownKind::Mode),
                    _ => None,
                }
            };
            if let Some(k) = kind {
                known[rep[i].index()].get_or_insert(k);
            }
        }

        // Room for a node per relation, split and state (definitions add a few more).
        let nodes = model.relations.len() + model.splits.len() + model.states.len();
        let mut p = Problem {
            model,
            process,
            rep,
            members: OnceCell::new(),
            known,
            nodes: Vec::with_capacity(nodes),
            uses: Groups::empty(),
            unknowns: Groups::with_capacity(nodes, 0),
            solved: RefCell::default(),
        };
        for (i, rel) in model.relations.iter().enumerate() {
            let id = multipole_model::RelId(i as u32);
            let (shape, base) = rel.kind.shape();
            let class = |v: VarId| p.rep[v.index() + base as usize];
            let kind = match shape {
                RelKind::Equation { .. } => NodeKind::Equation(Sides::Relation(id)),
                RelKind::Directed {
                    inputs, outputs, ..
                } => NodeKind::Directed(Box::new(Directed {
                    rel: id,
                    inputs: inputs.iter().map(|&v| class(v)).collect(),
                    outputs: outputs.iter().map(|o| class(o.0)).collect(),
                })),
            };
            p.push(kind, Origin::Relation(multipole_model::RelId(i as u32)));
        }
        for s in &model.splits {
            let kind = NodeKind::Equation(Sides::Split {
                var: s.var,
                partner: s.partner,
            });
            p.push(kind, Origin::Split(s.var));
        }
        if process == PlanProcess::Static {
            for (i, s) in model.states.iter().enumerate() {
                if !unread[s.var.index()] {
                    let kind = NodeKind::Equation(Sides::Steady(i as u32));
                    p.push(kind, Origin::Steady(s.var));
                }
            }
        }
        for &(id, _) in &model.definitions {
            let i = id.index();
            if p.known[p.rep[i].index()].is_none() {
                let kind = NodeKind::Fixed { var: p.rep[i] };
                p.push(kind, Origin::Definition(id));
            }
        }
        let unknowns = &p.unknowns;
        p.uses = Groups::build(n, || {
            (0..unknowns.len())
                .flat_map(|id| unknowns.get(id).iter().map(move |v| (v.index(), id as u32)))
        });
        p
    }

    /// The unknown classes node `n` mentions, sorted, without repeats.
    pub fn unknowns(&self, n: usize) -> &[VarId] {
        self.unknowns.get(n)
    }

    /// The classes node `n` reads when it computes `outputs` (inline up to eight: this is asked
    /// of each of a large model's millions of nodes).
    pub fn reads(&self, n: usize, outputs: &[VarId]) -> SmallVec<[VarId; 8]> {
        match &self.nodes[n].kind {
            NodeKind::Directed(d) => {
                let mut r: SmallVec<[VarId; 8]> = d.inputs.iter().copied().collect();
                r.sort_unstable();
                r.dedup();
                r
            }
            _ => self
                .unknowns(n)
                .iter()
                .copied()
                .filter(|u| !outputs.contains(u))
                .collect(),
        }
    }

    /// The members of the class `rep` represents.
    pub fn members(&self, rep: VarId) -> &[VarId] {
        let members = self.members.get_or_init(|| {
            Groups::build(self.rep.len(), || {
                self.rep
                    .iter()
                    .enumerate()
                    .map(|(v, r)| (r.index(), VarId(v as u32)))
            })
        });
        members.get(rep.index())
    }

    /// The nodes that mention the class `rep` represents as an unknown, in order.
    pub fn uses(&self, rep: VarId) -> impl Iterator<Item = usize> + '_ {
        self.uses.get(rep.index()).iter().map(|&n| n as usize)
    }

    /// Where node `n` is written: its relation, its split or parameter's declaration, or its
    /// state's derivative.
    pub fn span(&self, n: usize) -> Span {
        let m = self.model;
        let node = &self.nodes[n];
        match (node.origin, &node.kind) {
            (_, NodeKind::Equation(Sides::Steady(s))) => m.states[*s as usize].der_span,
            (Origin::Relation(r), _) => m.relations[r.index()].span,
            (Origin::Split(v) | Origin::Steady(v) | Origin::Definition(v), _) => m.var_span(v),
        }
    }

    fn push(&mut self, kind: NodeKind, origin: Origin) {
        let vars = self.vars_of(&kind, origin);
        let known = &self.known;
        self.unknowns
            .push(vars.into_iter().filter(|v| known[v.index()].is_none()));
        self.nodes.push(Node { kind, origin });
    }

    /// Every class node `n` mentions, known or not, sorted, without repeats.
    pub fn vars(&self, n: usize) -> Vec<VarId> {
        self.vars_of(&self.nodes[n].kind, self.nodes[n].origin)
    }

    fn vars_of(&self, kind: &NodeKind, origin: Origin) -> Vec<VarId> {
        let mut vars = Vec::new();
        let mut class = |v: VarId| vars.push(self.rep[v.index()]);
        match kind {
            NodeKind::Equation(sides) => {
                let (lhs, rhs, base) = self.model_sides(*sides);
                let mut class = |v: VarId| class(VarId(v.0 + base));
                lhs.visit_vars(&mut class);
                rhs.visit_vars(&mut class);
            }
            NodeKind::Fixed { var } => {
                if let Some(def) = self.definition(origin) {
                    def.visit_vars(&mut class);
                }
                vars.push(*var);
            }
            NodeKind::Directed(d) => {
                vars.extend(&d.inputs);
                vars.extend(&d.outputs);
            }
        }
        vars.sort_unstable();
        vars.dedup();
        vars
    }

    /// An equation's sides as the model has them (its own variables, not the classes'), over
    /// variable ids counted from the base beside them (`multipole_model::Shaped`).
    fn model_sides(
        &self,
        sides: Sides,
    ) -> (std::borrow::Cow<'m, Expr>, std::borrow::Cow<'m, Expr>, u32) {
        use std::borrow::Cow;
        let m = self.model;
        match sides {
            Sides::Relation(r) => match m.relations[r.index()].kind.shape() {
                (RelKind::Equation { lhs, rhs }, base) => {
                    (Cow::Borrowed(lhs), Cow::Borrowed(rhs), base)
                }
                (RelKind::Directed { .. }, _) => unreachable!("an equation's relation"),
            },
            Sides::Split { var, partner } => (
                Cow::Owned(Expr::Var(var)),
                Cow::Owned(Expr::Var(partner)),
                0,
            ),
            Sides::Steady(s) => {
                let (der, base) = m.states[s as usize].der.shape();
                (Cow::Owned(Expr::Num(0.0)), Cow::Borrowed(der), base)
            }
        }
    }

    /// The expression a definition's node computes its parameter from (the model's).
    fn definition(&self, origin: Origin) -> Option<&'m multipole_model::Shaped<Expr>> {
        match origin {
            Origin::Definition(v) => self.model.definition(v),
            _ => None,
        }
    }

    /// The representatives, and what is known in variable order (representatives), the rest
    /// of the problem freed first.
    pub fn into_classes(self) -> (Vec<VarId>, Vec<Known>) {
        let Problem { rep, known, .. } = self;
        let list = exactly(|| {
            (0..rep.len()).filter_map(|i| {
                let kind = known[i]?;
                (rep[i].index() == i).then_some(Known {
                    var: VarId(i as u32),
                    kind,
                })
            })
        });
        (rep, list)
    }

    /// An equation's sides over the classes.
    pub fn sides(&self, sides: Sides) -> (Expr, Expr) {
        let (lhs, rhs, base) = self.model_sides(sides);
        (
            over_classes(&self.rep, (&lhs, base)),
            over_classes(&self.rep, (&rhs, base)),
        )
    }

    /// What a definition's node computes its parameter's class from, over the classes.
    pub fn definition_expr(&self, n: usize) -> Expr {
        self.definition(self.nodes[n].origin)
            .map_or(Expr::Num(f64::NAN), |d| over_classes(&self.rep, d.shape()))
    }

    /// How node `n` can compute `var`.
    pub fn direction(&self, n: usize, var: VarId) -> Direction<StepExpr> {
        match &self.nodes[n].kind {
            NodeKind::Equation(sides) => {
                if let Sides::Relation(r) = sides
                    && let Some(d) = self.class_direction(*r, var)
                {
                    return d;
                }
                let (lhs, rhs) = self.sides(*sides);
                invert::solve(&lhs, &rhs, var).map(StepExpr::own)
            }
            NodeKind::Fixed { var: v } if *v == var => Direction::Explicit(invert::Solved {
                expr: StepExpr::own(self.definition_expr(n)),
                inversion: invert::Inversion::None,
                branches: vec![],
                inverted: false,
            }),
            NodeKind::Directed(d) if d.outputs.contains(&var) => {
                Direction::Explicit(invert::Solved {
                    expr: StepExpr::own(Expr::Num(f64::NAN)),
                    inversion: invert::Inversion::None,
                    branches: vec![],
                    inverted: false,
                })
            }
            _ => Direction::Lossy("a fixed direction"),
        }
    }

    /// Relation `r`, an equation its class states for all its instances, solved for `var` as
    /// the class's equation solved for the variable of `var`'s class, once per class and
    /// variable: that is the instance's own solution when the variables the equation mentions
    /// are in distinct classes (only the names differ). `None` where they are not (two of them
    /// connected: over the classes the equation is another one), or the equation is the
    /// relation's own.
    fn class_direction(
        &self,
        r: multipole_model::RelId,
        var: VarId,
    ) -> Option<Direction<StepExpr>> {
        let rel = &self.model.relations[r.index()];
        let key = rel.kind.shared_key()?;
        let (RelKind::Equation { lhs, rhs }, base) = rel.kind.shape() else {
            return None;
        };
        let mut locals: SmallVec<[u32; 8]> = SmallVec::new();
        lhs.visit_vars(&mut |v| locals.push(v.0));
        rhs.visit_vars(&mut |v| locals.push(v.0));
        locals.sort_unstable();
        locals.dedup();
        let class = |l: u32| self.rep[(l + base) as usize];
        let mut classes: SmallVec<[VarId; 8]> = locals.iter().map(|&l| class(l)).collect();
        let local = locals[classes.iter().position(|&c| c == var)?];
        classes.sort_unstable();
        if classes.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        let mut solved = self.solved.borrow_mut();
        let d = solved
            .entry((key, local))
            .or_insert_with(|| invert::solve(lhs, rhs, VarId(local)).map(renumbered));
        Some(d.clone().map(|s| instance_of(&s, &self.rep, base)))
    }

    /// The representatives of the unknown classes, in order.
    pub fn unknown_classes(&self) -> Vec<VarId> {
        (0..self.rep.len())
            .filter(|&i| self.rep[i].index() == i && self.known[i].is_none())
            .map(|i| VarId(i as u32))
            .collect()
    }

    /// The variables a process asks for.
    pub fn process_goal(&self) -> Vec<VarId> {
        let m = self.model;
        // Each once, in the order first named (a variable's id is its index in the model): a
        // variable is kept as it is met, so that the list is never longer than the goal (the
        // derivatives of a million states name each variable several times).
        struct Firsts {
            vars: Vec<VarId>,
            seen: Vec<bool>,
        }
        impl Firsts {
            fn push(&mut self, v: VarId) {
                if !std::mem::replace(&mut self.seen[v.index()], true) {
                    self.vars.push(v);
                }
            }
        }
        let mut goal = Firsts {
            vars: Vec::new(),
            seen: vec![false; m.vars.len()],
        };
        let records = |records: &[multipole_model::process::Record],
                       plots: &[multipole_model::process::Plot],
                       goal: &mut Firsts| {
            for r in records {
                r.vars.iter().for_each(|&v| goal.push(v));
            }
            for p in plots {
                p.ys.iter().for_each(|&v| goal.push(v));
                if let PlotAxis::Var(v) = p.x {
                    goal.push(v);
                }
            }
        };
        match self.process {
            PlanProcess::Static => {
                if let Some(p) = &m.static_process {
                    records(&p.records, &p.plots, &mut goal);
                }
            }
            PlanProcess::Dynamic | PlanProcess::None => {
                if let Some(p) = &m.dynamic_process {
                    records(&p.records, &p.plots, &mut goal);
                }
                for s in &m.states {
                    s.der.visit_vars(&mut |v| goal.push(v));
                    if let Some((lo, hi)) = s.limit.as_deref() {
                        lo.visit_vars(&mut |v| goal.push(v));
                        hi.visit_vars(&mut |v| goal.push(v));
                    }
                }
                for md in &m.modes {
                    md.on.visit_vars(&mut |v| goal.push(v));
                    md.off.visit_vars(&mut |v| goal.push(v));
                }
            }
        }
        goal.vars
    }

    /// The name of a class: its representative's dotted name.
    pub fn name(&self, v: VarId) -> multipole_syntax::ast::Name {
        self.model.var_name(v)
    }

    /// A start value for a class: the first member with a value (a state's initial value, a
    /// split's start), else 0.
    pub fn start_value(&self, rep: VarId) -> f64 {
        self.members(rep)
            .iter()
            .find_map(|m| {
                let v = self.model.var(*m);
                matches!(v.kind(), VarKind::Split | VarKind::State)
                    .then_some(v.value.get())
                    .flatten()
            })
            .unwrap_or(0.0)
    }

    /// Whether a class holds a declared split variable.
    pub fn is_split(&self, rep: VarId) -> bool {
        self.members(rep)
            .iter()
            .any(|m| self.model.var(*m).kind() == VarKind::Split)
    }
}

/// An expression of the model over the classes of `rep` (each variable's representative), its
/// variable ids counted from `base` (a `multipole_model::Shaped`'s `shape()`).
pub(crate) fn over_classes(rep: &[VarId], (e, base): (&Expr, u32)) -> Expr {
    let mut e = e.clone();
    e.map_vars(&|v| rep[v.index() + base as usize]);
    e
}

/// The items of `items()` in a vector of exactly their number, counted first (so `items` is
/// called twice): one grown by doubling copies itself as it grows, and the plan's lists over
/// every class are made at the planner's peak of memory (at a million components, tens of MB).
pub(crate) fn exactly<T, I: Iterator<Item = T>>(items: impl Fn() -> I) -> Vec<T> {
    let mut out = Vec::with_capacity(items().count());
    out.extend(items());
    out
}

#[cfg(test)]
mod tests {
    use super::least_of_classes;
    use multipole_model::VarId;
    use petgraph::unionfind::UnionFind;

    /// Against petgraph's union-find (union by rank): the same classes, each represented by
    /// its least member, over random pairs, few to many, chains in both directions included.
    #[test]
    fn each_variable_is_represented_by_the_least_of_its_class() {
        let mut next = crate::xorshift(0x2545_f491_4f6c_dd1d_u64);
        for round in 0..500 {
            let n = (next() % 200 + 1) as usize;
            let pairs: Vec<(VarId, VarId)> = match round % 3 {
                // A chain joined from its far end, and one from its near end.
                0 => (1..n as u32)
                    .rev()
                    .map(|v| (VarId(v), VarId(v - 1)))
                    .collect(),
                1 => (1..n as u32).map(|v| (VarId(v), VarId(v - 1))).collect(),
                _ => (0..next() % (2 * n as u64))
                    .map(|_| {
                        let mut v = || VarId((next() % n as u64) as u32);
                        (v(), v())
                    })
                    .collect(),
            };
            let mut sets = UnionFind::<u32>::new(n);
            for &(a, b) in &pairs {
                sets.union(a.0, b.0);
            }
            let expected: Vec<VarId> = (0..n as u32)
                .map(|v| VarId((0..n as u32).find(|&w| sets.equiv(v, w)).unwrap()))
                .collect();
            assert_eq!(
                least_of_classes(n, pairs.iter().copied()),
                expected,
                "{pairs:?}"
            );
        }
    }
}
