// error[E0132]: 10:9
class A {
    param k = 1;
    var y;
    y = 2 * k;
}
scheme S {
    a: A;
    static {
        tolerance rel 1e-6;
        sweep a.k over [1, 2];
    }
}
