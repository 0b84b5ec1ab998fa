// error[E0116]: 4:15
class A {
    pole p;
    param a = p + 1;
}
