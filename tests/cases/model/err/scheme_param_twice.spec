// error[E0105]: 8:11
class A {
    pole p;
    p = 1;
}
scheme S {
    param temp: degC = 40;
    param temp: degC = 60;
    a: A;
}
