// error[E0001]: 3:19
class A {
    param x = 1 + * 2;
}
