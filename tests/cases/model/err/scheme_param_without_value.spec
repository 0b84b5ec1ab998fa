// error[E0116]: 7:11
class A {
    pole p;
    p = 1;
}
scheme S {
    param temp: degC;
    a: A;
}
