// A chain: a flow source pushes through two resistors into a tank; every step is explicit.
use hydraulics.basic.*;

scheme Chain {
    pump: FlowSource(Q0 = 2e-4);
    r1: ResL(dpn = 1e5, Qn = 1e-4);
    r2: ResL(dpn = 3e5, Qn = 1e-4);
    tank: Tank;
    connect pump.Q = r1.Q = r2.Q;
    connect r1.p2 = r2.p1;
    connect r2.p2 = tank.p;
    static {
        record r1.p1, r2.p1;
    }
}
