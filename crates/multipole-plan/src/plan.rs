//! The plan: plain data in a deterministic order, serialisable (RON for snapshots and tools), with
//! a readable text form for people.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use multipole_model::process::LoopSettings;
use multipole_model::{Expr, FlatModel, RelId, VarId, expr_text};

/// Which process the plan serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlanProcess {
    /// Steady states: states are unknowns and their derivatives vanish.
    Static,
    /// A transient: states are known at each instant; the plan computes their derivatives.
    Dynamic,
    /// No process: states are known, everything computable is computed.
    None,
}

impl PlanProcess {
    /// The processes a scheme has (static first), or `None` when it has none.
    pub fn of(model: &FlatModel) -> Vec<PlanProcess> {
        let mut out = Vec::new();
        if model.static_process.is_some() {
            out.push(PlanProcess::Static);
        }
        if model.dynamic_process.is_some() {
            out.push(PlanProcess::Dynamic);
        }
        if out.is_empty() {
            out.push(PlanProcess::None);
        }
        out
    }
}

/// Why a variable is known before the plan runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum KnownKind {
    Param,
    /// A parameter or input set by a sweep.
    Sweep,
    /// A parameter or input driven by a source.
    Source,
    Input,
    State,
    Mode,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Known {
    pub var: VarId,
    pub kind: KnownKind,
}

/// Where a step's relation comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Origin {
    /// An equation or relation block of the model.
    Relation(RelId),
    /// A split variable equal to its partner: `split = partner`.
    Split(VarId),
    /// A state's derivative set to zero (static process).
    Steady(VarId),
    /// A parameter defined by other parameters.
    Definition(VarId),
}

/// An expression a step computes, over the classes (their representatives): its own tree, or
/// a tree that every instance of a class shares with the classes it reads beside it.
///
/// A class's equation solved for one of its variables is the same tree for each of its
/// instances whose variables are in distinct classes; only the classes differ. At a million
/// components the plan's own trees were a third of planning's memory (`docs/performance.md`).
/// Read with [`StepExpr::get`] or [`StepExpr::visit_vars`]; compared and serialised as the
/// expression it stands for, so a plan's text does not show how it is kept.
#[derive(Clone, Debug)]
pub struct StepExpr(StepRepr);

#[derive(Clone, Debug)]
enum StepRepr {
    /// Boxed, so that the shared form, which nearly every step of a large plan has, keeps its
    /// classes inline in the same 32 bytes.
    Own(Box<Expr>),
    /// `shape` reads its `Var(i)` as the class `classes[i]`.
    Shared(std::sync::Arc<Expr>, Classes),
}

/// The classes a shared tree reads: up to five inline (an allocation each would be as large
/// as what it holds, and a large plan has millions), more on the heap.
#[derive(Clone, Debug)]
enum Classes {
    Inline {
        len: u8,
        ids: [VarId; INLINE_CLASSES],
    },
    Heap(Box<[VarId]>),
}

const INLINE_CLASSES: usize = 5;

impl std::ops::Deref for Classes {
    type Target = [VarId];

    fn deref(&self) -> &[VarId] {
        match self {
            Classes::Inline { len, ids } => &ids[..*len as usize],
            Classes::Heap(ids) => ids,
        }
    }
}

impl StepExpr {
    /// `expr`, over the classes.
    pub fn own(expr: Expr) -> StepExpr {
        StepExpr(StepRepr::Own(Box::new(expr)))
    }

    /// `shape`, whose `Var(i)` is the class `classes[i]`.
    pub fn shared(
        shape: std::sync::Arc<Expr>,
        classes: impl ExactSizeIterator<Item = VarId>,
    ) -> StepExpr {
        let classes = if classes.len() <= INLINE_CLASSES {
            let mut ids = [VarId(0); INLINE_CLASSES];
            let mut len = 0;
            for (slot, c) in ids.iter_mut().zip(classes) {
                *slot = c;
                len += 1;
            }
            Classes::Inline { len, ids }
        } else {
            Classes::Heap(classes.collect())
        };
        debug_assert!({
            let mut ok = true;
            shape.visit_vars(&mut |v| ok &= v.index() < classes.len());
            ok
        });
        StepExpr(StepRepr::Shared(shape, classes))
    }

