//! The FMI 2.0 interface of a generated solver (Co-Simulation and Model Exchange), written from
//! the standard's headers (`fmi2FunctionTypes.h`, `fmi2TypesPlatform.h`): the one module of the
//! crate with `unsafe` code. A generated FMU crate exports the C functions with
//! [`crate::fmi2_export!`], each a call of the function of the same name here.
//!
//! Value references: variable `i` of the model is `i`; the derivative of the program's state
//! `k` is `vars + k` (see [`value_reference_of_derivative`]).
//!
//! Invariants, on which each `unsafe` below relies:
//! 1. A component is a pointer made by [`fmi2Instantiate`] from a `Box<Instance>` and
//!    given back only to [`fmi2FreeInstance`], which frees it once. Every other call turns it
//!    into `&mut Instance` for the length of the call; the standard forbids calls on one
//!    component from two threads at once, so no two references live together. A null
//!    component is refused.
//! 2. An instance's solver is a `Box<Solver>` leaked when the instance is made and taken back
//!    only when it is freed, after its stepper (which borrows it) is dropped: the stepper's
//!    `'static` borrow never outlives it.
//! 3. Arrays come from the importer with their lengths; each is read or written only within
//!    the length given, and a null array with a length above zero is refused.
//! 4. Strings from the importer are read only up to their terminating NUL and only when not
//!    null; strings handed back (the version, the platform) are `'static`.
//! 5. Nothing panics across the C boundary: every function catches unwinding
//!    (`std::panic::catch_unwind`) and returns `fmi2Error` (or a null component) instead.

#![allow(unsafe_code, non_snake_case, clippy::missing_safety_doc)]
// Every `unsafe fn` here takes a component and arrays from the importer: its safety is the
// invariants above.

use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};

use crate::{DynamicOptions, RunError, Solver, Stepper, VarId, VarKind};

/// `fmi2Status`.
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

/// `fmi2Type`.
pub const MODEL_EXCHANGE: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

/// `fmi2ValueReference`.
pub type ValueReference = c_uint;

/// The logger of `fmi2CallbackFunctions`: a C variadic function, called with the message as its
/// own format (`%` doubled), so that importers that format it (with `vsnprintf`) and those
/// that cannot (a Python callback sees only the format) read the same text.
pub type Logger = Option<
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    pub logger: Logger,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub component_environment: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Debug)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

/// A message as a C format string without conversions: `%` doubled, NUL taken out.
fn format_string(message: &str) -> CString {
    CString::new(message.replace('%', "%%").replace('\0', " ")).unwrap_or_default()
}

/// The FMU's GUID: a fingerprint of what its solver holds (the bundle's bytes), so that an
/// FMU whose description and binary were made from different schemes is refused.
pub fn guid(data: &[u8]) -> String {
    use std::hash::Hasher;
    let mut a = fnv::FnvHasher::default();
    a.write(data);
    let mut b = fnv::FnvHasher::with_key(0x9e37_79b9_7f4a_7c15);
    b.write(data);
    let (x, y) = (a.finish(), b.finish());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        x >> 32,
        (x >> 16) & 0xffff,
        x & 0xffff,
        y >> 48,
        y & 0xffff_ffff_ffff
    )
}

/// The value reference of the derivative of the program's state `k` in a model of `vars`
/// variables.
pub fn value_reference_of_derivative(vars: usize, k: usize) -> ValueReference {
    (vars + k) as ValueReference
}

/// Where an instance is in the standard's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    /// Co-Simulation's stepping, or Model Exchange's continuous-time mode.
    Running,
    /// Model Exchange's event mode.
    Event,
    Terminated,
    /// A call failed with `fmi2Error`: only freeing (or resetting) is allowed.
    Failed,
}

