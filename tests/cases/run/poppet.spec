// A poppet pressed onto its seat by a spring preload; the pressure under it ramps up from
// t = 0.5 s and lifts it once p A exceeds the preload.
class Poppet {
    param m: kg = 0.01;
    param c: N/m = 1e4;
    param F0: N = 100;
    param A: m2 = 1e-4;
    param d: N*s/m = 20;
    param ymax: m = 5e-3;
    input p: Pa = 0;
    state y: m = 0;
    state v: m/s = 0;
    der y = v;
    der v = (p * A - F0 - c * y - d * v) / m;
    limit y in [0, ymax];
}

scheme Lift {
    pop: Poppet;
    dynamic {
        method rk4;
        step 1e-5;
        until 1.5;
        input pop.p = ramp(offset = 0, slope = 2e6, at = 0.5);
        record pop.y, pop.v, pop.p every 1e-3;
    }
}
