// Two nested loops: the outer one broken by a declared split, the inner one (inside the
// resistor, where the resistance depends on the mean pressure) torn automatically. The
// relaxed fixed point nests the inner loop inside the outer one, as the authors' process
// managers do.
class ResHp {
    param R0: Pa*s/m3 = 1e9;
    param k: 1/Pa = 1e-7;
    split p1e: Pa = p1 start 1e5;
    pole p2: Pa;
    pole Q: m3/s;
    var p1: Pa;
    var pm: Pa;
    var R: Pa*s/m3;
    pm = (p1 + p2) / 2;
    R = R0 * (1 + k * pm);
    p1 = p2 + R * Q;
}

class FlowSource {
    param Q0: m3/s = 1e-4;
    pole Q: m3/s;
    Q = Q0;
}

class Source {
    param p0: Pa = 3e5;
    pole p: Pa;
    p = p0;
}

class Orifice {
    param K: Pa*s^2/m^6 = 1e13;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    Q = sqrt((p1 - p2) / K);
}

class Tank {
    pole p: Pa;
    p = 0;
}

scheme Nested {
    src: Source;
    o: Orifice;
    r: ResHp;
    tank: Tank;
    connect src.p = o.p1;
    connect o.p2 = r.p1e;
    connect o.Q = r.Q;
    connect r.p2 = tank.p;
    static {
        iterate method fixed max 1000;
        record r.Q, r.p1, r.pm;
    }
}
