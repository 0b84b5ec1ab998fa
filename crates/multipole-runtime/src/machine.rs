//! Running a program: the slot array, the loop blocks solved in place, warm-started from the
//! last converged values.

use crate::builtins;
use crate::ops::{BinaryOp, UnaryOp};
use multipole_solve::{LoopError, LoopSystem, LoopWork, solve_loop};

use crate::program::{Op, Program, ResidualProg, rolled_len};

/// A block that did not converge, found while running.
#[derive(Clone, Debug)]
pub struct BlockFailure {
    /// Index in the program's blocks.
    pub block: usize,
    pub error: LoopError,
    /// The first variable computed up to and in the block (in plan order, leaving out what
    /// only the records read) that is not a number when it failed, with its value.
    pub not_finite: Option<(u32, f64)>,
}

#[derive(Clone, Debug, Default)]
struct BlockState {
    guess: Vec<f64>,
    work: LoopWork,
    /// Iterations, summed over solves, and solves.
    pub iterations: u64,
    pub solves: u64,
    pub most: u32,
}

/// Compiled code for a program's ranges (what `multipole-codegen` generates): given a range of
/// operations, it runs them on the machine's slots and returns `Some`, or `None` for a range it
/// does not know (the machine then interprets it). `fingerprint` is the
/// [`Program::fingerprint`] of the program it was generated from.
#[derive(Clone, Copy, Debug)]
pub struct Native {
    pub fingerprint: u64,
    pub run: NativeFn,
}

/// Runs a range of a program natively: `None` for a range the code does not know.
pub type NativeFn =
    fn(std::ops::Range<usize>, &mut Machine<'_>) -> Option<Result<(), BlockFailure>>;

/// Machine code made for a program when a run starts (the JIT, `multipole-jit`): like
/// [`Native`], it runs a range of operations on the machine's slots and returns `Some`, or
/// `None` for a range it does not know (the machine then interprets it). It performs the
/// interpreter's operations in its order, so the slots come out the same, bit for bit.
pub trait Compiled: Send + Sync + std::fmt::Debug {
    /// The [`Program::fingerprint`] of the program it was compiled from.
    fn fingerprint(&self) -> u64;
    /// How many of the program's operations it compiled (the rest are interpreted).
    fn operations(&self) -> usize;
    fn run(
        &self,
        range: std::ops::Range<usize>,
        m: &mut Machine<'_>,
    ) -> Option<Result<(), BlockFailure>>;
}

/// What compiles a program to machine code (the JIT's entry point), or says why it did not.
pub type Compiler = fn(&Program) -> Result<Box<dyn Compiled>, String>;

/// How a run executes its program.
#[derive(Clone, Copy, Debug, Default)]
pub enum Engine {
    /// The interpreter.
    #[default]
    Interp,
    /// Machine code from the compiler, or the interpreter if it fails (the run says why).
    Jit(Compiler),
    /// The compiler for a program of a size that gains from it, else the interpreter.
    Auto(Compiler),
}

/// Programs with fewer operations than this are interpreted under [`Engine::Auto`]: their
/// evaluations cost less than compiling them would.
pub const AUTO_MIN_OPS: usize = 64;

/// Programs with more operations than this, a repeated body counted once
/// ([`crate::program::rolled_len`]: compiled code runs it as a loop), are interpreted under
/// [`Engine::Auto`]: their machine code outgrows the processor's caches, and runs no faster
/// than the interpreter's compact loop (a program of 600,005 operations compiled straight: 3.3
/// s to compile, then slower than interpreted; `docs/performance.md`).
pub const AUTO_MAX_OPS: usize = 50_000;

impl Engine {
    /// The code for `prog` under this engine: `Ok(None)` to interpret, `Err` with why the
    /// compiler failed (the run is then interpreted).
    pub fn compile(self, prog: &Program) -> Result<Option<Box<dyn Compiled>>, String> {
        match self {
            Engine::Jit(c) | Engine::Auto(c) if self.compiles(prog) => c(prog).map(Some),
            _ => Ok(None),
        }
    }

    /// Whether this engine compiles `prog` (rather than interpreting it).
    pub fn compiles(self, prog: &Program) -> bool {
        match self {
            Engine::Interp => false,
            Engine::Auto(_) => {
                let n = prog.ops.len();
                n >= AUTO_MIN_OPS && (n <= AUTO_MAX_OPS || rolled_len(&prog.ops) <= AUTO_MAX_OPS)
            }
            Engine::Jit(_) => true,
        }
    }
}

/// Machine code being compiled on another thread while a run begins interpreted: the
/// compiler's outcome and how long it took, once it is done (see [`Machine::with_pending`]).
pub type Pending = std::sync::OnceLock<(Result<Box<dyn Compiled>, String>, std::time::Duration)>;

/// A program with its slots.
#[derive(Clone, Debug)]
pub struct Machine<'p> {
    pub prog: &'p Program,
    pub slots: Vec<f64>,
    blocks: Vec<BlockState>,
    native: Option<Native>,
    compiled: Option<&'p dyn Compiled>,
    /// Code still being compiled, taken at the first range after it is done.
    pending: Option<&'p Pending>,
    /// Whether the setup steps have run since the fixed inputs last changed.
    ready: bool,
    /// The first slot of the states and of their derivatives where each lies in one run
    /// ([`Program::derivative_runs`]): copied as slices.
    runs: Option<(usize, usize)>,
}

