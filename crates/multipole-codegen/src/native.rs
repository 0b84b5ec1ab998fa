//! A compiled program ([`multipole_run::program::Program`]) as Rust: one function per range of
//! operations (the setup, the steps, the derivatives, each loop block), the same operations in
//! the same order as the interpreter runs them, so the results are the same to the last bit.
//!
//! A range without jumps becomes straight-line code over a fixed-size view of the slots, with
//! the temporaries as local variables and the constants inlined; a range with jumps (a
//! relation's `if` or `repeat`) becomes a small state machine over the slots.

use std::fmt::Write;
use std::ops::Range;

use multipole_run::program::{Op, Program, Repeat, repeats};
use multipole_syntax::ast::{BinaryOp, UnaryOp};

/// The module text: `pub const NATIVE: Native` and the functions it dispatches to.
pub fn native_module(prog: &Program) -> String {
    let mut ranges: Vec<(Range<usize>, String)> = vec![
        (prog.setup.clone(), "setup".to_string()),
        (prog.main.clone(), "steps".to_string()),
        (prog.derivs.clone(), "derivatives".to_string()),
        (prog.extra.clone(), "extras".to_string()),
    ];
    for (i, b) in prog.blocks.iter().enumerate() {
        ranges.push((b.ops.clone(), format!("block_{i}")));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "use multipole_runtime::{{BlockFailure, Machine, Native}};\n\n\
         /// The generated code of the plan, for a machine running this very program.\n\
         pub const NATIVE: Native = Native {{\n    fingerprint: {:#018x},\n    run,\n}};\n",
        prog.fingerprint()
    );
    out.push_str(
        "fn run(range: std::ops::Range<usize>, m: &mut Machine<'_>) -> Option<Result<(), BlockFailure>> {\n    Some(match (range.start, range.end) {\n",
    );
    let mut seen: Vec<(usize, usize)> = Vec::new();
    for (r, name) in &ranges {
        if seen.contains(&(r.start, r.end)) {
            continue;
        }
        seen.push((r.start, r.end));
        let _ = writeln!(out, "        ({}, {}) => {name}(m),", r.start, r.end);
    }
    out.push_str("        _ => return None,\n    })\n}\n");
    let mut seen: Vec<(usize, usize)> = Vec::new();
    for (r, name) in &ranges {
        if seen.contains(&(r.start, r.end)) {
            continue;
        }
        seen.push((r.start, r.end));
        out.push('\n');
        function(&mut out, prog, r.clone(), name);
    }
    system(&mut out, prog);
    out
}

