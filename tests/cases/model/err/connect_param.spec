// error[E0125]: 6:13
class A { param k = 1; pole p: Pa; p = k; }
scheme S {
    a: A;
    b: A;
    connect a.k = b.p;
}
