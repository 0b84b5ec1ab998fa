// error[E0113]: 5:10
class A {
    pole a;
    pole b;
    rel (b) from (a) {
        if a > 0 {
            b = a;
        }
    }
}
