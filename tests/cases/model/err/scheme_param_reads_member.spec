// error[E0106]: 10:14
class A {
    param k = 1;
    pole p;
    p = k;
}
scheme S {
    param gain = 2;
    a: A(k = gain);
    b: A(k = a.k * gain);
}
