// error[E0001]: 5:1
class A {
    param x = 1;
    x = 2;
