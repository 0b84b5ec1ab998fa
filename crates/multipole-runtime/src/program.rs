//! A plan compiled once into a flat program over an array of `f64` slots: three-address
//! operations, with no name lookups and no allocation when it runs.
//!
//! Slots: every variable of the flat model (by `VarId`), then constants (set once), then the
//! locals of relation blocks and loop counters, then temporaries shared by all expressions
//! (an expression's temporaries are dead once its step is done).

use std::hash::{Hash, Hasher};
use std::ops::Range;

use multipole_solve::LoopSettings;
use serde::{Deserialize, Serialize};

use crate::builtins::Builtin;
use crate::expr::VarId;
use crate::ops::{BinaryOp, UnaryOp};

/// An `f64` held by an operation, hashed by its bits (so that operations can derive `Hash`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Bits(pub f64);

impl Hash for Bits {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.to_bits().hash(state);
    }
}

/// One operation. Jumps are relative to the start of the range being run.
#[derive(Clone, Copy, Debug, PartialEq, Hash, Serialize, Deserialize)]
pub enum Op {
    Copy {
        dst: u32,
        a: u32,
    },
    // The commonest operations have their own codes (one dispatch instead of two).
    Add {
        dst: u32,
        a: u32,
        b: u32,
    },
    Sub {
        dst: u32,
        a: u32,
        b: u32,
    },
    Mul {
        dst: u32,
        a: u32,
        b: u32,
    },
    Div {
        dst: u32,
        a: u32,
        b: u32,
    },
    Max {
        dst: u32,
        a: u32,
        b: u32,
    },
    Min {
        dst: u32,
        a: u32,
        b: u32,
    },
    /// `a` to a constant integer power (by multiplications).
    PowI {
        dst: u32,
        a: u32,
        n: i32,
    },
    Sqrt {
        dst: u32,
        a: u32,
    },
    Abs {
        dst: u32,
        a: u32,
    },
    Un {
        op: UnaryOp,
        dst: u32,
        a: u32,
    },
    Bin {
        op: BinaryOp,
        dst: u32,
        a: u32,
        b: u32,
    },
    Call1 {
        f: Builtin,
        dst: u32,
        a: u32,
    },
    Call2 {
        f: Builtin,
        dst: u32,
        a: u32,
        b: u32,
    },
    Call3 {
        f: Builtin,
        dst: u32,
        a: u32,
        b: u32,
        c: u32,
    },
    Interp {
        dst: u32,
        x: u32,
        table: u32,
    },
    Select {
        dst: u32,
        c: u32,
        a: u32,
        b: u32,
    },
    /// Sets a slot to a value (loop counters).
    Set {
        dst: u32,
        v: Bits,
    },
    JumpIfZero {
        c: u32,
        to: u32,
    },
    Jump {
        to: u32,
    },
    /// If `counter >= limit` jump to `exit`, else add one to the counter.
    Count {
        counter: u32,
        limit: u32,
        exit: u32,
    },
    /// Solve block `index` of the program.
    Block {
        index: u32,
    },
}

/// How a residual of a block is read after its steps.
#[derive(Clone, Copy, Debug, PartialEq, Hash, Serialize, Deserialize)]
pub enum ResidualProg {
    /// The tear's slot holds its new value.
    Update,
    /// This slot holds `lhs - rhs`.
    Zero(u32),
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BlockProg {
    pub id: u32,
    pub tears: Vec<u32>,
    pub start: Vec<f64>,
    pub ops: Range<usize>,
    pub residuals: Vec<ResidualProg>,
    pub settings: LoopSettings,
    /// How many of [`Program::computed`] are computed when this block has been solved: where
    /// to look for the first value that is not a number when it fails.
    pub computed_end: u32,
}

/// A compiled plan.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Program {
    pub n_slots: usize,
    pub ops: Vec<Op>,
    /// The steps that read only parameters, sweeps and constants: run once per sweep point
    /// (or once per transient), not at every evaluation.
    pub setup: Range<usize>,
    /// The steps that read states, sources or modes (or what those compute).
    pub main: Range<usize>,
    pub blocks: Vec<BlockProg>,
    pub tables: Vec<(Vec<f64>, Vec<f64>)>,
    /// Constant slots and their values.
    pub consts: Vec<(u32, f64)>,
    /// Each state's slot and the slot its derivative is computed into (by `derivs`).
    pub derivatives: Vec<(u32, u32)>,
    pub derivs: Range<usize>,
    /// The steps of a transient that no derivative needs (what only the records read): run at
    /// a recorded row, not at every evaluation. Empty for a static plan.
    pub extra: Range<usize>,
    /// The representative slot of every variable (connected variables share one).
    pub rep: Vec<u32>,
    /// The variables the steps compute, in plan order (for finding the first one not finite).
    pub computed: Vec<u32>,
    /// Which of `computed` the extras compute (not up to date between recorded rows).
    pub computed_extra: Vec<bool>,
    /// Slots from here up are temporaries (dead after their step).
    pub temp_base: u32,
    /// The variable whose value each slot below [`Program::temp_base`] holds (a
    /// representative), or [`Program::NO_VAR`] for a constant, a local, a derivative or a
    /// residual. Slots are not numbered as the variables are: the states come first, then
    /// their derivatives, then the rest in the order the operations first touch them, so that
    /// an evaluation copies the states in and the derivatives out as two runs of memory, and
    /// the operations walk the slots front to back (`docs/architecture.md`).
    pub slot_var: Vec<u32>,
}

