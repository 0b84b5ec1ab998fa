// error[E0132]: 6:5
class A { param k = 1; pole p; p = k; }
scheme S {
    a: A;
    static { record a.p; }
    static { record a.p; }
}
