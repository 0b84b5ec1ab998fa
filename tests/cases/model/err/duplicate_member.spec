// error[E0105]: 4:10
class A {
    pole p: Pa;
    pole p: Pa;
}
