//! The processes of a scheme, checked and resolved while it is flattened: settings, sweeps,
//! sources, records, plots and stops, each against the variables of the flat model.

use std::collections::HashMap;

use multipole_syntax::ast::{self, ProcessItemKind, SweepRange};
use multipole_syntax::{Code, Diagnostic, Span};

use super::Flattener;
use crate::flat::*;
use crate::lower::{Lowerer, Names, Scopes, did_you_mean};
use crate::process::*;

/// Names in a source's arguments: the scheme's parameters, and `inst.param`.
struct ProcessNames<'a, 'b> {
    instances: &'b super::instances::InstanceTable<'a>,
    /// The model's instances, whose names the table's are.
    placed: &'b [Instance],
    scheme_params: &'b fnv::FnvHashMap<String, VarId>,
}

impl Names for ProcessNames<'_, '_> {
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>> {
        self.scheme_params.get(name).map(|v| Ok(*v))
    }
    fn candidates(&self) -> Vec<String> {
        self.scheme_params.keys().cloned().collect()
    }
    fn dotted(&self, path: &str) -> Option<Result<VarId, (Code, String)>> {
        let (inst, member) = path.rsplit_once('.')?;
        let (t, base) = self.instances.get(self.placed, inst)??;
        let local = *t.by_name.get(member)?;
        Some(if t.vars[local as usize].kind == VarKind::Param {
            Ok(VarId(base + local))
        } else {
            Err((
                Code::ProcessSetting,
                "a source's arguments read parameters only".to_string(),
            ))
        })
    }
}

