//! The JIT back end: a compiled program's ranges (the steps, the derivatives, the extras, each
//! loop block's steps, and a static program's setup: a transient's runs once and is
//! interpreted) translated to machine code with Cranelift when a run starts, and run by the
//! machine's range hook ([`multipole_run::Compiled`]) in place of the interpreter. The Process
//! managers, loop solvers and integrators stay as they are.
//!
//! The code performs the interpreter's operations in the interpreter's order on the same slots:
//! additions, subtractions, products, quotients, square roots, absolute values, negations and
//! comparisons are the processor's IEEE instructions, as the interpreter's are; `max` and `min`
//! are comparisons and selections that give what the interpreter's functions give (their tie
//! of `+0` against `-0` asked of those functions, [`Tie`]); everything else (the built-in
//! functions, powers, table interpolation) is a call of the very function the interpreter
//! calls. So the slots come out the same, bit for bit. A loop block
//! is solved by a call back into the machine (`Machine::solve_block`), whose residuals run the
//! block's own compiled range.
//!
//! Each range is a function `fn(slots, frame) -> i32` (0: done; else a block failed, kept in the
//! frame). A long range is cut into functions of at most [`CHUNK`] operations where no jump
//! crosses the cut, so that compiling stays linear in the program's size. Within a
//! straight-line stretch, a slot read again is taken from a register rather than loaded. A
//! repeat ([`multipole_run::program::repeats`]: a network's like components, one body of
//! operations with each slot moved by a stride) is a loop over its repetitions with the body
//! once, so that the code grows with the distinct bodies, not with the network.
//!
//! Only [`call`] holds `unsafe` code: calling the compiled functions, and what they call back.

mod call;

use std::collections::HashMap;
use std::ops::Range;

use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::immediates::Ieee64;
use cranelift_codegen::ir::{
    AbiParam, Block, FuncRef, InstBuilder, MemFlagsData, Signature, Type, UserFuncName, Value,
    types,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext, Variable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module, default_libcall_names};
use multipole_model::builtins::Builtin;
use multipole_run::Compiled;
use multipole_run::program::{Op, Program, Repeat, repeats};
use multipole_syntax::ast::{BinaryOp, UnaryOp};

/// Which of two equal values `max` or `min` returns (only `+0` and `-0` tell them apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tie {
    First,
    Second,
    /// The bits of both and-ed: `+0` from `+0` and `-0`.
    And,
    /// The bits of both or-ed: `-0` from `+0` and `-0`.
    Or,
}

impl Tie {
    /// The tie rule of `f`, seen on `+0` against `-0` both ways: the standard library leaves
    /// it to the platform, so it is asked of the very function the interpreter calls.
    fn of(f: fn(f64, f64) -> f64) -> Tie {
        let bb = std::hint::black_box;
        let positive = |v: f64| v.to_bits() == 0;
        match (
            positive(f(bb(0.0), bb(-0.0))),
            positive(f(bb(-0.0), bb(0.0))),
        ) {
            (true, false) => Tie::First,
            (false, true) => Tie::Second,
            (true, true) => Tie::And,
            (false, false) => Tie::Or,
        }
    }
}

/// The tie rules of the interpreter's `max` and `min`.
struct Ties {
    max: Tie,
    min: Tie,
}

static TIES: std::sync::LazyLock<Ties> = std::sync::LazyLock::new(|| Ties {
    max: Tie::of(multipole_model::builtins::max),
    min: Tie::of(multipole_model::builtins::min),
});

/// The most operations in one compiled function: a range longer than this is cut into several.
pub const CHUNK: usize = 2048;

/// Compiles `prog` for this machine: the entry point of [`multipole_run::Engine::Jit`].
pub fn compile(prog: &Program) -> Result<Box<dyn Compiled>, String> {
    check(prog)?;
    let mut jit = Jit::new(prog)?;
    let mut entries = Vec::new();
    let ranges = ranges(prog);
    let operations = ranges.iter().map(|r| r.len()).sum();
    for range in ranges {
        let id = jit.range(range.clone())?;
        entries.push((range, id));
    }
    jit.module
        .finalize_definitions()
        .map_err(|e| format!("cannot finish the machine code: {e}"))?;
    let entries: HashMap<(usize, usize), *const u8> = entries
        .into_iter()
        .map(|(r, id)| ((r.start, r.end), jit.module.get_finalized_function(id)))
        .collect();
    Ok(Box::new(call::JitCode::new(
        jit.module,
        entries,
        prog.fingerprint(),
        prog.n_slots,
        operations,
    )))
}