/// One instance of the FMU.
pub struct Instance {
    name: CString,
    kind: c_int,
    logger: Logger,
    env: *mut c_void,
    logging: bool,
    /// Leaked for the stepper's borrow (invariant 2); taken back when freed. Changed only
    /// while there is no stepper.
    solver: *mut Solver,
    /// The pristine solver, for `fmi2Reset`.
    original: Solver,
    stepper: Option<Stepper<'static>>,
    /// Inputs given before the stepper is made: applied when it is.
    inputs: Vec<(VarId, f64)>,
    start: f64,
    stop: Option<f64>,
    phase: Phase,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl Instance {
    fn log(&self, status: Status, category: &str, message: &str) {
        if status == OK && !self.logging {
            return;
        }
        let Some(logger) = self.logger else { return };
        let category = CString::new(category).unwrap_or_default();
        let message = format_string(message);
        // SAFETY: the logger is the importer's, given at instantiation with its environment;
        // the strings are NUL-terminated and live across the call; the message is its own
        // format, with no conversion in it.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                message.as_ptr(),
            );
        }
    }

    /// Logs an error and, for a failure of the model, refuses further calls.
    fn error(&mut self, message: &str) -> Status {
        self.log(ERROR, "logStatusError", message);
        ERROR
    }

    fn failed(&mut self, message: &str) -> Status {
        self.phase = Phase::Failed;
        self.error(message)
    }

    fn solver(&self) -> &Solver {
        // SAFETY (invariant 2): leaked until the instance is freed.
        unsafe { &*self.solver }
    }

    /// The solver to change: only while no stepper borrows it.
    fn solver_mut(&mut self) -> &mut Solver {
        self.stepper = None;
        // SAFETY (invariant 2): leaked until the instance is freed, and no stepper borrows it.
        unsafe { &mut *self.solver }
    }

    fn vars(&self) -> usize {
        self.solver().model().vars.len()
    }

    /// The stepper, made from the values set so far when first needed.
    fn stepper(&mut self) -> Result<&mut Stepper<'static>, String> {
        if self.stepper.is_none() {
            // SAFETY (invariant 2): the solver is leaked until the instance is freed, after
            // the stepper; it is not changed while a stepper exists (setting a parameter drops
            // the stepper first).
            let solver: &'static Solver = unsafe { &*self.solver };
            let mut st = solver
                .transient(DynamicOptions::default())
                .map_err(|e| e.to_string())?;
            st.set_time(self.start);
            for (v, x) in &self.inputs {
                st.set_input(*v, *x)?;
            }
            self.stepper = Some(st);
        }
        self.stepper
            .as_mut()
            .ok_or_else(|| "no transient".to_string())
    }

    fn get_real(&mut self, vr: ValueReference) -> Result<f64, String> {
        let vars = self.vars();
        let i = vr as usize;
        if i >= vars {
            let k = i - vars;
            let st = self.stepper()?;
            let n = st.states().len();
            if k >= n {
                return Err(format!("no variable has the value reference {vr}"));
            }
            let mut dy = vec![0.0; n];
            st.derivatives(&mut dy).map_err(|e| e.to_string())?;
            return Ok(dy[k]);
        }
        let var = &self.solver().model().vars[i];
        // Before the run, what is given reads as given.
        if self.phase == Phase::Instantiated
            && let Some(v) = var.value
            && var.definition.is_none()
        {
            return Ok(v);
        }
        let st = self.stepper()?;
        st.value(VarId(i as u32)).map_err(|e| e.to_string())
    }

    fn set_real(&mut self, vr: ValueReference, value: f64) -> Result<(), String> {
        let i = vr as usize;
        if i >= self.vars() {
            return Err(format!(
                "the value reference {vr} is not of a variable that can be set"
            ));
        }
        let var = &self.solver().model().vars[i];
        let (name, kind) = (var.name.clone(), var.kind);
        let is_input = self
            .solver()
            .model()
            .dynamic_process
            .as_ref()
            .is_some_and(|p| p.inputs.iter().any(|s| s.var.index() == i));
        if is_input {
            if !value.is_finite() {
                return Err(format!("`{name}` cannot be set to {value}"));
            }
            if let Some(st) = self.stepper.as_mut() {
                st.set_input(VarId(i as u32), value)?;
            }
            self.inputs.retain(|(v, _)| v.index() != i);
            self.inputs.push((VarId(i as u32), value));
            return Ok(());
        }
        if kind == VarKind::Input && matches!(self.phase, Phase::Running | Phase::Event) {
            return Err(format!(
                "`{name}` has no source to replace: it is a parameter of the run"
            ));
        }
        match self.phase {
            Phase::Instantiated | Phase::Initialization => {
                // A parameter or a start value: the transient is made again from it.
                self.solver_mut().set(&name, value)
            }
            _ => Err(format!(
                "`{name}` is a {} and can be set only before the run starts",
                kind.keyword()
            )),
        }
    }
}

