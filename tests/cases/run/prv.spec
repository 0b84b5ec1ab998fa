// The relief valve of the transmission alone: a swept relief flow at the feeding and the
// flushing preloads, the tank at 0.
use hydraulics.basic.*;
use transmission.relief.*;
scheme ReliefCheck {
    flow: FlowSource(Q0 = 1e-4);
    v: ReliefValveSt;
    tank: Tank;
    connect flow.Q = v.Q;
    connect v.p3 = tank.p;
    static {
        sweep flow.Q0 over [1e-7, 5.3e-5, 1.5e-4, 1.7e-4, 1.9e-4];
        sweep v.fV0 over [0.005, 0.0022];
        record v.p1, v.p2, v.lift, v.c;
    }
}
