// An orifice law used backwards: the flow is imposed, so the equation is solved for the
// downstream pressure, through its square root.
class Orifice {
    param mu = 0.7;
    param d: m = 1e-3;
    param rho: kg/m3 = 870;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    Q = mu * pi * d^2 / 4 * sqrt(2 * (p1 - p2) / rho);
}

class Source {
    param p0: Pa = 1e7;
    pole p: Pa;
    p = p0;
}

class FlowSource {
    param Q0: m3/s = 1e-5;
    pole Q: m3/s;
    Q = Q0;
}

scheme Inverted {
    src: Source;
    o: Orifice;
    pump: FlowSource;
    connect src.p = o.p1;
    connect o.Q = pump.Q;
    static {
        sweep pump.Q0 from 0 to 2e-5 points 5;
        record o.p2;
    }
}