/// Runs `f` on the instance behind `c`, catching panics (invariant 5).
fn with(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Status) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY (invariant 1): `c` was made by `fmi2Instantiate` and not yet freed.
    let inst = unsafe { &mut *(c as *mut Instance) };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(_) => FATAL,
    }
}

/// Checks that `phase` is one of `allowed` for `what`.
fn allowed(inst: &mut Instance, what: &str, allowed: &[Phase]) -> Result<(), Status> {
    if allowed.contains(&inst.phase) {
        return Ok(());
    }
    let why = if inst.phase == Phase::Failed {
        format!("{what} after an error: only fmi2FreeInstance or fmi2Reset may follow")
    } else {
        format!("{what} is not allowed now ({:?})", inst.phase)
    };
    Err(inst.error(&why))
}

/// Reads a C string (invariant 4).
fn text(s: *const c_char) -> String {
    if s.is_null() {
        return String::new();
    }
    // SAFETY (invariant 4): not null, NUL-terminated by the importer.
    unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
}

/// An array of `n` from the importer (invariant 3); `None` when null with `n > 0`.
fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY (invariant 3): the importer gives `n` elements at `p`.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY (invariant 3): the importer gives room for `n` elements at `p`.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

pub fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

pub fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// `functions` is null or points to the importer's callbacks, which live as long as the
/// instance; the strings are null or NUL-terminated.
#[allow(clippy::too_many_arguments)]
pub unsafe fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
    make: fn() -> Result<Solver, String>,
    data: &[u8],
) -> *mut c_void {
    let made = std::panic::catch_unwind(|| {
        // SAFETY: the importer's callbacks, or none.
        let (logger, env) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let name = CString::new(text(instance_name)).unwrap_or_default();
        let early = |message: &str| {
            if let Some(logger) = logger {
                let message = format_string(message);
                // SAFETY: as in `Instance::log`.
                unsafe {
                    logger(
                        env,
                        name.as_ptr(),
                        ERROR,
                        c"logStatusError".as_ptr(),
                        message.as_ptr(),
                    );
                }
            }
            std::ptr::null_mut()
        };
        let expected = guid(data);
        if text(fmu_guid) != expected {
            return early(&format!(
                "the GUID {} is not this FMU's ({expected})",
                text(fmu_guid)
            ));
        }
        if fmu_type != MODEL_EXCHANGE && fmu_type != CO_SIMULATION {
            return early(&format!("unknown FMU type {fmu_type}"));
        }
        let solver = match make() {
            Ok(s) => s,
            Err(e) => return early(&format!("the solver cannot be made: {e}")),
        };
        if solver.model().dynamic_process.is_none() {
            return early("the scheme has no dynamic process");
        }
        let inst = Box::new(Instance {
            name: name.clone(),
            kind: fmu_type,
            logger,
            env,
            logging: logging_on != 0,
            solver: Box::into_raw(Box::new(solver.clone())),
            original: solver,
            stepper: None,
            inputs: Vec::new(),
            start: 0.0,
            stop: None,
            phase: Phase::Instantiated,
        });
        Box::into_raw(inst) as *mut c_void
    });
    made.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is null or a component of [`fmi2Instantiate`] not freed yet.
pub unsafe fn fmi2FreeInstance(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(|| {
        // SAFETY (invariants 1, 2): made by `Box::into_raw`, freed once; the stepper goes
        // before the solver it borrows.
        let mut inst = unsafe { Box::from_raw(c as *mut Instance) };
        inst.stepper = None;
        let solver = inst.solver;
        drop(inst);
        drop(unsafe { Box::from_raw(solver) });
    });
}

pub unsafe fn fmi2SetDebugLogging(c: *mut c_void, logging_on: c_int) -> Status {
    with(c, |inst| {
        inst.logging = logging_on != 0;
        OK
    })
}

pub unsafe fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2SetupExperiment", &[Phase::Instantiated]) {
            return s;
        }
        if !start_time.is_finite() {
            return inst.error(&format!("the start time {start_time} is not a number"));
        }
        inst.start = start_time;
        inst.stop = (stop_time_defined != 0).then_some(stop_time);
        OK
    })
}

