// error[E0116]: 8:5
class A {
    param k;
    pole p;
    p = k;
}
scheme S {
    a: A;
}
