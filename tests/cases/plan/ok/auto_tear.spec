// The loop of split_loop.spec with no split declared: the planner tears it automatically.
class ResH {
    param R: Pa*s/m3 = 1e9;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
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

class Node {
    pole Qa: m3/s;
    pole Qb: m3/s;
    Qa = Qb;
}

scheme AutoTear {
    src: Source;
    r1: ResH;
    n: Node;
    r2: ResH(R = 2e9);
    tank: Tank;
    connect src.p = r1.p1;
    connect r1.p2 = r2.p1;
    connect r1.Q = n.Qa;
    connect n.Qb = r2.Q;
    connect r2.p2 = tank.p;
    static {
        record r1.Q, r1.p2;
    }
}
