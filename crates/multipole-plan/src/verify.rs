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

use std::collections::{HashMap, HashSet};

use multipole_model::VarId;

use crate::plan::*;

/// Checks the plan; returns every violation found.
pub fn verify(plan: &Plan) -> Result<(), Vec<String>> {
    let mut v = Verifier {
        plan,
        known: plan.known.iter().map(|k| k.var).collect(),
        computed: HashMap::new(),
        open_tears: HashMap::new(),
        errors: Vec::new(),
        aliases: plan.aliases.iter().map(|a| a.0).collect(),
    };
    v.steps(&plan.steps);
    let reps: HashMap<VarId, VarId> = plan.aliases.iter().copied().collect();
    let rep = |x: VarId| reps.get(&x).copied().unwrap_or(x);
    for g in &plan.goal {
        let r = rep(*g);
        if !v.available(r) {
            v.errors
                .push(format!("goal `{}` is not computed", plan.name(*g)));
        }
    }
    for d in &plan.derivatives {
        let mut reads = Vec::new();
        d.expr.visit_vars(&mut |x| reads.push(x));
        v.reads(&reads, &format!("der {}", plan.name(d.state)));
    }
    if v.errors.is_empty() {
        Ok(())
    } else {
        Err(v.errors)
    }
}

struct Verifier<'a> {
    plan: &'a Plan,
    known: HashSet<VarId>,
    /// What is computed so far, with its place in the order of computation.
    computed: HashMap<VarId, usize>,
    /// The tears of the blocks being checked, each with how many of them hold it open.
    open_tears: HashMap<VarId, usize>,
    errors: Vec<String>,
    aliases: HashSet<VarId>,
}

impl Verifier<'_> {
    fn available(&self, x: VarId) -> bool {
        self.known.contains(&x)
            || self.computed.contains_key(&x)
            || self.open_tears.contains_key(&x)
    }

    fn reads(&mut self, reads: &[VarId], what: &str) {
        for &x in reads {
            if self.aliases.contains(&x) {
                self.errors.push(format!(
                    "{what} reads `{}`, which is not a representative",
                    self.plan.name(x)
                ));
            } else if !self.available(x) {
                self.errors.push(format!(
                    "{what} reads `{}` before it is computed",
                    self.plan.name(x)
                ));
            }
        }
    }

    fn writes(&mut self, x: VarId, what: &str) {
        if self.known.contains(&x) {
            self.errors.push(format!(
                "{what} computes `{}`, which is known",
                self.plan.name(x)
            ));
        } else if self.computed.insert(x, self.computed.len()).is_some() {
            self.errors.push(format!(
                "{what} computes `{}` a second time",
                self.plan.name(x)
            ));
        }
    }

    fn steps(&mut self, steps: &[Step]) {
        for s in steps {
            match s {
                Step::Assign(a) => {
                    let mut reads = Vec::new();
                    a.expr.visit_vars(&mut |x| reads.push(x));
                    self.reads(&reads, &a.text);
                    self.writes(a.var, &a.text);
                }
                Step::Call(c) => {
                    self.reads(&c.inputs, &c.text);
                    for &o in &c.outputs {
                        self.writes(o, &c.text);
                    }
                }
                Step::Block(b) => self.block(b),
            }
        }
    }

    fn block(&mut self, b: &Block) {
        let what = format!("block {}", b.id);
        for t in &b.tears {
            if self.known.contains(&t.var) || self.computed.contains_key(&t.var) {
                self.errors.push(format!(
                    "{what}: tear `{}` is already known",
                    self.plan.name(t.var)
                ));
            }
            *self.open_tears.entry(t.var).or_insert(0) += 1;
        }
        // What the block's steps compute comes after this place in the order.
        let start = self.computed.len();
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
                    if self.computed.get(&r.tear).is_none_or(|&at| at < start) {
                        self.errors.push(format!(
                            "{what}: no step of the block computes the new value of `{}`",
                            self.plan.name(r.tear)
                        ));
                    }
                }
                ResidualForm::Zero(e) => {
                    let mut reads = Vec::new();
                    e.visit_vars(&mut |x| reads.push(x));
                    self.reads(&reads, &format!("{what}: residual"));
                    self.writes(r.tear, &format!("{what}: residual"));
                }
            }
        }
        for t in &b.tears {
            if let Some(n) = self.open_tears.get_mut(&t.var) {
                *n -= 1;
                if *n == 0 {
                    self.open_tears.remove(&t.var);
                }
            }
        }
    }
}
