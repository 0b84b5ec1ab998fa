// error[E0106]: 5:15
class A {
    pole p1: Pa;
    pole p2: Pa;
    p1 = p2 + dP;
}
