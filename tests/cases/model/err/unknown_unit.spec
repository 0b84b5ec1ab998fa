// warning[W0117]: 5:13
// error[E0106]: 6:9
// A unit that is not known is a warning, and the unit is kept as written; the error is the name.
class A {
    pole p: furlong;
    p = q;
}
