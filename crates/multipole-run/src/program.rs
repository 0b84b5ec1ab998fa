//! The compiler of a plan into a slot program ([`Program`], whose types are the runtime's).

use std::ops::Range;

use multipole_model::builtins::Builtin;
use multipole_model::{Expr, FlatModel, RelKind, Stmt, VarId};
use multipole_plan::{KnownKind, Plan, ResidualForm, Step};
use multipole_syntax::ast::BinaryOp;

pub use multipole_runtime::program::*;

struct Compiler<'a> {
    model: &'a FlatModel,
    /// The representative of every variable: relation bodies are written over the model's
    /// variables, the plan over representatives.
    rep: Vec<u32>,
    ops: Vec<Op>,
    blocks: Vec<BlockProg>,
    tables: Vec<(Vec<f64>, Vec<f64>)>,
    consts: Vec<(u32, f64)>,
    /// Next free slot for constants and locals.
    next: u32,
    /// Temporaries in use by the expression being compiled.
    temp_used: u32,
    temp_max: u32,
    /// Break targets of the enclosing `repeat`s (indices of jumps to patch).
    breaks: Vec<Vec<usize>>,
    computed: Vec<u32>,
    /// Which variables vary during a run (by slot); the rest are fixed once set up.
    varying: Vec<bool>,
    /// Whether fixed subexpressions are moved to `hoisted` (while compiling the varying part).
    hoist: bool,
    /// Operations computing fixed subexpressions of varying steps: run with the setup.
    hoisted: Vec<Op>,
}

const TEMP: u32 = 1 << 31;

pub fn compile(model: &FlatModel, plan: &Plan) -> Program {
    let n = model.vars.len() as u32;
    let mut rep: Vec<u32> = (0..n).collect();
    for &(alias, r) in &plan.aliases {
        rep[alias.index()] = r.0;
    }
    let mut c = Compiler {
        model,
        rep: rep.clone(),
        ops: Vec::new(),
        blocks: Vec::new(),
        tables: Vec::new(),
        consts: Vec::new(),
        next: n,
        temp_used: 0,
        temp_max: 0,
        breaks: Vec::new(),
        computed: Vec::new(),
        varying: Vec::new(),
        hoist: false,
        hoisted: Vec::new(),
    };
    // Steps whose inputs stay fixed for a whole run go to `setup`: a variable varies when it
    // is a state, a source or a mode, or a step that reads one computes it.
    let mut varying = vec![false; n as usize];
    for k in &plan.known {
        if matches!(
            k.kind,
            KnownKind::State | KnownKind::Source | KnownKind::Mode
        ) {
            varying[rep[k.var.index()] as usize] = true;
        }
    }
    let (fixed, varying) = fixed_steps(plan, &rep, varying);
    // In a transient, the varying steps that no derivative needs, directly or through other
    // steps, go to `extra`: found backwards from what the derivatives read.
    let needed = derivative_slice(model, plan, &rep, &fixed);
    // A step reads only what steps before it compute, so what varies by the end is what
    // varies where it runs.
    c.varying = varying;
    let mut setup_ops = Vec::new();
    let mut main_ops = Vec::new();
    let mut extra_ops = Vec::new();
    let mut extra_at = Vec::new();
    for (k, s) in plan.steps.iter().enumerate() {
        if fixed[k] {
            c.hoist = false;
            c.steps(std::slice::from_ref(s), &mut setup_ops);
        } else {
            c.hoist = true;
            let out = if needed[k] {
                &mut main_ops
            } else {
                &mut extra_ops
            };
            let before = c.computed.len();
            c.steps(std::slice::from_ref(s), out);
            if !needed[k] {
                extra_at.extend(before..c.computed.len());
            }
        }
    }
    c.hoist = true;
    let mut deriv_ops = Vec::new();
    let mut derivatives = Vec::new();
    for d in &plan.derivatives {
        let slot = c.next;
        c.next += 1;
        c.expr_into(&d.expr.get(), slot, &mut deriv_ops);
        derivatives.push((d.state.0, slot));
    }
    setup_ops.append(&mut c.hoisted);
    let setup = c.append(setup_ops);
    let main = c.append(main_ops);
    let derivs = c.append(deriv_ops);
    let extra = c.append(extra_ops);
    // Temporaries go above every other slot.
    let base = c.next;
    let shift = |s: &mut u32| {
        if *s >= TEMP {
            *s = *s - TEMP + base;
        }
    };
    for op in &mut c.ops {
        op.visit_slots(|s, _| shift(s));
    }
    for b in &mut c.blocks {
        for r in &mut b.residuals {
            if let ResidualProg::Zero(s) = r {
                shift(s);
            }
        }
    }
    let mut prog = Program {
        n_slots: (base + c.temp_max) as usize,
        ops: c.ops,
        setup,
        main,
        blocks: c.blocks,
        tables: c.tables,
        consts: c.consts,
        derivatives,
        derivs,
        extra,
        rep,
        computed_extra: {
            let mut extra = vec![false; c.computed.len()];
            extra_at.into_iter().for_each(|i| extra[i] = true);
            extra
        },
        computed: c.computed,
        temp_base: base,
        slot_var: Vec::new(),
    };
    renumber(&mut prog, n);
    prog
}