/// Every slot an operation names is in the program, and every table and block it names too:
/// what makes the compiled code's loads and stores stay inside the slots (see [`call`]).
fn check(prog: &Program) -> Result<(), String> {
    let n = prog.n_slots as u64;
    let slot = |s: u32| {
        (u64::from(s) < n)
            .then_some(())
            .ok_or(format!("slot {s} outside the {n} slots"))
    };
    for op in &prog.ops {
        for s in slots_of(op) {
            slot(s)?;
        }
        match *op {
            Op::Interp { table, .. } if table as usize >= prog.tables.len() => {
                return Err(format!("table {table} outside the program"));
            }
            Op::Block { index } if index as usize >= prog.blocks.len() => {
                return Err(format!("block {index} outside the program"));
            }
            _ => {}
        }
    }
    if u64::try_from(prog.n_slots).unwrap_or(u64::MAX) * 8 > i32::MAX as u64 {
        return Err(format!("{n} slots: too many for 32-bit offsets"));
    }
    Ok(())
}

/// The slots an operation reads or writes.
fn slots_of(op: &Op) -> Vec<u32> {
    match *op {
        Op::Copy { dst, a }
        | Op::PowI { dst, a, .. }
        | Op::Sqrt { dst, a }
        | Op::Abs { dst, a }
        | Op::Un { dst, a, .. }
        | Op::Call1 { dst, a, .. } => vec![dst, a],
        Op::Add { dst, a, b }
        | Op::Sub { dst, a, b }
        | Op::Mul { dst, a, b }
        | Op::Div { dst, a, b }
        | Op::Max { dst, a, b }
        | Op::Min { dst, a, b }
        | Op::Bin { dst, a, b, .. }
        | Op::Call2 { dst, a, b, .. } => vec![dst, a, b],
        Op::Call3 { dst, a, b, c, .. } | Op::Select { dst, c, a, b } => vec![dst, a, b, c],
        Op::Interp { dst, x, .. } => vec![dst, x],
        Op::Set { dst, .. } => vec![dst],
        Op::JumpIfZero { c, .. } => vec![c],
        Op::Count { counter, .. } => vec![counter],
        Op::Jump { .. } | Op::Block { .. } => Vec::new(),
    }
}

/// The ranges compiled, each once: the steps, the derivatives, the extras, each block's steps,
/// and a static program's setup.
fn ranges(prog: &Program) -> Vec<Range<usize>> {
    let mut out: Vec<Range<usize>> = Vec::new();
    // A transient's setup runs once before its thousands of evaluations (again only where a
    // parameter changes), so it is interpreted: compiling it would cost milliseconds to save
    // microseconds (the long line: 2,061 of its 3,002 operations). A static program's setup
    // may run at every point of a sweep, as often as its steps, and is compiled.
    let setup = prog.derivatives.is_empty().then(|| prog.setup.clone());
    let all = setup
        .into_iter()
        .chain([prog.main.clone(), prog.derivs.clone(), prog.extra.clone()])
        .chain(prog.blocks.iter().map(|b| b.ops.clone()));
    for r in all {
        if r.start <= r.end && r.end <= prog.ops.len() && !out.contains(&r) {
            out.push(r);
        }
    }
    out
}

/// Where a range may be cut: `allowed[p]` when no jump crosses between operation `p - 1` and
/// `p` (relative to the range).
fn cuts(ops: &[Op]) -> Vec<bool> {
    let mut diff = vec![0i64; ops.len() + 2];
    let mut span = |from: usize, to: usize| {
        // Positions from..to (exclusive) may not be cut.
        if from < to {
            diff[from] += 1;
            diff[to] -= 1;
        }
    };
    for (i, op) in ops.iter().enumerate() {
        let target = match *op {
            Op::JumpIfZero { to, .. } | Op::Jump { to } => to as usize,
            Op::Count { exit, .. } => exit as usize,
            _ => continue,
        };
        if target > i {
            // Forward: the ops between are skipped; the target may begin the next piece.
            span(i + 1, target);
        } else {
            // Backward: the loop from the target to the jump stays whole.
            span(target + 1, i + 1);
        }
    }
    let mut allowed = Vec::with_capacity(ops.len() + 1);
    let mut depth = 0;
    for d in diff.iter().take(ops.len() + 1) {
        depth += d;
        allowed.push(depth == 0);
    }
    allowed
}

/// The module being built, with the functions the code calls.
struct Jit<'p> {
    prog: &'p Program,
    /// The constant slots no operation writes, with their values: inlined into the code.
    consts: HashMap<u32, f64>,
    module: JITModule,
    ctx: cranelift_codegen::Context,
    fctx: FunctionBuilderContext,
    /// The signature of every compiled function: `(slots, frame) -> i32`.
    sig: Signature,
    imports: HashMap<String, FuncId>,
    functions: u32,
}

