// error[E0110]: 4:21
class A {
    pole p1: Pa;
    split p1e: Pa = p2;
}
