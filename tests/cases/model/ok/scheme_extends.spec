/// A base scheme and a scenario that extends it: an instance replaced by another class, one
/// modified, a connection added, the process amended.
class Source {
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

/// The same poles as `ResL`, a square law.
class ResT {
    param K: Pa*s2/m6 = 1e15;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    p1 - p2 = K * Q * abs(Q);
}

scheme Base {
    param ps: Pa = 3e5;
    high: Source(p0 = ps);
    low: Source(p0 = 0);
    r: ResL;
    connect high.p = r.p1;
    connect r.p2 = low.p;
    static {
        sweep ps from 0 to 3e5 points 4;
        record r.Q;
    }
}

scheme Scenario extends Base {
    param ps: Pa = 2e5;
    r: ResT;
    low(p0 = 1e4);
    gauge: ResL(R = 1e12);
    connect gauge.p1 = r.p1;
    connect gauge.p2 = r.p2;
    static extends {
        sweep ps from 0 to 2e5 points 3;
        record gauge.Q;
    }
}