impl<'p> Jit<'p> {
    fn new(prog: &'p Program) -> Result<Jit<'p>, String> {
        let mut flags = settings::builder();
        // The IR verifier checks this crate's translation: on in debug builds (the tests), off
        // in release builds, where it would take a third of the compile.
        let verify = if cfg!(debug_assertions) {
            "true"
        } else {
            "false"
        };
        for (k, v) in [
            ("opt_level", "speed"),
            ("enable_verifier", verify),
            ("use_colocated_libcalls", "false"),
            ("is_pic", "false"),
        ] {
            flags.set(k, v).map_err(|e| format!("setting {k}: {e}"))?;
        }
        let isa = cranelift_native::builder()
            .map_err(|e| format!("this machine is not supported: {e}"))?
            .finish(settings::Flags::new(flags))
            .map_err(|e| format!("no code generator for this machine: {e}"))?;
        let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
        for (name, ptr, _, _) in call::symbols() {
            builder.symbol(name, ptr);
        }
        if Builtin::ALL.len() > call::BUILTIN_CALLBACKS {
            return Err("more built-in functions than callbacks".to_string());
        }
        let mut module = JITModule::new(builder);
        let ptr = module.target_config().pointer_type();
        let mut sig = module.make_signature();
        sig.params.push(AbiParam::new(ptr));
        sig.params.push(AbiParam::new(ptr));
        sig.returns.push(AbiParam::new(types::I32));
        let mut imports = HashMap::new();
        for (name, _, params, returns) in call::symbols() {
            let mut s = module.make_signature();
            let ty = |t: &call::Ty| match t {
                call::Ty::F64 => types::F64,
                call::Ty::I32 => types::I32,
                call::Ty::Ptr => ptr,
            };
            s.params.extend(params.iter().map(|t| AbiParam::new(ty(t))));
            s.returns
                .extend(returns.iter().map(|t| AbiParam::new(ty(t))));
            let id = module
                .declare_function(&name, Linkage::Import, &s)
                .map_err(|e| format!("declaring {name}: {e}"))?;
            imports.insert(name, id);
        }
        // A constant slot that an operation writes is not a constant (none is, today).
        let written: std::collections::HashSet<u32> =
            prog.ops.iter().filter_map(Op::written).collect();
        let consts = prog
            .consts
            .iter()
            .filter(|(s, _)| !written.contains(s))
            .copied()
            .collect();
        Ok(Jit {
            prog,
            consts,
            ctx: module.make_context(),
            module,
            fctx: FunctionBuilderContext::new(),
            sig,
            imports,
            functions: 0,
        })
    }

    fn declare(&mut self) -> Result<FuncId, String> {
        self.functions += 1;
        self.module
            .declare_function(&format!("f{}", self.functions), Linkage::Local, &self.sig)
            .map_err(|e| format!("declaring a function: {e}"))
    }

    /// Compiles a range: one function, or one per piece and a function that calls them.
    fn range(&mut self, range: Range<usize>) -> Result<FuncId, String> {
        let ops = &self.prog.ops[range.clone()];
        let allowed = cuts(ops);
        // Where jumps land: a stretch of code starts there, which a loop cannot hold.
        let mut landed = vec![false; ops.len() + 1];
        for op in ops {
            if let Op::JumpIfZero { to, .. } | Op::Jump { to } | Op::Count { exit: to, .. } = *op
                && let Some(l) = landed.get_mut(to as usize)
            {
                *l = true;
            }
        }
        // The repeats no jump enters or crosses, each a loop (by where it starts): a jump may
        // land at a repeat's start or end, not between its repetitions (an `if` whose last
        // operation the first repetition continues).
        let loops: HashMap<usize, Repeat> = repeats(ops)
            .into_iter()
            .filter(|r| (r.start + 1..r.end()).all(|p| allowed[p] && !landed[p]))
            .map(|r| (r.start, r))
            .collect();
        // Pieces of at most CHUNK operations of code (a loop counts as its body), cut where
        // no jump crosses and never inside a loop.
        let mut pieces = Vec::new();
        let (mut start, mut size, mut p) = (0, 0, 0);
        while p < ops.len() {
            if size >= CHUNK && allowed[p] {
                pieces.push(start..p);
                (start, size) = (p, 0);
            }
            match loops.get(&p) {
                Some(r) => (p, size) = (r.end(), size + r.period),
                None => (p, size) = (p + 1, size + 1),
            }
        }
        pieces.push(start..ops.len());
        if pieces.len() == 1 {
            return self.piece(range.start, pieces[0].clone(), &loops);
        }
        let ids = pieces
            .into_iter()
            .map(|p| self.piece(range.start, p, &loops))
            .collect::<Result<Vec<_>, _>>()?;
        // The range: each piece in turn, stopping at a failure.
        let id = self.declare()?;
        self.ctx.func.signature = self.sig.clone();
        self.ctx.func.name = UserFuncName::user(0, id.as_u32());
        let refs: Vec<FuncRef> = ids
            .iter()
            .map(|p| self.module.declare_func_in_func(*p, &mut self.ctx.func))
            .collect();
        let config = self.module.target_config();
        let mut b = FunctionBuilder::new(&mut self.ctx.func, &mut self.fctx);
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let (slots, frame) = (b.block_params(entry)[0], b.block_params(entry)[1]);
        for f in refs {
            let call = b.ins().call(f, &[slots, frame]);
            let rc = b.inst_results(call)[0];
            let (fail, next) = (b.create_block(), b.create_block());
            b.ins().brif(rc, fail, &[], next, &[]);
            b.switch_to_block(fail);
            b.ins().return_(&[rc]);
            b.switch_to_block(next);
        }
        let zero = b.ins().iconst(types::I32, 0);
        b.ins().return_(&[zero]);
        b.seal_all_blocks();
        b.finalize(config);
        self.define(id)?;
        Ok(id)
    }

    fn define(&mut self, id: FuncId) -> Result<(), String> {
        self.module
            .define_function(id, &mut self.ctx)
            .map_err(|e| format!("compiling a function: {e:?}"))?;
        self.module.clear_context(&mut self.ctx);
        Ok(())
    }

    /// Compiles the operations `piece` of the range that starts at `base` (jumps are relative
    /// to it) into one function.
    fn piece(
        &mut self,
        base: usize,
        piece: Range<usize>,
        loops: &HashMap<usize, Repeat>,
    ) -> Result<FuncId, String> {
        let id = self.declare()?;
        self.ctx.func.signature = self.sig.clone();
        self.ctx.func.name = UserFuncName::user(0, id.as_u32());
        let mut imports = HashMap::new();
        for (name, f) in &self.imports {
            imports.insert(
                name.clone(),
                self.module.declare_func_in_func(*f, &mut self.ctx.func),
            );
        }
        let config = self.module.target_config();
        let ptr = config.pointer_type();
        let ops = &self.prog.ops[base..];
        let mut b = FunctionBuilder::new(&mut self.ctx.func, &mut self.fctx);
        let temp_base = self.prog.temp_base;
        let mut e = Emit::new(&mut b, ptr, imports, temp_base, &self.consts);
        e.body(ops, piece, loops)?;
        b.seal_all_blocks();
        b.finalize(config);
        self.define(id)?;
        Ok(id)
    }
}

/// The translation of one function's operations.
struct Emit<'a, 'b> {
    b: &'a mut FunctionBuilder<'b>,
    imports: HashMap<String, FuncRef>,
    /// The slots' address (a variable: it is read again after a block is solved).
    slots: Variable,
    frame: Value,
    /// The values of slots read or written since the start of the current straight stretch.
    known: HashMap<u32, Value>,
    /// Slots from here up are temporaries: held in variables (registers), read from the slots
    /// when the function starts and written back before it returns or calls a block, so that
    /// the slots are the interpreter's wherever anything else can see them.
    temp_base: u32,
    temps: HashMap<u32, Variable>,
    /// The constants, inlined where read.
    consts: &'a HashMap<u32, f64>,
    /// The Cranelift block of each operation that starts a stretch, by its index in the range.
    starts: HashMap<usize, Block>,
    /// The repeat whose body is being emitted as a loop's, if any.
    rolled: Option<Rolled>,
}

/// A repeat's body in its loop: the operations' slots are those of repetition `k`, each moved
/// from the first repetition's by `k` times its stride.
struct Rolled {
    repeat: Repeat,
    /// The repetition (an `i64` variable of the loop) and, by stride, the slots' address moved
    /// by `k` times the stride.
    k: Value,
    at: HashMap<i64, Value>,
    /// The values of slots read or written since the body's last store, by the slot the body
    /// names (which has one stride, so one address in a repetition wherever the body names
    /// it). A store forgets the others: two slots of different strides meet in some
    /// repetitions.
    known: HashMap<u32, Value>,
}

impl<'a, 'b> Emit<'a, 'b> {
    fn new(
        b: &'a mut FunctionBuilder<'b>,
        ptr: Type,
        imports: HashMap<String, FuncRef>,
        temp_base: u32,
        consts: &'a HashMap<u32, f64>,
    ) -> Emit<'a, 'b> {
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let (slots_param, frame) = (b.block_params(entry)[0], b.block_params(entry)[1]);
        let slots = b.declare_var(ptr);
        b.def_var(slots, slots_param);
        Emit {
            b,
            imports,
            slots,
            frame,
            known: HashMap::new(),
            temp_base,
            temps: HashMap::new(),
            consts,
            starts: HashMap::new(),
            rolled: None,
        }
    }

