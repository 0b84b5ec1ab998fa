// error[E0201]: 13:5
// The resistor's outlet is not connected: its pressure cannot be computed.
class ResL {
    param R: Pa*s/m3 = 1e9;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    p1 - p2 = R * Q;
}
class Source { param p0: Pa = 1e5; pole p: Pa; p = p0; }
scheme Dangling {
    src: Source;
    r: ResL;
    connect src.p = r.p1;
    static { record r.Q; }
}
