// error[E0132]: 5:29
class A { param k = 1; pole p; p = k; }
scheme S {
    a: A;
    static { iterate adjust 1.5; record a.p; }
}
