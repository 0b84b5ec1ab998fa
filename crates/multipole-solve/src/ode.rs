//! Time integration: the system of state derivatives, hard stops, and the classical fixed-step
//! fourth-order Runge-Kutta method.

/// States and their derivatives: `dy = f(t, y)`.
pub trait OdeSystem {
    fn dim(&self) -> usize;
    /// Writes the derivatives at time `t` and states `y` into `dy`.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
}

/// A hard stop: state `state` stays in `[lo, hi]`. When its derivative is another state (a
/// position whose `der` is its velocity), `rate` names that state: at the stop the velocity is
/// zeroed and its own rate cut while it pushes into the stop, so a body pressed onto a seat stays
/// there at rest until the forces lift it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    pub state: usize,
    pub lo: f64,
    pub hi: f64,
    pub rate: Option<usize>,
}

/// Cuts the rates that push a state into its stop (call after every evaluation of `f`).
pub fn cut_rates(stops: &[Stop], y: &[f64], dy: &mut [f64]) {
    for s in stops {
        let x = y[s.state];
        if x <= s.lo {
            if dy[s.state] < 0.0 {
                dy[s.state] = 0.0;
            }
            if let Some(v) = s.rate
                && y[v] <= 0.0
                && dy[v] < 0.0
            {
                dy[v] = 0.0;
            }
        } else if x >= s.hi {
            if dy[s.state] > 0.0 {
                dy[s.state] = 0.0;
            }
            if let Some(v) = s.rate
                && y[v] >= 0.0
                && dy[v] > 0.0
            {
                dy[v] = 0.0;
            }
        }
    }
}

/// Puts states back into their stops and stops the velocities that push into them (call after
/// every step).
pub fn apply_stops(stops: &[Stop], y: &mut [f64]) {
    for s in stops {
        if y[s.state] <= s.lo {
            y[s.state] = s.lo;
            if let Some(v) = s.rate
                && y[v] < 0.0
            {
                y[v] = 0.0;
            }
        } else if y[s.state] >= s.hi {
            y[s.state] = s.hi;
            if let Some(v) = s.rate
                && y[v] > 0.0
            {
                y[v] = 0.0;
            }
        }
    }
}

/// The classical fourth-order Runge-Kutta method with a fixed step; its buffers are kept so that
/// a step allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(n: usize) -> Rk4 {
        Rk4 {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
    }

    /// Advances `y` from `t` to `t + h`.
    #[allow(clippy::needless_range_loop)] // reason: each stage reads and writes parallel arrays by index
    pub fn step(
        &mut self,
        sys: &mut impl OdeSystem,
        stops: &[Stop],
        t: f64,
        y: &mut [f64],
        h: f64,
    ) {
        let n = y.len();
        sys.rhs(t, y, &mut self.k1);
        cut_rates(stops, y, &mut self.k1);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2);
        cut_rates(stops, &self.tmp, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3);
        cut_rates(stops, &self.tmp, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = y[i] + h * self.k3[i];
        }
        sys.rhs(t + h, &self.tmp, &mut self.k4);
        cut_rates(stops, &self.tmp, &mut self.k4);
        for i in 0..n {
            y[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        apply_stops(stops, y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl OdeSystem for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -y[0];
        }
    }

    #[test]
    fn rk4_is_fourth_order_on_exponential_decay() {
        let err = |h: f64| {
            let mut y = [1.0];
            let mut rk = Rk4::new(1);
            let n = (1.0 / h).round() as usize;
            for k in 0..n {
                rk.step(&mut Decay, &[], k as f64 * h, &mut y, h);
            }
            (y[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    /// A falling body on a floor at 0: it comes to rest there.
    struct Fall;
    impl OdeSystem for Fall {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -9.81;
        }
    }

    #[test]
    fn a_body_on_its_stop_rests_there() {
        let stops = [Stop {
            state: 0,
            lo: 0.0,
            hi: 1.0,
            rate: Some(1),
        }];
        let mut y = [0.1, 0.0];
        let mut rk = Rk4::new(2);
        for k in 0..1000 {
            rk.step(&mut Fall, &stops, k as f64 * 1e-3, &mut y, 1e-3);
        }
        assert_eq!(y, [0.0, 0.0]);
    }
}
