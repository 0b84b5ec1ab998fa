// error[E0106]: 5:10
// error[E0107]: 6:10
// error[E0121]: 11:15
class A {
    p1 = p9;
    p2 = foo(p1);
    pole p1; pole p2;
}
scheme S {
    a: A; b: A;
    connect a.p1 = b.p7;
}
