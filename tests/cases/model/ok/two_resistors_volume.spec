/// Two resistors and a volume between them.
package demo.volume;

class PressureSource {
    param p0: Pa = 1e5;
    pole p: Pa;
    p = p0;
}

class ResL {
    param R: Pa*s/m3 = 1e9;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    p1 - p2 = R * Q;
}

/// A hydraulic volume: its pressure rises with the net inflow.
class Volume {
    param V: m3 = 1e-3;
    param beta: 1/Pa = 6.1e-10;
    pole Qin: m3/s;
    pole Qout: m3/s;
    state p: Pa = 1e5;
    der p = (Qin - Qout) / (V * beta);
}

scheme Discharge {
    src: PressureSource(p0 = 2e5);
    r1: ResL(R = 1e9);
    vol: Volume(p = 1e5);
    r2: ResL(R = 3e9);
    tank: PressureSource(p0 = 0);
    connect src.p = r1.p1;
    connect r1.p2 = vol.p = r2.p1;
    connect r1.Q = vol.Qin;
    connect vol.Qout = r2.Q;
    connect r2.p2 = tank.p;
    dynamic {
        method bdf;
        until 0.5;
        record vol.p, r1.Q every 1e-3;
        plot "pressure" vol.p against time;
    }
}