/// Numbers the slots afresh (they were the variables' indices, then the constants and locals,
/// then the temporaries): the states first, then their derivatives, then every other slot in
/// the order the operations first touch it, then the variables no operation touches; the
/// temporaries stay on top. A variable that is not its own representative has no slot of its
/// own. An evaluation then copies the states in and the derivatives out as two runs of
/// memory, and the operations walk the slots mostly front to back (the 10⁵ chain's states
/// lay about ten slots apart, each on a cache line of its own).
fn renumber(prog: &mut Program, n_vars: u32) {
    const NONE: u32 = u32::MAX;
    let base = prog.temp_base;
    let mut new = vec![NONE; base as usize];
    let mut next = 0u32;
    let mut number = |s: u32| {
        if s < base && new[s as usize] == NONE {
            new[s as usize] = next;
            next += 1;
        }
    };
    // In this order: the states, their derivatives, then what the operations touch.
    each_slot(prog, |s| number(*s));
    let new_base = next;
    each_slot(prog, |s| {
        *s = if *s < base {
            new[*s as usize]
        } else {
            *s - base + new_base
        };
    });
    let mut slot_var = vec![Program::NO_VAR; new_base as usize];
    for (old, &s) in new.iter().enumerate() {
        if s != NONE && (old as u32) < n_vars {
            slot_var[s as usize] = old as u32;
        }
    }
    prog.slot_var = slot_var;
    prog.n_slots = prog.n_slots - base as usize + new_base as usize;
    prog.temp_base = new_base;
}

/// Every slot the program names, the states first, then their derivatives, then the
/// operations', the blocks' tears and residuals, the constants and the variables'
/// representatives ([`renumber`] numbers them in this order, then maps them all).
fn each_slot(prog: &mut Program, mut f: impl FnMut(&mut u32)) {
    prog.derivatives.iter_mut().for_each(|(s, _)| f(s));
    prog.derivatives.iter_mut().for_each(|(_, d)| f(d));
    for op in &mut prog.ops {
        op.visit_slots(|s, _| f(s));
    }
    for b in &mut prog.blocks {
        b.tears.iter_mut().for_each(&mut f);
        for r in &mut b.residuals {
            if let ResidualProg::Zero(s) = r {
                f(s);
            }
        }
    }
    prog.consts.iter_mut().for_each(|(s, _)| f(s));
    prog.rep.iter_mut().for_each(f);
}

/// Which steps read nothing that varies during a run (they go to the setup), and what varies
/// once every step has run: `varying` (the states, sources and modes) and what a step that
/// reads one of them writes. A block always varies.
fn fixed_steps(plan: &Plan, rep: &[u32], mut varying: Vec<bool>) -> (Vec<bool>, Vec<bool>) {
    let mut fixed = Vec::with_capacity(plan.steps.len());
    for s in &plan.steps {
        let mut reads_varying = matches!(s, Step::Block(_));
        read(s, &mut |v| {
            reads_varying |= varying[rep[v.index()] as usize]
        });
        if reads_varying {
            written(s, &mut |v| varying[rep[v.index()] as usize] = true);
        }
        fixed.push(!reads_varying);
    }
    (fixed, varying)
}

