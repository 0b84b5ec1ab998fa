// error[E0126]: 6:13
class A { pole p: Pa; }
class B { pole Q: m3/s; }
scheme S {
    a: A; b: B;
    connect a.p = b.Q;
}
