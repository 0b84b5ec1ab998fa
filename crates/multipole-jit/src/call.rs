//! Calling the compiled code, and what it calls back: the one module of the crate with
//! `unsafe` code.
//!
//! Invariants, on which each `unsafe` below relies:
//! 1. A compiled function reads and writes only the slots its program names, every one below
//!    `n_slots` (checked before compiling, `crate::check`), at the address it is given; it is
//!    called only with the address of a machine's slots that hold exactly `n_slots` values
//!    ([`JitCode::run`] checks it), so every access is inside that vector.
//! 2. The code is called only for a machine of the program it was compiled from: the machine
//!    takes it only when the fingerprints agree (`Machine::with_compiled`).
//! 3. While the code runs, nothing else touches the machine: [`JitCode::run`] holds it by
//!    `&mut` and gives the code only raw pointers, and a callback that needs the machine
//!    (`mp_block`, `mp_slots`, `mp_interp`) makes its own reference from the frame for the
//!    length of the call. After `mp_block` the code reads the slots' address again.
//! 4. The machine code lives as long as the [`JitCode`]: a machine borrows the code for its
//!    lifetime, so no function is called after the code is dropped, and dropping frees it.
//! 5. No callback unwinds: they call the interpreter's own functions, which do not panic on
//!    any value (a panic in an `extern "C"` function aborts rather than unwind into the code).

use std::collections::HashMap;
use std::ops::Range;

use cranelift_jit::JITModule;
use multipole_model::builtins::{self, Builtin};
use multipole_run::{BlockFailure, Compiled, Machine};

/// The types of the callbacks' arguments and results, for their signatures.
pub(crate) enum Ty {
    F64,
    I32,
    Ptr,
}

/// Built-in function `F` of [`Builtin::ALL`], called with one, two or three arguments: each
/// its own function, in which the interpreter's `eval` is folded for that function, so the
/// code calls the function itself rather than a dispatch.
extern "C" fn b1<const F: usize>(a: f64) -> f64 {
    Builtin::ALL[F].eval(&[a])
}

extern "C" fn b2<const F: usize>(a: f64, b: f64) -> f64 {
    Builtin::ALL[F].eval(&[a, b])
}

extern "C" fn b3<const F: usize>(a: f64, b: f64, c: f64) -> f64 {
    Builtin::ALL[F].eval(&[a, b, c])
}

/// The name of built-in function `f`'s callback (`mp_b12`).
pub(crate) fn builtin_symbol(f: Builtin) -> String {
    let index = Builtin::ALL.iter().position(|b| *b == f).unwrap_or(0);
    format!("mp_b{index}")
}

macro_rules! builtins {
    ($($f:literal)*) => {
        /// Each built-in function's callback: name, address, arguments and result.
        fn builtin_symbols() -> Vec<(String, *const u8, &'static [Ty], &'static [Ty])> {
            const F1: &[Ty] = &[Ty::F64];
            const F2: &[Ty] = &[Ty::F64, Ty::F64];
            const F3: &[Ty] = &[Ty::F64, Ty::F64, Ty::F64];
            let mut out = Vec::new();
            $(
                if $f < Builtin::ALL.len() {
                    let (address, params) = match Builtin::ALL[$f].arity() {
                        1 => (b1::<$f> as *const u8, F1),
                        2 => (b2::<$f> as *const u8, F2),
                        _ => (b3::<$f> as *const u8, F3),
                    };
                    out.push((format!("mp_b{}", $f), address, params, &[Ty::F64][..]));
                }
            )*
            out
        }
    };
}

// As many as there are built-in functions, and room for more (a test checks).
builtins!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31);

/// How many built-in functions have a callback.
pub(crate) const BUILTIN_CALLBACKS: usize = 32;

/// The callbacks: name, address, arguments and result.
pub(crate) fn symbols() -> Vec<(String, *const u8, &'static [Ty], &'static [Ty])> {
    let fixed: [(&str, *const u8, &'static [Ty], &'static [Ty]); 5] = [
        (
            "mp_powi",
            mp_powi as *const u8,
            &[Ty::F64, Ty::I32],
            &[Ty::F64],
        ),
        (
            "mp_pow",
            mp_pow as *const u8,
            &[Ty::F64, Ty::F64],
            &[Ty::F64],
        ),
        (
            "mp_interp",
            mp_interp as *const u8,
            &[Ty::Ptr, Ty::I32, Ty::F64],
            &[Ty::F64],
        ),
        (
            "mp_block",
            mp_block as *const u8,
            &[Ty::Ptr, Ty::I32],
            &[Ty::I32],
        ),
        ("mp_slots", mp_slots as *const u8, &[Ty::Ptr], &[Ty::Ptr]),
    ];
    let mut out: Vec<(String, *const u8, &'static [Ty], &'static [Ty])> = fixed
        .into_iter()
        .map(|(n, p, a, r)| (n.to_string(), p, a, r))
        .collect();
    out.extend(builtin_symbols());
    out
}

