// The feed circuit's parts that the steady scheme does not use, and the feed pump, alone: a
// pressure source drives a HoseH_Q, the check valve and the cooler into the tank (the flow is
// what the three drops leave); a feed pump turns at a swept speed against a swept pressure.
use hydraulics.basic.*;
use transmission.feed.*;

class Speed {
    input om: rad/s = 150;
    pole out: rad/s;
    out = om;
}

scheme FeedParts {
    src: PressureSource(p0 = 2e5);
    hq: HoseH_Q;
    cv: CheckValveSt;
    co: Cooler;
    tank: Tank;
    connect src.p = hq.p1;
    connect hq.p2 = cv.p1;
    connect hq.Q2 = cv.Q1;
    connect cv.p2 = co.p1;
    connect cv.Q2 = co.Q1;
    connect co.p2 = tank.p;
    shaft: Speed;
    delivery: PressureSource(p0 = 1e6);
    pc: FeedPump;
    drain: Tank;
    connect shaft.out = pc.om;
    connect delivery.p = pc.p1;
    connect drain.p = pc.p2;
    static {
        sweep src.p0 over [1.5e5, 3e5, 6e5, 1.2e6];
        sweep shaft.om over [100, 160];
        sweep delivery.p0 over [5e5, 2e6];
        record hq.p1, hq.p2, hq.Q1, hq.RL, hq.RT, hq.nu, hq.rho, cv.p1, cv.p2, co.p1, co.p2, co.Q2;
        record pc.Q, pc.M;
    }
}
