//! The processes of a scheme as the model keeps them: resolved to variables, values evaluated.
//! Running them is the run crate's work.

use serde::{Deserialize, Serialize};

use crate::span::Span;

use crate::{Expr, VarId};

/// How an algebraic loop is solved, and `iterate`'s settings with the defaults of the authors'
/// process managers where they fit: the loop solvers' own types, one for the model and the run.
pub use multipole_solve::{LoopMethod, LoopSettings};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    pub var: VarId,
    pub values: Vec<f64>,
    pub span: Span,
    /// Sweeps of the same group vary together (one sample of several variables: the random
    /// sweeps of a process, a `sample` block); `None` nests as a grid.
    pub joint: Option<u32>,
}

/// The number of points of some sweeps: the product of their wheels' lengths (a joint group
/// is one wheel).
pub fn sweep_points(sweeps: &[Sweep]) -> usize {
    Odometer::new(sweeps).points()
}

/// The points of some sweeps, as an odometer: its wheels in the order of their first sweep,
/// each the sweeps that turn together (a joint group, or one sweep) and its length; the first
/// wheel turns fastest.
#[derive(Clone, Debug)]
pub struct Odometer {
    wheels: Vec<(Vec<usize>, usize)>,
    sweeps: usize,
}

impl Odometer {
    pub fn new(sweeps: &[Sweep]) -> Odometer {
        let mut wheels: Vec<(Vec<usize>, usize)> = Vec::new();
        let mut groups: Vec<(u32, usize)> = Vec::new();
        for (i, s) in sweeps.iter().enumerate() {
            let grouped = s
                .joint
                .and_then(|g| groups.iter().find(|(h, _)| *h == g).map(|&(_, w)| w));
            match grouped {
                Some(w) => wheels[w].0.push(i),
                None => {
                    if let Some(g) = s.joint {
                        groups.push((g, wheels.len()));
                    }
                    wheels.push((vec![i], s.values.len().max(1)));
                }
            }
        }
        Odometer {
            wheels,
            sweeps: sweeps.len(),
        }
    }

    /// How many points: the product of the wheels' lengths (1 without sweeps).
    pub fn points(&self) -> usize {
        self.wheels.iter().map(|w| w.1).product()
    }

    /// The sweeps of the first (fastest) wheel, and its length (none, 1 without sweeps).
    pub fn first(&self) -> (&[usize], usize) {
        self.wheels
            .first()
            .map_or((&[][..], 1), |(w, n)| (w.as_slice(), *n))
    }

    /// The index into each sweep's values at point `k`.
    pub fn index(&self, k: usize) -> Vec<usize> {
        let mut index = vec![0; self.sweeps];
        let mut k = k;
        for (w, n) in &self.wheels {
            for &i in w {
                index[i] = k % n;
            }
            k /= n;
        }
        index
    }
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

/// A variable that a process's CSV (`record pv.p1 in MPa;`) or a figure (`plot "p" pv.p1 in
/// bar against ...;`) shows in another unit of its dimension: `shown = value * factor +
/// offset`, on output only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Display {
    pub var: VarId,
    pub unit: String,
    pub factor: f64,
    pub offset: f64,
    pub span: Span,
}

/// `summary max pv.p1 in MPa;`: a statistic of a variable over each transient, one row per
/// sweep point in `summary.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub stat: Stat,
    pub var: VarId,
    /// The unit the value is shown in, when not the variable's own (`time_of_*` are in s).
    pub display: Option<Display>,
    pub span: Span,
}

/// A summary of a variable over a transient.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Stat {
    Max,
    Min,
    /// The value at the end.
    Final,
    /// The time average (trapezoidal over the recorded rows).
    Mean,
    /// The root mean square over time.
    Rms,
    /// When the largest value is first reached.
    TimeOfMax,
    /// When the smallest value is first reached.
    TimeOfMin,
}

impl Stat {
    pub const ALL: [Stat; 7] = [
        Stat::TimeOfMax,
        Stat::TimeOfMin,
        Stat::Max,
        Stat::Min,
        Stat::Final,
        Stat::Mean,
        Stat::Rms,
    ];