pub unsafe fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2EnterInitializationMode", &[Phase::Instantiated]) {
            return s;
        }
        inst.phase = Phase::Initialization;
        OK
    })
}

pub unsafe fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2ExitInitializationMode", &[Phase::Initialization]) {
            return s;
        }
        if let Err(e) = inst.stepper() {
            return inst.failed(&format!("the initial state cannot be found: {e}"));
        }
        inst.phase = if inst.kind == MODEL_EXCHANGE {
            Phase::Event
        } else {
            Phase::Running
        };
        OK
    })
}

pub unsafe fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(
            inst,
            "fmi2Terminate",
            &[Phase::Running, Phase::Event, Phase::Initialization],
        ) {
            return s;
        }
        inst.phase = Phase::Terminated;
        OK
    })
}

pub unsafe fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, |inst| {
        let original = inst.original.clone();
        *inst.solver_mut() = original;
        inst.inputs.clear();
        inst.start = 0.0;
        inst.stop = None;
        inst.phase = Phase::Instantiated;
        OK
    })
}

const SETTABLE: &[Phase] = &[
    Phase::Instantiated,
    Phase::Initialization,
    Phase::Running,
    Phase::Event,
];

/// # Safety
/// `vr` and `value` hold `nvr` elements (or are null with `nvr` 0).
pub unsafe fn fmi2GetReal(
    c: *mut c_void,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut f64,
) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(
            inst,
            "fmi2GetReal",
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::Running,
                Phase::Event,
                Phase::Terminated,
            ],
        ) {
            return s;
        }
        let (Some(vr), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
            return inst.error("fmi2GetReal: a null array");
        };
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            match inst.get_real(*r) {
                Ok(x) => *o = x,
                Err(e) if e.contains("no variable has") => return inst.error(&e),
                Err(e) => return inst.failed(&e),
            }
        }
        OK
    })
}

/// # Safety
/// `vr` and `value` hold `nvr` elements (or are null with `nvr` 0).
pub unsafe fn fmi2SetReal(
    c: *mut c_void,
    vr: *const ValueReference,
    nvr: usize,
    value: *const f64,
) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2SetReal", SETTABLE) {
            return s;
        }
        let (Some(vr), Some(vals)) = (slice(vr, nvr), slice(value, nvr)) else {
            return inst.error("fmi2SetReal: a null array");
        };
        for (r, x) in vr.iter().zip(vals) {
            if let Err(e) = inst.set_real(*r, *x) {
                return inst.error(&e);
            }
        }
        OK
    })
}

/// The model has no integer, boolean or string variables: any reference is an error, none
/// is fine.
pub unsafe fn no_such_variables(c: *mut c_void, nvr: usize, what: &str) -> Status {
    with(c, |inst| {
        if inst.phase == Phase::Failed {
            return inst.error(&format!("{what} after an error"));
        }
        if nvr == 0 {
            OK
        } else {
            inst.error(&format!("{what}: the model has no such variable"))
        }
    })
}

