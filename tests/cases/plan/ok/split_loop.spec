// A loop broken by the split variables the resistor class declares (the authors' "suffix e").
/// A resistor in H causality: it computes its inlet pressure `p1` from the outlet and the flow,
/// and hands `p1e` to its upstream neighbour, iterated until it equals `p1`.
class ResHs {
    param R: Pa*s/m3 = 1e9;
    split p1e: Pa = p1 start 1e5;
    pole p2: Pa;
    pole Q: m3/s;
    var p1: Pa;
    p1 = p2 + R * Q;
}

class Source {
    param p0: Pa = 3e5;
    pole p: Pa;
    p = p0;
}

class Tank {
    pole p: Pa;
    p = 0;
}

/// A node where two series resistors meet: one flow.
class Node {
    pole Qa: m3/s;
    pole Qb: m3/s;
    Qa = Qb;
}

scheme SplitLoop {
    src: Source;
    r1: ResHs;
    n: Node;
    r2: ResHs(R = 2e9);
    tank: Tank;
    connect src.p = r1.p1e;
    connect r1.p2 = r2.p1e;
    connect r1.Q = n.Qa;
    connect n.Qb = r2.Q;
    connect r2.p2 = tank.p;
    static {
        iterate method fixed max 200 adjust 0.5;
        record r1.Q, r1.p2;
    }
}
