// The relief valve's two flow openings of the paper's dynamics, one the inverse of the other:
// RPPC gives the flow from the pressures at a lift, RPC_rel_dyn the inlet pressure from that
// flow at the same lift, which must be the pressure RPPC saw.
use hydraulics.basic.*;
use transmission.relief.*;

class Lift {
    input y: m = 1e-3;
    pole out: m;
    out = y;
}

scheme Openings {
    hi: PressureSource(p0 = 1e6);
    lo: PressureSource(p0 = 1e5);
    lift: Lift;
    a: RPPC;
    b: RPC_rel_dyn;
    connect hi.p = a.p1;
    connect lo.p = a.p2 = b.p2;
    connect lift.out = a.y = b.y;
    connect a.Q = b.Q;
    static {
        sweep hi.p0 over [2e5, 6e5, 1.2e6, 3e6];
        sweep lift.y over [0, 2e-4, 1e-3, 1.8e-3];
        record a.Q, a.A, a.rho, b.p1;
    }
}
