//! The dynamic Process manager: the clock, the states in a vector, their derivatives from the
//! plan, inputs from sources, hard stops and discrete switches, integrated by RK4.

use std::path::Path;

use multipole_model::process::{InitMode, Method, RecordRate, Source};
use multipole_model::{Expr, FlatModel, VarId, eval};
use multipole_plan::{Goal, Plan, PlanOptions, PlanProcess, synthesize};
use multipole_solve::{
    LoopMethod, LoopSettings, LoopSystem, LoopWork, OdeSystem, Recorder, Rk4, Signal, Stop,
    solve_loop,
};

use crate::error::{At, RunError};
use crate::machine::Machine;
use crate::program::{Program, compile};
use crate::{RunSummary, columns, first_not_finite, header, initial_values, loop_error};

/// A model source as a signal of the numerical kernels.
pub(crate) fn signal(s: &Source) -> Signal {
    match s.clone() {
        Source::Const { value } => Signal::Const { value },
        Source::Step {
            before,
            after,
            at,
            rise,
        } => Signal::Step {
            before,
            after,
            at,
            rise,
        },
        Source::Ramp { offset, slope, at } => Signal::Ramp { offset, slope, at },
        Source::Pulse {
            base,
            height,
            at,
            rise,
            hold,
            fall,
        } => Signal::Pulse {
            base,
            height,
            at,
            rise,
            hold,
            fall,
        },
        Source::Sine {
            offset,
            amplitude,
            freq,
            phase,
        } => Signal::Sine {
            offset,
            amplitude,
            freq,
            phase,
        },
        Source::Table { t, y } => Signal::Table { t, y },
    }
}

/// What the command line may change of a dynamic process.
#[derive(Clone, Debug, Default)]
pub struct DynamicOptions {
    pub method: Option<Method>,
    pub step: Option<f64>,
    pub until: Option<f64>,
    /// Where the run reports how far it is, as the bits of an `f64` fraction in [0, 1], for a
    /// progress bar drawn by the caller.
    pub progress: Option<crate::Progress>,
    /// Generated code for the plan's steps (see [`crate::Native`]).
    pub native: Option<crate::Native>,
    /// Relative and absolute tolerances of the adaptive methods (`bdf`, `dopri5`), instead of
    /// 1e-9 and 1e-12.
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
}

/// The states, derivatives, inputs, stops and switches of a transient over a machine.
struct Transient<'p> {
    m: Machine<'p>,
    plan: &'p Plan,
    states: Vec<u32>,
    inputs: Vec<(u32, Signal)>,
    failure: Option<RunError>,
}

impl OdeSystem for Transient<'_> {
    fn dim(&self) -> usize {
        self.states.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        for (slot, s) in &self.inputs {
            self.m.slots[*slot as usize] = s.value(t);
        }
        for (slot, v) in self.states.iter().zip(y) {
            self.m.slots[*slot as usize] = *v;
        }
        if let Err(f) = self.m.run_with_derivatives() {
            if self.failure.is_none() {
                self.failure = Some(loop_error(self.plan, self.m.prog, f, At::Time(t)));
            }
            dy.fill(f64::NAN);
            return;
        }
        for (d, (_, slot)) in dy.iter_mut().zip(&self.m.prog.derivatives) {
            *d = self.m.slots[*slot as usize];
        }
        // The computed variables are scanned (for the first one not finite, to name it) only
        // when a derivative is not finite; record rows scan them all.
        if self.failure.is_none() && dy.iter().any(|d| !d.is_finite()) {
            // What only the records read is computed too, so that the scan sees this state.
            let _ = self.m.run_extra();
            self.failure = first_not_finite(self.plan, self.m.prog, &self.m.slots, &At::Time(t));
        }
    }
}

/// Solves der = 0 for the states, by Newton from the given values.
struct Equilibrium<'a, 'p>(&'a mut Transient<'p>);

impl LoopSystem for Equilibrium<'_, '_> {
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        self.0.rhs(0.0, x, r);
    }

    /// The residuals are derivatives, not the states' units.
    fn is_update(&self, _i: usize) -> bool {
        false
    }
}