/// For a program without loops, jumps or tables: the derivatives as a
/// [`multipole_solve::OdeSystem`] of their own, with no machine in between (inputs keep their
/// given values).
fn system(out: &mut String, prog: &Program) {
    let ops = &prog.ops[prog.setup.start..prog.derivs.end];
    let plain = prog.blocks.is_empty()
        && !prog.derivatives.is_empty()
        && ops.iter().all(|op| {
            !matches!(
                op,
                Op::Jump { .. }
                    | Op::JumpIfZero { .. }
                    | Op::Count { .. }
                    | Op::Block { .. }
                    | Op::Interp { .. }
            )
        });
    if !plain {
        return;
    }
    let n = prog.n_slots;
    let (setup, rhs) = (
        &prog.ops[prog.setup.clone()],
        &prog.ops[prog.main.start..prog.derivs.end],
    );
    // Many states are copied as slices where they lie in one run (a few, one by one).
    let n_states = prog.derivatives.len();
    let runs = prog.derivative_runs().filter(|_| n_states >= 16);
    let mut w = Writer {
        prog,
        temps: true,
        declared: vec![false; n],
        rolled: None,
    };
    // As for a range's function: a long `new` or `rhs` (the 100 x 100 mesh's) is written
    // indented already.
    let skip = |ops: &[Op]| match skips_rustfmt(ops) {
        true => "#[rustfmt::skip]\n    ",
        false => "",
    };
    let _ = writeln!(
        out,
        "\n/// The derivatives as an ODE system of their own, with no machine in between: states in,\n/// derivatives out (inputs keep their given values).\n#[derive(Clone, Debug)]\npub struct System {{\n    s: Box<[f64; {n}]>,\n}}\n\nimpl System {{\n    /// The system with the model's given values (`values`: one per variable, NaN where none).\n    {}pub fn new(values: &[f64]) -> System {{\n        let mut s = Box::new([f64::NAN; {n}]);\n        // The variable each slot holds (u32::MAX: none).\n        const VARS: [u32; {}] = {:?};\n        for (slot, &v) in VARS.iter().enumerate() {{\n            if let Some(x) = values.get(v as usize) {{\n                s[slot] = *x;\n            }}\n        }}",
        skip(setup),
        prog.slot_var.len(),
        prog.slot_var
    );
    for (slot, v) in &prog.consts {
        let _ = writeln!(out, "        s[{slot}] = {};", lit(*v));
    }
    w.ops(out, setup, "        ", loops_every_repeat(setup));
    let _ = writeln!(
        out,
        "        System {{ s }}\n    }}\n\n    /// The states' values in their slots.\n    pub fn initial(&self) -> Vec<f64> {{\n        {}\n    }}\n}}\n\nimpl multipole_runtime::solve::OdeSystem for System {{\n    fn dim(&self) -> usize {{\n        {}\n    }}\n\n    {}fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {{\n        let s = &mut *self.s;",
        match runs {
            Some((s0, _)) => format!("self.s[{s0}..{}].to_vec()", s0 + n_states),
            None => format!(
                "vec![{}]",
                prog.derivatives
                    .iter()
                    .map(|(st, _)| format!("self.s[{st}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        },
        n_states,
        skip(rhs)
    );
    // The states in and the derivatives out: as slices where each lies in one run of slots.
    let (states_in, derivatives_out): (Vec<String>, Vec<String>) = match runs {
        Some((s0, d0)) => (
            vec![format!("s[{s0}..{}].copy_from_slice(y);", s0 + n_states)],
            vec![format!("dy.copy_from_slice(&s[{d0}..{}]);", d0 + n_states)],
        ),
        None => prog
            .derivatives
            .iter()
            .enumerate()
            .map(|(i, (st, d))| (format!("s[{st}] = y[{i}];"), format!("dy[{i}] = s[{d}];")))
            .unzip(),
    };
    for line in states_in {
        let _ = writeln!(out, "        {line}");
    }
    w.declared.fill(false);
    w.ops(out, rhs, "        ", loops_every_repeat(rhs));
    for line in derivatives_out {
        let _ = writeln!(out, "        {line}");
    }
    out.push_str("    }\n}\n");
}

/// The fewest operations a repeat covers to be written as a loop, in a function of at most
/// [`LONGEST_FORMATTED`] operations. LLVM's code for a short repeat is faster straight (the
/// long line's 20 segments, repeats of 19: RK4 in 0.062 s straight, 0.069 s as loops); a
/// network's code is the size of its bodies as loops, not of the network, and compiles in
/// seconds, not minutes. A longer function (a network's: the 100 x 100 mesh's rows are
/// repeats of 99) writes every repeat as a loop. (The JIT loops every repeat: its compile is
/// part of every run.)
const LOOP_MIN_OPS: usize = 2048;

/// Whether a function of these operations writes every repeat as a loop (else only those of
/// [`LOOP_MIN_OPS`]).
fn loops_every_repeat(function: &[Op]) -> bool {
    function.len() > LONGEST_FORMATTED
}

/// The repeats of `ops` written as loops: all of them, or those of [`LOOP_MIN_OPS`].
fn loops(ops: &[Op], every: bool) -> Vec<Repeat> {
    let mut all = repeats(ops);
    if !every {
        all.retain(|r| r.period * r.count >= LOOP_MIN_OPS);
    }
    all
}

/// The statements a function of `ops` is written as, a loop's body once.
fn written_len(function: &[Op]) -> usize {
    let loops = loops(function, loops_every_repeat(function));
    function.len() - loops.iter().map(Repeat::folded).sum::<usize>()
}

/// The most operations in a function that rustfmt is given to format.
const LONGEST_FORMATTED: usize = 10_000;

/// Whether the function of these operations is marked `#[rustfmt::skip]` (and written
/// indented already): rustfmt overflows its stack on a function of tens of thousands of
/// statements (the setup of a 200-segment line, the 100 x 100 mesh's `rhs`).
fn skips_rustfmt(function: &[Op]) -> bool {
    written_len(function) > LONGEST_FORMATTED
}

fn function(out: &mut String, prog: &Program, range: Range<usize>, name: &str) {
    let ops = &prog.ops[range];
    if ops.is_empty() {
        let _ = writeln!(
            out,
            "fn {name}(_m: &mut Machine<'_>) -> Result<(), BlockFailure> {{\n    Ok(())\n}}"
        );
        return;
    }
    if skips_rustfmt(ops) {
        out.push_str("#[rustfmt::skip]\n");
    }
    let _ = writeln!(
        out,
        "fn {name}(m: &mut Machine<'_>) -> Result<(), BlockFailure> {{"
    );
    let jumps = ops.iter().any(|op| {
        matches!(
            op,
            Op::Jump { .. } | Op::JumpIfZero { .. } | Op::Count { .. }
        )
    });
    let mut w = Writer {
        prog,
        temps: !jumps,
        declared: vec![false; prog.n_slots],
        rolled: None,
    };
    if uses_tables(ops) {
        out.push_str("    let prog = m.prog;\n");
    }
    if jumps {
        out.push_str("    let mut pc = 0usize;\n    loop {\n        match pc {\n");
        for (i, op) in ops.iter().enumerate() {
            let next = i + 1;
            let body = match *op {
                Op::Jump { to } => format!("pc = {to};"),
                Op::JumpIfZero { c, to } => {
                    format!("pc = if {} == 0.0 {{ {to} }} else {{ {next} }};", w.read(c))
                }
                Op::Count {
                    counter,
                    limit,
                    exit,
                } => format!(
                    "if {c} >= {} {{ pc = {exit}; }} else {{ {c} += 1.0; pc = {next}; }}",
                    lit(f64::from(limit)),
                    c = w.slot(counter)
                ),
                Op::Block { index } => format!("m.solve_block({index})?; pc = {next};"),
                ref op => format!("{} pc = {next};", w.statement(op)),
            };
            let _ = writeln!(out, "            {i} => {{ {body} }}");
        }
        out.push_str("            _ => break,\n        }\n    }\n    Ok(())\n}\n");
        return;
    }
    // Segments of straight-line code over a view of the slots, between the blocks solved;
    // whether every repeat is a loop is the function's choice, as its `rustfmt::skip` was.
    let every = loops_every_repeat(ops);
    for segment in ops.split_inclusive(|op| matches!(op, Op::Block { .. })) {
        let (straight, block) = match segment.split_last() {
            Some((Op::Block { index }, rest)) => (rest, Some(*index)),
            _ => (segment, None),
        };
        if !straight.is_empty() {
            let _ = writeln!(
                out,
                "    {{\n        let s: &mut [f64; {}] = m.slots.as_mut_slice().try_into().expect(\"the program's slots\");",
                prog.n_slots
            );
            w.declared.fill(false);
            w.ops(out, straight, "        ", every);
            out.push_str("    }\n");
        }
        if let Some(index) = block {
            let _ = writeln!(out, "    m.solve_block({index})?;");
        }
    }
    out.push_str("    Ok(())\n}\n");
}

fn uses_tables(ops: &[Op]) -> bool {
    ops.iter().any(|op| matches!(op, Op::Interp { .. }))
}

/// A float literal that reads back to the same bits (a named constant where it is one).
fn lit(v: f64) -> String {
    use std::f64::consts as c;
    let named = [
        (c::PI, "PI"),
        (c::TAU, "TAU"),
        (c::E, "E"),
        (c::FRAC_PI_2, "FRAC_PI_2"),
        (c::FRAC_PI_3, "FRAC_PI_3"),
        (c::FRAC_PI_4, "FRAC_PI_4"),
        (c::FRAC_PI_6, "FRAC_PI_6"),
        (c::FRAC_PI_8, "FRAC_PI_8"),
        (c::FRAC_1_PI, "FRAC_1_PI"),
        (c::FRAC_2_PI, "FRAC_2_PI"),
        (c::LN_2, "LN_2"),
        (c::LN_10, "LN_10"),
        (c::SQRT_2, "SQRT_2"),
        (c::FRAC_1_SQRT_2, "FRAC_1_SQRT_2"),
    ];
    if let Some((_, name)) = named.iter().find(|(x, _)| x.to_bits() == v.to_bits()) {
        return format!("std::f64::consts::{name}");
    }
    if v.is_finite() {
        let text = format!("{v:?}");
        if text
            .parse::<f64>()
            .is_ok_and(|x| x.to_bits() == v.to_bits())
        {
            return format!("{text}_f64");
        }
    }
    format!("f64::from_bits({:#018x})", v.to_bits())
}

struct Writer<'p> {
    prog: &'p Program,
    /// Whether temporaries are local variables (straight-line code) or slots.
    temps: bool,
    /// Temporaries declared so far in the current segment.
    declared: Vec<bool>,
    /// The repeat whose body is being written as a loop's, over `k` (see [`Writer::ops`]).
    rolled: Option<Repeat>,
}

impl Writer<'_> {
    fn is_temp(&self, slot: u32) -> bool {
        self.temps && self.rolled.is_none() && slot >= self.prog.temp_base
    }

    /// A slot's stride in the loop being written (0 outside one).
    fn stride(&self, slot: u32) -> i64 {
        self.rolled
            .as_ref()
            .and_then(|r| r.stride(slot))
            .unwrap_or(0)
    }

    fn slot(&self, slot: u32) -> String {
        let k = |d: i64| match d.abs() {
            1 => "k".to_string(),
            d => format!("{d} * k"),
        };
        let at = match self.stride(slot) {
            0 => format!("{slot}"),
            d if slot == 0 && d > 0 => k(d),
            d if d > 0 => format!("{slot} + {}", k(d)),
            d => format!("{slot} - {}", k(d)),
        };
        if self.temps {
            format!("s[{at}]")
        } else {
            format!("m.slots[{at}]")
        }
    }

    fn read(&self, slot: u32) -> String {
        if self.stride(slot) == 0
            && let Some((_, v)) = self.prog.consts.iter().find(|(s, _)| *s == slot)
        {
            return lit(*v);
        }
        if self.is_temp(slot) && self.declared[slot as usize] {
            return format!("t{}", slot - self.prog.temp_base);
        }
        self.slot(slot)
    }

    fn assign(&mut self, dst: u32, value: String) -> String {
        if self.is_temp(dst) {
            self.declared[dst as usize] = true;
            format!("let t{} = {value};", dst - self.prog.temp_base)
        } else {
            format!("{} = {value};", self.slot(dst))
        }
    }

    /// Straight-line operations (no jump, counter or block), `indent` deep, each repeat of
    /// them as a loop over the repetition `k` with its body once, each slot moved by `k` times
    /// its stride ([`multipole_run::program::repeats`]; `every` repeat, or only long ones:
    /// [`loops_every_repeat`] of the function they are in): the interpreter's operations in its
    /// order. Inside a loop the temporaries are slots: those declared as locals that it reads
    /// or writes are stored before it, and those it writes are read from the slots after it.
    fn ops(&mut self, out: &mut String, ops: &[Op], indent: &str, every: bool) {
        let loops = loops(ops, every);
        let mut next = loops.iter().peekable();
        let mut i = 0;
        while i < ops.len() {
            let Some(r) = next.next_if(|r| r.start == i) else {
                let _ = writeln!(out, "{indent}{}", self.statement(&ops[i]));
                i += 1;
                continue;
            };
            let body = &ops[r.start..r.start + r.period];
            let touched: Vec<(u32, bool)> = (self.prog.temp_base..self.prog.n_slots as u32)
                .filter(|&t| self.is_temp(t) && self.declared[t as usize])
                .filter_map(|t| Some((t, r.touches(body, t)?)))
                .collect();
            let base = self.prog.temp_base;
            for &(t, _) in &touched {
                let _ = writeln!(out, "{indent}s[{t}] = t{};", t - base);
            }
            let _ = writeln!(out, "{indent}for k in 0..{}usize {{", r.count);
            self.rolled = Some(r.clone());
            let inner = format!("{indent}    ");
            for op in body {
                let _ = writeln!(out, "{inner}{}", self.statement(op));
            }
            self.rolled = None;
            let _ = writeln!(out, "{indent}}}");
            // What the loop wrote is read from the slots until written again.
            for &(t, _) in touched.iter().filter(|t| t.1) {
                self.declared[t as usize] = false;
            }
            i = r.end();
        }
    }

    fn statement(&mut self, op: &Op) -> String {
        let r = |w: &Self, s: u32| w.read(s);
        let (dst, value) = match *op {
            Op::Copy { dst, a } => (dst, r(self, a)),
            Op::Add { dst, a, b } => (dst, format!("{} + {}", r(self, a), r(self, b))),
            Op::Sub { dst, a, b } => (dst, format!("{} - {}", r(self, a), r(self, b))),
            Op::Mul { dst, a, b } => (dst, format!("{} * {}", r(self, a), r(self, b))),
            Op::Div { dst, a, b } => (dst, format!("{} / {}", r(self, a), r(self, b))),
            Op::Max { dst, a, b } => (
                dst,
                format!(
                    "multipole_runtime::builtins::max({}, {})",
                    r(self, a),
                    r(self, b)
                ),
            ),
            Op::Min { dst, a, b } => (
                dst,
                format!(
                    "multipole_runtime::builtins::min({}, {})",
                    r(self, a),
                    r(self, b)
                ),
            ),
            Op::PowI { dst, a, n } => {
                (dst, format!("multipole_runtime::powi({}, {n})", r(self, a)))
            }
            Op::Sqrt { dst, a } => (dst, format!("{}.sqrt()", r(self, a))),
            Op::Abs { dst, a } => (dst, format!("{}.abs()", r(self, a))),
            Op::Un { op, dst, a } => match op {
                UnaryOp::Neg => (dst, format!("-{}", r(self, a))),
                UnaryOp::Not => (dst, format!("f64::from(u8::from({} == 0.0))", r(self, a))),
            },
            Op::Bin { op, dst, a, b } => (
                dst,
                format!(
                    "multipole_runtime::binary(multipole_runtime::ops::BinaryOp::{}, {}, {})",
                    binary_name(op),
                    r(self, a),
                    r(self, b)
                ),
            ),
            Op::Call1 { f, dst, a } => (
                dst,
                format!(
                    "multipole_runtime::builtins::Builtin::{f:?}.eval(&[{}])",
                    r(self, a)
                ),
            ),
            Op::Call2 { f, dst, a, b } => (
                dst,
                format!(
                    "multipole_runtime::builtins::Builtin::{f:?}.eval(&[{}, {}])",
                    r(self, a),
                    r(self, b)
                ),
            ),
            Op::Call3 { f, dst, a, b, c } => (
                dst,
                format!(
                    "multipole_runtime::builtins::Builtin::{f:?}.eval(&[{}, {}, {}])",
                    r(self, a),
                    r(self, b),
                    r(self, c)
                ),
            ),
            Op::Interp { dst, x, table } => (
                dst,
                format!(
                    "multipole_runtime::builtins::interp({}, &prog.tables[{table}].0, &prog.tables[{table}].1)",
                    r(self, x)
                ),
            ),
            Op::Select { dst, c, a, b } => (
                dst,
                format!(
                    "if {} != 0.0 {{ {} }} else {{ {} }}",
                    r(self, c),
                    r(self, a),
                    r(self, b)
                ),
            ),
            Op::Set { dst, v } => (dst, lit(v.0)),
            Op::Jump { .. } | Op::JumpIfZero { .. } | Op::Count { .. } | Op::Block { .. } => {
                return String::new();
            }
        };
        self.assign(dst, value)
    }
}

fn binary_name(op: BinaryOp) -> &'static str {
    match op {
        BinaryOp::Add => "Add",
        BinaryOp::Sub => "Sub",
        BinaryOp::Mul => "Mul",
        BinaryOp::Div => "Div",
        BinaryOp::Pow => "Pow",
        BinaryOp::Or => "Or",
        BinaryOp::And => "And",
        BinaryOp::Eq => "Eq",
        BinaryOp::Ne => "Ne",
        BinaryOp::Lt => "Lt",
        BinaryOp::Le => "Le",
        BinaryOp::Gt => "Gt",
        BinaryOp::Ge => "Ge",
    }
}
