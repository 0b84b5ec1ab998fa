// warning[W0136]: 11:15
// warning[W0136]: 13:22
// warning[W0136]: 15:31
// warning[W0136]: 17:17
// error[E0137]: 19:10
// An equation whose two sides differ in dimension warns at the side that differs; so do the
// terms of a sum, the branches of `if`, the arguments of `min`; a scale is an error.
class R {
    pole p1: Pa; pole p2: Pa; pole Q: m3/s;
    param R: Pa*s/m3 = 1e9; param m: kg = 2;
    p1 - p2 = R * Q * m;
    var a: Pa;
    a = p1 + R * Q + Q;
    var b: Pa;
    b = if Q > 0 then p1 else Q;
    var c: Pa;
    c = min(p1, 2 * Q) + p2;
    param p0: bar = 100;
    p1 = p0;
}
