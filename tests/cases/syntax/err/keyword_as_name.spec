// error[E0001]: 3:11
class A {
    param state = 1;
}
