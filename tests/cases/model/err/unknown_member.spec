// error[E0121]: 6:21
class A { pole p: Pa; }
scheme S {
    a: A;
    b: A;
    connect a.p = b.q;
}