/// A compiled function: `(slots, frame) -> 0` when done, else a block failed.
type Entry = unsafe extern "C" fn(*mut f64, *mut Frame) -> i32;

/// What the code is given besides the slots: the machine, and where a block's failure goes.
struct Frame<'m, 'p> {
    machine: *mut Machine<'p>,
    failure: Option<BlockFailure>,
    _borrow: std::marker::PhantomData<&'m mut Machine<'p>>,
}

/// A program's machine code: the functions of its ranges.
pub(crate) struct JitCode {
    /// The module that owns the code; used only to free it (invariant 4).
    module: Option<JITModule>,
    /// Each range's function, by its start and end, sorted (found by a binary search: a
    /// program has a handful of ranges, looked up at every evaluation).
    entries: Vec<((usize, usize), usize)>,
    fingerprint: u64,
    n_slots: usize,
    /// How many operations the entries cover.
    operations: usize,
}

// The module is never used through a shared reference: it is only freed, on drop, which
// has the code to itself; the entries are addresses of code that is only read.
#[allow(unsafe_code)]
unsafe impl Send for JitCode {}
#[allow(unsafe_code)]
unsafe impl Sync for JitCode {}

impl std::fmt::Debug for JitCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JitCode")
            .field("functions", &self.entries.len())
            .field("fingerprint", &self.fingerprint)
            .finish()
    }
}

impl JitCode {
    pub(crate) fn new(
        module: JITModule,
        entries: HashMap<(usize, usize), *const u8>,
        fingerprint: u64,
        n_slots: usize,
        operations: usize,
    ) -> JitCode {
        let mut entries: Vec<((usize, usize), usize)> =
            entries.into_iter().map(|(k, p)| (k, p as usize)).collect();
        entries.sort_unstable();
        JitCode {
            module: Some(module),
            entries,
            fingerprint,
            n_slots,
            operations,
        }
    }
}

impl Drop for JitCode {
    fn drop(&mut self) {
        if let Some(module) = self.module.take() {
            // Invariant 4: no machine borrows the code any more.
            #[allow(unsafe_code)]
            unsafe {
                module.free_memory();
            }
        }
    }
}

impl Compiled for JitCode {
    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    fn operations(&self) -> usize {
        self.operations
    }

    fn run(&self, range: Range<usize>, m: &mut Machine<'_>) -> Option<Result<(), BlockFailure>> {
        let key = (range.start, range.end);
        let at = self.entries.binary_search_by(|e| e.0.cmp(&key)).ok()?;
        let address = self.entries[at].1;
        if m.slots.len() != self.n_slots {
            return None;
        }
        #[allow(unsafe_code)]
        // Invariant 1 and 2: the address is one of this code's functions, made for these slots.
        let f: Entry = unsafe { std::mem::transmute::<usize, Entry>(address) };
        let mut frame = Frame {
            machine: m as *mut Machine<'_>,
            failure: None,
            _borrow: std::marker::PhantomData,
        };
        #[allow(unsafe_code)]
        // Invariants 1 and 3: the slots' address comes from the machine the frame points to.
        let rc = unsafe {
            let slots = (*frame.machine).slots.as_mut_ptr();
            f(slots, &mut frame as *mut Frame)
        };
        if rc == 0 {
            Some(Ok(()))
        } else {
            Some(Err(frame.failure.take()?))
        }
    }
}

extern "C" fn mp_powi(x: f64, n: i32) -> f64 {
    multipole_run::powi(x, n)
}

extern "C" fn mp_pow(x: f64, y: f64) -> f64 {
    multipole_run::binary(multipole_syntax::ast::BinaryOp::Pow, x, y)
}

/// Table `table`'s value at `x`.
extern "C" fn mp_interp(frame: *mut Frame, table: i32, x: f64) -> f64 {
    #[allow(unsafe_code)]
    // Invariant 3: the frame and its machine outlive the call; the table exists (`check`).
    let prog = unsafe { (*(*frame).machine).prog };
    let (xs, ys) = &prog.tables[usize::try_from(table).unwrap_or(0)];
    builtins::interp(x, xs, ys)
}

/// Solves block `index`; 0 when it converged, else 1 with the failure in the frame.
extern "C" fn mp_block(frame: *mut Frame, index: i32) -> i32 {
    #[allow(unsafe_code)]
    // Invariant 3: the code holds no reference into the machine during the call.
    let frame = unsafe { &mut *frame };
    #[allow(unsafe_code)]
    let m = unsafe { &mut *frame.machine };
    match m.solve_block(usize::try_from(index).unwrap_or(0)) {
        Ok(()) => 0,
        Err(f) => {
            frame.failure = Some(f);
            1
        }
    }
}

/// The address of the machine's slots, read again after a block was solved.
extern "C" fn mp_slots(frame: *mut Frame) -> *mut f64 {
    #[allow(unsafe_code)]
    // Invariant 3.
    unsafe {
        (*(*frame).machine).slots.as_mut_ptr()
    }
}
