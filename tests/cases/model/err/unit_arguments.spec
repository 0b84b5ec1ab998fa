// error[E0137]: 13:16
// warning[W0136]: 14:15
// error[E0137]: 15:15
// error[E0137]: 9:41
// error[E0137]: 9:55
// An instance's arguments and a scheme parameter's value are checked like equations: against
// the parameter's unit, with the scheme's parameters' units (once per declaration in a class).
class T { param p0: Pa = 1e5; param l: m = 1; pole p: Pa; p = p0; }
class Two { param q: bar = 2; a: T(p0 = q); b: T(p0 = q); }
scheme S {
    param pb: bar = 3;
    param len: mm = 10;
    t1: T(p0 = pb);
    t2: T(l = pb);
    t3: T(l = len);
    t4: T(p0 = pb * 1e5 [Pa/bar], l = len / 1000 [mm/m]);
    w1: Two;
    w2: Two;
    param pc: Pa = pb * 1e5 [Pa/bar];
}
