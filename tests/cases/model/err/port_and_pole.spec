// error[E0128]: 6:20
class R { pole p1: Pa; pole p2: Pa; pole Q: m3/s; port a = (p1, flow Q); port b = (p2, flow -Q); p1 - p2 = Q; }
scheme S {
    r1: R;
    r2: R;
    connect r1.b = r2.p1;
}
