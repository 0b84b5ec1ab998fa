// error[E0128]: 8:25
class R { pole p1: Pa; pole p2: Pa; pole Q: m3/s; port a = (p1, flow Q); port b = (p2, flow -Q); p1 - p2 = Q; }
class M { pole p: Pa; pole m: kg/s; port a = (p, flow m); m = 0; }
scheme S {
    r: R;
    s: R;
    x: M;
    connect r.b = s.a = x.a;
}