impl<'p> Machine<'p> {
    /// Slots from `values` (one per variable of the model; `NaN` where none).
    pub fn new(prog: &'p Program, values: &[f64]) -> Machine<'p> {
        let slots = prog.initial_slots(values);
        let blocks = prog
            .blocks
            .iter()
            .map(|b| BlockState {
                guess: b.start.clone(),
                ..BlockState::default()
            })
            .collect();
        Machine {
            prog,
            slots,
            blocks,
            native: None,
            compiled: None,
            pending: None,
            ready: false,
            runs: prog.derivative_runs(),
        }
    }

    /// Puts the states `y` (in the order of [`Program::derivatives`]) in their slots.
    pub fn set_states(&mut self, y: &[f64]) {
        match self.runs {
            Some((s0, _)) => self.slots[s0..s0 + y.len()].copy_from_slice(y),
            None => {
                for ((s, _), v) in self.prog.derivatives.iter().zip(y) {
                    self.slots[*s as usize] = *v;
                }
            }
        }
    }

    /// The derivatives' values, in the order of [`Program::derivatives`], into `dy`.
    pub fn get_derivatives(&self, dy: &mut [f64]) {
        match self.runs {
            Some((_, d0)) => dy.copy_from_slice(&self.slots[d0..d0 + dy.len()]),
            None => {
                for (d, (_, slot)) in dy.iter_mut().zip(&self.prog.derivatives) {
                    *d = self.slots[*slot as usize];
                }
            }
        }
    }

    /// Runs the program's ranges with generated code instead of interpreting them. The code
    /// must come from this very program: `None` (interpret) when the fingerprints differ.
    pub fn with_native(mut self, native: Option<Native>) -> Machine<'p> {
        self.native = native.filter(|n| n.fingerprint == self.prog.fingerprint());
        self
    }

    /// Whether generated code runs the ranges.
    pub fn is_native(&self) -> bool {
        self.native.is_some()
    }