/// What this FMU cannot do (FMU states, directional derivatives, input derivatives): said in
/// its description, and refused with a message if asked.
pub unsafe fn unsupported(c: *mut c_void, what: &str) -> Status {
    with(c, |inst| {
        inst.error(&format!("{what} is not supported by this FMU"))
    })
}

pub unsafe fn fmi2DoStep(
    c: *mut c_void,
    current: f64,
    step: f64,
    _no_set_state_prior: c_int,
) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2DoStep", &[Phase::Running]) {
            return s;
        }
        if inst.kind != CO_SIMULATION {
            return inst.error("fmi2DoStep on a Model Exchange instance");
        }
        let st = match inst.stepper() {
            Ok(st) => st,
            Err(e) => return inst.failed(&e),
        };
        let now = st.time();
        if (current - now).abs() > 1e-9 * now.abs().max(step.abs()).max(1e-300) {
            let msg = format!("fmi2DoStep from t = {current} s, but the FMU is at t = {now} s");
            return inst.error(&msg);
        }
        match st.advance(step) {
            Ok(()) => OK,
            Err(e) => {
                let msg = format!("the step from t = {current} s failed: {e}");
                inst.failed(&msg)
            }
        }
    })
}

pub unsafe fn fmi2CancelStep(c: *mut c_void) -> Status {
    with(c, |inst| {
        inst.error("fmi2CancelStep: the FMU's steps are not asynchronous")
    })
}

/// `fmi2GetStatus` and its kinds: the steps are synchronous, so nothing is pending.
pub unsafe fn fmi2GetStatus(c: *mut c_void, _kind: c_int, value: *mut Status) -> Status {
    with(c, |inst| {
        if value.is_null() {
            return inst.error("fmi2GetStatus: a null pointer");
        }
        // SAFETY (invariant 3): one element.
        unsafe { *value = OK };
        OK
    })
}

/// `fmi2GetRealStatus`: the last successful time (`fmi2LastSuccessfulTime`, kind 2).
pub unsafe fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Status {
    with(c, |inst| {
        if value.is_null() || kind != 2 {
            return inst.error("fmi2GetRealStatus: only fmi2LastSuccessfulTime is known");
        }
        let t = inst.stepper.as_ref().map_or(inst.start, Stepper::time);
        // SAFETY (invariant 3): one element.
        unsafe { *value = t };
        OK
    })
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (kind 3) is never set.
pub unsafe fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Status {
    with(c, |inst| {
        if value.is_null() || kind != 3 {
            return inst.error("fmi2GetBooleanStatus: only fmi2Terminated is known");
        }
        // SAFETY (invariant 3): one element.
        unsafe { *value = 0 };
        OK
    })
}

// Model Exchange.

pub unsafe fn fmi2EnterEventMode(c: *mut c_void) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2EnterEventMode", &[Phase::Running, Phase::Event]) {
            return s;
        }
        inst.phase = Phase::Event;
        OK
    })
}

/// # Safety
/// `info` is null or points to an `fmi2EventInfo`.
pub unsafe fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2NewDiscreteStates", &[Phase::Event]) {
            return s;
        }
        // SAFETY (invariant 3): one element, or null.
        let Some(info) = (unsafe { info.as_mut() }) else {
            return inst.error("fmi2NewDiscreteStates: a null pointer");
        };
        let st = match inst.stepper() {
            Ok(st) => st,
            Err(e) => return inst.failed(&e),
        };
        match st.update_discrete() {
            Ok(moved) => {
                info.new_discrete_states_needed = 0;
                info.terminate_simulation = 0;
                info.nominals_of_continuous_states_changed = 0;
                info.values_of_continuous_states_changed = c_int::from(moved);
                info.next_event_time_defined = 0;
                info.next_event_time = 0.0;
                OK
            }
            Err(e) => inst.failed(&e.to_string()),
        }
    })
}

