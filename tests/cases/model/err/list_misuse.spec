// error[E0115]: 4:13
class A {
    pole p;
    p = 1 + [1, 2];
}