    /// Runs the program's ranges with code compiled at run time (the JIT) instead of
    /// interpreting them; `None` (interpret) when it was compiled from another program.
    pub fn with_compiled(mut self, code: Option<&'p dyn Compiled>) -> Machine<'p> {
        self.compiled = code.filter(|c| c.fingerprint() == self.prog.fingerprint());
        self
    }

    /// Interprets until the code being compiled elsewhere is done, then runs it (unless it
    /// was compiled from another program, or the compiler failed). The code computes what the
    /// interpreter does, bit for bit, so when the switch comes does not change the results.
    pub fn with_pending(mut self, pending: Option<&'p Pending>) -> Machine<'p> {
        self.pending = pending;
        self
    }

    /// Whether compiled code runs the ranges.
    pub fn is_compiled(&self) -> bool {
        self.compiled.is_some()
    }

    /// Says that a parameter or sweep value was changed: the setup steps run again before
    /// the next evaluation.
    pub fn invalidate(&mut self) {
        self.ready = false;
    }

    /// Runs the setup steps (what parameters and sweep values give), if they have not run
    /// since the fixed inputs last changed.
    pub fn run_setup(&mut self) -> Result<(), BlockFailure> {
        if !self.ready {
            self.run(self.prog.setup.clone())?;
            self.ready = true;
        }
        Ok(())
    }

    /// Runs the plan's steps (the setup steps first, if they have not run yet).
    pub fn run_main(&mut self) -> Result<(), BlockFailure> {
        self.run_setup()?;
        self.run(self.prog.main.clone())
    }

    /// Runs the steps and computes the derivatives.
    pub fn run_with_derivatives(&mut self) -> Result<(), BlockFailure> {
        self.run_main()?;
        self.run(self.prog.derivs.clone())
    }

    /// Runs the steps only the records need (after [`Machine::run_with_derivatives`] at the
    /// same state).
    pub fn run_extra(&mut self) -> Result<(), BlockFailure> {
        self.run(self.prog.extra.clone())
    }

    /// Mean and largest iteration counts of each block, and how many times it was solved.
    pub fn iteration_counts(&self) -> Vec<(u32, f64, u32, u64)> {
        self.prog
            .blocks
            .iter()
            .zip(&self.blocks)
            .map(|(p, s)| {
                let mean = if s.solves == 0 {
                    0.0
                } else {
                    s.iterations as f64 / s.solves as f64
                };
                (p.id, mean, s.most, s.solves)
            })
            .collect()
    }

    fn run(&mut self, range: std::ops::Range<usize>) -> Result<(), BlockFailure> {
        if range.is_empty() {
            // Nothing to run (a model whose derivatives need no steps before them).
            return Ok(());
        }
        // The outcome is matched rather than passed on: returning the callee's whole
        // `Option<Result<..>>` copied it out of its stack slot right after the callee's
        // narrower stores (a store-forwarding stall that was a third of the oscillator's step).
        if let Some(native) = self.native {
            match (native.run)(range.clone(), self) {
                Some(Ok(())) => return Ok(()),
                Some(Err(e)) => return Err(e),
                None => {}
            }
        }
        if let Some(pending) = self.pending
            && let Some((done, _)) = pending.get()
        {
            self.pending = None;
            if self.compiled.is_none()
                && let Ok(code) = done
                && code.fingerprint() == self.prog.fingerprint()
            {
                self.compiled = Some(code.as_ref());
            }
        }
        if let Some(code) = self.compiled {
            match code.run(range.clone(), self) {
                Some(Ok(())) => return Ok(()),
                Some(Err(e)) => return Err(e),
                None => {}
            }
        }
        self.interpret(range)
    }

    /// Runs `range` by the interpreter. A function of its own, not inlined into [`Machine::run`]:
    /// inlined there with the back ends' dispatch, the loop came out slower (the long line's
    /// RK4 0.54 to 0.70 s).
    #[inline(never)]
    fn interpret(&mut self, range: std::ops::Range<usize>) -> Result<(), BlockFailure> {
        let prog: &'p Program = self.prog;
        let ops = &prog.ops[range];
        let mut pc = 0usize;
        while pc < ops.len() {
            let op = ops[pc];
            pc += 1;
            if let Op::Block { index } = op {
                self.solve_block(index as usize)?;
                continue;
            }
            let s = &mut self.slots;
            match op {
                Op::Copy { dst, a } => s[dst as usize] = s[a as usize],
                Op::Add { dst, a, b } => s[dst as usize] = s[a as usize] + s[b as usize],
                Op::Sub { dst, a, b } => s[dst as usize] = s[a as usize] - s[b as usize],
                Op::Mul { dst, a, b } => s[dst as usize] = s[a as usize] * s[b as usize],
                Op::Div { dst, a, b } => s[dst as usize] = s[a as usize] / s[b as usize],
                Op::Max { dst, a, b } => {
                    s[dst as usize] = builtins::max(s[a as usize], s[b as usize])
                }
                Op::Min { dst, a, b } => {
                    s[dst as usize] = builtins::min(s[a as usize], s[b as usize])
                }
                Op::PowI { dst, a, n } => s[dst as usize] = powi(s[a as usize], n),
                Op::Sqrt { dst, a } => s[dst as usize] = s[a as usize].sqrt(),
                Op::Abs { dst, a } => s[dst as usize] = s[a as usize].abs(),
                Op::Un { op, dst, a } => {
                    let x = s[a as usize];
                    s[dst as usize] = match op {
                        UnaryOp::Neg => -x,
                        UnaryOp::Not => f64::from(u8::from(x == 0.0)),
                    };
                }
                Op::Bin { op, dst, a, b } => {
                    let (x, y) = (s[a as usize], s[b as usize]);
                    s[dst as usize] = binary(op, x, y);
                }
                Op::Call1 { f, dst, a } => s[dst as usize] = f.eval(&[s[a as usize]]),
                Op::Call2 { f, dst, a, b } => {
                    s[dst as usize] = f.eval(&[s[a as usize], s[b as usize]])
                }
                Op::Call3 { f, dst, a, b, c } => {
                    s[dst as usize] = f.eval(&[s[a as usize], s[b as usize], s[c as usize]]);
                }
                Op::Interp { dst, x, table } => {
                    let (xs, ys) = &prog.tables[table as usize];
                    s[dst as usize] = builtins::interp(s[x as usize], xs, ys);
                }
                Op::Select { dst, c, a, b } => {
                    s[dst as usize] = if s[c as usize] != 0.0 {
                        s[a as usize]
                    } else {
                        s[b as usize]
                    };
                }
                Op::Set { dst, v } => s[dst as usize] = v.0,
                Op::JumpIfZero { c, to } => {
                    if s[c as usize] == 0.0 {
                        pc = to as usize;
                    }
                }
                Op::Jump { to } => pc = to as usize,
                Op::Count {
                    counter,
                    limit,
                    exit,
                } => {
                    if s[counter as usize] >= f64::from(limit) {
                        pc = exit as usize;
                    } else {
                        s[counter as usize] += 1.0;
                    }
                }
                Op::Block { .. } => {}
            }
        }
        Ok(())
    }

    /// Starts each block's tears from `values` (one per variable) where those are finite:
    /// the values a nearby solution gives, in place of the planner's start values.
    pub fn seed_guesses(&mut self, values: &[f64]) {
        for (state, b) in self.blocks.iter_mut().zip(&self.prog.blocks) {
            for (guess, &tear) in state.guess.iter_mut().zip(&b.tears) {
                let value = self.prog.var_of(tear).and_then(|v| values.get(v.index()));
                if let Some(v) = value.filter(|v| v.is_finite()) {
                    *guess = *v;
                }
            }
        }
    }

    /// Solves block `b` in place (its steps run natively or interpreted).
    pub fn solve_block(&mut self, b: usize) -> Result<(), BlockFailure> {
        let mut state = std::mem::take(&mut self.blocks[b]);
        let settings = self.prog.blocks[b].settings;
        let mut eval = BlockEval {
            m: self,
            b,
            failed: None,
        };
        let result = solve_loop(&mut eval, &mut state.guess, &settings, &mut state.work);
        // `solve_loop` leaves the system evaluated at its last guess: the slots hold the solution.
        let failed = eval.failed.take();
        state.solves += 1;
        state.iterations += u64::from(state.work.iterations);
        state.most = state.most.max(state.work.iterations);
        let out = match (failed, result) {
            (Some(inner), Err(_)) => Err(inner),
            (None, Err(error)) => {
                let prog = self.prog;
                let end = prog.blocks[b].computed_end as usize;
                let not_finite = prog.computed[..end]
                    .iter()
                    .zip(&prog.computed_extra)
                    .filter(|(_, extra)| !**extra)
                    .map(|(&v, _)| (v, self.slots[prog.rep[v as usize] as usize]))
                    .find(|(_, x)| !x.is_finite());
                Err(BlockFailure {
                    block: b,
                    error,
                    not_finite,
                })
            }
            (_, Ok(())) => Ok(()),
        };
        if out.is_err() {
            // Start the next solve from the block's start values, not from a failed guess.
            state.guess = self.prog.blocks[b].start.clone();
        }
        self.blocks[b] = state;
        out
    }
}

/// `x^n` for an integer `n`: the small powers by multiplication (`powi` is a library call).
pub fn powi(x: f64, n: i32) -> f64 {
    match n {
        0 => 1.0,
        1 => x,
        2 => x * x,
        3 => x * x * x,
        4 => {
            let y = x * x;
            y * y
        }
        -1 => 1.0 / x,
        -2 => 1.0 / (x * x),
        _ => x.powi(n),
    }
}

/// The binary operators as the interpreter computes them.
pub fn binary(op: BinaryOp, x: f64, y: f64) -> f64 {
    let b = |v: bool| f64::from(u8::from(v));
    match op {
        BinaryOp::Add => x + y,
        BinaryOp::Sub => x - y,
        BinaryOp::Mul => x * y,
        BinaryOp::Div => x / y,
        BinaryOp::Pow => {
            if y == 2.0 {
                x * x
            } else {
                x.powf(y)
            }
        }
        BinaryOp::Or => b(x != 0.0 || y != 0.0),
        BinaryOp::And => b(x != 0.0 && y != 0.0),
        BinaryOp::Eq => b(x == y),
        BinaryOp::Ne => b(x != y),
        BinaryOp::Lt => b(x < y),
        BinaryOp::Le => b(x <= y),
        BinaryOp::Gt => b(x > y),
        BinaryOp::Ge => b(x >= y),
    }
}

struct BlockEval<'a, 'p> {
    m: &'a mut Machine<'p>,
    b: usize,
    /// A nested block that failed in the last evaluation of the residuals.
    failed: Option<BlockFailure>,
}

impl LoopSystem for BlockEval<'_, '_> {
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        let prog = self.m.prog;
        let block = &prog.blocks[self.b];
        for (t, v) in block.tears.iter().zip(x) {
            self.m.slots[*t as usize] = *v;
        }
        // A nested block that fails here makes this a point with no residuals (a trial that
        // the solver rejects); its failure is kept only while it is the last evaluation's.
        if let Err(inner) = self.m.run(block.ops.clone()) {
            self.failed = Some(inner);
            r.fill(f64::NAN);
            return;
        }
        self.failed = None;
        for (i, res) in block.residuals.iter().enumerate() {
            r[i] = match res {
                ResidualProg::Update => self.m.slots[block.tears[i] as usize] - x[i],
                ResidualProg::Zero(s) => self.m.slots[*s as usize],
            };
        }
    }

    fn is_update(&self, i: usize) -> bool {
        self.m.prog.blocks[self.b].residuals[i] == ResidualProg::Update
    }
}
