// warning[W0127]: 9:19
// error[E0106]: 4:27
// Connecting the same two poles twice is a warning; the error is the unknown name.
class A { pole p: Pa; p = zz; }
class B { pole p: Pa; }
scheme S {
    a: B; b: B;
    connect a.p = b.p;
    connect b.p = a.p;
}
