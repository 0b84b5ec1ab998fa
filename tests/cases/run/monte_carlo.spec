// A Monte Carlo study of a laminar resistor fed by a flow source into a tank: p = R Q, with
// R normal (mean 2e9, sd 1e8) and Q uniform over [1e-4, 2e-4], 2,000 samples; and a Latin
// hypercube of the same two over [1.8e9, 2.2e9] and [1e-4, 2e-4].
use hydraulics.basic.*;

scheme MonteCarlo {
    src: FlowSource(Q0 = 1e-4);
    r: ResL(dpn = 2e5, Qn = 1e-4);
    tank: Tank;
    connect src.Q = r.Q;
    connect r.p2 = tank.p;
    static {
        sweep r.dpn random normal(2e5, 1e4) points 2000 seed 11;
        sweep src.Q0 random uniform(1e-4, 2e-4) points 2000 seed 11;
        record r.p1 in bar, r.R;
    }
}

scheme Hypercube {
    src: FlowSource(Q0 = 1e-4);
    r: ResL(dpn = 2e5, Qn = 1e-4);
    tank: Tank;
    connect src.Q = r.Q;
    connect r.p2 = tank.p;
    static {
        sample lhs points 100 seed 5 {
            r.dpn in [1.8e5, 2.2e5];
            src.Q0 in [1e-4, 2e-4];
        }
        record r.p1;
    }
}
