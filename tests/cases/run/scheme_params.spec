// Scheme parameters: a supply pressure and a scale that the second resistor reads, through a
// scheme parameter defined by another (`R2`) and through an argument (`k`).
class Source {
    param p0: Pa = 1e5;
    pole p: Pa;
    p = p0;
}
class ResL {
    param R: Pa*s/m3 = 1e9;
    param k = 1;
    param Rk = R * k;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    p1 - p2 = Rk * Q;
}
scheme S {
    /// supply pressure
    param ps: Pa = 3e5;
    param scale = 2;
    param R2: Pa*s/m3 = 1e9 * scale;
    high: Source(p0 = ps);
    low: Source(p0 = 0);
    r1: ResL;
    r2: ResL(R = R2, k = scale / 2);
    connect high.p = r1.p1;
    connect r1.p2 = r2.p1;
    connect r1.Q = r2.Q;
    connect r2.p2 = low.p;
    static {
        sweep scale over [1, 2, 4];
        record r1.Q, r2.Rk, ps;
    }
}
