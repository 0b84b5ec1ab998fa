// error[E0114]: 6:9
class A {
    pole a;
    pole b;
    rel (b) from (a) {
        break;
        b = a;
    }
}