/// Which of the plan's steps the derivatives need (all of them when there are none: a static
/// plan computes everything at every point). A step is needed when it writes a variable that
/// a derivative, a mode's switching condition (read after every step), or a needed step after
/// it reads; a block counts as one step.
fn derivative_slice(model: &FlatModel, plan: &Plan, rep: &[u32], fixed: &[bool]) -> Vec<bool> {
    if plan.derivatives.is_empty() {
        return vec![true; plan.steps.len()];
    }
    let mut wanted = vec![false; rep.len()];
    for d in &plan.derivatives {
        d.expr
            .visit_vars(&mut |v| wanted[rep[v.index()] as usize] = true);
    }
    for m in &model.modes {
        m.on.visit_vars(&mut |v| wanted[rep[v.index()] as usize] = true);
        m.off
            .visit_vars(&mut |v| wanted[rep[v.index()] as usize] = true);
    }
    let mut needed = vec![false; plan.steps.len()];
    for (k, s) in plan.steps.iter().enumerate().rev() {
        let mut writes = false;
        written(s, &mut |v| writes |= wanted[rep[v.index()] as usize]);
        // A step that reads nothing varying runs once in the setup: whether it is needed does
        // not matter.
        if writes || fixed[k] {
            needed[k] = true;
            read(s, &mut |v| wanted[rep[v.index()] as usize] = true);
        }
    }
    needed
}

/// The variables a step reads.
fn read(step: &Step, f: &mut impl FnMut(VarId)) {
    match step {
        Step::Assign(a) => a.expr.visit_vars(f),
        Step::Call(c) => c.inputs.iter().copied().for_each(f),
        Step::Block(b) => {
            b.tears.iter().for_each(|t| f(t.var));
            b.steps.iter().for_each(|s| read(s, f));
            for r in &b.residuals {
                if let ResidualForm::Zero(e) = &r.form {
                    e.visit_vars(f);
                }
            }
        }
    }
}

/// Every variable a step (with its nested steps) computes.
fn written(step: &Step, f: &mut impl FnMut(VarId)) {
    match step {
        Step::Assign(a) => f(a.var),
        Step::Call(c) => c.outputs.iter().copied().for_each(f),
        Step::Block(b) => {
            b.tears.iter().for_each(|t| f(t.var));
            b.steps.iter().for_each(|s| written(s, f));
        }
    }
}