    /// The expression over the classes: borrowed when it is the step's own, else a copy.
    pub fn get(&self) -> std::borrow::Cow<'_, Expr> {
        match &self.0 {
            StepRepr::Own(e) => std::borrow::Cow::Borrowed(&**e),
            StepRepr::Shared(shape, classes) => {
                let mut e = Expr::clone(shape);
                e.map_vars(&|v| classes[v.index()]);
                std::borrow::Cow::Owned(e)
            }
        }
    }

    /// Whether the tree is a class's, shared with its other instances.
    pub fn is_shared(&self) -> bool {
        matches!(self.0, StepRepr::Shared(..))
    }

    /// Calls `f` on every class the expression reads, in order, with repeats.
    pub fn visit_vars(&self, f: &mut impl FnMut(VarId)) {
        match &self.0 {
            StepRepr::Own(e) => e.visit_vars(f),
            StepRepr::Shared(shape, classes) => shape.visit_vars(&mut |v| f(classes[v.index()])),
        }
    }
}

/// Compared as the expressions they stand for.
impl PartialEq for StepExpr {
    fn eq(&self, other: &StepExpr) -> bool {
        *self.get() == *other.get()
    }
}

impl Serialize for StepExpr {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.get().serialize(s)
    }
}

impl<'de> Deserialize<'de> for StepExpr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<StepExpr, D::Error> {
        Expr::deserialize(d).map(StepExpr::own)
    }
}

/// `var := expr`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Assign {
    pub var: VarId,
    pub expr: StepExpr,
    pub origin: Origin,
    /// Whether the equation was rearranged to compute `var`.
    pub inverted: bool,
    /// Branches chosen where an inverse is not unique.
    pub branches: Branches,
    /// The step as text, for people (empty in a plan from `synthesize_without_texts`).
    pub text: Text,
}

/// A directed relation block run as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Call {
    pub rel: RelId,
    pub inputs: Box<[VarId]>,
    pub outputs: Box<[VarId]>,
    pub text: Text,
}

/// A step's text in one word: none when empty, as in a plan made without texts, which may have
/// millions of steps. Read as the string, compared and serialised as it.
#[derive(Clone, Default, PartialEq, Eq)]
#[expect(
    clippy::box_collection,
    reason = "one word where a string is two or three: a plan without texts has none"
)]
pub struct Text(Option<Box<String>>);

impl From<String> for Text {
    fn from(text: String) -> Text {
        Text((!text.is_empty()).then(|| Box::new(text)))
    }
}

impl From<&str> for Text {
    fn from(text: &str) -> Text {
        Text::from(text.to_string())
    }
}

impl std::ops::Deref for Text {
    type Target = str;

    fn deref(&self) -> &str {
        self.0.as_deref().map_or("", String::as_str)
    }
}

impl std::fmt::Debug for Text {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&**self, f)
    }
}

impl std::fmt::Display for Text {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self)
    }
}

impl Serialize for Text {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self)
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Text, D::Error> {
        String::deserialize(d).map(Text::from)
    }
}

/// The branches an assignment chose, in one word: none where the inverse is unique, as nearly
/// every one is ([`multipole_model::lines::Lines`]).
pub type Branches = multipole_model::lines::Lines;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Step {
    Assign(Assign),
    Call(Call),
    /// Boxed: a block is larger than an assignment, and a plan of a million components has a
    /// million assignments and few blocks.
    Block(Box<Block>),
}

/// Why a variable is a tear variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TearOrigin {
    /// A split variable declared by the class.
    Split,
    /// Chosen by the planner's heuristic.
    Auto,
    /// Its equation cannot be solved for it explicitly: it is found numerically.
    Implicit,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tear {
    pub var: VarId,
    pub start: f64,
    pub origin: TearOrigin,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ResidualForm {
    /// After the block's steps, the tear's slot holds its new value (the steps end with the
    /// tear's own relation); the residual is new minus guess.
    Update,
    /// This expression (`lhs - rhs` of the tear's equation) must vanish.
    Zero(Expr),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    pub tear: VarId,
    pub origin: Origin,
    pub form: ResidualForm,
    pub text: String,
}

/// An algebraic loop: guess the tears, run the steps, compare, update, until the residuals vanish.
///
/// The solver sets each tear's slot to its guess, runs `steps` in order, then reads the residuals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Block {
    /// Numbered in the order blocks appear in the plan, from 1.
    pub id: u32,
    pub tears: Vec<Tear>,
    pub steps: Vec<Step>,
    pub residuals: Vec<Residual>,
    pub solver: LoopSettings,
}

/// A state's derivative, evaluated after the steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Derivative {
    pub state: VarId,
    pub expr: StepExpr,
}

