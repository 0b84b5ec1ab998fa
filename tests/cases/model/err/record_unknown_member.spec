// error[E0121]: 5:23
class A { param x = 1; pole p; p = x; }
scheme S {
    a: A;
    static { record a.pp; }
}
