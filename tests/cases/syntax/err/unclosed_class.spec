// error[E0001]: 4:11
class A {
    param x = 1;
    x = 2;
