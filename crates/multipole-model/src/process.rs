//! The processes of a scheme as the model keeps them: resolved to variables, values evaluated.
//! Running them is the run crate's work.

use serde::{Deserialize, Serialize};

use multipole_syntax::Span;

use crate::flat::VarId;

/// How an algebraic loop is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LoopMethod {
    /// Relaxed fixed-point iteration (the paper's method).
    Fixed,
    /// Newton on the tear variables.
    Newton,
}

/// The settings of `iterate`, with the defaults of the authors' process managers where they fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterSettings {
    pub max_iter: u32,
    pub adjust: f64,
    pub abs_tol: f64,
    pub rel_tol: f64,
    pub method: LoopMethod,
}

impl Default for IterSettings {
    fn default() -> IterSettings {
        IterSettings {
            max_iter: 100,
            adjust: 0.8,
            abs_tol: 1e-9,
            rel_tol: 1e-9,
            method: LoopMethod::Newton,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    pub var: VarId,
    pub values: Vec<f64>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RecordRate {
    /// Every `dt` of simulated time.
    Every(f64),
    /// Every n-th step.
    Each(u32),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub vars: Vec<VarId>,
    pub rate: Option<RecordRate>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlotAxis {
    Time,
    Var(VarId),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plot {
    pub title: String,
    pub ys: Vec<VarId>,
    pub x: PlotAxis,
    pub span: Span,
}

/// A signal source driving an input or parameter over time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Source {
    /// `value` at all times.
    Const { value: f64 },
    /// From `before` to `after`, starting at `at`, ramped over `rise` (0: a jump).
    Step {
        before: f64,
        after: f64,
        at: f64,
        rise: f64,
    },
    /// `offset` until `at`, then rising with `slope`.
    Ramp { offset: f64, slope: f64, at: f64 },
    /// A trapezoid: `base`, rising by `height` from `at` over `rise`, held for `hold`, falling over
    /// `fall`.
    Pulse {
        base: f64,
        height: f64,
        at: f64,
        rise: f64,
        hold: f64,
        fall: f64,
    },
    /// `offset + amplitude * sin(2 pi freq t + phase)`, phase in degrees.
    Sine {
        offset: f64,
        amplitude: f64,
        freq: f64,
        phase: f64,
    },
    /// Piecewise-linear through the points `(t[i], y[i])`, constant beyond the ends.
    Table { t: Vec<f64>, y: Vec<f64> },
}

/// A source's parameters, with the defaults of those that have one.
pub type SourceParams = &'static [(&'static str, Option<f64>)];

/// Names of the sources and their parameters.
pub const SOURCES: &[(&str, SourceParams)] = &[
    ("const", &[("value", None)]),
    (
        "step",
        &[
            ("before", Some(0.0)),
            ("after", None),
            ("at", Some(0.0)),
            ("rise", Some(0.0)),
        ],
    ),
    (
        "ramp",
        &[("offset", Some(0.0)), ("slope", None), ("at", Some(0.0))],
    ),
    (
        "pulse",
        &[
            ("base", Some(0.0)),
            ("height", None),
            ("at", Some(0.0)),
            ("rise", Some(0.0)),
            ("hold", None),
            ("fall", Some(0.0)),
        ],
    ),
    (
        "sine",
        &[
            ("offset", Some(0.0)),
            ("amplitude", None),
            ("freq", None),
            ("phase", Some(0.0)),
        ],
    ),
    ("table", &[("t", None), ("y", None)]),
];

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputSource {
    pub var: VarId,
    pub source: Source,
    pub span: Span,
}

/// `static { ... }`: steady states over sweeps.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StaticProcess {
    /// Innermost first: the first sweep written varies fastest and is the x axis of the curves.
    pub sweeps: Vec<Sweep>,
    pub iterate: IterSettings,
    pub inputs: Vec<InputSource>,
    pub records: Vec<Record>,
    pub plots: Vec<Plot>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Classical fixed-step fourth-order Runge-Kutta.
    Rk4,
    /// Adaptive Dormand-Prince 5(4).
    Dopri5,
    /// Adaptive implicit BDF, for stiff systems.
    Bdf,
}

impl Method {
    pub const NAMES: &'static [(&'static str, Method)] = &[
        ("rk4", Method::Rk4),
        ("dopri5", Method::Dopri5),
        ("bdf", Method::Bdf),
    ];
}

/// Where the initial state comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InitMode {
    /// The values written on the states and instance arguments.
    Given,
    /// The static solution of the same scheme at the start values of the inputs.
    Steady,
    /// der = 0 solved by Newton from the given values.
    Equilibrium,
}

impl InitMode {
    pub const NAMES: &'static [(&'static str, InitMode)] = &[
        ("given", InitMode::Given),
        ("steady", InitMode::Steady),
        ("equilibrium", InitMode::Equilibrium),
    ];
}

/// `dynamic { ... }`: a transient.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicProcess {
    pub method: Method,
    /// Fixed step (RK4) or initial step (adaptive methods); `None` for the method's default.
    pub step: Option<f64>,
    pub until: f64,
    pub init: InitMode,
    /// The adaptive methods' relative and absolute tolerances (`tolerance rel .. abs ..;`);
    /// `None` for the method's default.
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub iterate: IterSettings,
    pub inputs: Vec<InputSource>,
    pub records: Vec<Record>,
    pub plots: Vec<Plot>,
}

impl Default for DynamicProcess {
    fn default() -> DynamicProcess {
        DynamicProcess {
            method: Method::Rk4,
            step: None,
            until: 1.0,
            init: InitMode::Given,
            rtol: None,
            atol: None,
            iterate: IterSettings::default(),
            inputs: Vec::new(),
            records: Vec::new(),
            plots: Vec::new(),
        }
    }
}
