// error[E0001]: 3:15
class A {
    pole p: Pa
    pole q: Pa;
}
