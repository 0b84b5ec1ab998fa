//! Signal sources: the value of an input over time.

/// A signal, as the language's sources describe it (`docs/language.md`, Sources).
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    Const {
        value: f64,
    },
    Step {
        before: f64,
        after: f64,
        at: f64,
        rise: f64,
    },
    Ramp {
        offset: f64,
        slope: f64,
        at: f64,
    },
    Pulse {
        base: f64,
        height: f64,
        at: f64,
        rise: f64,
        hold: f64,
        fall: f64,
    },
    Sine {
        offset: f64,
        amplitude: f64,
        freq: f64,
        phase: f64,
    },
    Table {
        t: Vec<f64>,
        y: Vec<f64>,
    },
}

/// `from` at 0, `to` at 1, linear between (a jump when `span` is 0).
fn ramp(x: f64, span: f64) -> f64 {
    if span <= 0.0 {
        if x >= 0.0 { 1.0 } else { 0.0 }
    } else {
        (x / span).clamp(0.0, 1.0)
    }
}

impl Signal {
    /// The times where the signal has a corner (its slope jumps): an adaptive method should
    /// land on them rather than step across.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Signal::Const { .. } | Signal::Sine { .. } => vec![],
            Signal::Step { at, rise, .. } => vec![*at, at + rise],
            Signal::Ramp { at, .. } => vec![*at],
            Signal::Pulse {
                at,
                rise,
                hold,
                fall,
                ..
            } => vec![*at, at + rise, at + rise + hold, at + rise + hold + fall],
            Signal::Table { t, .. } => t.clone(),
        }
    }

    /// The longest step that still follows the signal (a twentieth of a sine's period): an
    /// adaptive method that starts from a steady state sees no error and could otherwise step
    /// over whole periods.
    pub fn max_step(&self) -> f64 {
        match self {
            Signal::Sine { freq, .. } if *freq > 0.0 => 1.0 / (20.0 * freq),
            _ => f64::INFINITY,
        }
    }

    pub fn value(&self, t: f64) -> f64 {
        match self {
            Signal::Const { value } => *value,
            Signal::Step {
                before,
                after,
                at,
                rise,
            } => before + (after - before) * ramp(t - at, *rise),
            Signal::Ramp { offset, slope, at } => offset + slope * (t - at).max(0.0),
            Signal::Pulse {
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
            Signal::Sine {
                offset,
                amplitude,
                freq,
                phase,
            } => {
                offset
                    + amplitude * (2.0 * std::f64::consts::PI * freq * t + phase.to_radians()).sin()
            }
            Signal::Table { t: ts, y } => crate::math::interp(t, ts, y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_load_impulse() {
        // Mean 100, height 200, rise and drop 0.01 s, held 1 s from t = 1.
        let p = Signal::Pulse {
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
        let s = Signal::Step {
            before: 1.0,
            after: 3.0,
            at: 2.0,
            rise: 0.0,
        };
        assert_eq!((s.value(1.9), s.value(2.0)), (1.0, 3.0));
        let r = Signal::Ramp {
            offset: 1.0,
            slope: 2.0,
            at: 1.0,
        };
        assert_eq!((r.value(0.5), r.value(2.0)), (1.0, 3.0));
        let w = Signal::Sine {
            offset: 0.0,
            amplitude: 2.0,
            freq: 0.25,
            phase: 0.0,
        };
        assert!((w.value(1.0) - 2.0).abs() < 1e-12);
        let t = Signal::Table {
            t: vec![0.0, 1.0],
            y: vec![0.0, 10.0],
        };
        assert_eq!((t.value(0.25), t.value(5.0)), (2.5, 10.0));
    }
}