/// A computation plan for one scheme, process and goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub scheme: String,
    pub process: PlanProcess,
    /// The variables asked for.
    pub goal: Vec<VarId>,
    /// Every variable of the flat model by dotted name, indexed by `VarId` (only their count in
    /// a plan from `synthesize_without_texts`).
    pub vars: VarNames,
    /// What is known before the steps run.
    pub known: Vec<Known>,
    /// Connected variables: `(alias, representative)`; the plan computes the representative.
    pub aliases: Vec<(VarId, VarId)>,
    pub steps: Vec<Step>,
    pub derivatives: Vec<Derivative>,
}

/// The flat model's variables by name, indexed by `VarId`; or, in a plan made without texts,
/// only how many there are. The names are for people (the printed plan, a verifier's report):
/// a plan that is only checked and run needs none, and a copy of a 10⁶-volume chain's names is
/// 183 MiB beside the model's own. Serialised as the list of names.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VarNames {
    names: Vec<multipole_syntax::ast::Name>,
    count: usize,
}

impl VarNames {
    /// Every variable's name, in `VarId` order.
    pub fn new(names: Vec<multipole_syntax::ast::Name>) -> VarNames {
        VarNames {
            count: names.len(),
            names,
        }
    }

    /// `count` variables without their names.
    pub fn unnamed(count: usize) -> VarNames {
        VarNames {
            names: Vec::new(),
            count,
        }
    }

    /// How many variables there are.
    pub fn len(&self) -> usize {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The name of `v`, if the plan has its names.
    pub fn get(&self, v: VarId) -> Option<&str> {
        self.names.get(v.index()).map(|n| n.as_str())
    }
}

impl Serialize for VarNames {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.names.serialize(s)
    }
}

impl<'de> Deserialize<'de> for VarNames {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<VarNames, D::Error> {
        Vec::deserialize(d).map(VarNames::new)
    }
}

impl Plan {
    /// The name of `v`; in a plan without names, `variable N` (its index).
    pub fn name(&self, v: VarId) -> std::borrow::Cow<'_, str> {
        match self.vars.get(v) {
            Some(name) => name.into(),
            None => format!("variable {}", v.0).into(),
        }
    }

    /// What computes `v` (or its representative): the relation of its step, or, for a tear,
    /// the relation of its residual; `None` for what is known before the run.
    pub fn origin_of(&self, v: VarId) -> Option<Origin> {
        let v = self
            .aliases
            .iter()
            .find(|(a, _)| *a == v)
            .map_or(v, |(_, r)| *r);
        fn walk(steps: &[Step], v: VarId) -> Option<Origin> {
            steps.iter().find_map(|s| match s {
                Step::Assign(a) if a.var == v => Some(a.origin),
                Step::Call(c) if c.outputs.contains(&v) => Some(Origin::Relation(c.rel)),
                Step::Block(b) => b
                    .residuals
                    .iter()
                    .find(|r| r.tear == v)
                    .map(|r| r.origin)
                    .or_else(|| walk(&b.steps, v)),
                _ => None,
            })
        }
        walk(&self.steps, v)
    }

    /// Every block, outer before inner, in plan order.
    pub fn blocks(&self) -> Vec<&Block> {
        fn walk<'a>(steps: &'a [Step], out: &mut Vec<&'a Block>) {
            for s in steps {
                if let Step::Block(b) = s {
                    out.push(b);
                    walk(&b.steps, out);
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.steps, &mut out);
        out
    }

    /// The plan as text, for people.
    pub fn text(&self, model: &FlatModel) -> String {
        let mut out = String::new();
        let goal: Vec<_> = self.goal.iter().map(|v| self.name(*v)).collect();
        let _ = writeln!(out, "plan {} ({:?})", self.scheme, self.process);
        let _ = writeln!(out, "goal: {}", goal.join(", "));
        let mut by_kind: Vec<(KnownKind, Vec<_>)> = Vec::new();
        for k in &self.known {
            match by_kind.iter_mut().find(|(kind, _)| *kind == k.kind) {
                Some((_, names)) => names.push(self.name(k.var)),
                None => by_kind.push((k.kind, vec![self.name(k.var)])),
            }
        }
        for (kind, names) in by_kind {
            let _ = writeln!(out, "known ({kind:?}): {}", names.join(", "));
        }
        if !self.aliases.is_empty() {
            let parts: Vec<String> = self
                .aliases
                .iter()
                .map(|(a, r)| format!("{} = {}", self.name(*a), self.name(*r)))
                .collect();
            let _ = writeln!(out, "connected: {}", parts.join(", "));
        }
        let _ = writeln!(out, "steps:");
        steps_text(self, &self.steps, 1, &mut out);
        for d in &self.derivatives {
            let _ = writeln!(
                out,
                "der {} = {}",
                self.name(d.state),
                expr_text(model, &d.expr.get())
            );
        }
        out
    }
}

