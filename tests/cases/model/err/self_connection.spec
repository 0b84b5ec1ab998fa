// error[E0124]: 5:19
class A { pole p: Pa; }
scheme S {
    a: A;
    connect a.p = a.p;
}