    /// Declares a variable for each temporary that the operations `piece` of `ops` name
    /// outside the loops, each holding its slot's value (inside a loop, the temporaries are
    /// in the slots).
    fn take_temps(&mut self, ops: &[Op], piece: Range<usize>, loops: &HashMap<usize, Repeat>) {
        let mut straight = Vec::new();
        let mut i = piece.start;
        while i < piece.end {
            match loops.get(&i) {
                Some(r) if r.end() <= piece.end => i = r.end(),
                _ => {
                    straight.push(ops[i]);
                    i += 1;
                }
            }
        }
        let mut used: Vec<u32> = straight
            .iter()
            .flat_map(slots_of)
            .filter(|s| *s >= self.temp_base)
            .collect();
        used.sort_unstable();
        used.dedup();
        for s in used {
            let var = self.b.declare_var(types::F64);
            self.temps.insert(s, var);
        }
        self.reload_temps();
    }

    /// The temporaries from the slots.
    fn reload_temps(&mut self) {
        let base = self.b.use_var(self.slots);
        let mut temps: Vec<(u32, Variable)> = self.temps.iter().map(|(s, v)| (*s, *v)).collect();
        temps.sort_unstable_by_key(|t| t.0);
        for (s, var) in temps {
            let v = self
                .b
                .ins()
                .load(types::F64, MemFlagsData::trusted(), base, (s * 8) as i32);
            self.b.def_var(var, v);
        }
    }

