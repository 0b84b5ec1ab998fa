//! The JIT against the interpreter on random programs: straight-line operations of every kind,
//! `if`s (a forward jump over a body) and counted loops (a count, a body, a jump back), nested;
//! the slots must come out the same, bit for bit.

use multipole_model::builtins::Builtin;
use multipole_run::Machine;
use multipole_run::program::{Bits, Op, Program, Repeat, repeats};
use multipole_syntax::ast::{BinaryOp, UnaryOp};
use proptest::prelude::*;

/// Slots 0..8 are inputs, 8..COUNTERS what the operations write, and from COUNTERS on the
/// loops' counters, one per depth of nesting (only the loops write them).
const SLOTS: u32 = 24;
const COUNTERS: u32 = 20;

#[derive(Clone, Debug)]
enum Item {
    Op(Op),
    /// Runs the body when slot `c` is not zero.
    If(u32, Vec<Item>),
    /// Runs the body `n` times.
    Loop(u32, Vec<Item>),
}

fn slot() -> impl Strategy<Value = u32> {
    0..SLOTS
}

fn dst() -> impl Strategy<Value = u32> {
    8..COUNTERS
}

fn builtin(arity: usize) -> impl Strategy<Value = Builtin> {
    let all: Vec<Builtin> = Builtin::ALL
        .iter()
        .copied()
        .filter(|b| b.arity() == arity)
        .collect();
    proptest::sample::select(all)
}

fn op() -> impl Strategy<Value = Op> {
    let bin = proptest::sample::select(vec![
        BinaryOp::Add,
        BinaryOp::Sub,
        BinaryOp::Mul,
        BinaryOp::Div,
        BinaryOp::Pow,
        BinaryOp::Or,
        BinaryOp::And,
        BinaryOp::Eq,
        BinaryOp::Ne,
        BinaryOp::Lt,
        BinaryOp::Le,
        BinaryOp::Gt,
        BinaryOp::Ge,
    ]);
    prop_oneof![
        (dst(), slot()).prop_map(|(dst, a)| Op::Copy { dst, a }),
        (dst(), slot(), slot()).prop_map(|(dst, a, b)| Op::Add { dst, a, b }),
        (dst(), slot(), slot()).prop_map(|(dst, a, b)| Op::Sub { dst, a, b }),
        (dst(), slot(), slot()).prop_map(|(dst, a, b)| Op::Mul { dst, a, b }),
        (dst(), slot(), slot()).prop_map(|(dst, a, b)| Op::Div { dst, a, b }),
        (dst(), slot(), slot()).prop_map(|(dst, a, b)| Op::Max { dst, a, b }),
        (dst(), slot(), slot()).prop_map(|(dst, a, b)| Op::Min { dst, a, b }),
        (dst(), slot(), -3i32..7).prop_map(|(dst, a, n)| Op::PowI { dst, a, n }),
        (dst(), slot()).prop_map(|(dst, a)| Op::Sqrt { dst, a }),
        (dst(), slot()).prop_map(|(dst, a)| Op::Abs { dst, a }),
        (dst(), slot(), any::<bool>()).prop_map(|(dst, a, neg)| Op::Un {
            op: if neg { UnaryOp::Neg } else { UnaryOp::Not },
            dst,
            a
        }),
        (bin, dst(), slot(), slot()).prop_map(|(op, dst, a, b)| Op::Bin { op, dst, a, b }),
        (builtin(1), dst(), slot()).prop_map(|(f, dst, a)| Op::Call1 { f, dst, a }),
        (builtin(2), dst(), slot(), slot()).prop_map(|(f, dst, a, b)| Op::Call2 { f, dst, a, b }),
        (builtin(3), dst(), slot(), slot(), slot()).prop_map(|(f, dst, a, b, c)| Op::Call3 {
            f,
            dst,
            a,
            b,
            c
        }),
        (dst(), slot()).prop_map(|(dst, x)| Op::Interp { dst, x, table: 0 }),
        (dst(), slot(), slot(), slot()).prop_map(|(dst, c, a, b)| Op::Select { dst, c, a, b }),
        (dst(), -1e3f64..1e3).prop_map(|(dst, v)| Op::Set { dst, v: Bits(v) }),
    ]
}

