// error[E0116]: 3:11
class A {
    param a = b + 1;
    param b = a * 2;
    pole p;
    p = a;
}
scheme S { x: A; }