    /// The temporaries to the slots.
    fn flush_temps(&mut self) {
        let base = self.b.use_var(self.slots);
        let mut temps: Vec<(u32, Variable)> = self.temps.iter().map(|(s, v)| (*s, *v)).collect();
        temps.sort_unstable_by_key(|t| t.0);
        for (s, var) in temps {
            let v = self.b.use_var(var);
            self.b
                .ins()
                .store(MemFlagsData::trusted(), v, base, (s * 8) as i32);
        }
    }

    fn start(&mut self, at: usize) -> Block {
        *self
            .starts
            .entry(at)
            .or_insert_with(|| self.b.create_block())
    }

    fn load(&mut self, slot: u32) -> Value {
        if self.rolled.is_some() {
            return self.load_rolled(slot);
        }
        if let Some(var) = self.temps.get(&slot) {
            return self.b.use_var(*var);
        }
        if let Some(&c) = self.consts.get(&slot) {
            return self.f64(c);
        }
        if let Some(v) = self.known.get(&slot) {
            return *v;
        }
        let base = self.b.use_var(self.slots);
        let v = self
            .b
            .ins()
            .load(types::F64, MemFlagsData::trusted(), base, (slot * 8) as i32);
        self.known.insert(slot, v);
        v
    }

    fn store(&mut self, slot: u32, v: Value) {
        if self.rolled.is_some() {
            return self.store_rolled(slot, v);
        }
        if let Some(var) = self.temps.get(&slot) {
            self.b.def_var(*var, v);
            return;
        }
        let base = self.b.use_var(self.slots);
        self.b
            .ins()
            .store(MemFlagsData::trusted(), v, base, (slot * 8) as i32);
        self.known.insert(slot, v);
    }

    /// The address that slot `slot` of the first repetition has in the current one, less the
    /// slot's own offset.
    fn rolled_base(&mut self, slot: u32) -> Value {
        let base = self.b.use_var(self.slots);
        let r = self.rolled.as_mut().expect("inside a loop");
        let stride = r.repeat.stride(slot).expect("a slot of the body");
        if stride == 0 {
            return base;
        }
        // The body is one Cranelift block, and no operation of it changes the slots' address.
        match r.at.get(&stride) {
            Some(at) => *at,
            None => {
                let off = self.b.ins().imul_imm_s(r.k, stride * 8);
                let at = self.b.ins().iadd(base, off);
                r.at.insert(stride, at);
                at
            }
        }
    }

    /// A slot inside a loop: a constant (of stride zero) inlined, else what the body last
    /// read or wrote of it, else loaded.
    fn load_rolled(&mut self, slot: u32) -> Value {
        let r = self.rolled.as_ref().expect("inside a loop");
        if let Some(v) = r.known.get(&slot) {
            return *v;
        }
        if r.repeat.stride(slot) == Some(0)
            && let Some(&c) = self.consts.get(&slot)
        {
            return self.f64(c);
        }
        let base = self.rolled_base(slot);
        let v = self
            .b
            .ins()
            .load(types::F64, MemFlagsData::trusted(), base, (slot * 8) as i32);
        let r = self.rolled.as_mut().expect("inside a loop");
        r.known.insert(slot, v);
        v
    }

    fn store_rolled(&mut self, slot: u32, v: Value) {
        let base = self.rolled_base(slot);
        self.b
            .ins()
            .store(MemFlagsData::trusted(), v, base, (slot * 8) as i32);
        let r = self.rolled.as_mut().expect("inside a loop");
        r.known.clear();
        r.known.insert(slot, v);
    }

