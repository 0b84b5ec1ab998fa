// error[E0132]: 11:26
// error[E0132]: 13:9
// error[E0132]: 14:16
// error[E0132]: 15:9
// The distributions are uniform, normal and lognormal; the random sweeps of a process are one
// sample, of one size; the sampling method is `lhs`; a sample has at least one point.
class V { param a: 1 = 1; param b: 1 = 2; param c: 1 = 3; pole p: 1; p = a + b + c; }
scheme S {
    v: V;
    static {
        sweep v.a random gauss(1, 0.1) points 10 seed 1;
        sweep v.b random normal(1, 0.1) points 10 seed 1;
        sweep v.c random uniform(0, 1) points 20 seed 1;
        sample sobol points 10 seed 1 { v.a in [0, 1]; }
        sweep v.c random uniform(0, 1) points 0 seed 1;
        record v.p;
    }
}