/// Runs the dynamic process of `model` with its plan, writing `csv`: time, then the recorded
/// variables, at the recording rate (by default 1,000 rows over the run).
pub fn run_dynamic(
    model: &FlatModel,
    plan: &Plan,
    csv: &Path,
    opts: &DynamicOptions,
) -> Result<RunSummary, RunError> {
    let Some(process) = &model.dynamic_process else {
        return Err(RunError::Setup(format!(
            "`{}` has no dynamic process",
            model.name
        )));
    };
    let method = opts.method.unwrap_or(process.method);
    for (name, tol) in [("rtol", opts.rtol), ("atol", opts.atol)] {
        if let Some(t) = tol
            && !(t.is_finite() && t > 0.0)
        {
            return Err(RunError::Setup(format!(
                "{name} must be a positive number, not {t}"
            )));
        }
    }
    let until = opts.until.unwrap_or(process.until);
    let h = opts.step.or(process.step).unwrap_or(until / 10_000.0);
    let steps = (until / h).round().max(1.0) as u64;
    let prog = compile(model, plan);
    let values = initial_values(model);
    let states: Vec<u32> = prog.derivatives.iter().map(|d| d.0).collect();
    let inputs: Vec<(u32, Signal)> = process
        .inputs
        .iter()
        .map(|i| (prog.rep[i.var.index()], signal(&i.source)))
        .collect();
    let stops = stops(model, &prog, &states, &values);
    if opts.native.is_some() && opts.native.map(|n| n.fingerprint) != Some(prog.fingerprint()) {
        return Err(RunError::Setup(
            "the generated code was made from another plan: generate it again".to_string(),
        ));
    }
    let mut sys = Transient {
        m: Machine::new(&prog, &values).with_native(opts.native),
        plan,
        states: states.clone(),
        inputs,
        failure: None,
    };
    let mut y: Vec<f64> = states.iter().map(|s| values[*s as usize]).collect();
    match process.init {
        InitMode::Given => {}
        InitMode::Equilibrium => {
            let settings = LoopSettings {
                method: LoopMethod::Newton,
                max_iter: 200,
                ..LoopSettings::default()
            };
            let mut w = LoopWork::default();
            let solved = solve_loop(&mut Equilibrium(&mut sys), &mut y, &settings, &mut w);
            if let Err(e) = solved {
                // What was not a number: the first computed variable, or else the derivative.
                let why = match (sys.failure.take(), &e) {
                    (Some(RunError::NotFinite { var, value, .. }), _) => {
                        format!("; `{var}` is {value} there")
                    }
                    (Some(other), _) => format!("; {other}"),
                    (None, multipole_solve::LoopError::NotFinite { r, .. }) => r
                        .iter()
                        .position(|v| !v.is_finite())
                        .map(|i| {
                            format!("; `der {}` is {} there", plan.name(VarId(states[i])), r[i])
                        })
                        .unwrap_or_default(),
                    (None, _) => String::new(),
                };
                return Err(RunError::Setup(format!(
                    "no equilibrium (der = 0) found {}: {e}{why}",
                    At::Init
                )));
            }
        }
        InitMode::Steady => {
            // The transient's plan at the written initial state gives every variable a value
            // near the steady state: the steady plan's tears start from those.
            let mut dy0 = vec![0.0; y.len()];
            sys.rhs(0.0, &y, &mut dy0);
            let _ = sys.m.run_extra();
            sys.failure = None;
            let seed: Vec<f64> = (0..model.vars.len())
                .map(|v| sys.m.slots[prog.rep[v] as usize])
                .collect();
            y = steady_states(model, &states, &seed)?;
        }
    }
    multipole_solve::apply_stops(&stops, &mut y);
    let modes = modes(model, &prog);

    let recs = columns(&process.records, &process.plots, &[]);
    let keep = !process.plots.is_empty();
    let mut data: Vec<Vec<f64>> = Vec::new();
    let mut head = vec!["time [s]".to_string()];
    head.extend(recs.iter().map(|v| header(model, *v)));
    let io = |e| RunError::Io {
        path: csv.display().to_string(),
        source: e,
    };
    let mut rec = Recorder::create(csv, &head).map_err(io)?;
    let every = record_every(process.records.iter().filter_map(|r| r.rate), h, steps);
    let mut row = vec![0.0; head.len()];
    // Evaluates the plan at (t, y) and writes a row; an error ends the run.
    let mut write = |sys: &mut Transient<'_>,
                     t: f64,
                     y: &[f64],
                     dy: &mut [f64],
                     rec: &mut Recorder<std::fs::File>| {
        sys.rhs(t, y, dy);
        if let Some(e) = sys.failure.take() {
            return Err(e);
        }
        let at = At::Time(t);
        sys.m
            .run_extra()
            .map_err(|f| loop_error(sys.plan, sys.m.prog, f, at.clone()))?;
        if let Some(e) = first_not_finite(plan, &prog, &sys.m.slots, &at) {
            return Err(e);
        }
        if let Some(i) = dy.iter().position(|d| !d.is_finite()) {
            return Err(RunError::NotFinite {
                var: format!("der {}", plan.name(VarId(states[i]))),
                value: dy[i],
                at,
            });
        }
        row[0] = t;
        for (slot, v) in row[1..].iter_mut().zip(&recs) {
            *slot = sys.m.slots[prog.rep[v.index()] as usize];
        }
        if keep {
            data.push(row.clone());
        }
        rec.row(&row).map_err(io)
    };
    let mut dy = vec![0.0; y.len()];
    if method == Method::Bdf || method == Method::Dopri5 {
        let times: Vec<f64> = (0..=steps / every)
            .map(|k| ((k * every) as f64 * h).min(until))
            .chain((!steps.is_multiple_of(every)).then_some(until))
            .collect();
        let mut checkpoints: Vec<f64> = sys
            .inputs
            .iter()
            .flat_map(|(_, s)| s.breakpoints())
            .filter(|&c| c > 0.0 && c < until)
            .collect();
        checkpoints.sort_by(f64::total_cmp);
        let defaults = multipole_solve::BdfSettings::default();
        let settings = multipole_solve::BdfSettings {
            h0: opts.step.or(process.step).unwrap_or(1e-6).min(until),
            checkpoints,
            // Never across more than one recorded row (a switch of a mode is seen at the end
            // of a step: a long step over a straight stretch would overshoot it), nor a
            // twentieth of a sine input's period.
            max_step: sys
                .inputs
                .iter()
                .map(|(_, s)| s.max_step())
                .fold(every as f64 * h, f64::min),
            explicit: method == Method::Dopri5,
            rtol: opts.rtol.or(process.rtol).unwrap_or(defaults.rtol),
            atol: opts.atol.or(process.atol).unwrap_or(defaults.atol),
        };
        let mut failure = None;
        let pattern = prog.state_pattern();
        let mut scratch = vec![0.0; y.len()];
        let result = multipole_solve::bdf(
            &mut sys,
            &stops,
            &y,
            0.0,
            until,
            &times,
            &settings,
            Some(&pattern),
            |sys, t, y| match write(sys, t, y, &mut dy, &mut rec) {
                Ok(()) => {
                    crate::report(&opts.progress, t / until);
                    true
                }
                Err(e) => {
                    failure = Some(e);
                    false
                }
            },
            |sys, t, y| {
                if modes.is_empty() {
                    return false;
                }
                sys.rhs(t, y, &mut scratch);
                switch_modes(&modes, &mut sys.m.slots)
            },
        );
        rec.finish().map_err(io)?;
        if let Some(e) = failure.or_else(|| sys.failure.take()) {
            return Err(e);
        }
        if let Err(e) = result {
            let name = if method == Method::Bdf {
                "the BDF method"
            } else {
                "the adaptive explicit method (dopri5)"
            };
            return Err(RunError::Setup(format!("{name} failed: {e}")));
        }
        let iterations = sys.m.iteration_counts();
        let plots = dynamic_plots(model, &process.plots, &recs, &data, csv)?;
        return Ok(RunSummary {
            rows: rec.rows(),
            iterations,
            plots,
        });
    }
    let mut rk = Rk4::new(y.len());
    for k in 0..=steps {
        let t = k as f64 * h;
        if k % every == 0 || k == steps {
            crate::report(&opts.progress, k as f64 / steps as f64);
            if let Err(e) = write(&mut sys, t, &y, &mut dy, &mut rec) {
                rec.finish().map_err(io)?;
                return Err(e);
            }
        } else if !modes.is_empty() {
            // The switches read the algebraic values at the current state.
            sys.rhs(t, &y, &mut dy);
        }
        if let Some(e) = sys.failure.take() {
            rec.finish().map_err(io)?;
            return Err(e);
        }
        if k == steps {
            break;
        }
        switch_modes(&modes, &mut sys.m.slots);
        rk.step(&mut sys, &stops, t, &mut y, h);
        // A failure inside the step (a loop that did not converge) is the cause of any NaN.
        if let Some(e) = sys.failure.take() {
            rec.finish().map_err(io)?;
            return Err(e);
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            rec.finish().map_err(io)?;
            return Err(RunError::NotFinite {
                var: plan.name(VarId(states[i])).to_string(),
                value: y[i],
                at: At::Time(t + h),
            });
        }
    }
    rec.finish().map_err(io)?;
    let iterations = sys.m.iteration_counts();
    let plots = dynamic_plots(model, &process.plots, &recs, &data, csv)?;
    Ok(RunSummary {
        rows: rec.rows(),
        iterations,
        plots,
    })
}

