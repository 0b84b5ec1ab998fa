// error[E0120]: 5:19
class A { pole p: Pa; }
scheme S {
    a: A;
    connect a.p = b.p;
}