pub unsafe fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2EnterContinuousTimeMode", &[Phase::Event]) {
            return s;
        }
        inst.phase = Phase::Running;
        OK
    })
}

/// # Safety
/// `enter_event_mode` and `terminate` are null or point to an `fmi2Boolean` each.
pub unsafe fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set_state_prior: c_int,
    enter_event_mode: *mut c_int,
    terminate: *mut c_int,
) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2CompletedIntegratorStep", &[Phase::Running]) {
            return s;
        }
        let st = match inst.stepper() {
            Ok(st) => st,
            Err(e) => return inst.failed(&e),
        };
        let due = match st.discrete_change_due() {
            Ok(d) => d,
            Err(e) => return inst.failed(&e.to_string()),
        };
        // SAFETY (invariant 3): one element each, or null.
        unsafe {
            if let Some(e) = enter_event_mode.as_mut() {
                *e = c_int::from(due);
            }
            if let Some(t) = terminate.as_mut() {
                *t = 0;
            }
        }
        OK
    })
}

pub unsafe fn fmi2SetTime(c: *mut c_void, time: f64) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(inst, "fmi2SetTime", &[Phase::Running, Phase::Event]) {
            return s;
        }
        match inst.stepper() {
            Ok(st) => {
                st.set_time(time);
                OK
            }
            Err(e) => inst.failed(&e),
        }
    })
}

/// # Safety
/// `x` holds `nx` elements.
pub unsafe fn fmi2SetContinuousStates(c: *mut c_void, x: *const f64, nx: usize) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(
            inst,
            "fmi2SetContinuousStates",
            &[Phase::Running, Phase::Event],
        ) {
            return s;
        }
        let Some(x) = slice(x, nx) else {
            return inst.error("fmi2SetContinuousStates: a null array");
        };
        let result = inst.stepper().and_then(|st| st.set_states(x));
        match result {
            Ok(()) => OK,
            Err(e) => inst.error(&e),
        }
    })
}