    /// A repeat as a loop over its body, `k` from 0 to its count: the body's operations at
    /// repetition `k`, in the interpreter's order. Inside it the temporaries are in the slots
    /// (the body names them at strides of their own): those held in variables that it reads
    /// or writes are stored before it, and those it writes loaded after it.
    fn rolled(&mut self, ops: &[Op], repeat: &Repeat) -> Result<(), String> {
        // The temporaries held in variables whose slots the loop reads or writes: to the
        // slots before it, and those it writes from the slots after it.
        let body = repeat.start..repeat.start + repeat.period;
        let mut touched: Vec<(u32, Variable, bool)> = self
            .temps
            .iter()
            .filter_map(|(t, v)| Some((*t, *v, repeat.touches(&ops[body.clone()], *t)?)))
            .collect();
        touched.sort_unstable_by_key(|t| t.0);
        let base = self.b.use_var(self.slots);
        for &(t, var, _) in &touched {
            let v = self.b.use_var(var);
            self.b
                .ins()
                .store(MemFlagsData::trusted(), v, base, (t * 8) as i32);
        }
        self.known.clear();
        let k = self.b.declare_var(types::I64);
        let zero = self.b.ins().iconst(types::I64, 0);
        self.b.def_var(k, zero);
        let (head, each, exit) = (
            self.b.create_block(),
            self.b.create_block(),
            self.b.create_block(),
        );
        self.b.ins().jump(head, &[]);
        self.b.switch_to_block(head);
        let kv = self.b.use_var(k);
        let more = self
            .b
            .ins()
            .icmp_imm_s(IntCC::UnsignedLessThan, kv, repeat.count as i64);
        self.b.ins().brif(more, each, &[], exit, &[]);
        self.b.switch_to_block(each);
        let kv = self.b.use_var(k);
        self.rolled = Some(Rolled {
            repeat: repeat.clone(),
            k: kv,
            at: HashMap::new(),
            known: HashMap::new(),
        });
        for (j, op) in body.clone().zip(&ops[body]) {
            self.op(j, *op)?;
        }
        self.rolled = None;
        let next = self.b.ins().iadd_imm_s(kv, 1);
        self.b.def_var(k, next);
        self.b.ins().jump(head, &[]);
        self.b.switch_to_block(exit);
        let base = self.b.use_var(self.slots);
        for &(t, var, _) in touched.iter().filter(|t| t.2) {
            let v = self
                .b
                .ins()
                .load(types::F64, MemFlagsData::trusted(), base, (t * 8) as i32);
            self.b.def_var(var, v);
        }
        Ok(())
    }

    fn call(&mut self, name: &str, args: &[Value]) -> Value {
        let f = self.imports[name];
        let call = self.b.ins().call(f, args);
        self.b.inst_results(call)[0]
    }

    fn f64(&mut self, x: f64) -> Value {
        self.b.ins().f64const(Ieee64::with_bits(x.to_bits()))
    }

    /// 1.0 where `c` holds, else 0.0: a comparison's value as the interpreter gives it.
    fn flag(&mut self, c: Value) -> Value {
        let (one, zero) = (self.f64(1.0), self.f64(0.0));
        self.b.ins().select(c, one, zero)
    }

    fn cmp(&mut self, cc: FloatCC, x: Value, y: Value) -> Value {
        let c = self.b.ins().fcmp(cc, x, y);
        self.flag(c)
    }

    /// `max(x, y)` (or `min`) as the interpreter's function computes it, in registers: not a
    /// number (the one `f64::NAN`) if either is; else the larger (smaller); of two equal
    /// values, the one the interpreter's function gives for a tie, which matters only for
    /// `+0` against `-0` ([`Tie`]). A call would cost more than the comparison: every
    /// floating-point register is lost across it.
    fn extreme(&mut self, max: bool, x: Value, y: Value) -> Value {
        let (wins, tie) = if max {
            (FloatCC::GreaterThan, TIES.max)
        } else {
            (FloatCC::LessThan, TIES.min)
        };
        let y_wins = self.b.ins().fcmp(wins, y, x);
        let mut v = self.b.ins().select(y_wins, y, x);
        match tie {
            Tie::First => {}
            Tie::Second => {
                let equal = self.b.ins().fcmp(FloatCC::Equal, x, y);
                v = self.b.ins().select(equal, y, v);
            }
            Tie::And | Tie::Or => {
                let equal = self.b.ins().fcmp(FloatCC::Equal, x, y);
                let flags = MemFlagsData::new();
                let (i, j) = (
                    self.b.ins().bitcast(types::I64, flags, x),
                    self.b.ins().bitcast(types::I64, flags, y),
                );
                let k = if tie == Tie::And {
                    self.b.ins().band(i, j)
                } else {
                    self.b.ins().bor(i, j)
                };
                let both = self.b.ins().bitcast(types::F64, flags, k);
                v = self.b.ins().select(equal, both, v);
            }
        }
        let nan = self.b.ins().fcmp(FloatCC::Unordered, x, y);
        let not_a_number = self.f64(f64::NAN);
        self.b.ins().select(nan, not_a_number, v)
    }

