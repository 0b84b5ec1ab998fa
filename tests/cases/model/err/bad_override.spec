// error[E0122]: 4:10
class A { param d = 1; pole p; p = d; }
scheme S {
    a: A(dd = 2);
}
