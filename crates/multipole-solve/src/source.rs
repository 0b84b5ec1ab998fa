//! Signal sources: the value of an input over time.

/// A signal source driving an input or parameter over time, as the language's sources
/// describe it (`docs/language.md`, Sources).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Source<V = f64> {
    /// `value` at all times.
    Const { value: V },
    /// From `before` to `after`, starting at `at`, ramped over `rise` (0: a jump).
    Step { before: V, after: V, at: V, rise: V },
    /// `offset` until `at`, then rising with `slope`.
    Ramp { offset: V, slope: V, at: V },
    /// A trapezoid: `base`, rising by `height` from `at` over `rise`, held for `hold`, falling over
    /// `fall`.
    Pulse {
        base: V,
        height: V,
        at: V,
        rise: V,
        hold: V,
        fall: V,
    },
    /// `offset + amplitude * sin(2 pi freq t + phase)`, phase in degrees.
    Sine {
        offset: V,
        amplitude: V,
        freq: V,
        phase: V,
    },
    /// Piecewise-linear through the points `(t[i], y[i])`, constant beyond the ends.
    Table { t: Vec<f64>, y: Vec<f64> },
}

/// `from` at 0, `to` at 1, linear between (a jump when `span` is 0).
fn ramp(x: f64, span: f64) -> f64 {
    if span <= 0.0 {
        if x >= 0.0 { 1.0 } else { 0.0 }
    } else {
        (x / span).clamp(0.0, 1.0)
    }
}

impl<V> Source<V> {
    /// The same source with every scalar argument mapped by `f` (an argument's expression to
    /// its value, once the parameters it reads are known).
    pub fn map<W>(&self, mut f: impl FnMut(&V) -> W) -> Source<W> {
        match self {
            Source::Const { value } => Source::Const { value: f(value) },
            Source::Step {
                before,
                after,
                at,
                rise,
            } => Source::Step {
                before: f(before),
                after: f(after),
                at: f(at),
                rise: f(rise),
            },
            Source::Ramp { offset, slope, at } => Source::Ramp {
                offset: f(offset),
                slope: f(slope),
                at: f(at),
            },
            Source::Pulse {
                base,
                height,
                at,
                rise,
                hold,
                fall,
            } => Source::Pulse {
                base: f(base),
                height: f(height),
                at: f(at),
                rise: f(rise),
                hold: f(hold),
                fall: f(fall),
            },
            Source::Sine {
                offset,
                amplitude,
                freq,
                phase,
            } => Source::Sine {
                offset: f(offset),
                amplitude: f(amplitude),
                freq: f(freq),
                phase: f(phase),
            },
            Source::Table { t, y } => Source::Table {
                t: t.clone(),
                y: y.clone(),
            },
        }
    }
}

impl Source {
    /// The times where the signal has a corner (its slope jumps): an adaptive method should
    /// land on them rather than step across.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Source::Const { .. } | Source::Sine { .. } => vec![],
            Source::Step { at, rise, .. } => vec![*at, at + rise],
            Source::Ramp { at, .. } => vec![*at],
            Source::Pulse {
                at,
                rise,
                hold,
                fall,
                ..
            } => vec![*at, at + rise, at + rise + hold, at + rise + hold + fall],
            Source::Table { t, .. } => t.clone(),
        }
    }

    /// The longest step that still follows the signal (a twentieth of a sine's period): an
    /// adaptive method that starts from a steady state sees no error and could otherwise step
    /// over whole periods.
    pub fn max_step(&self) -> f64 {
        match self {
            Source::Sine { freq, .. } if *freq > 0.0 => 1.0 / (20.0 * freq),
            _ => f64::INFINITY,
        }
    }

    pub fn value(&self, t: f64) -> f64 {
        match self {
            Source::Const { value } => *value,
            Source::Step {
                before,
                after,
                at,
                rise,
            } => before + (after - before) * ramp(t - at, *rise),
            Source::Ramp { offset, slope, at } => offset + slope * (t - at).max(0.0),
            Source::Pulse {
                base,
                height,
                at,
                rise,
                hold,
                fall,
            } => {
                let up = ramp(t - at, *rise);
                let down = ramp(t - at - rise - hold, *fall);
                base + height * (up - down)
            }
            Source::Sine {
                offset,
                amplitude,
                freq,
                phase,
            } => {
                offset
                    + amplitude * (2.0 * std::f64::consts::PI * freq * t + phase.to_radians()).sin()
            }
            Source::Table { t: ts, y } => crate::math::interp(t, ts, y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_load_impulse() {
        // Mean 100, height 200, rise and drop 0.01 s, held 1 s from t = 1.
        let p = Source::Pulse {
            base: 100.0,
            height: 200.0,
            at: 1.0,
            rise: 0.01,
            hold: 1.0,
            fall: 0.01,
        };
        assert_eq!(p.value(0.5), 100.0);
        assert!((p.value(1.005) - 200.0).abs() < 1e-9);
        assert_eq!(p.value(1.5), 300.0);
        assert!((p.value(2.015) - 200.0).abs() < 1e-9);
        assert_eq!(p.value(3.0), 100.0);
    }

    #[test]
    fn steps_ramps_sines_and_tables() {
        let s = Source::Step {
            before: 1.0,
            after: 3.0,
            at: 2.0,
            rise: 0.0,
        };
        assert_eq!((s.value(1.9), s.value(2.0)), (1.0, 3.0));
        let r = Source::Ramp {
            offset: 1.0,
            slope: 2.0,
            at: 1.0,
        };
        assert_eq!((r.value(0.5), r.value(2.0)), (1.0, 3.0));
        let w = Source::Sine {
            offset: 0.0,
            amplitude: 2.0,
            freq: 0.25,
            phase: 0.0,
        };
        assert!((w.value(1.0) - 2.0).abs() < 1e-12);
        let t = Source::Table {
            t: vec![0.0, 1.0],
            y: vec![0.0, 10.0],
        };
        assert_eq!((t.value(0.25), t.value(5.0)), (2.5, 10.0));
    }
}
