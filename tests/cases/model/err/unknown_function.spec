// error[E0107]: 4:9
class A {
    pole p: Pa;
    p = sqr(2);
}