fn items() -> impl Strategy<Value = Vec<Item>> {
    let leaf = op().prop_map(Item::Op);
    let item = leaf.prop_recursive(3, 48, 6, |inner| {
        prop_oneof![
            4 => op().prop_map(Item::Op),
            1 => (slot(), prop::collection::vec(inner.clone(), 0..6))
                .prop_map(|(c, body)| Item::If(c, body)),
            1 => (0u32..4, prop::collection::vec(inner, 0..6))
                .prop_map(|(n, body)| Item::Loop(n, body)),
        ]
    });
    prop::collection::vec(item, 0..40)
}

/// The items as operations, jumps relative to the start; a loop at nesting `depth` counts in
/// its own slot.
fn flatten(items: &[Item], depth: u32, out: &mut Vec<Op>) {
    for item in items {
        match item {
            Item::Op(op) => out.push(*op),
            Item::If(c, body) => {
                let at = out.len();
                out.push(Op::Jump { to: 0 });
                flatten(body, depth, out);
                out[at] = Op::JumpIfZero {
                    c: *c,
                    to: out.len() as u32,
                };
            }
            Item::Loop(n, body) => {
                let counter = COUNTERS + depth;
                out.push(Op::Set {
                    dst: counter,
                    v: Bits(0.0),
                });
                let head = out.len();
                out.push(Op::Jump { to: 0 });
                flatten(body, depth + 1, out);
                out.push(Op::Jump { to: head as u32 });
                out[head] = Op::Count {
                    counter,
                    limit: *n,
                    exit: out.len() as u32,
                };
            }
        }
    }
}

fn program(ops: Vec<Op>) -> Program {
    let n = ops.len();
    Program {
        n_slots: SLOTS as usize,
        ops,
        setup: 0..n,
        main: n..n,
        blocks: Vec::new(),
        tables: vec![(vec![-1.0, 0.0, 2.0, 10.0], vec![3.0, -1.0, 0.5, 7.0])],
        // Slot 7 is a constant, which the code inlines.
        consts: vec![(7, 2.5)],
        derivatives: Vec::new(),
        derivs: n..n,
        extra: n..n,
        rep: (0..SLOTS).collect(),
        computed: Vec::new(),
        computed_extra: Vec::new(),
        // Slots 14.. are temporaries: the code holds them in registers between the slots.
        temp_base: 14,
        slot_var: (0..14).collect(),
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_programs_compute_the_interpreters_slots(
        items in items(),
        inputs in prop::collection::vec(
            prop_oneof![-10.0f64..10.0, Just(0.0), Just(-0.0), Just(f64::NAN), Just(1e308)],
            8,
        ),
    ) {
        let mut ops = Vec::new();
        flatten(&items, 0, &mut ops);
        let prog = program(ops);
        let code = crate::compile(&prog).map_err(TestCaseError::fail)?;
        let mut values = vec![0.0; SLOTS as usize];
        values[..8].copy_from_slice(&inputs);
        let mut interp = Machine::new(&prog, &values);
        let mut jit = Machine::new(&prog, &values).with_compiled(Some(&*code));
        prop_assert!(jit.is_compiled());
        interp.run_main().unwrap();
        jit.run_main().unwrap();
        for (i, (a, b)) in interp.slots.iter().zip(&jit.slots).enumerate() {
            prop_assert!(same(*a, *b), "slot {}: interpreted {:e}, compiled {:e}", i, a, b);
        }
    }
}

/// Code is used only on the program it was made from, and only on slots of its size.
#[test]
fn code_runs_only_its_own_program_on_slots_of_its_size() {
    let ops = vec![Op::Add { dst: 8, a: 0, b: 1 }];
    let prog = program(ops.clone());
    let code = crate::compile(&prog).unwrap();
    let mut other = program(vec![Op::Sub { dst: 8, a: 0, b: 1 }]);
    let m = Machine::new(&other, &[]).with_compiled(Some(&*code));
    assert!(!m.is_compiled(), "another program's code is refused");
    // Slots of another size: the code declines, and the range is interpreted.
    other = program(ops);
    let mut m = Machine::new(&other, &[1.0, 2.0]);
    m.slots.push(0.0);
    assert!(code.run(0..1, &mut m).is_none());
    m.slots.pop();
    assert!(code.run(0..1, &mut m).is_some());
    assert_eq!(m.slots[8], 3.0);
    // A range the code does not know is the interpreter's; the empty steps are compiled.
    assert!(code.run(0..0, &mut m).is_none());
    assert!(code.run(1..1, &mut m).is_some());
}

/// A program that names a slot it does not have is refused, not compiled.
#[test]
fn a_program_outside_its_slots_is_refused() {
    let prog = program(vec![Op::Copy { dst: 8, a: SLOTS }]);
    let err = crate::compile(&prog).unwrap_err();
    assert!(err.contains("outside"), "{err}");
}

/// A long range is cut into pieces where no jump crosses, and runs the same.
#[test]
fn a_range_longer_than_a_piece_is_cut_and_runs_the_same() {
    let mut ops = Vec::new();
    for i in 0..(3 * crate::CHUNK + 17) {
        let k = (i % 7) as u32;
        ops.push(Op::Add {
            dst: 8 + (k % 8),
            a: k,
            b: 8 + ((k + 3) % 8),
        });
        if i % 500 == 0 {
            // An `if` across what would be a cut.
            let at = ops.len() as u32;
            ops.push(Op::JumpIfZero { c: 2, to: at + 3 });
            ops.push(Op::Mul { dst: 9, a: 9, b: 1 });
            ops.push(Op::Sqrt { dst: 10, a: 10 });
        }
    }
    let prog = program(ops);
    let code = crate::compile(&prog).unwrap();
    let values: Vec<f64> = (0..SLOTS).map(|i| 0.5 + f64::from(i) * 1e-3).collect();
    let mut interp = Machine::new(&prog, &values);
    let mut jit = Machine::new(&prog, &values).with_compiled(Some(&*code));
    interp.run_main().unwrap();
    jit.run_main().unwrap();
    for (a, b) in interp.slots.iter().zip(&jit.slots) {
        assert!(same(*a, *b), "{a:e} against {b:e}");
    }
}

/// `max` and `min`, compiled inline, give the interpreter's values on every pair of the values
/// where they could differ: `+0` against `-0` both ways (the tie), not-a-number on either side,
/// infinities, equal values.
#[test]
fn max_and_min_inline_agree_with_the_interpreter_on_ties_and_nans() {
    let values = [
        0.0,
        -0.0,
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1.5,
        -1.5,
        f64::MIN_POSITIVE,
    ];
    let ops = vec![
        Op::Max { dst: 8, a: 0, b: 1 },
        Op::Min { dst: 9, a: 0, b: 1 },
        Op::Max {
            dst: 10,
            a: 1,
            b: 0,
        },
        Op::Min {
            dst: 11,
            a: 1,
            b: 0,
        },
    ];
    let prog = program(ops);
    let code = crate::compile(&prog).unwrap();
    for &x in &values {
        for &y in &values {
            let mut inputs = vec![0.0; SLOTS as usize];
            inputs[0] = x;
            inputs[1] = y;
            let mut interp = Machine::new(&prog, &inputs);
            let mut jit = Machine::new(&prog, &inputs).with_compiled(Some(&*code));
            interp.run_main().unwrap();
            jit.run_main().unwrap();
            for slot in 8..12 {
                let (a, b) = (interp.slots[slot], jit.slots[slot]);
                // Bit for bit, the sign of a zero included; any NaN is the one `f64::NAN`.
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "slot {slot} of max/min({x:e}, {y:e}): interpreted {a:e}, compiled {b:e}"
                );
            }
        }
    }
}