fn steps_text(plan: &Plan, steps: &[Step], depth: usize, out: &mut String) {
    let pad = "    ".repeat(depth);
    for s in steps {
        match s {
            Step::Assign(a) => {
                let mut line = format!("{pad}{}", a.text);
                if a.inverted {
                    line.push_str("    (inverted)");
                }
                for b in a.branches.iter() {
                    let _ = write!(line, "    [{b}]");
                }
                let _ = writeln!(out, "{line}");
            }
            Step::Call(c) => {
                let _ = writeln!(out, "{pad}{}", c.text);
            }
            Step::Block(b) => {
                let tears: Vec<String> = b
                    .tears
                    .iter()
                    .map(|t| format!("{} ({:?}, start {:?})", plan.name(t.var), t.origin, t.start))
                    .collect();
                let _ = writeln!(
                    out,
                    "{pad}block {} [{:?}, max {}, adjust {:?}, abs {:?}, rel {:?}] tear {}:",
                    b.id,
                    b.solver.method,
                    b.solver.max_iter,
                    b.solver.adjust,
                    b.solver.abs_tol,
                    b.solver.rel_tol,
                    tears.join(", ")
                );
                steps_text(plan, &b.steps, depth + 1, out);
                for r in &b.residuals {
                    let _ = writeln!(out, "{pad}    residual {}", r.text);
                }
                let _ = writeln!(out, "{pad}end block {}", b.id);
            }
        }
    }
}

// A plan has a step for nearly every relation (a million at the 10⁶-volume chain): its size is
// the plan's.
const _: () = assert!(std::mem::size_of::<Assign>() <= 64);
const _: () = assert!(std::mem::size_of::<Call>() <= 64);
const _: () = assert!(std::mem::size_of::<Origin>() <= 8);
const _: () = assert!(std::mem::size_of::<Step>() <= 64);
const _: () = assert!(std::mem::size_of::<StepExpr>() <= 32);

#[cfg(test)]
mod tests {
    use super::*;
    use multipole_syntax::ast::BinaryOp;

    /// `Var(0) + Var(1) + ... + Var(n - 1)`.
    fn sum(n: u32) -> Expr {
        (1..n).fold(Expr::Var(VarId(0)), |acc, i| {
            Expr::Binary(BinaryOp::Add, Box::new(acc), Box::new(Expr::Var(VarId(i))))
        })
    }

    /// A shared tree reads its classes the same whether they are kept inline (up to five) or on
    /// the heap (more): as the tree with each variable replaced by its class, and in order.
    #[test]
    fn a_shared_tree_reads_its_classes_inline_or_not() {
        for n in [1, 2, 5, 6, 9] {
            let classes: Vec<VarId> = (0..n).map(|i| VarId(100 + 7 * i)).collect();
            let shared = StepExpr::shared(std::sync::Arc::new(sum(n)), classes.iter().copied());
            let mut own = sum(n);
            own.map_vars(&|v| classes[v.index()]);
            assert_eq!(*shared.get(), own, "{n} classes");
            assert_eq!(shared, StepExpr::own(own.clone()));
            let mut read = Vec::new();
            shared.visit_vars(&mut |v| read.push(v));
            assert_eq!(read, classes, "{n} classes");
            let StepRepr::Shared(_, kept) = &shared.0 else {
                panic!("shared");
            };
            assert_eq!(
                matches!(kept, Classes::Inline { .. }),
                n as usize <= INLINE_CLASSES
            );
        }
    }

    /// A step's text and branches read, compare and serialise as the string and the list they
    /// hold, empty or not.
    #[test]
    fn texts_and_branches_are_their_contents() {
        for text in ["", "x := y    [eq]"] {
            let t = Text::from(text);
            assert_eq!(&*t, text);
            assert_eq!(t.to_string(), text);
            assert_eq!(format!("{t:?}"), format!("{text:?}"));
            let ron = ron::to_string(&t).unwrap();
            assert_eq!(ron, ron::to_string(text).unwrap());
            assert_eq!(ron::from_str::<Text>(&ron).unwrap(), t);
        }
        for list in [vec![], vec!["+".to_string(), "-".to_string()]] {
            let b = Branches::from(list.clone());
            assert_eq!(&*b, &list[..]);
            assert_eq!(format!("{b:?}"), format!("{list:?}"));
            let ron = ron::to_string(&b).unwrap();
            assert_eq!(ron, ron::to_string(&list).unwrap());
            assert_eq!(ron::from_str::<Branches>(&ron).unwrap(), b);
        }
    }
}