    /// `x^n` as [`multipole_run::powi`] computes it.
    fn powi(&mut self, x: Value, n: i32) -> Value {
        match n {
            0 => self.f64(1.0),
            1 => x,
            2 => self.b.ins().fmul(x, x),
            3 => {
                let y = self.b.ins().fmul(x, x);
                self.b.ins().fmul(y, x)
            }
            4 => {
                let y = self.b.ins().fmul(x, x);
                self.b.ins().fmul(y, y)
            }
            -1 => {
                let one = self.f64(1.0);
                self.b.ins().fdiv(one, x)
            }
            -2 => {
                let one = self.f64(1.0);
                let y = self.b.ins().fmul(x, x);
                self.b.ins().fdiv(one, y)
            }
            _ => {
                let n = self.b.ins().iconst(types::I32, i64::from(n));
                self.call("mp_powi", &[x, n])
            }
        }
    }

    /// The operations `piece` of `ops` (a range from its start; jumps relative to it).
    fn body(
        &mut self,
        ops: &[Op],
        piece: Range<usize>,
        loops: &HashMap<usize, Repeat>,
    ) -> Result<(), String> {
        let end = piece.end;
        self.take_temps(ops, piece.clone(), loops);
        // Where stretches start: jump targets and the operations after jumps.
        for i in piece.clone() {
            match ops[i] {
                Op::JumpIfZero { to, .. } | Op::Jump { to } => {
                    self.start(to as usize);
                    self.start(i + 1);
                }
                Op::Count { exit, .. } => {
                    self.start(exit as usize);
                    self.start(i + 1);
                }
                _ => {}
            }
        }
        if self
            .starts
            .keys()
            .any(|&t| t < piece.start || t > piece.end)
        {
            return Err("a jump leaves its piece".to_string());
        }
        // Falling into a stretch's start jumps there.
        let mut open = true;
        let mut i = piece.start;
        while i < piece.end {
            if let Some(&blk) = self.starts.get(&i) {
                if open {
                    self.b.ins().jump(blk, &[]);
                }
                self.b.switch_to_block(blk);
                self.known.clear();
                open = true;
            }
            match loops.get(&i) {
                Some(r) if open && r.end() <= piece.end => {
                    self.rolled(ops, r)?;
                    i = r.end();
                }
                _ => {
                    open = self.op(i, ops[i])?;
                    i += 1;
                }
            }
        }
        let exit = self.start(end);
        if open {
            self.b.ins().jump(exit, &[]);
        }
        self.b.switch_to_block(exit);
        self.flush_temps();
        let zero = self.b.ins().iconst(types::I32, 0);
        self.b.ins().return_(&[zero]);
        Ok(())
    }