impl Flattener<'_> {
    /// Checks a `static` or `dynamic` block and resolves it into the model's process.
    pub(super) fn process(&mut self, p: &ast::ProcessBlock) {
        let mut seen: HashMap<&'static str, Span> = HashMap::new();
        let mut st = StaticProcess::default();
        let mut dy = DynamicProcess::default();
        let mut iterate = LoopSettings::default();
        let mut iterate_span = None;
        let dynamic = p.kind == ast::ProcessKind::Dynamic;
        for item in &p.items {
            let key = match &item.kind {
                ProcessItemKind::Method(_) => Some("method"),
                ProcessItemKind::Step(_) => Some("step"),
                ProcessItemKind::Until(_) => Some("until"),
                ProcessItemKind::Init(_) => Some("init"),
                ProcessItemKind::Tolerance(_) => Some("tolerance"),
                ProcessItemKind::Iterate(_) => Some("iterate"),
                _ => None,
            };
            if let Some(key) = key {
                if !dynamic && key != "iterate" {
                    self.diags.push(
                        Diagnostic::new(
                            Code::ProcessSetting,
                            item.span,
                            format!("`{key}` belongs in a `dynamic` process"),
                        )
                        .with_note("a static process computes steady states; it has no clock"),
                    );
                    continue;
                }
                if !self.first_time(&mut seen, key, item.span) {
                    continue;
                }
            }
            match &item.kind {
                ProcessItemKind::Sweep { target, range } => {
                    let Some(v) = self.target(target, "sweep", dynamic) else {
                        continue;
                    };
                    let values = match range {
                        SweepRange::Points { from, to, points } => {
                            let (a, b) = (self.number(from), self.number(to));
                            let (Some(a), Some(b)) = (a, b) else { continue };
                            if *points == 0 || *points > MAX_SWEEP_POINTS {
                                self.diags.push(
                                    Diagnostic::new(
                                        Code::ProcessSetting,
                                        item.span,
                                        format!("a sweep of {points} points"),
                                    )
                                    .with_note(format!("give from 1 to {MAX_SWEEP_POINTS} points")),
                                );
                                continue;
                            }
                            let n = *points as usize;
                            (0..n)
                                .map(|k| {
                                    if n == 1 {
                                        a
                                    } else {
                                        a + (b - a) * k as f64 / (n - 1) as f64
                                    }
                                })
                                .collect()
                        }
                        SweepRange::List(items) => {
                            let vals: Vec<Option<f64>> =
                                items.iter().map(|e| self.number(e)).collect();
                            if vals.is_empty() {
                                self.diags.push(Diagnostic::new(
                                    Code::ProcessSetting,
                                    item.span,
                                    "a sweep over an empty list",
                                ));
                                continue;
                            }
                            vals.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect()
                        }
                        SweepRange::Random {
                            dist,
                            a,
                            b,
                            points,
                            seed,
                        } => {
                            let (Some(a), Some(b)) = (self.number(a), self.number(b)) else {
                                continue;
                            };
                            let Some(d) = crate::sample::Distribution::new(&dist.name, a, b) else {
                                self.unknown_choice(
                                    dist,
                                    "distribution",
                                    crate::sample::Distribution::NAMES.into_iter(),
                                );
                                continue;
                            };
                            if !self.sample_size(*points, item.span) {
                                continue;
                            }
                            let sweeps = if dynamic { &dy.sweeps } else { &st.sweeps };
                            // One stream per random sweep of the process: their draws are
                            // independent, and the same whatever else the process sweeps.
                            let stream = sweeps.iter().filter(|s| s.joint == Some(0)).count();
                            if let Some(first) = sweeps.iter().find(|s| s.joint == Some(0))
                                && first.values.len() != *points as usize
                            {
                                self.diags.push(
                                    Diagnostic::new(
                                        Code::ProcessSetting,
                                        item.span,
                                        format!(
                                            "a random sweep of {points} points beside one of {}",
                                            first.values.len()
                                        ),
                                    )
                                    .with_label(first.span, "the first random sweep")
                                    .with_note(
                                        "the random sweeps of a process are one sample: give \
                                         them the same number of points",
                                    ),
                                );
                                continue;
                            }
                            let values =
                                crate::sample::draws(d, *points as usize, *seed, stream as u64);
                            self.push_sweep(
                                if dynamic {
                                    &mut dy.sweeps
                                } else {
                                    &mut st.sweeps
                                },
                                v,
                                target,
                                values,
                                item.span,
                                Some(0),
                            );
                            continue;
                        }
                    };
                    self.push_sweep(
                        if dynamic {
                            &mut dy.sweeps
                        } else {
                            &mut st.sweeps
                        },
                        v,
                        target,
                        values,
                        item.span,
                        None,
                    );
                }
                ProcessItemKind::Sample {
                    method,
                    points,
                    seed,
                    vars,
                } => {
                    if method.name != "lhs" {
                        self.unknown_choice(method, "sampling method", ["lhs"].into_iter());
                        continue;
                    }
                    if !self.sample_size(*points, item.span) {
                        continue;
                    }
                    let mut targets = Vec::new();
                    for sv in vars {
                        let (Some(t), Some(lo), Some(hi)) = (
                            self.target(&sv.target, "sample", dynamic),
                            self.number(&sv.lo),
                            self.number(&sv.hi),
                        ) else {
                            continue;
                        };
                        targets.push((t, &sv.target, lo, hi, sv.span));
                    }
                    let ranges: Vec<(f64, f64)> = targets.iter().map(|t| (t.2, t.3)).collect();
                    let cube = crate::sample::latin_hypercube(&ranges, *points as usize, *seed);
                    // A group of its own, after the random sweeps' (0).
                    let sweeps = if dynamic { &dy.sweeps } else { &st.sweeps };
                    let group = 1 + sweeps.iter().filter_map(|s| s.joint).max().unwrap_or(0);
                    for ((t, path, _, _, span), values) in targets.into_iter().zip(cube) {
                        self.push_sweep(
                            if dynamic {
                                &mut dy.sweeps
                            } else {
                                &mut st.sweeps
                            },
                            t,
                            path,
                            values,
                            span,
                            Some(group),
                        );
                    }
                }
                ProcessItemKind::Iterate(settings) => {
                    self.iterate(settings, &mut iterate);
                    iterate_span = Some(item.span);
                }
                ProcessItemKind::Record { vars, rate } => {
                    let mut ids: Vec<VarId> = Vec::new();
                    for v in vars {
                        let Some(found) = self.paths(&v.path) else {
                            continue;
                        };
                        let shown = if dynamic {
                            &mut dy.display
                        } else {
                            &mut st.display
                        };
                        self.display(v, &found, shown);
                        ids.extend(found);
                    }
                    let rate = match rate {
                        None => None,
                        Some(ast::RecordRate::Each(n)) => Some(RecordRate::Each((*n).max(1))),
                        Some(ast::RecordRate::Every(e)) => {
                            match self.positive(e, "recording interval") {
                                Some(dt) => Some(RecordRate::Every(dt)),
                                None => continue,
                            }
                        }
                    };
                    if rate.is_some() && !dynamic {
                        self.diags.push(
                            Diagnostic::new(
                                Code::ProcessSetting,
                                item.span,
                                "a recording rate in a `static` process",
                            )
                            .with_note("a static process records every sweep point"),
                        );
                    }
                    let rec = Record {
                        vars: ids,
                        rate,
                        span: item.span,
                    };
                    if dynamic {
                        dy.records.push(rec)
                    } else {
                        st.records.push(rec)
                    }
                }
                ProcessItemKind::Surface { title, z, time, x } => {
                    if !dynamic {
                        self.diags.push(Diagnostic::new(
                            Code::ProcessSetting,
                            item.span,
                            "`surface` belongs in a `dynamic` process",
                        ));
                        continue;
                    }
                    if time.path.dotted() != "time" || time.unit.is_some() {
                        self.diags.push(
                            Diagnostic::new(
                                Code::ProcessSetting,
                                time.path.span,
                                "a surface's first axis is `time`",
                            )
                            .with_note("write `surface \"title\" z against time, x;`"),
                        );
                        continue;
                    }
                    let (Some(zv), Some(xv)) = (self.path(&z.path), self.path(&x.path)) else {
                        continue;
                    };
                    let mut display = Vec::new();
                    self.display(z, &[zv], &mut display);
                    self.display(x, &[xv], &mut display);
                    dy.surfaces.push(Surface {
                        title: title.clone(),
                        z: zv,
                        x: xv,
                        display,
                        span: item.span,
                    });
                }
                ProcessItemKind::Summary(stats) => {
                    if !dynamic {
                        self.diags.push(
                            Diagnostic::new(
                                Code::ProcessSetting,
                                item.span,
                                "`summary` belongs in a `dynamic` process",
                            )
                            .with_note("a static process's CSV is already one row per point"),
                        );
                        continue;
                    }
                    for v in stats {
                        let Some(found) = self.paths(&v.path) else {
                            continue;
                        };
                        for var in found {
                            let mut one = Vec::new();
                            self.display(v, &[var], &mut one);
                            dy.summaries.push(Summary {
                                stat: v.stat.unwrap_or(Stat::Final),
                                var,
                                display: one.pop(),
                                span: v.path.span,
                            });
                        }
                    }
                }
                ProcessItemKind::Plot { title, ys, x } => {
                    let mut ids: Vec<VarId> = Vec::new();
                    let mut display = Vec::new();
                    let mut stats = Vec::new();
                    let summarised = ys.iter().any(|y| y.stat.is_some());
                    for v in ys {
                        let Some(found) = self.paths(&v.path) else {
                            continue;
                        };
                        match v.stat {
                            Some(stat) => stats.extend(found.iter().map(|_| stat)),
                            None if summarised => {
                                self.diags.push(
                                    Diagnostic::new(
                                        Code::ProcessSetting,
                                        v.path.span,
                                        "a variable among summaries in one plot",
                                    )
                                    .with_primary_label("no statistic")
                                    .with_note(
                                        "a figure shows either variables over time or \
                                         summaries (`max p`) against a sweep",
                                    ),
                                );
                            }
                            None => {}
                        }
                        self.display(v, &found, &mut display);
                        ids.extend(found);
                    }

                    let ys = ids;
                    let axis = if x.path.dotted() == "time" {
                        if let Some(u) = &x.unit {
                            self.diags.push(
                                Diagnostic::new(
                                    Code::DisplayUnit,
                                    u.span,
                                    "time is shown in seconds",
                                )
                                .with_primary_label("a unit for `time`"),
                            );
                        }
                        if !dynamic {
                            self.diags.push(
                                Diagnostic::new(
                                    Code::ProcessSetting,
                                    x.path.span,
                                    "a plot against `time` in a `static` process",
                                )
                                .with_note("plot against a swept variable"),
                            );
                            continue;
                        }
                        PlotAxis::Time
                    } else {
                        match self.path(&x.path) {
                            Some(v) => {
                                self.display(x, &[v], &mut display);
                                PlotAxis::Var(v)
                            }
                            None => continue,
                        }
                    };
                    let plot = Plot {
                        title: title.clone(),
                        ys,
                        x: axis,
                        span: item.span,
                        display,
                        stats,
                    };
                    if dynamic {
                        dy.plots.push(plot)
                    } else {
                        st.plots.push(plot)
                    }
                }
                ProcessItemKind::Method(m) => {
                    match Method::NAMES.iter().find(|(n, _)| *n == m.name) {
                        Some((_, method)) => dy.method = *method,
                        None => self.unknown_choice(m, "method", Method::NAMES.iter().map(|x| x.0)),
                    }
                }
                ProcessItemKind::Init(m) => {
                    match InitMode::NAMES.iter().find(|(n, _)| *n == m.name) {
                        Some((_, init)) => dy.init = *init,
                        None => self.unknown_choice(
                            m,
                            "initial state",
                            InitMode::NAMES.iter().map(|x| x.0),
                        ),
                    }
                }
                ProcessItemKind::Step(e) => dy.step = self.positive(e, "step"),
                ProcessItemKind::Tolerance(settings) => {
                    let mut given: HashMap<&str, Span> = HashMap::new();
                    for s in settings {
                        if !self.first_time(&mut given, s.kind.keyword(), s.span) {
                            continue;
                        }
                        match &s.kind {
                            ast::IterSettingKind::Rel(e) => {
                                dy.rtol = self.positive(e, "relative tolerance");
                            }
                            ast::IterSettingKind::Abs(e) => {
                                dy.atol = self.positive(e, "absolute tolerance");
                            }
                            _ => {}
                        }
                    }
                }
                ProcessItemKind::Until(e) => {
                    if let Some(t) = self.positive(e, "end time") {
                        dy.until = t;
                    }
                }
                ProcessItemKind::Input {
                    target,
                    source,
                    args,
                } => {
                    let Some(v) = self.input_target(target, "input source") else {
                        continue;
                    };
                    let Some(src) = self.source(source, args, item.span) else {
                        continue;
                    };
                    let list = if dynamic {
                        &mut dy.inputs
                    } else {
                        &mut st.inputs
                    };
                    if let Some(prev) = list.iter().find(|s| s.var == v) {
                        self.diags.push(
                            Diagnostic::new(
                                Code::ProcessSetting,
                                target.span,
                                format!("`{}` is driven twice", target.dotted()),
                            )
                            .with_label(prev.span, "first source"),
                        );
                        continue;
                    }
                    list.push(InputSource {
                        var: v,
                        source: src,
                        span: item.span,
                    });
                }
            }
        }
        // A figure of summaries is drawn against a swept variable of a dynamic process, from
        // the summaries (a statistic plotted and not asked for is summarised too).
        for p in &dy.plots {
            for (&var, &stat) in p.ys.iter().zip(&p.stats) {
                if !dy.summaries.iter().any(|s| s.var == var && s.stat == stat) {
                    dy.summaries.push(Summary {
                        stat,
                        var,
                        display: None,
                        span: p.span,
                    });
                }
            }
        }
        for f in &dy.surfaces {
            if !dy.sweeps.iter().any(|s| s.var == f.x) {
                self.diags.push(
                    Diagnostic::new(
                        Code::ProcessSetting,
                        f.span,
                        "a surface's second axis is a swept variable",
                    )
                    .with_note("sweep it in this dynamic process: `sweep x over [...];`"),
                );
            }
        }
        let plots = if dynamic { &dy.plots } else { &st.plots };
        for p in plots.iter().filter(|p| !p.stats.is_empty()) {
            let swept = match p.x {
                PlotAxis::Var(v) => dy.sweeps.iter().any(|s| s.var == v),
                PlotAxis::Time => false,
            };
            if !dynamic || !swept {
                self.diags.push(
                    Diagnostic::new(
                        Code::ProcessSetting,
                        p.span,
                        "summaries are plotted against a swept variable",
                    )
                    .with_note("sweep it in this dynamic process: `sweep x over [...];`"),
                );
            }
        }
        if dynamic {
            dy.iterate = iterate;
            dy.iterate_span = iterate_span;
            if let Some(s) = dy
                .sweeps
                .iter()
                .find(|s| dy.inputs.iter().any(|i| i.var == s.var))
            {
                self.diags.push(Diagnostic::new(
                    Code::ProcessSetting,
                    s.span,
                    "a variable both swept and driven by a source",
                ));
            }
            let points = sweep_points(&dy.sweeps);
            if points > MAX_SWEEP_POINTS as usize {
                self.diags.push(
                    Diagnostic::new(
                        Code::ProcessSetting,
                        dy.sweeps[0].span,
                        format!("the sweeps make {points} transients"),
                    )
                    .with_note(format!("at most {MAX_SWEEP_POINTS} points in all")),
                );
            }
            self.model.dynamic_process = Some(dy);
        } else {
            st.iterate = iterate;
            st.iterate_span = iterate_span;
            if let Some(s) = st
                .sweeps
                .iter()
                .find(|s| st.inputs.iter().any(|i| i.var == s.var))
            {
                self.diags.push(Diagnostic::new(
                    Code::ProcessSetting,
                    s.span,
                    "a variable both swept and driven by a source",
                ));
            }
            self.model.static_process = Some(st);
        }
    }

    /// `x in MPa`: the display of the variables `found` for `x`, checked against their own
    /// units; one process shows a variable in one unit.
    fn display(&mut self, x: &ast::Shown, found: &[VarId], shown: &mut Vec<Display>) {
        let Some(u) = &x.unit else { return };
        let to = match crate::units::dimension(&u.text) {
            Ok(d) => d,
            Err(bad) => {
                self.diags.push(
                    Diagnostic::new(
                        Code::DisplayUnit,
                        u.span,
                        crate::units::unknown(&bad, &u.text),
                    )
                    .with_primary_label("a variable is shown in a unit whose names are known"),
                );
                return;
            }
        };
        for &v in found {
            let var = self.model.view(v);
            let own = var.unit.as_deref().map(crate::units::dimension);
            let Some(Ok(from)) = own else {
                let why = match &var.unit {
                    None => format!("`{}` has no unit to convert from", var.name),
                    Some(t) => format!("the unit of `{}`, `{t}`, is not known", var.name),
                };
                self.diags.push(
                    Diagnostic::new(
                        Code::DisplayUnit,
                        u.span,
                        format!("`{}` cannot be shown in `{}`", var.name, u.text),
                    )
                    .with_primary_label(why),
                );
                return;
            };
            if from.dims != to.dims {
                self.diags.push(
                    Diagnostic::new(
                        Code::DisplayUnit,
                        u.span,
                        format!(
                            "`{}` is in `{}`, which cannot be shown in `{}`",
                            var.name,
                            var.unit.as_deref().unwrap_or(""),
                            u.text
                        ),
                    )
                    .with_primary_label("a unit of another dimension"),
                );
                return;
            }
            // value_si = from.scale * v + from.offset = to.scale * shown + to.offset
            let factor = from.scale / to.scale;
            let offset = (from.offset - to.offset) / to.scale;
            if let Some(prev) = display_of(shown, v) {
                if prev.unit != u.text {
                    self.diags.push(
                        Diagnostic::new(
                            Code::DisplayUnit,
                            u.span,
                            format!(
                                "`{}` is shown in `{}` and in `{}`",
                                var.name, prev.unit, u.text
                            ),
                        )
                        .with_primary_label("a second unit")
                        .with_label(prev.span, "the first")
                        .with_note(
                            "a process's CSV has one column per variable, and a figure one axis \
                             per unit",
                        ),
                    );
                }
                continue;
            }
            shown.push(Display {
                var: v,
                unit: u.text.clone(),
                factor,
                offset,
                span: u.span,
            });
        }
    }

    /// Whether a sample of `points` points can be drawn (1 to the most points of a sweep).
    fn sample_size(&mut self, points: u32, span: Span) -> bool {
        if points == 0 || points > MAX_SWEEP_POINTS {
            self.diags.push(
                Diagnostic::new(
                    Code::ProcessSetting,
                    span,
                    format!("a sample of {points} points"),
                )
                .with_note(format!("give from 1 to {MAX_SWEEP_POINTS} points")),
            );
            return false;
        }
        true
    }

    /// A sweep of `v` over `values` added to `sweeps`, unless `v` is swept already.
    fn push_sweep(
        &mut self,
        sweeps: &mut Vec<Sweep>,
        v: VarId,
        target: &ast::Path,
        values: Vec<f64>,
        span: Span,
        joint: Option<u32>,
    ) {
        if let Some(prev) = sweeps.iter().find(|s| s.var == v) {
            self.diags.push(
                Diagnostic::new(
                    Code::ProcessSetting,
                    target.span,
                    format!("`{}` is swept twice", target.dotted()),
                )
                .with_label(prev.span, "first sweep"),
            );
            return;
        }
        sweeps.push(Sweep {
            var: v,
            values,
            span,
            joint,
        });
    }

    fn unknown_choice<'n>(
        &mut self,
        m: &ast::Ident,
        what: &str,
        names: impl Iterator<Item = &'n str>,
    ) {
        let names: Vec<&str> = names.collect();
        self.diags.push(
            Diagnostic::new(
                Code::ProcessSetting,
                m.span,
                format!("unknown {what} `{}`", m.name),
            )
            .with_note(format!("choose one of: {}", names.join(", "))),
        );
    }

    /// A sweep or source target: a parameter or input.
    fn input_target(&mut self, p: &ast::Path, what: &str) -> Option<VarId> {
        self.target(p, what, false)
    }

    /// What a sweep or source sets: a parameter or an input; a dynamic sweep may also set a
    /// state's initial value (`states`).
    fn target(&mut self, p: &ast::Path, what: &str, states: bool) -> Option<VarId> {
        let v = self.path(p)?;
        let var = self.model.view(v);
        if self.model.structural.contains(&v) {
            self.diags.push(
                Diagnostic::new(
                    Code::SweepTarget,
                    p.span,
                    format!("a {what} over `{}`, which fixes the structure", var.name),
                )
                .with_primary_label("an array's size or a loop's range reads it")
                .with_note("the instances are made once, when the scheme is flattened"),
            );
            None
        } else if matches!(var.kind, VarKind::Param | VarKind::Input)
            || (states && var.kind == VarKind::State)
        {
            Some(v)
        } else {
            self.diags.push(
                Diagnostic::new(
                    Code::SweepTarget,
                    p.span,
                    format!(
                        "a {what} over `{}`, which is a {}",
                        var.name,
                        var.kind.keyword()
                    ),
                )
                .with_primary_label(if states {
                    "not a parameter, input or state"
                } else {
                    "not a parameter or input"
                })
                .with_label(var.span, "declared here")
                .with_note(if states {
                    "only parameters, inputs and states' initial values are known from outside"
                } else {
                    "only parameters and inputs are known from outside; the rest is computed"
                }),
            );
            None
        }
    }

    /// A source's argument: an expression over the scheme's parameters and the instances'
    /// parameters (`2 * pi * cyl.X`), evaluated when the run has set them.
    fn source_arg(&mut self, e: &ast::Expr) -> Option<Expr> {
        let before = self.diags.len();
        let names = ProcessNames {
            instances: &self.instances,
            placed: &self.model.instances,
            scheme_params: &self.scheme_params,
        };
        let mut lw = Lowerer { diags: self.diags };
        let lowered = lw.expr(e, &names, &Scopes::default());
        (self.diags.len() == before).then_some(lowered)
    }

    fn number(&mut self, e: &ast::Expr) -> Option<f64> {
        let mut lw = Lowerer { diags: self.diags };
        lw.constant(e)
    }

    fn positive(&mut self, e: &ast::Expr, what: &str) -> Option<f64> {
        let v = self.number(e)?;
        if v > 0.0 && v.is_finite() {
            Some(v)
        } else {
            self.diags.push(
                Diagnostic::new(
                    Code::ProcessSetting,
                    e.span,
                    format!("the {what} must be positive"),
                )
                .with_primary_label(format!("this is {v}")),
            );
            None
        }
    }

    /// Whether a process setting `key` is given here for the first time; a second time is
    /// E0132, with a label on the first.
    fn first_time<'k>(
        &mut self,
        seen: &mut HashMap<&'k str, Span>,
        key: &'k str,
        at: Span,
    ) -> bool {
        let Some(prev) = seen.insert(key, at) else {
            return true;
        };
        self.diags.push(
            Diagnostic::new(Code::ProcessSetting, at, format!("`{key}` given twice"))
                .with_label(prev, "first given here"),
        );
        false
    }

    fn iterate(&mut self, settings: &[ast::IterSetting], out: &mut LoopSettings) {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for s in settings {
            if !self.first_time(&mut seen, s.kind.keyword(), s.span) {
                continue;
            }
            match &s.kind {
                ast::IterSettingKind::Max(n) => {
                    if *n == 0 {
                        self.diags.push(Diagnostic::new(
                            Code::ProcessSetting,
                            s.span,
                            "at least one iteration is needed",
                        ));
                    }
                    out.max_iter = *n;
                }
                ast::IterSettingKind::Adjust(e) => {
                    if let Some(v) = self.number(e) {
                        if v > 0.0 && v <= 1.0 {
                            out.adjust = v;
                        } else {
                            self.diags.push(
                                Diagnostic::new(
                                    Code::ProcessSetting,
                                    e.span,
                                    "the adjusting factor must be in (0, 1]",
                                )
                                .with_primary_label(format!("this is {v}")),
                            );
                        }
                    }
                }
                ast::IterSettingKind::Abs(e) => {
                    if let Some(v) = self.positive(e, "absolute error") {
                        out.abs_tol = v;
                    }
                }
                ast::IterSettingKind::Rel(e) => {
                    if let Some(v) = self.positive(e, "relative error") {
                        out.rel_tol = v;
                    }
                }
                ast::IterSettingKind::Method(m) => match m.name.as_str() {
                    "fixed" => out.method = LoopMethod::Fixed,
                    "newton" => out.method = LoopMethod::Newton,
                    _ => self.unknown_choice(m, "loop method", ["fixed", "newton"].into_iter()),
                },
            }
        }
    }

    fn source(
        &mut self,
        name: &ast::Ident,
        args: &[ast::NamedArg],
        span: Span,
    ) -> Option<Source<Expr>> {
        let Some((_, params)) = SOURCES.iter().find(|(n, _)| *n == name.name) else {
            let names: Vec<String> = SOURCES.iter().map(|s| s.0.to_string()).collect();
            let mut d = Diagnostic::new(
                Code::UnknownSource,
                name.span,
                format!("unknown source `{}`", name.name),
            )
            .with_note(format!("sources: {}", names.join(", ")));
            if let Some(note) = did_you_mean(&name.name, &names) {
                d = d.with_note(note);
            }
            self.diags.push(d);
            return None;
        };
        let mut vals: HashMap<&str, Expr> = HashMap::new();
        let mut lists: HashMap<&str, Vec<f64>> = HashMap::new();
        let mut ok = true;
        for a in args {
            let Some((pname, _)) = params.iter().find(|(p, _)| *p == a.name.name) else {
                let names: Vec<&str> = params.iter().map(|p| p.0).collect();
                self.diags.push(
                    Diagnostic::new(
                        Code::WrongArguments,
                        a.name.span,
                        format!("`{}` has no argument `{}`", name.name, a.name.name),
                    )
                    .with_note(format!(
                        "`{}` takes: {}",
                        name.name,
                        names.join(", ")
                    )),
                );
                ok = false;
                continue;
            };
            if vals.contains_key(pname) || lists.contains_key(pname) {
                self.diags.push(Diagnostic::new(
                    Code::WrongArguments,
                    a.span,
                    format!("`{}` given twice", a.name.name),
                ));
                ok = false;
                continue;
            }
            if name.name == "table" {
                let mut lw = Lowerer { diags: self.diags };
                if let Expr::List(l) = lw.list(&a.value) {
                    lists.insert(pname, l);
                }
            } else if let Some(v) = self.source_arg(&a.value) {
                vals.insert(pname, v);
            } else {
                ok = false;
            }
        }
        for (p, default) in params.iter() {
            if default.is_none() && !vals.contains_key(p) && !lists.contains_key(p) {
                self.diags.push(
                    Diagnostic::new(
                        Code::WrongArguments,
                        span,
                        format!("`{}` needs the argument `{p}`", name.name),
                    )
                    .with_primary_label("missing argument"),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        let g = |p: &str| {
            vals.get(p).cloned().unwrap_or_else(|| {
                Expr::Num(
                    params
                        .iter()
                        .find(|x| x.0 == p)
                        .and_then(|x| x.1)
                        .unwrap_or(f64::NAN),
                )
            })
        };
        Some(match name.name.as_str() {
            "const" => Source::Const { value: g("value") },
            "step" => Source::Step {
                before: g("before"),
                after: g("after"),
                at: g("at"),
                rise: g("rise"),
            },
            "ramp" => Source::Ramp {
                offset: g("offset"),
                slope: g("slope"),
                at: g("at"),
            },
            "pulse" => Source::Pulse {
                base: g("base"),
                height: g("height"),
                at: g("at"),
                rise: g("rise"),
                hold: g("hold"),
                fall: g("fall"),
            },
            "sine" => Source::Sine {
                offset: g("offset"),
                amplitude: g("amplitude"),
                freq: g("freq"),
                phase: g("phase"),
            },
            _ => {
                let t = lists.remove("t").unwrap_or_default();
                let y = lists.remove("y").unwrap_or_default();
                if t.len() != y.len() || t.is_empty() || t.windows(2).any(|w| w[1] <= w[0]) {
                    self.diags.push(Diagnostic::new(
                        Code::ListMisuse,
                        span,
                        "a table needs columns `t` and `y` of one length, with `t` increasing",
                    ));
                    return None;
                }
                Source::Table { t, y }
            }
        })
    }
}

/// The most points one sweep may have (ten million values are 80 MB).
const MAX_SWEEP_POINTS: u32 = 10_000_000;
