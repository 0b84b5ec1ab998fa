// error[E0138]: 11:35
// error[E0138]: 12:23
// error[E0138]: 13:23
// error[E0138]: 13:35
// error[E0138]: 14:37
// A variable is shown in a unit of its own dimension, known by name, once per CSV.
class V { pole p: Pa; pole q; p = 1; q = 2; }
scheme S {
    v: V;
    static {
        record v.p in MPa, v.p in m;
        record v.q in bar;
        record v.p in bar, v.p in furlong;
        plot "p" v.p in bar, v.p in MPa against v.q;
    }
}