    /// The word as written.
    pub fn word(self) -> &'static str {
        match self {
            Stat::Max => "max",
            Stat::Min => "min",
            Stat::Final => "final",
            Stat::Mean => "mean",
            Stat::Rms => "rms",
            Stat::TimeOfMax => "time_of_max",
            Stat::TimeOfMin => "time_of_min",
        }
    }

    pub fn from_word(w: &str) -> Option<Stat> {
        Stat::ALL.into_iter().find(|s| s.word() == w)
    }
}

/// `surface "title" z against time, x;`: a heat map of `z` over time and the sweep of `x` (the
/// other sweeps at their first value), with a colour bar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    pub title: String,
    pub z: VarId,
    pub x: VarId,
    /// The units `z` and `x` are shown in, when not their own.
    pub display: Vec<Display>,
    pub span: Span,
}

/// The display of `v` among `displays`, if it has one.
pub fn display_of(displays: &[Display], v: VarId) -> Option<&Display> {
    displays.iter().find(|d| d.var == v)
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
    /// The variables this figure shows in units of their own choosing.
    pub display: Vec<Display>,
    /// A figure of summaries against a sweep (`plot "peak" max p against h;`): the statistic
    /// of each of `ys`; empty for a figure of the variables themselves.
    pub stats: Vec<Stat>,
}

/// A signal source driving an input or parameter over time (one type for the model and the
/// run: its values and what they mean are `multipole_solve::Source`'s).
pub use multipole_solve::Source;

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
    /// Its arguments as expressions over the scheme's and the instances' parameters, evaluated
    /// once the parameters are set (per sweep point, after `--set`): [`InputSource::at`].
    pub source: Source<Expr>,
    pub span: Span,
}

impl InputSource {
    /// The source with its arguments' values, `param(v)` giving each parameter's.
    pub fn at(&self, param: &dyn Fn(VarId) -> f64) -> Source {
        self.source.map(|e| crate::eval(e, param, &[]))
    }
}

/// `static { ... }`: steady states over sweeps.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StaticProcess {
    /// Innermost first: the first sweep written varies fastest and is the x axis of the curves.
    pub sweeps: Vec<Sweep>,
    pub iterate: LoopSettings,
    /// Where `iterate` is written, if it is.
    pub iterate_span: Option<Span>,
    pub inputs: Vec<InputSource>,
    pub records: Vec<Record>,
    pub plots: Vec<Plot>,
    /// The variables the CSV shows in units of their own choosing (`record x in MPa`).
    pub display: Vec<Display>,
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

/// `dynamic { ... }`: a transient, or one transient per point of its sweeps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicProcess {
    /// One whole transient per point, each from its own initial state; the first sweep written
    /// varies fastest. Empty: one transient.
    pub sweeps: Vec<Sweep>,
    /// `summary ...;`: the statistics of each transient, in `summary.csv`.
    pub summaries: Vec<Summary>,
    /// `surface ...;`: heat maps over time and a sweep.
    pub surfaces: Vec<Surface>,
    pub method: Method,
    /// Fixed step (RK4) or initial step (adaptive methods); `None` for the method's default.
    pub step: Option<f64>,
    pub until: f64,
    pub init: InitMode,
    /// The adaptive methods' relative and absolute tolerances (`tolerance rel .. abs ..;`);
    /// `None` for the method's default.
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub iterate: LoopSettings,
    /// Where `iterate` is written, if it is.
    pub iterate_span: Option<Span>,
    pub inputs: Vec<InputSource>,
    pub records: Vec<Record>,
    pub plots: Vec<Plot>,
    /// The variables the CSV shows in units of their own choosing (`record x in MPa`).
    pub display: Vec<Display>,
}

impl Default for DynamicProcess {
    fn default() -> DynamicProcess {
        DynamicProcess {
            sweeps: Vec::new(),
            summaries: Vec::new(),
            surfaces: Vec::new(),
            method: Method::Rk4,
            step: None,
            until: 1.0,
            init: InitMode::Given,
            rtol: None,
            atol: None,
            iterate: LoopSettings::default(),
            iterate_span: None,
            inputs: Vec::new(),
            records: Vec::new(),
            plots: Vec::new(),
            display: Vec::new(),
        }
    }
}
