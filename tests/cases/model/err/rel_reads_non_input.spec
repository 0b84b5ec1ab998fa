// error[E0112]: 6:13
class A {
    pole a;
    pole b;
    rel (b) from () {
        b = a * 2;
    }
}
