// error[E0108]: 4:9
class A {
    pole p: Pa;
    p = atan2(1);
}
