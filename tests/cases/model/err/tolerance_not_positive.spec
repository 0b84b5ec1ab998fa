// error[E0132]: 9:32
class A {
    state x = 1;
    der x = -x;
}
scheme S {
    a: A;
    dynamic {
        tolerance rel 1e-6 abs 0;
        until 1;
    }
}
