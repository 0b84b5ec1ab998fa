// error[E0001]: 3:19
class A {
    param x: Pa*  = 1;
}
