// Two circuits that do not touch; the goal needs only the first, so the second is not planned.
use hydraulics.basic.*;

scheme Pruning {
    high: PressureSource(p0 = 2e5);
    r: ResL;
    tank: Tank;
    pump: FlowSource;
    r2: ResL;
    tank2: Tank;
    connect high.p = r.p1;
    connect r.p2 = tank.p;
    connect pump.Q = r2.Q;
    connect r2.p2 = tank2.p;
    static {
        record r.Q;
    }
}
