/// A small composite: a pair of laminar resistors as a subsystem with ports, an array of pairs
/// joined by a loop, one element modified, a shared parameter, flow ports closing a branch
/// point without a junction class.
class R {
    param rho: kg/m3 = 870;
    param k: Pa*s/m3 = 1e9;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    port a = (p1, flow Q);
    port b = (p2, flow -Q);
    p1 - p2 = k * Q;
}

class Source {
    param p0: Pa = 1e5;
    pole p: Pa;
    pole Q: m3/s;
    port b = (p, flow -Q);
    p = p0;
}

class Tank {
    pole p: Pa;
    pole Q: m3/s;
    port a = (p, flow Q);
    p = 0;
}

/// Two resistors in series; the second's resistance is `ratio` times the first's.
class Pair {
    param k: Pa*s/m3 = 1e9;
    param ratio = 2;
    shared param rho: kg/m3 = 860;
    r1: R(k = k);
    r2: R(k = k * ratio);
    port a = r1.a;
    port b = r2.b;
    connect r1.b = r2.a;
}

scheme Composed {
    param k0: Pa*s/m3 = 2e9;
    s: Source(p0 = 3e5);
    pairs: Pair[3](k = k0);
    pairs[2](ratio = 3);
    tank: Tank;
    side: R(k = 4e9);
    for i in 1..2 {
        connect pairs[i].b = pairs[i + 1].a;
    }
    connect s.b = pairs[1].a = side.a;
    connect pairs[3].b = side.b = tank.a;
    static {
        record pairs[*].r1.Q, side.Q, s.Q, pairs[2..3].r2.k;
    }
}
