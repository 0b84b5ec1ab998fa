//! `verify(plan)`: the invariants every plan keeps.
//!
//! 1. Every variable is computed once: no step computes a known variable, and no two steps
//!    compute the same one.
//! 2. Every variable is computed before it is read: a step reads only what is known, what an
//!    earlier step computed, or a tear of a block it is in.
//! 3. Every block is closed: each tear has exactly one residual, in the tears' order (the
//!    machine pairs them by position), each residual belongs to a tear;
//!    an `Update` residual's tear is computed by a step of the block; after the block its tears
//!    count as computed.
//! 4. The goal and the derivatives read only what is known or computed.
//! 5. Only representatives of connected classes appear in steps.

use multipole_model::VarId;

use crate::plan::*;

/// Checks the plan; returns every violation found.
pub fn verify(plan: &Plan) -> Result<(), Vec<String>> {
    let n = plan.vars.len();
    let mut v = Verifier {
        plan,
        known: vec![false; n],
        computed: vec![NOT; n],
        count: 0,
        open_tears: vec![0; n],
        errors: Vec::new(),
        rep: vec![NOT; n],
    };
    for k in &plan.known {
        if let Some(slot) = v.known.get_mut(k.var.index()) {
            *slot = true;
        }
    }
    for &(a, r) in &plan.aliases {
        if let Some(slot) = v.rep.get_mut(a.index()) {
            *slot = r.0;
        }
    }
    v.steps(&plan.steps);
    for g in &plan.goal {
        if !v.available(v.rep_of(*g)) {
            v.errors
                .push(format!("goal `{}` is not computed", plan.name(*g)));
        }
    }
    let mut reads = Vec::new();
    for d in &plan.derivatives {
        reads.clear();
        d.expr.visit_vars(&mut |x| reads.push(x));
        v.reads(&reads, || format!("der {}", plan.name(d.state)));
    }
    if v.errors.is_empty() {
        Ok(())
    } else {
        Err(v.errors)
    }
}

/// No place: a variable not computed, or one that is its own representative.
const NOT: u32 = u32::MAX;

/// The verifier's state, in vectors indexed by variable (a plan of a million components has
/// millions of variables, and a hash set of them was most of the check's time).
struct Verifier<'a> {
    plan: &'a Plan,
    known: Vec<bool>,
    /// What is computed so far: its place in the order of computation, or [`NOT`].
    computed: Vec<u32>,
    /// How many variables are computed so far.
    count: u32,
    /// The tears of the blocks being checked: how many of them hold each open.
    open_tears: Vec<u32>,
    errors: Vec<String>,
    /// An alias's representative, or [`NOT`] for a variable that is no alias.
    rep: Vec<u32>,
}

