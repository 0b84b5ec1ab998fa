// error[E0132]: 12:9
// error[E0132]: 16:9
// error[E0132]: 17:9
// error[E0132]: 18:31
// Summaries belong in a dynamic process and are plotted against a swept variable; a surface's
// axes are time and a swept variable; a figure shows either variables or summaries.
class V { param k: 1/s = 1; state x: 1 = 1; der x = -k * x; }
scheme S {
    v: V;
    static {
        sweep v.k over [1, 2];
        summary max v.x;
    }
    dynamic {
        sweep v.k over [1, 2];
        plot "peak" max v.x against time;
        surface "x" v.x against time, v.x;
        plot "mixed" max v.x, v.x against v.k;
    }
}
