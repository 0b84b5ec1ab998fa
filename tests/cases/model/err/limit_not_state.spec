// error[E0109]: 4:11
class A {
    param x = 1;
    limit x in [0, 1];
}
