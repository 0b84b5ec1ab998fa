// error[E0101]: 2:17
class A extends Missing {
    pole p: Pa;
}
