// Runs whose integrators or solvers try points where a value is not a number (a square root
// of a negative trial), points the method rejects: they must not end the run.

/// A tank drained through a square-root law, fed at a constant rate: p falls from 100 to the
/// level 1 where inflow and outflow balance. `der p = 1 - sqrt(p) / R`; Newton's full step from
/// p = 100 lands at p < 0, where the square root is not a number.
class Drain {
    param R = 1;
    state p = 100;
    var q;
    q = sqrt(p);
    der p = 1 - q / R;
}

scheme AtRest {
    t: Drain;
    dynamic {
        init equilibrium;
        until 1;
        step 0.01;
        record t.p, t.q;
    }
}

/// The same tank with a hundred times the outflow: p falls from 100 to its level 1e-4 in
/// about 0.2 s, and BDF's Newton iterates near the end of the fall try negative pressures.
scheme Draining {
    t: Drain(R = 0.01);
    dynamic {
        method bdf;
        tolerance rel 1e-3 abs 1e-9;
        until 1;
        record t.p every 0.01;
    }
}

/// A state that rises at unit rate into a stop at half a parameter: the stop is `half` after
/// the setup, so `--set c.L=4` moves it to 2.
class Rise {
    param L = 1;
    param half = L / 2;
    state x = 0;
    der x = 1;
    limit x in [0, half];
}

scheme Stop {
    c: Rise;
    dynamic {
        until 3;
        step 0.01;
        record c.x, c.half;
    }
}

/// RK4 with a step that does not divide the run: the last step is shorter and ends at `until`.
class Grow {
    state x = 0;
    der x = 1;
}

scheme Short {
    g: Grow;
    dynamic {
        until 0.01;
        step 0.003;
        record g.x each 1;
    }
}

/// A source whose arguments read parameters: the rate is `2 * A` (a given parameter) plus
/// `B` (derived from `A`, and read by nothing else), evaluated after `--set` and per sweep point.
class Driven {
    param A = 1;
    param B = A / 2;
    input u = 0;
    state x = 0;
    der x = u;
    var y;
    y = u;
}

scheme Drive {
    d: Driven;
    dynamic {
        until 1;
        step 0.01;
        input d.u = const(value = 2 * d.A + d.B);
        record d.x;
    }
}

scheme DriveSweep {
    d: Driven;
    static {
        sweep d.A over [1, 2, 4];
        input d.u = const(value = 2 * d.A + d.B);
        record d.y;
    }
}
