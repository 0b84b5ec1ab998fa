// error[E0109]: 4:9
class A {
    var x;
    der x = 1;
}