/// What a Model Exchange call that reads the states or derivatives does with its array.
fn states_out(
    c: *mut c_void,
    what: &str,
    out: *mut f64,
    n: usize,
    fill: impl FnOnce(&mut Stepper<'static>, &mut [f64]) -> Result<(), RunError>,
) -> Status {
    values_out(c, what, out, n, |st| st.states().len(), fill)
}

/// As [`states_out`], for `len(stepper)` values.
fn values_out(
    c: *mut c_void,
    what: &str,
    out: *mut f64,
    n: usize,
    len: impl FnOnce(&Stepper<'static>) -> usize,
    fill: impl FnOnce(&mut Stepper<'static>, &mut [f64]) -> Result<(), RunError>,
) -> Status {
    with(c, |inst| {
        if let Err(s) = allowed(
            inst,
            what,
            &[
                Phase::Initialization,
                Phase::Running,
                Phase::Event,
                Phase::Terminated,
            ],
        ) {
            return s;
        }
        let Some(out) = slice_mut(out, n) else {
            return inst.error(&format!("{what}: a null array"));
        };
        let st = match inst.stepper() {
            Ok(st) => st,
            Err(e) => return inst.failed(&e),
        };
        let len = len(st);
        if out.len() != len {
            let msg = format!("{what}: {} values asked, the model has {len}", out.len());
            return inst.error(&msg);
        }
        match fill(st, out) {
            Ok(()) => OK,
            Err(e) => inst.failed(&e.to_string()),
        }
    })
}

/// # Safety
/// `dx` has room for `nx` elements.
pub unsafe fn fmi2GetDerivatives(c: *mut c_void, dx: *mut f64, nx: usize) -> Status {
    states_out(c, "fmi2GetDerivatives", dx, nx, |st, out| {
        st.derivatives(out)
    })
}

/// # Safety
/// `x` has room for `nx` elements.
pub unsafe fn fmi2GetContinuousStates(c: *mut c_void, x: *mut f64, nx: usize) -> Status {
    states_out(c, "fmi2GetContinuousStates", x, nx, |st, out| {
        out.copy_from_slice(st.states());
        Ok(())
    })
}

/// # Safety
/// `x` has room for `nx` elements.
pub unsafe fn fmi2GetNominalsOfContinuousStates(c: *mut c_void, x: *mut f64, nx: usize) -> Status {
    states_out(c, "fmi2GetNominalsOfContinuousStates", x, nx, |st, out| {
        out.copy_from_slice(st.nominals());
        Ok(())
    })
}

/// The event indicators: one per mode (its watched condition's zero crossing), two per stop
/// (the distances to its bounds); see [`Stepper::event_indicators`].
///
/// # Safety
/// `z` has room for `ni` elements.
pub unsafe fn fmi2GetEventIndicators(c: *mut c_void, z: *mut f64, ni: usize) -> Status {
    if ni == 0 {
        return with(c, |_| OK);
    }
    values_out(
        c,
        "fmi2GetEventIndicators",
        z,
        ni,
        Stepper::event_indicator_count,
        |st, out| st.event_indicators(out),
    )
}

/// Exports the FMI 2.0 functions from a generated FMU crate (a `cdylib`): `make` makes the
/// scheme's solver, `data` is what it holds (the bundle's bytes, whose fingerprint is the
/// GUID).
#[macro_export]
macro_rules! fmi2_export {
    ($make:path, $data:path) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use std::ffi::{c_char, c_int, c_void};
            use $crate::fmi2::{self as f, CallbackFunctions, EventInfo, Status, ValueReference};

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                f::fmi2GetTypesPlatform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                f::fmi2GetVersion()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: *mut c_void,
                on: c_int,
                _n: usize,
                _categories: *const *const c_char,
            ) -> Status {
                unsafe { f::fmi2SetDebugLogging(c, on) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: *const c_char,
                kind: c_int,
                guid: *const c_char,
                resources: *const c_char,
                functions: *const CallbackFunctions,
                visible: c_int,
                logging: c_int,
            ) -> *mut c_void {
                unsafe {
                    f::fmi2Instantiate(
                        name, kind, guid, resources, functions, visible, logging, $make, $data,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
                unsafe { f::fmi2FreeInstance(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: *mut c_void,
                tol_defined: c_int,
                tol: f64,
                start: f64,
                stop_defined: c_int,
                stop: f64,
            ) -> Status {
                unsafe { f::fmi2SetupExperiment(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
                unsafe { f::fmi2EnterInitializationMode(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
                unsafe { f::fmi2ExitInitializationMode(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
                unsafe { f::fmi2Terminate(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
                unsafe { f::fmi2Reset(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: *mut c_void,
                vr: *const ValueReference,
                n: usize,
                v: *mut f64,
            ) -> Status {
                unsafe { f::fmi2GetReal(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: *mut c_void,
                vr: *const ValueReference,
                n: usize,
                v: *const f64,
            ) -> Status {
                unsafe { f::fmi2SetReal(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: *mut c_void,
                _vr: *const ValueReference,
                n: usize,
                _v: *mut c_int,
            ) -> Status {
                unsafe { f::no_such_variables(c, n, "fmi2GetInteger") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: *mut c_void,
                _vr: *const ValueReference,
                n: usize,
                _v: *mut c_int,
            ) -> Status {
                unsafe { f::no_such_variables(c, n, "fmi2GetBoolean") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: *mut c_void,
                _vr: *const ValueReference,
                n: usize,
                _v: *mut *const c_char,
            ) -> Status {
                unsafe { f::no_such_variables(c, n, "fmi2GetString") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: *mut c_void,
                _vr: *const ValueReference,
                n: usize,
                _v: *const c_int,
            ) -> Status {
                unsafe { f::no_such_variables(c, n, "fmi2SetInteger") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: *mut c_void,
                _vr: *const ValueReference,
                n: usize,
                _v: *const c_int,
            ) -> Status {
                unsafe { f::no_such_variables(c, n, "fmi2SetBoolean") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: *mut c_void,
                _vr: *const ValueReference,
                n: usize,
                _v: *const *const c_char,
            ) -> Status {
                unsafe { f::no_such_variables(c, n, "fmi2SetString") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: *mut c_void,
                _s: *mut *mut c_void,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2GetFMUstate") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, _s: *mut c_void) -> Status {
                unsafe { f::unsupported(c, "fmi2SetFMUstate") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: *mut c_void,
                _s: *mut *mut c_void,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2FreeFMUstate") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: *mut c_void,
                _s: *mut c_void,
                _n: *mut usize,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2SerializedFMUstateSize") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: *mut c_void,
                _s: *mut c_void,
                _b: *mut c_char,
                _n: usize,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2SerializeFMUstate") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: *mut c_void,
                _b: *const c_char,
                _n: usize,
                _s: *mut *mut c_void,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2DeSerializeFMUstate") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: *mut c_void,
                _u: *const ValueReference,
                _nu: usize,
                _z: *const ValueReference,
                _nz: usize,
                _dv: *const f64,
                _dz: *mut f64,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2GetDirectionalDerivative") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: *mut c_void,
                _vr: *const ValueReference,
                _n: usize,
                _order: *const c_int,
                _v: *const f64,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2SetRealInputDerivatives") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: *mut c_void,
                _vr: *const ValueReference,
                _n: usize,
                _order: *const c_int,
                _v: *mut f64,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2GetRealOutputDerivatives") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: *mut c_void,
                t: f64,
                h: f64,
                no_prior: c_int,
            ) -> Status {
                unsafe { f::fmi2DoStep(c, t, h, no_prior) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
                unsafe { f::fmi2CancelStep(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut Status,
            ) -> Status {
                unsafe { f::fmi2GetStatus(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut f64,
            ) -> Status {
                unsafe { f::fmi2GetRealStatus(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: *mut c_void,
                _k: c_int,
                _v: *mut c_int,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2GetIntegerStatus") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut c_int,
            ) -> Status {
                unsafe { f::fmi2GetBooleanStatus(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: *mut c_void,
                _k: c_int,
                _v: *mut *const c_char,
            ) -> Status {
                unsafe { f::unsupported(c, "fmi2GetStringStatus") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Status {
                unsafe { f::fmi2EnterEventMode(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: *mut c_void,
                info: *mut EventInfo,
            ) -> Status {
                unsafe { f::fmi2NewDiscreteStates(c, info) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Status {
                unsafe { f::fmi2EnterContinuousTimeMode(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: *mut c_void,
                no_prior: c_int,
                enter: *mut c_int,
                terminate: *mut c_int,
            ) -> Status {
                unsafe { f::fmi2CompletedIntegratorStep(c, no_prior, enter, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, t: f64) -> Status {
                unsafe { f::fmi2SetTime(c, t) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: *mut c_void,
                x: *const f64,
                n: usize,
            ) -> Status {
                unsafe { f::fmi2SetContinuousStates(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: *mut c_void,
                dx: *mut f64,
                n: usize,
            ) -> Status {
                unsafe { f::fmi2GetDerivatives(c, dx, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: *mut c_void,
                z: *mut f64,
                n: usize,
            ) -> Status {
                unsafe { f::fmi2GetEventIndicators(c, z, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: *mut c_void,
                x: *mut f64,
                n: usize,
            ) -> Status {
                unsafe { f::fmi2GetContinuousStates(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: *mut c_void,
                x: *mut f64,
                n: usize,
            ) -> Status {
                unsafe { f::fmi2GetNominalsOfContinuousStates(c, x, n) }
            }
        }
    };
}