fn dynamic_plots(
    model: &FlatModel,
    plots: &[multipole_model::process::Plot],
    recs: &[VarId],
    data: &[Vec<f64>],
    csv: &Path,
) -> Result<Vec<std::path::PathBuf>, RunError> {
    let mut columns: Vec<Option<VarId>> = vec![None];
    columns.extend(recs.iter().map(|v| Some(*v)));
    let figs = crate::figures(model, plots, &columns, &[], data);
    crate::write_figures(csv, "dynamic", &figs)
}

/// Every how many steps a row is written.
fn record_every(mut rates: impl Iterator<Item = RecordRate>, h: f64, steps: u64) -> u64 {
    match rates.next() {
        Some(RecordRate::Each(n)) => u64::from(n).max(1),
        Some(RecordRate::Every(dt)) => ((dt / h).round() as u64).max(1),
        None => (steps / 1000).max(1),
    }
}

/// The stops of the states with limits; their bounds use only parameters.
fn stops(model: &FlatModel, prog: &Program, states: &[u32], values: &[f64]) -> Vec<Stop> {
    let value = |e: &Expr| eval(e, &|v| values[v.index()], &[]);
    model
        .states
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let (lo, hi) = s.limit.as_ref()?;
            let rate = match &s.der {
                Expr::Var(v) => states.iter().position(|st| *st == prog.rep[v.index()]),
                _ => None,
            };
            Some(Stop {
                state: i,
                lo: value(lo),
                hi: value(hi),
                rate,
            })
        })
        .collect()
}