/// A transient's setup (a program with derivatives) is left to the interpreter, and a static
/// program's is compiled; either way the slots are the interpreter's, and the code says how
/// many operations it compiled.
#[test]
fn a_transients_setup_is_interpreted_and_a_static_ones_compiled() {
    // Setup: slot 8 from the inputs; steps: slot 9 from it; derivatives: slot 10.
    let ops = vec![
        Op::Mul { dst: 8, a: 0, b: 1 },
        Op::Add { dst: 8, a: 8, b: 2 },
        Op::Sqrt { dst: 9, a: 8 },
        Op::Sub {
            dst: 10,
            a: 9,
            b: 3,
        },
    ];
    let values: Vec<f64> = (0..8).map(|i| 1.0 + f64::from(i)).collect();
    for transient in [false, true] {
        let mut prog = program(ops.clone());
        prog.setup = 0..2;
        prog.main = 2..3;
        prog.derivs = 3..4;
        prog.extra = 4..4;
        if transient {
            prog.derivatives = vec![(3, 10)];
        }
        let code = crate::compile(&prog).unwrap();
        let mut m = Machine::new(&prog, &values);
        // The setup is the code's only for the static program.
        assert_eq!(code.run(0..2, &mut m).is_some(), !transient);
        assert_eq!(code.operations(), if transient { 2 } else { 4 });
        let mut interp = Machine::new(&prog, &values);
        let mut jit = Machine::new(&prog, &values).with_compiled(Some(&*code));
        interp.run_with_derivatives().unwrap();
        jit.run_with_derivatives().unwrap();
        assert_eq!(jit.slots[10], (1.0f64 * 2.0 + 3.0).sqrt() - 4.0);
        for (a, b) in interp.slots.iter().zip(&jit.slots) {
            assert!(same(*a, *b), "{a:e} against {b:e}");
        }
    }
}