impl Compiler<'_> {
    fn append(&mut self, ops: Vec<Op>) -> Range<usize> {
        let start = self.ops.len();
        self.ops.extend(ops);
        start..self.ops.len()
    }

    fn temp(&mut self) -> u32 {
        let t = TEMP + self.temp_used;
        self.temp_used += 1;
        self.temp_max = self.temp_max.max(self.temp_used);
        t
    }

    fn constant(&mut self, v: f64) -> u32 {
        if let Some((s, _)) = self.consts.iter().find(|(_, c)| c.to_bits() == v.to_bits()) {
            return *s;
        }
        let s = self.next;
        self.next += 1;
        self.consts.push((s, v));
        s
    }

    fn steps(&mut self, steps: &[Step], out: &mut Vec<Op>) {
        for s in steps {
            match s {
                Step::Assign(a) => {
                    self.temp_used = 0;
                    self.expr_into(&a.expr.get(), a.var.0, out);
                    self.computed.push(a.var.0);
                }
                Step::Call(call) => {
                    self.temp_used = 0;
                    self.call(call.rel.index(), &call.outputs, out);
                    self.computed.extend(call.outputs.iter().map(|v| v.0));
                }
                Step::Block(b) => {
                    let mut ops = Vec::new();
                    self.steps(&b.steps, &mut ops);
                    let mut residuals = Vec::new();
                    for r in &b.residuals {
                        residuals.push(match &r.form {
                            ResidualForm::Update => ResidualProg::Update,
                            ResidualForm::Zero(e) => {
                                self.temp_used = 0;
                                let slot = self.next;
                                self.next += 1;
                                self.expr_into(e, slot, &mut ops);
                                ResidualProg::Zero(slot)
                            }
                        });
                    }
                    let range = self.append(ops);
                    self.computed.extend(b.tears.iter().map(|t| t.var.0));
                    let index = self.blocks.len() as u32;
                    self.blocks.push(BlockProg {
                        computed_end: self.computed.len() as u32,
                        id: b.id,
                        tears: b.tears.iter().map(|t| t.var.0).collect(),
                        start: b.tears.iter().map(|t| t.start).collect(),
                        ops: range,
                        residuals,
                        settings: b.solver,
                    });
                    out.push(Op::Block { index });
                }
            }
        }
    }

    /// A relation block's statements, then its outputs copied to their slots.
    fn call(&mut self, rel: usize, outputs: &[VarId], out: &mut Vec<Op>) {
        let (
            RelKind::Directed {
                outputs: outs,
                locals,
                body,
                ..
            },
            shift,
        ) = self.model.relations[rel].kind.shape()
        else {
            return;
        };
        let base = self.next;
        self.next += *locals;
        let start = out.len();
        let mut ops = Vec::new();
        let mut body = body.clone();
        let rep = &self.rep;
        body.iter_mut()
            .for_each(|s| s.map_vars(&|v| VarId(rep[v.index() + shift as usize])));
        self.stmts(&body, base, &mut ops);
        // Jumps inside the body are relative to the block being run: shift them by where the
        // body starts.
        for op in &mut ops {
            match op {
                Op::JumpIfZero { to, .. } | Op::Jump { to } => *to += start as u32,
                Op::Count { exit, .. } => *exit += start as u32,
                _ => {}
            }
        }
        out.extend(ops);
        for (i, (_, local)) in outs.iter().enumerate() {
            if let Some(v) = outputs.get(i) {
                out.push(Op::Copy {
                    dst: v.0,
                    a: base + local,
                });
            }
        }
    }

    fn stmts(&mut self, stmts: &[Stmt], base: u32, out: &mut Vec<Op>) {
        for s in stmts {
            match s {
                Stmt::Set(l, e) => {
                    self.temp_used = 0;
                    self.expr_local(e, base, base + l, out);
                }
                Stmt::If(c, a, b) => {
                    self.temp_used = 0;
                    let cs = self.expr_in_body(c, base, out);
                    // The condition lives in a temporary; the branches start afresh.
                    let cond = self.next;
                    self.next += 1;
                    out.push(Op::Copy { dst: cond, a: cs });
                    let jz = out.len();
                    out.push(Op::JumpIfZero { c: cond, to: 0 });
                    self.stmts(a, base, out);
                    let jend = out.len();
                    out.push(Op::Jump { to: 0 });
                    let else_start = out.len() as u32;
                    self.stmts(b, base, out);
                    let end = out.len() as u32;
                    out[jz] = Op::JumpIfZero {
                        c: cond,
                        to: else_start,
                    };
                    out[jend] = Op::Jump { to: end };
                }
                Stmt::Repeat(n, body) => {
                    let counter = self.next;
                    self.next += 1;
                    out.push(Op::Set {
                        dst: counter,
                        v: Bits(0.0),
                    });
                    let top = out.len();
                    out.push(Op::Count {
                        counter,
                        limit: *n,
                        exit: 0,
                    });
                    self.breaks.push(Vec::new());
                    self.stmts(body, base, out);
                    out.push(Op::Jump { to: top as u32 });
                    let exit = out.len() as u32;
                    out[top] = Op::Count {
                        counter,
                        limit: *n,
                        exit,
                    };
                    for j in self.breaks.pop().unwrap_or_default() {
                        out[j] = Op::Jump { to: exit };
                    }
                }
                Stmt::Break => {
                    let j = out.len();
                    out.push(Op::Jump { to: 0 });
                    if let Some(b) = self.breaks.last_mut() {
                        b.push(j);
                    }
                }
            }
        }
    }

    fn expr_local(&mut self, e: &Expr, base: u32, dst: u32, out: &mut Vec<Op>) {
        let e = with_locals(e, base);
        self.expr_into(&e, dst, out);
    }

    fn expr_in_body(&mut self, e: &Expr, base: u32, out: &mut Vec<Op>) -> u32 {
        let e = with_locals(e, base);
        self.expr(&e, out)
    }

    /// Compiles `e` so that its value ends in `dst`.
    fn expr_into(&mut self, e: &Expr, dst: u32, out: &mut Vec<Op>) {
        let s = self.expr_to(e, Some(dst), out);
        if s != dst {
            out.push(Op::Copy { dst, a: s });
        }
    }

    /// Compiles `e`; returns the slot holding its value.
    fn expr(&mut self, e: &Expr, out: &mut Vec<Op>) -> u32 {
        self.expr_to(e, None, out)
    }

    /// Whether `e` is worth computing once at setup: an operation reading only fixed variables.
    fn fixed(&self, e: &Expr) -> bool {
        fn reads_fixed(e: &Expr, varying: &[bool]) -> bool {
            match e {
                Expr::Num(_) | Expr::List(_) => true,
                Expr::Var(v) => !varying.get(v.index()).copied().unwrap_or(true),
                Expr::Local(_) => false,
                Expr::Unary(_, a) => reads_fixed(a, varying),
                Expr::Binary(_, a, b) => reads_fixed(a, varying) && reads_fixed(b, varying),
                Expr::Call(_, args) => args.iter().all(|a| reads_fixed(a, varying)),
                Expr::If(c, a, b) => [c, a, b].iter().all(|x| reads_fixed(x, varying)),
            }
        }
        !matches!(
            e,
            Expr::Num(_) | Expr::Var(_) | Expr::Local(_) | Expr::List(_)
        ) && reads_fixed(e, &self.varying)
    }

    /// Whether `e` is fixed during a run: a constant or an expression of fixed variables.
    fn fixed_value(&self, e: &Expr) -> bool {
        match e {
            Expr::Var(v) => !self.varying.get(v.index()).copied().unwrap_or(true),
            other => self.fixed(other),
        }
    }

    fn expr_to(&mut self, e: &Expr, dst: Option<u32>, out: &mut Vec<Op>) -> u32 {
        if self.hoist && self.fixed(e) {
            let slot = self.next;
            self.next += 1;
            let mut ops = std::mem::take(&mut self.hoisted);
            self.hoist = false;
            self.expr_into(e, slot, &mut ops);
            self.hoist = true;
            self.hoisted = ops;
            return slot;
        }
        let dst_or_temp = |c: &mut Self| dst.unwrap_or_else(|| c.temp());
        match e {
            Expr::Num(v) => self.constant(*v),
            // Locals were rewritten to variable slots by `with_locals`.
            Expr::Var(v) => v.0,
            Expr::Local(l) => *l,
            Expr::List(_) => self.constant(f64::NAN),
            Expr::Unary(op, a) => {
                let a = self.expr(a, out);
                let d = dst_or_temp(self);
                out.push(Op::Un { op: *op, dst: d, a });
                d
            }
            Expr::Binary(BinaryOp::Pow, a, b) if matches!(**b, Expr::Num(n) if n.fract() == 0.0 && n.abs() <= 16.0) =>
            {
                let Expr::Num(n) = **b else { unreachable!() };
                let a = self.expr(a, out);
                let d = dst_or_temp(self);
                out.push(Op::PowI {
                    dst: d,
                    a,
                    n: n as i32,
                });
                d
            }
            // Dividing by a power of two is multiplying by its inverse, exactly; dividing by
            // a fixed value is multiplying by its inverse computed at setup.
            Expr::Binary(BinaryOp::Div, a, b)
                if matches!(**b, Expr::Num(n) if n != 0.0 && (1.0 / n) * n == 1.0
                    && (1.0 / n).abs().log2().fract() == 0.0)
                    || (self.hoist && self.fixed_value(b)) =>
            {
                let b = match **b {
                    Expr::Num(n) => self.constant(1.0 / n),
                    _ => {
                        let inverse =
                            Expr::Binary(BinaryOp::Div, Box::new(Expr::Num(1.0)), b.clone());
                        self.expr(&inverse, out)
                    }
                };
                let a = self.expr(a, out);
                let d = dst_or_temp(self);
                out.push(Op::Mul { dst: d, a, b });
                d
            }
            Expr::Binary(op, a, b) => {
                let a = self.expr(a, out);
                let b = self.expr(b, out);
                let d = dst_or_temp(self);
                out.push(match op {
                    BinaryOp::Add => Op::Add { dst: d, a, b },
                    BinaryOp::Sub => Op::Sub { dst: d, a, b },
                    BinaryOp::Mul => Op::Mul { dst: d, a, b },
                    BinaryOp::Div => Op::Div { dst: d, a, b },
                    _ => Op::Bin {
                        op: *op,
                        dst: d,
                        a,
                        b,
                    },
                });
                d
            }
            Expr::If(c, a, b) => {
                let c = self.expr(c, out);
                let a = self.expr(a, out);
                let b = self.expr(b, out);
                let d = dst_or_temp(self);
                out.push(Op::Select { dst: d, c, a, b });
                d
            }
            Expr::Call(f, args) => {
                if *f == Builtin::Interp {
                    let x = self.expr(&args[0], out);
                    let (Expr::List(xs), Expr::List(ys)) = (&args[1], &args[2]) else {
                        return self.constant(f64::NAN);
                    };
                    let table = self.tables.len() as u32;
                    self.tables.push((xs.clone(), ys.clone()));
                    let d = dst_or_temp(self);
                    out.push(Op::Interp { dst: d, x, table });
                    return d;
                }
                let slots: Vec<u32> = args.iter().map(|a| self.expr(a, out)).collect();
                let d = dst_or_temp(self);
                out.push(match (f, slots.as_slice()) {
                    (Builtin::Sqrt, [a]) => Op::Sqrt { dst: d, a: *a },
                    (Builtin::Abs, [a]) => Op::Abs { dst: d, a: *a },
                    (Builtin::Max, [a, b]) => Op::Max {
                        dst: d,
                        a: *a,
                        b: *b,
                    },
                    (Builtin::Min, [a, b]) => Op::Min {
                        dst: d,
                        a: *a,
                        b: *b,
                    },
                    (_, [a]) => Op::Call1 {
                        f: *f,
                        dst: d,
                        a: *a,
                    },
                    (_, [a, b]) => Op::Call2 {
                        f: *f,
                        dst: d,
                        a: *a,
                        b: *b,
                    },
                    (_, [a, b, c]) => Op::Call3 {
                        f: *f,
                        dst: d,
                        a: *a,
                        b: *b,
                        c: *c,
                    },
                    _ => Op::Set {
                        dst: d,
                        v: Bits(f64::NAN),
                    },
                });
                d
            }
        }
    }
}

/// Rewrites a relation body's locals to their slots (as `Local(slot)`).
fn with_locals(e: &Expr, base: u32) -> Expr {
    match e {
        Expr::Local(l) => Expr::Local(base + l),
        Expr::Unary(op, a) => Expr::Unary(*op, Box::new(with_locals(a, base))),
        Expr::Binary(op, a, b) => Expr::Binary(
            *op,
            Box::new(with_locals(a, base)),
            Box::new(with_locals(b, base)),
        ),
        Expr::If(c, a, b) => Expr::If(
            Box::new(with_locals(c, base)),
            Box::new(with_locals(a, base)),
            Box::new(with_locals(b, base)),
        ),
        Expr::Call(f, args) => Expr::Call(*f, args.iter().map(|a| with_locals(a, base)).collect()),
        other => other.clone(),
    }
}