/// `acc` united with `other`, both sorted without repeats.
fn union_into(acc: &mut Vec<u32>, other: &[u32]) {
    if other.is_empty() {
        return;
    }
    if acc.is_empty() {
        acc.extend_from_slice(other);
        return;
    }
    let mut out = Vec::with_capacity(acc.len() + other.len());
    let (mut i, mut j) = (0, 0);
    while i < acc.len() && j < other.len() {
        match acc[i].cmp(&other[j]) {
            std::cmp::Ordering::Less => {
                out.push(acc[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(other[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push(acc[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&acc[i..]);
    out.extend_from_slice(&other[j..]);
    *acc = out;
}

/// How an operation uses a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    Read,
    Write,
    /// Read and written (a loop counter).
    ReadWrite,
}

impl Op {
    /// Calls `f` on every slot the operation names, with how it uses it: the operands first
    /// (in the order `a`, `b`, `c`), then the result. The one place that knows each
    /// operation's slots: compiling (moving temporaries), dependencies and the pattern use it.
    pub fn visit_slots(&mut self, mut f: impl FnMut(&mut u32, Access)) {
        use Access::{Read, ReadWrite, Write};
        match self {
            Op::Copy { dst, a }
            | Op::Un { dst, a, .. }
            | Op::Call1 { dst, a, .. }
            | Op::PowI { dst, a, .. }
            | Op::Sqrt { dst, a }
            | Op::Abs { dst, a }
            | Op::Interp { dst, x: a, .. } => {
                f(a, Read);
                f(dst, Write);
            }
            Op::Bin { dst, a, b, .. }
            | Op::Call2 { dst, a, b, .. }
            | Op::Add { dst, a, b }
            | Op::Sub { dst, a, b }
            | Op::Mul { dst, a, b }
            | Op::Div { dst, a, b }
            | Op::Max { dst, a, b }
            | Op::Min { dst, a, b } => {
                f(a, Read);
                f(b, Read);
                f(dst, Write);
            }
            Op::Call3 { dst, a, b, c, .. } | Op::Select { dst, c, a, b } => {
                f(a, Read);
                f(b, Read);
                f(c, Read);
                f(dst, Write);
            }
            Op::Set { dst, .. } => f(dst, Write),
            Op::JumpIfZero { c, .. } => f(c, Read),
            Op::Count { counter, .. } => f(counter, ReadWrite),
            Op::Jump { .. } | Op::Block { .. } => {}
        }
    }

    /// The slot it writes (or reads and writes), if any.
    pub fn written(&self) -> Option<u32> {
        let (mut op, mut out) = (*self, None);
        op.visit_slots(|s, access| {
            if access != Access::Read {
                out = Some(*s);
            }
        });
        out
    }

    /// The slots it reads and the slot it writes.
    fn slots(&self) -> (Vec<u32>, Option<u32>) {
        let (mut reads, mut write) = (Vec::with_capacity(3), None);
        let mut op = *self;
        op.visit_slots(|s, access| {
            if access != Access::Write {
                reads.push(*s);
            }
            if access != Access::Read {
                write = Some(*s);
            }
        });
        (reads, write)
    }
}

impl Program {
    /// What [`Program::slot_var`] holds for a slot that is no variable's.
    pub const NO_VAR: u32 = u32::MAX;

    /// The variable whose value `slot` holds, if any (a representative: see [`Program::rep`]).
    pub fn var_of(&self, slot: u32) -> Option<VarId> {
        self.slot_var
            .get(slot as usize)
            .filter(|&&v| v != Program::NO_VAR)
            .map(|&v| VarId(v))
    }

    /// Where the states' slots and their derivatives' slots each lie in one run, in the
    /// states' order (as [`Program::slot_var`]'s numbering lays them): the first slot of
    /// each, so that they can be copied as slices.
    pub fn derivative_runs(&self) -> Option<(usize, usize)> {
        let (&(s0, d0), rest) = self.derivatives.split_first()?;
        let consecutive = rest
            .iter()
            .zip(1..)
            .all(|(&(s, d), k)| s == s0 + k && d == d0 + k);
        consecutive.then_some((s0 as usize, d0 as usize))
    }

    /// The slots' starting values from one value per variable (`values`, indexed by
    /// variable; `NaN` where none, as for the slots that hold no variable), and the
    /// constants.
    pub fn initial_slots(&self, values: &[f64]) -> Vec<f64> {
        let mut slots = vec![f64::NAN; self.n_slots];
        for (slot, &v) in slots.iter_mut().zip(&self.slot_var) {
            if let Some(x) = values.get(v as usize) {
                *slot = *x;
            }
        }
        for &(s, v) in &self.consts {
            slots[s as usize] = v;
        }
        slots
    }

    /// A hash of the operations, the ranges, the constants, the tables and the blocks: generated code
    /// carries the fingerprint of the program it was made from, and is used only on that
    /// program. Derived `Hash` fed to FNV-1a, whose algorithm is fixed (unlike the standard
    /// library's hasher): the same on every run and every machine of the same word size.
    pub fn fingerprint(&self) -> u64 {
        let mut h = fnv::FnvHasher::default();
        self.ops.hash(&mut h);
        for r in [&self.setup, &self.main, &self.derivs, &self.extra] {
            r.hash(&mut h);
        }
        for (slot, v) in &self.consts {
            (slot, Bits(*v)).hash(&mut h);
        }
        for (xs, ys) in &self.tables {
            xs.iter().chain(ys).for_each(|v| Bits(*v).hash(&mut h));
        }
        (self.n_slots, self.temp_base, &self.slot_var).hash(&mut h);
        for b in &self.blocks {
            (&b.tears, &b.ops, &b.residuals).hash(&mut h);
        }
        h.finish()
    }

    /// For each state's derivative, the states it depends on: the sparsity of the Jacobian,
    /// found by following the operations, round every `repeat` until nothing more is found. A
    /// loop block is taken whole: everything it writes depends on everything it reads from
    /// outside. Conservative: it may list a state that does not matter, never miss one that
    /// does.
    pub fn state_pattern(&self) -> Vec<Vec<usize>> {
        // Each slot's set of states, sorted without repeats: memory with what depends on
        // what (a chain's slots hold two or three states), not slots times states.
        let mut deps: Vec<Vec<u32>> = vec![Vec::new(); self.n_slots];
        for (i, (s, _)) in self.derivatives.iter().enumerate() {
            deps[*s as usize] = vec![i as u32];
        }
        self.flow(self.setup.clone(), &mut deps);
        self.flow(self.main.clone(), &mut deps);
        self.flow(self.derivs.clone(), &mut deps);
        self.derivatives
            .iter()
            .map(|(_, d)| deps[*d as usize].iter().map(|&j| j as usize).collect())
            .collect()
    }

    fn flow(&self, range: Range<usize>, deps: &mut [Vec<u32>]) {
        self.flow_ops(range.start, range.clone(), deps, &mut Vec::new());
    }

    /// Where the branches of the `if` whose `JumpIfZero` is at `k` (jumps relative to
    /// `origin`) stop deciding what is written: the end of its `else`, or, where a branch
    /// leaves a `repeat` (`break`), the end of that `repeat`.
    fn branch_end(&self, origin: usize, k: usize, else_start: usize) -> usize {
        // The then-branch ends with the jump over the else-branch.
        let mut end = match self.ops.get(else_start.wrapping_sub(1)) {
            Some(Op::Jump { to }) if else_start > k + 1 => origin + *to as usize,
            _ => else_start,
        };
        let mut j = k + 1;
        while j < end {
            if let Op::Jump { to } = self.ops[j] {
                end = end.max(origin + to as usize);
            }
            j += 1;
        }
        end
    }

    /// Follows the dependencies through `ops[span]`, jumps relative to `origin`; returns
    /// whether any slot's set grew. What a branch writes depends on its condition too (`ctl`:
    /// the conditions in force, each with where it stops). A jump back (a `repeat`) carries
    /// what the end of its body computes round to its start: the body is followed again until
    /// nothing grows (the sets only grow, so this ends).
    fn flow_ops(
        &self,
        origin: usize,
        span: Range<usize>,
        deps: &mut [Vec<u32>],
        ctl: &mut Vec<(usize, Vec<u32>)>,
    ) -> bool {
        let mut changed = false;
        let outer = ctl.len();
        for k in span {
            while ctl.len() > outer && ctl.last().is_some_and(|(end, _)| *end <= k) {
                ctl.pop();
            }
            let op = self.ops[k];
            if let Op::Block { index } = op {
                let b = &self.blocks[index as usize];
                let (reads, writes) = self.block_slots(index as usize);
                let mut all = Vec::new();
                for r in reads.iter().filter(|r| writes.binary_search(r).is_err()) {
                    union_into(&mut all, &deps[*r as usize]);
                }
                for w in writes.iter().chain(&b.tears) {
                    changed |= deps[*w as usize] != all;
                    deps[*w as usize].clone_from(&all);
                }
                continue;
            }
            match op {
                Op::Jump { to } if origin + to as usize <= k => {
                    while self.flow_ops(origin, origin + to as usize..k, deps, ctl) {
                        changed = true;
                    }
                    continue;
                }
                Op::JumpIfZero { c, to } => {
                    let end = self.branch_end(origin, k, origin + to as usize);
                    ctl.push((end, deps[c as usize].clone()));
                    continue;
                }
                _ => {}
            }
            let (reads, dst) = op.slots();
            let Some(dst) = dst else { continue };
            let mut acc = Vec::new();
            for r in reads {
                union_into(&mut acc, &deps[r as usize]);
            }
            for (_, cond) in ctl.iter() {
                union_into(&mut acc, cond);
            }
            // Temporaries and variables are written once per step: overwrite. Locals of
            // relation blocks may be written on several branches: accumulate.
            let local = dst < self.temp_base && self.var_of(dst).is_none();
            let d = &mut deps[dst as usize];
            if local {
                let before = d.len();
                union_into(d, &acc);
                changed |= d.len() != before;
            } else {
                // A temporary is dead after its step (and reused by the next one): only what
                // outlives a step counts as grown.
                changed |= dst < self.temp_base && *d != acc;
                *d = acc;
            }
        }
        ctl.truncate(outer);
        changed
    }

    /// Every slot a block (with its nested blocks) reads and writes.
    fn block_slots(&self, index: usize) -> (Vec<u32>, Vec<u32>) {
        let b = &self.blocks[index];
        let mut reads = Vec::new();
        let mut writes: Vec<u32> = b.tears.clone();
        for op in &self.ops[b.ops.clone()] {
            if let Op::Block { index } = op {
                let (r, w) = self.block_slots(*index as usize);
                reads.extend(r);
                writes.extend(w);
            } else {
                let (r, w) = op.slots();
                reads.extend(r);
                writes.extend(w);
            }
        }
        reads.sort_unstable();
        reads.dedup();
        writes.sort_unstable();
        writes.dedup();
        (reads, writes)
    }
}

/// A stretch of operations that is one body repeated, each slot it names moved by the same
/// stride from one repetition to the next: the operations of a network's like components, one
/// after another (a chain of volumes: `Sub`, `Mul` for each resistor's flow, a hundred thousand
/// times). Compiled code runs it as a loop over the body ([`repeats`]), so that its size, and
/// the time to compile it, go with the body, not with the network.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Repeat {
    /// Where it starts, in the operations given to [`repeats`].
    pub start: usize,
    /// The body's length and how many times it is repeated (at least [`Repeat::MIN_COUNT`]).
    pub period: usize,
    pub count: usize,
    /// Every slot the body names (as its first repetition names it), sorted, with how far it
    /// moves from one repetition to the next: one stride a slot, wherever the body names it.
    pub strides: Vec<(u32, i64)>,
}

impl Repeat {
    /// The longest body looked for.
    pub const MAX_PERIOD: usize = 32;
    /// The fewest repetitions, and the fewest operations, of a repeat worth a loop.
    pub const MIN_COUNT: usize = 4;
    pub const MIN_OPS: usize = 32;

    /// Where it ends (exclusive).
    pub fn end(&self) -> usize {
        self.start + self.period * self.count
    }

    /// The operations its loop leaves out of the code: every repetition but the first.
    pub fn folded(&self) -> usize {
        self.period * (self.count - 1)
    }

    /// Whether the repeat names slot `t` in some repetition (`Some`), and whether it writes
    /// it there; `body` is its body (its first `period` operations).
    pub fn touches(&self, body: &[Op], t: u32) -> Option<bool> {
        let reaches = |s: u32| {
            let (gap, d) = (i64::from(t) - i64::from(s), self.stride(s).unwrap_or(0));
            if d == 0 {
                gap == 0
            } else {
                gap % d == 0 && (0..self.count as i64).contains(&(gap / d))
            }
        };
        self.strides
            .iter()
            .any(|&(s, _)| reaches(s))
            .then(|| body.iter().filter_map(Op::written).any(reaches))
    }

    /// The stride of a slot the body names.
    pub fn stride(&self, slot: u32) -> Option<i64> {
        self.strides
            .binary_search_by_key(&slot, |s| s.0)
            .ok()
            .map(|i| self.strides[i].1)
    }
}

/// An operation with its slots taken out (zero), and those slots in the order
/// [`Op::visit_slots`] gives them: two operations of one shape differ only in their slots.
fn shape(op: &Op) -> (Op, [u32; 4], usize) {
    let (mut shape, mut slots, mut n) = (*op, [0u32; 4], 0);
    shape.visit_slots(|s, _| {
        slots[n] = *s;
        *s = 0;
        n += 1;
    });
    (shape, slots, n)
}

/// Whether an operation may be in a repeated body: not a jump, a counter or a block.
fn repeatable(op: &Op) -> bool {
    !matches!(
        op,
        Op::Jump { .. } | Op::JumpIfZero { .. } | Op::Count { .. } | Op::Block { .. }
    )
}

/// The repeats in `ops`, in order and disjoint: at each operation, the body of at most
/// [`Repeat::MAX_PERIOD`] operations that covers the most operations from there (the
/// shortest of those that cover as many), if it repeats [`Repeat::MIN_COUNT`] times and
/// covers [`Repeat::MIN_OPS`] operations. Linear in the operations (for each, a bounded
/// number of bodies tried; a repeat found is stepped over).
pub fn repeats(ops: &[Op]) -> Vec<Repeat> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < ops.len() {
        let mut best: Option<Repeat> = None;
        for period in 1..=Repeat::MAX_PERIOD {
            if i + period * Repeat::MIN_COUNT > ops.len()
                || best.as_ref().is_some_and(|b| b.end() >= ops.len())
            {
                break;
            }
            // A multiple of the best body's length repeats it and ends no later.
            if best.as_ref().is_some_and(|b| period % b.period == 0) {
                continue;
            }
            if let Some(r) = repeat_at(ops, i, period)
                && best.as_ref().is_none_or(|b| r.end() > b.end())
            {
                best = Some(r);
            }
        }
        match best {
            Some(r) => {
                i = r.end();
                out.push(r);
            }
            None => i += 1,
        }
    }
    out
}

/// The repeat of the body `ops[i..i + period]` from `i`, if it is one worth a loop.
fn repeat_at(ops: &[Op], i: usize, period: usize) -> Option<Repeat> {
    // The body's operations, each as its shape and slots, and the stride of each slot from
    // the first repetition to the second, operand by operand. Each stride is checked on the
    // first repetitions before the next operation is looked at (where nothing repeats, a try
    // costs a comparison or two).
    let mut body: Vec<(Op, [u32; 4], usize)> = Vec::with_capacity(period);
    let mut strides: Vec<[i64; 4]> = Vec::with_capacity(period);
    // Repetition `r` of the body's operation `j`: the same shape, and every slot moved by `r`
    // times the stride.
    let matches = |r: usize, a: &(Op, [u32; 4], usize), d: &[i64; 4], j: usize| {
        let b = shape(&ops[i + r * period + j]);
        a.0 == b.0 && (0..a.2).all(|k| i64::from(b.1[k]) == i64::from(a.1[k]) + r as i64 * d[k])
    };
    for j in 0..period {
        let (a, b) = (shape(&ops[i + j]), shape(&ops[i + period + j]));
        if !repeatable(&ops[i + j]) || a.0 != b.0 {
            return None;
        }
        let mut d = [0i64; 4];
        for ((d, x), y) in d.iter_mut().zip(&a.1).zip(&b.1).take(a.2) {
            *d = i64::from(*y) - i64::from(*x);
        }
        if !(2..Repeat::MIN_COUNT).all(|r| matches(r, &a, &d, j)) {
            return None;
        }
        body.push(a);
        strides.push(d);
    }
    // One stride a slot.
    let mut by_slot: Vec<(u32, i64)> = body
        .iter()
        .zip(&strides)
        .flat_map(|((_, slots, n), d)| (0..*n).map(move |k| (slots[k], d[k])))
        .collect();
    by_slot.sort_unstable();
    by_slot.dedup();
    if by_slot.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    // As many repetitions as follow with the same strides.
    let mut count = Repeat::MIN_COUNT;
    while i + (count + 1) * period <= ops.len()
        && (0..period).all(|j| matches(count, &body[j], &strides[j], j))
    {
        count += 1;
    }
    (count * period >= Repeat::MIN_OPS).then_some(Repeat {
        start: i,
        period,
        count,
        strides: by_slot,
    })
}

/// How many operations `ops` amounts to with each repeat counted as its body: what compiled
/// code for it grows with.
pub fn rolled_len(ops: &[Op]) -> usize {
    ops.len() - repeats(ops).iter().map(Repeat::folded).sum::<usize>()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `body` repeated `count` times, its slots moved by `stride(slot)` each time.
    fn repeated(body: &[Op], stride: impl Fn(u32) -> u32, count: u32) -> Vec<Op> {
        let mut out = Vec::new();
        for k in 0..count {
            for op in body {
                let mut op = *op;
                op.visit_slots(|s, _| *s += k * stride(*s));
                out.push(op);
            }
        }
        out
    }

    /// Each repeat found is its body moved by its strides, repetition by repetition.
    fn check(ops: &[Op], found: &[Repeat]) {
        for r in found {
            for k in 0..r.count {
                for j in 0..r.period {
                    let mut want = ops[r.start + j];
                    want.visit_slots(|s, _| {
                        *s = (i64::from(*s) + k as i64 * r.stride(*s).unwrap()) as u32;
                    });
                    assert_eq!(ops[r.start + k * r.period + j], want, "{r:?}, {k}, {j}");
                }
            }
        }
    }

    /// A chain's flows (`Sub` into a temporary, `Mul` by a resistor's inverse into the flow),
    /// after a first flow of its own (the source's, whose slots fit no stride): one repeat of
    /// two operations, from the second flow on, each slot with its stride (the temporary's
    /// none).
    #[test]
    fn a_chains_flows_are_one_repeat_after_the_first() {
        let mut ops = vec![
            Op::Sub {
                dst: 900,
                a: 500,
                b: 0,
            },
            Op::Mul {
                dst: 600,
                a: 900,
                b: 299,
            },
        ];
        let body = [
            Op::Sub {
                dst: 900,
                a: 0,
                b: 1,
            },
            Op::Mul {
                dst: 601,
                a: 900,
                b: 302,
            },
        ];
        // The pressures and the flows move by one, the inverses by two (each beside its
        // resistance), the temporary not at all.
        let stride = |s: u32| match s {
            300..600 => 2,
            900.. => 0,
            _ => 1,
        };
        ops.extend(repeated(&body, stride, 100));
        let found = repeats(&ops);
        assert_eq!(
            found,
            vec![Repeat {
                start: 2,
                period: 2,
                count: 100,
                strides: vec![(0, 1), (1, 1), (302, 2), (601, 1), (900, 0)],
            }]
        );
        check(&ops, &found);
        assert_eq!(rolled_len(&ops), 4);
        // What the loop reads and writes over its repetitions: the temporary (written), a
        // pressure and an inverse (read), the last flow (written), and nothing past them.
        let (r, body) = (&found[0], &ops[2..4]);
        assert_eq!(r.touches(body, 900), Some(true));
        assert_eq!(r.touches(body, 50), Some(false));
        assert_eq!(r.touches(body, 350), Some(false));
        assert_eq!(r.touches(body, 700), Some(true));
        assert_eq!(r.touches(body, 701), None);
        assert_eq!(r.touches(body, 303), None);
    }

    /// Too few repetitions, a jump in the body, a slot at two strides, operations of
    /// another kind or a table of its own: no repeat.
    #[test]
    fn what_does_not_repeat_is_no_repeat() {
        let add = |k: u32| Op::Add {
            dst: 100 + k,
            a: k,
            b: 50 + 2 * k,
        };
        // Fifteen repetitions of two: 30 operations, under the fewest a loop is worth.
        let short: Vec<Op> = (0..15).flat_map(|k| [add(k), add(k + 1000)]).collect();
        assert_eq!(repeats(&short), Vec::new());
        // Forty of one: a repeat of one operation, its three slots at their strides.
        let long: Vec<Op> = (0..40).map(add).collect();
        assert_eq!(
            repeats(&long),
            vec![Repeat {
                start: 0,
                period: 1,
                count: 40,
                strides: vec![(0, 1), (50, 2), (100, 1)],
            }]
        );
        // A jump every other operation.
        let jumps: Vec<Op> = (0..40)
            .flat_map(|k| [add(k), Op::JumpIfZero { c: k, to: 0 }])
            .collect();
        assert_eq!(repeats(&jumps), Vec::new());
        // Slot 7 read at stride 0 by the first operation and written at stride 1 by the
        // second of each repetition (7 + k): no stride of its own for a body from the first
        // or the second operation. From the third, the body reads 7 and writes 8 + k.
        let two: Vec<Op> = (0..40)
            .flat_map(|k| {
                [
                    Op::Copy { dst: 200 + k, a: 7 },
                    Op::Copy {
                        dst: 7 + k,
                        a: 300 + k,
                    },
                ]
            })
            .collect();
        let found = repeats(&two);
        check(&two, &found);
        assert_eq!(found.len(), 1);
        assert_eq!((found[0].start, found[0].period), (2, 2));
        // Two of every three operations reading a table of their own.
        let kinds: Vec<Op> = (0..40)
            .map(|k| match k % 3 {
                0 => add(k),
                _ => Op::Interp {
                    dst: 100 + k,
                    x: k,
                    table: k,
                },
            })
            .collect();
        assert_eq!(repeats(&kinds), Vec::new());
    }

    /// Random runs of repeated bodies between random operations: whatever is found is the
    /// body moved by its strides, disjoint and in order.
    #[test]
    fn repeats_found_in_noise_are_their_bodies_moved() {
        let mut seed = 12345u64;
        let mut next = move |n: u32| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) % u64::from(n)) as u32
        };
        let mut ops = Vec::new();
        for _ in 0..30 {
            for _ in 0..next(20) {
                ops.push(Op::Add {
                    dst: next(64),
                    a: next(64),
                    b: next(64),
                });
            }
            let body: Vec<Op> = (0..1 + next(6))
                .map(|_| match next(3) {
                    0 => Op::Sub {
                        dst: next(64),
                        a: next(64),
                        b: next(64),
                    },
                    1 => Op::Sqrt {
                        dst: next(64),
                        a: next(64),
                    },
                    _ => Op::Select {
                        dst: next(64),
                        c: next(64),
                        a: next(64),
                        b: next(64),
                    },
                })
                .collect();
            let strides: Vec<u32> = (0..64).map(|_| next(3)).collect();
            ops.extend(repeated(&body, |s| strides[s as usize], 4 + next(40)));
        }
        let found = repeats(&ops);
        assert!(found.len() >= 10, "{} repeats", found.len());
        check(&ops, &found);
        for w in found.windows(2) {
            assert!(w[0].end() <= w[1].start);
        }
    }
}