/// `body` repeated `count` times, each slot it names moved by its stride (`strides[slot]`)
/// from one repetition to the next.
fn repeated(body: &[Op], strides: &[u32], count: usize) -> Vec<Op> {
    let mut out = Vec::with_capacity(body.len() * count);
    for k in 0..count as u32 {
        for op in body {
            let mut op = *op;
            op.visit_slots(|s, _| *s += k * strides[*s as usize]);
            out.push(op);
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// A body repeated with strides (a network's like components), between random
    /// operations, `if`s and loops: compiled as a loop, it computes the interpreter's slots.
    /// The constant slot (7) and the temporaries (14 and up) are among those that move.
    #[test]
    fn a_repeated_body_compiled_as_a_loop_computes_the_interpreters_slots(
        before in items(),
        body in prop::collection::vec(op(), 1..7),
        strides in prop::collection::vec(prop::sample::select(vec![0u32, 0, 1, 2, 3]), SLOTS as usize),
        count in 4usize..60,
        after in items(),
        inputs in prop::collection::vec(-10.0f64..10.0, 8),
    ) {
        let mut ops = Vec::new();
        flatten(&before, 0, &mut ops);
        let start = ops.len();
        ops.extend(repeated(&body, &strides, count));
        let end = ops.len();
        let mut tail = Vec::new();
        flatten(&after, 0, &mut tail);
        // The items' jumps are relative to their own start.
        for op in &mut tail {
            match op {
                Op::JumpIfZero { to, .. } | Op::Jump { to } | Op::Count { exit: to, .. } => {
                    *to += end as u32;
                }
                _ => {}
            }
        }
        ops.extend(tail);
        if body.len() * count >= Repeat::MIN_OPS {
            let found = repeats(&ops);
            prop_assert!(
                found.iter().any(|r| r.start < end && r.end() > start),
                "no repeat found in {found:?}"
            );
        }
        let mut prog = program(ops);
        prog.n_slots = SLOTS as usize + 3 * count;
        prog.rep = (0..prog.n_slots as u32).collect();
        let code = crate::compile(&prog).map_err(TestCaseError::fail)?;
        let mut values: Vec<f64> = (0..prog.n_slots).map(|i| 0.25 + i as f64 * 0.125).collect();
        values[..8].copy_from_slice(&inputs);
        let mut interp = Machine::new(&prog, &values);
        let mut jit = Machine::new(&prog, &values).with_compiled(Some(&*code));
        interp.run_main().unwrap();
        jit.run_main().unwrap();
        for (i, (a, b)) in interp.slots.iter().zip(&jit.slots).enumerate() {
            prop_assert!(same(*a, *b), "slot {}: interpreted {:e}, compiled {:e}", i, a, b);
        }
    }
}

/// An `if` whose last operation is the first repetition of a repeat that follows it: the jump
/// past the `if` lands between repetitions, where a loop has no place for it to land, so the
/// operations are compiled one by one and compute the interpreter's slots either way the
/// condition goes (found by the property above; Cranelift's verifier refused the loop).
#[test]
fn a_jump_landing_between_repetitions_keeps_them_out_of_a_loop() {
    let mut ops = vec![Op::JumpIfZero { c: 0, to: 2 }];
    ops.extend(repeated(
        &[Op::Copy { dst: 15, a: 3 }],
        &[0; SLOTS as usize],
        32,
    ));
    let mut prog = program(ops);
    prog.n_slots = SLOTS as usize;
    prog.rep = (0..prog.n_slots as u32).collect();
    let code = crate::compile(&prog).expect("compiles");
    for cond in [0.0, 1.0] {
        let mut values: Vec<f64> = (0..prog.n_slots).map(|i| 0.5 + i as f64).collect();
        values[0] = cond;
        let mut interp = Machine::new(&prog, &values);
        let mut jit = Machine::new(&prog, &values).with_compiled(Some(&*code));
        interp.run_main().unwrap();
        jit.run_main().unwrap();
        assert_eq!(jit.slots[15], values[3]);
        for (a, b) in interp.slots.iter().zip(&jit.slots) {
            assert!(same(*a, *b), "{a:e} against {b:e}");
        }
    }
}
