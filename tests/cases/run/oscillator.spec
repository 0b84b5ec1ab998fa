// A mass on a spring with a damper, released from x0 at rest.
class Oscillator {
    param m: kg = 2;
    param c: N/m = 800;
    param d: N*s/m = 8;
    state x: m = 0.01;
    state v: m/s = 0;
    der x = v;
    der v = -(c * x + d * v) / m;
}

scheme Released {
    o: Oscillator;
    dynamic {
        method rk4;
        step 1e-4;
        until 1;
        record o.x, o.v every 1e-3;
    }
}