/// Mode slots with their conditions over representative slots.
fn modes(model: &FlatModel, prog: &Program) -> Vec<(u32, Expr, Expr)> {
    let rep = |e: &Expr| {
        let mut e = e.clone();
        e.map_vars(&|v| VarId(prog.rep[v.index()]));
        e
    };
    model
        .modes
        .iter()
        .map(|m| (prog.rep[m.var.index()], rep(&m.on), rep(&m.off)))
        .collect()
}

/// Turns the switches whose condition holds; returns whether any changed.
fn switch_modes(modes: &[(u32, Expr, Expr)], slots: &mut [f64]) -> bool {
    let mut changed = false;
    for (slot, on, off) in modes {
        let value = |e: &Expr| eval(e, &|v| slots[v.index()], &[]);
        let now = slots[*slot as usize];
        let next = if now == 0.0 && value(on) != 0.0 {
            1.0
        } else if now != 0.0 && value(off) != 0.0 {
            0.0
        } else {
            now
        };
        changed |= next != now;
        slots[*slot as usize] = next;
    }
    changed
}

/// The steady state of the same scheme (its static solution, everything computed), for
/// `init steady`.
fn steady_states(model: &FlatModel, states: &[u32], seed: &[f64]) -> Result<Vec<f64>, RunError> {
    let (plan, diags) = synthesize(
        model,
        &PlanOptions {
            process: PlanProcess::Static,
            goal: Goal::All,
        },
    );
    let Some(plan) = plan else {
        let why: Vec<String> = diags.iter().map(|d| d.message.clone()).collect();
        return Err(RunError::Setup(format!(
            "no steady state can be planned for `init steady`: {}",
            why.join("; ")
        )));
    };
    let prog = compile(model, &plan);
    let mut m = Machine::new(&prog, &initial_values(model));
    m.seed_guesses(seed);
    if let Some(p) = &model.dynamic_process {
        for i in &p.inputs {
            m.slots[prog.rep[i.var.index()] as usize] = signal(&i.source).value(0.0);
        }
    }
    m.run_main()
        .map_err(|f| loop_error(&plan, &prog, f, At::Init))?;
    Ok(states
        .iter()
        .map(|s| m.slots[prog.rep[*s as usize] as usize])
        .collect())
}
