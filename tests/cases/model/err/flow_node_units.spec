// error[E0126]: 11:5
// Flows meet through a port without units: the node itself finds the mismatch.
class R { pole p1: Pa; pole p2: Pa; pole Q: m3/s; port a = (p1, flow Q); port b = (p2, flow -Q); p1 - p2 = Q; }
class Plain { pole p: Pa; pole q; port a = (p, flow q); port b = (p, flow -q); q = 0; }
class M { pole p: Pa; pole m: kg/s; port a = (p, flow m); m = 0; }
scheme S {
    r: R;
    x: Plain;
    y: M;
    z: R;
    connect r.b = x.a = z.a;
    connect x.a = y.a;
}
