// error[E0106]: 7:10
// error[E0107]: 8:10
// error[E0121]: 14:22
// Every error is reported, not only the first; an instance of a class with errors is not
// reported again.
class A {
    p1 = p9;
    p2 = foo(p1);
    pole p1; pole p2;
}
class B { pole p1; }
scheme S {
    a: A; b: B;
    connect a.p1 = b.p7;
}