    /// One operation; `false` when it ended its stretch (a jump).
    fn op(&mut self, i: usize, op: Op) -> Result<bool, String> {
        match op {
            Op::Copy { dst, a } => {
                let v = self.load(a);
                self.store(dst, v);
            }
            Op::Add { dst, a, b }
            | Op::Sub { dst, a, b }
            | Op::Mul { dst, a, b }
            | Op::Div { dst, a, b } => {
                let (x, y) = (self.load(a), self.load(b));
                let v = match op {
                    Op::Add { .. } => self.b.ins().fadd(x, y),
                    Op::Sub { .. } => self.b.ins().fsub(x, y),
                    Op::Mul { .. } => self.b.ins().fmul(x, y),
                    _ => self.b.ins().fdiv(x, y),
                };
                self.store(dst, v);
            }
            Op::Max { dst, a, b } | Op::Min { dst, a, b } => {
                let (x, y) = (self.load(a), self.load(b));
                let v = self.extreme(matches!(op, Op::Max { .. }), x, y);
                self.store(dst, v);
            }
            Op::PowI { dst, a, n } => {
                let x = self.load(a);
                let v = self.powi(x, n);
                self.store(dst, v);
            }
            Op::Sqrt { dst, a } => {
                let x = self.load(a);
                let v = self.b.ins().sqrt(x);
                self.store(dst, v);
            }
            Op::Abs { dst, a } => {
                let x = self.load(a);
                let v = self.b.ins().fabs(x);
                self.store(dst, v);
            }
            Op::Un { op, dst, a } => {
                let x = self.load(a);
                let v = match op {
                    UnaryOp::Neg => self.b.ins().fneg(x),
                    UnaryOp::Not => {
                        let zero = self.f64(0.0);
                        self.cmp(FloatCC::Equal, x, zero)
                    }
                };
                self.store(dst, v);
            }
            Op::Bin { op, dst, a, b } => {
                let (x, y) = (self.load(a), self.load(b));
                let v = match op {
                    BinaryOp::Add => self.b.ins().fadd(x, y),
                    BinaryOp::Sub => self.b.ins().fsub(x, y),
                    BinaryOp::Mul => self.b.ins().fmul(x, y),
                    BinaryOp::Div => self.b.ins().fdiv(x, y),
                    BinaryOp::Pow => self.call("mp_pow", &[x, y]),
                    BinaryOp::Or | BinaryOp::And => {
                        let zero = self.f64(0.0);
                        let p = self.b.ins().fcmp(FloatCC::NotEqual, x, zero);
                        let q = self.b.ins().fcmp(FloatCC::NotEqual, y, zero);
                        let c = if op == BinaryOp::Or {
                            self.b.ins().bor(p, q)
                        } else {
                            self.b.ins().band(p, q)
                        };
                        self.flag(c)
                    }
                    BinaryOp::Eq => self.cmp(FloatCC::Equal, x, y),
                    BinaryOp::Ne => self.cmp(FloatCC::NotEqual, x, y),
                    BinaryOp::Lt => self.cmp(FloatCC::LessThan, x, y),
                    BinaryOp::Le => self.cmp(FloatCC::LessThanOrEqual, x, y),
                    BinaryOp::Gt => self.cmp(FloatCC::GreaterThan, x, y),
                    BinaryOp::Ge => self.cmp(FloatCC::GreaterThanOrEqual, x, y),
                };
                self.store(dst, v);
            }
            Op::Call1 { f, dst, a } => {
                let x = self.load(a);
                let v = self.call(&call::builtin_symbol(f), &[x]);
                self.store(dst, v);
            }
            Op::Call2 { f, dst, a, b } => {
                let (x, y) = (self.load(a), self.load(b));
                let v = self.call(&call::builtin_symbol(f), &[x, y]);
                self.store(dst, v);
            }
            Op::Call3 { f, dst, a, b, c } => {
                let (x, y, z) = (self.load(a), self.load(b), self.load(c));
                let v = self.call(&call::builtin_symbol(f), &[x, y, z]);
                self.store(dst, v);
            }
            Op::Interp { dst, x, table } => {
                let x = self.load(x);
                let t = self.b.ins().iconst(types::I32, i64::from(table));
                let v = self.call("mp_interp", &[self.frame, t, x]);
                self.store(dst, v);
            }
            Op::Select { dst, c, a, b } => {
                let (cv, x, y) = (self.load(c), self.load(a), self.load(b));
                let zero = self.f64(0.0);
                let cond = self.b.ins().fcmp(FloatCC::NotEqual, cv, zero);
                let v = self.b.ins().select(cond, x, y);
                self.store(dst, v);
            }
            Op::Set { dst, v } => {
                let v = self.f64(v.0);
                self.store(dst, v);
            }
            Op::JumpIfZero { c, to } => {
                let cv = self.load(c);
                let zero = self.f64(0.0);
                let cond = self.b.ins().fcmp(FloatCC::Equal, cv, zero);
                let (yes, no) = (self.start(to as usize), self.start(i + 1));
                self.b.ins().brif(cond, yes, &[], no, &[]);
                return Ok(false);
            }
            Op::Jump { to } => {
                let to = self.start(to as usize);
                self.b.ins().jump(to, &[]);
                return Ok(false);
            }
            Op::Count {
                counter,
                limit,
                exit,
            } => {
                let v = self.load(counter);
                let lim = self.f64(f64::from(limit));
                let cond = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, v, lim);
                let (out, on) = (self.start(exit as usize), self.b.create_block());
                self.b.ins().brif(cond, out, &[], on, &[]);
                self.b.switch_to_block(on);
                let one = self.f64(1.0);
                let next = self.b.ins().fadd(v, one);
                self.store(counter, next);
                let after = self.start(i + 1);
                self.b.ins().jump(after, &[]);
                return Ok(false);
            }
            Op::Block { index } => {
                self.flush_temps();
                let index = self.b.ins().iconst(types::I32, i64::from(index));
                let rc = self.call("mp_block", &[self.frame, index]);
                let (fail, on) = (self.b.create_block(), self.b.create_block());
                self.b.ins().brif(rc, fail, &[], on, &[]);
                self.b.switch_to_block(fail);
                self.b.ins().return_(&[rc]);
                // The block wrote slots: what is known of them is not, and the slots' address
                // is read again.
                self.b.switch_to_block(on);
                let slots = self.call("mp_slots", &[self.frame]);
                self.b.def_var(self.slots, slots);
                self.known.clear();
                self.reload_temps();
            }
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests;
