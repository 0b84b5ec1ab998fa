/// A laminar resistor between two pressure sources.
package demo.laminar;

/// A pressure source.
class PressureSource {
    param p0: Pa = 1e5;
    pole p: Pa;
    p = p0;
}

/// A laminar resistor: the pressure drop is proportional to the flow.
class ResL {
    param R: Pa*s/m3 = 1e9;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    p1 - p2 = R * Q;
}

scheme Laminar {
    high: PressureSource(p0 = 3e5);
    low: PressureSource;
    r: ResL(R = 2e9);
    connect high.p = r.p1;
    connect r.p2 = low.p;
    static {
        sweep high.p0 from 1e5 to 5e5 points 5;
        record r.Q;
        plot "flow" r.Q against high.p0;
    }
}