impl Verifier<'_> {
    fn is_known(&self, x: VarId) -> bool {
        self.known.get(x.index()).copied().unwrap_or(false)
    }

    /// Where `x` was computed in the order, if it was.
    fn computed_at(&self, x: VarId) -> Option<u32> {
        self.computed
            .get(x.index())
            .copied()
            .filter(|&at| at != NOT)
    }

    fn is_alias(&self, x: VarId) -> bool {
        self.rep.get(x.index()).is_some_and(|&r| r != NOT)
    }

    /// The representative of `x`'s connected class (`x` itself where it is no alias).
    fn rep_of(&self, x: VarId) -> VarId {
        match self.rep.get(x.index()) {
            Some(&r) if r != NOT => VarId(r),
            _ => x,
        }
    }

    fn available(&self, x: VarId) -> bool {
        self.is_known(x)
            || self.computed_at(x).is_some()
            || self.open_tears.get(x.index()).is_some_and(|&n| n > 0)
    }

    /// Checks what a step reads; `what` describes the step, made only for a message.
    fn reads<S: std::fmt::Display>(&mut self, reads: &[VarId], what: impl Fn() -> S) {
        for &x in reads {
            if x.index() >= self.known.len() {
                self.errors.push(format!(
                    "{} reads variable {}, which does not exist",
                    what(),
                    x.0
                ));
            } else if self.is_alias(x) {
                self.errors.push(format!(
                    "{} reads `{}`, which is not a representative",
                    what(),
                    self.plan.name(x)
                ));
            } else if !self.available(x) {
                self.errors.push(format!(
                    "{} reads `{}` before it is computed",
                    what(),
                    self.plan.name(x)
                ));
            }
        }
    }

    /// Checks what a step computes; `what` describes the step, made only for a message.
    fn writes<S: std::fmt::Display>(&mut self, x: VarId, what: impl Fn() -> S) {
        if x.index() >= self.known.len() {
            self.errors.push(format!(
                "{} computes variable {}, which does not exist",
                what(),
                x.0
            ));
        } else if self.is_known(x) {
            self.errors.push(format!(
                "{} computes `{}`, which is known",
                what(),
                self.plan.name(x)
            ));
        } else if self.computed_at(x).is_some() {
            self.errors.push(format!(
                "{} computes `{}` a second time",
                what(),
                self.plan.name(x)
            ));
        } else {
            self.computed[x.index()] = self.count;
            self.count += 1;
        }
    }

    fn steps(&mut self, steps: &[Step]) {
        for s in steps {
            match s {
                Step::Assign(a) => {
                    let mut reads = Vec::new();
                    a.expr.visit_vars(&mut |x| reads.push(x));
                    let plan = self.plan;
                    let what = || described(plan, &a.text, &[a.var]);
                    self.reads(&reads, what);
                    self.writes(a.var, what);
                }
                Step::Call(c) => {
                    let plan = self.plan;
                    let what = || described(plan, &c.text, &c.outputs);
                    self.reads(&c.inputs, what);
                    for &o in &c.outputs {
                        self.writes(o, what);
                    }
                }
                Step::Block(b) => self.block(b),
            }
        }
    }

    fn block(&mut self, b: &Block) {
        let what = format!("block {}", b.id);
        for t in &b.tears {
            let Some(open) = self.open_tears.get(t.var.index()).copied() else {
                self.errors
                    .push(format!("{what}: tear {} does not exist", t.var.0));
                continue;
            };
            if self.is_known(t.var) || self.computed_at(t.var).is_some() {
                self.errors.push(format!(
                    "{what}: tear `{}` is already known",
                    self.plan.name(t.var)
                ));
            }
            self.open_tears[t.var.index()] = open + 1;
        }
        // What the block's steps compute comes after this place in the order.
        let start = self.count;
        self.steps(&b.steps);
        for t in &b.tears {
            let n = b.residuals.iter().filter(|r| r.tear == t.var).count();
            if n != 1 {
                self.errors.push(format!(
                    "{what}: tear `{}` has {n} residuals",
                    self.plan.name(t.var)
                ));
            }
        }
        // The machine pairs the residuals with the tears by position.
        if b.residuals.len() != b.tears.len()
            || b.residuals
                .iter()
                .zip(&b.tears)
                .any(|(r, t)| r.tear != t.var)
        {
            let order = |v: &mut dyn Iterator<Item = VarId>| {
                v.map(|x| self.plan.name(x).to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            self.errors.push(format!(
                "{what}: residuals ({}) not in the order of the tears ({})",
                order(&mut b.residuals.iter().map(|r| r.tear)),
                order(&mut b.tears.iter().map(|t| t.var))
            ));
        }
        for r in &b.residuals {
            if !b.tears.iter().any(|t| t.var == r.tear) {
                self.errors.push(format!(
                    "{what}: residual for `{}`, which is not a tear",
                    self.plan.name(r.tear)
                ));
            }
            match &r.form {
                ResidualForm::Update => {
                    if self.computed_at(r.tear).is_none_or(|at| at < start) {
                        self.errors.push(format!(
                            "{what}: no step of the block computes the new value of `{}`",
                            self.plan.name(r.tear)
                        ));
                    }
                }
                ResidualForm::Zero(e) => {
                    let mut reads = Vec::new();
                    e.visit_vars(&mut |x| reads.push(x));
                    self.reads(&reads, || format!("{what}: residual"));
                    self.writes(r.tear, || format!("{what}: residual"));
                }
            }
        }
        for t in &b.tears {
            if let Some(n) = self.open_tears.get_mut(t.var.index()) {
                *n = n.saturating_sub(1);
            }
        }
    }
}

/// A step's text, or, in a plan made without texts, what the step computes.
fn described<'t>(plan: &Plan, text: &'t str, outputs: &[VarId]) -> std::borrow::Cow<'t, str> {
    if !text.is_empty() {
        return text.into();
    }
    let names: Vec<_> = outputs.iter().map(|&v| plan.name(v)).collect();
    format!("the step computing {}", names.join(", ")).into()
}
