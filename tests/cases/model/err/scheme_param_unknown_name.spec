// error[E0106]: 9:14
class A {
    param k = 1;
    pole p;
    p = k;
}
scheme S {
    param gain = 2;
    a: A(k = gian);
}
