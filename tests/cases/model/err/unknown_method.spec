// error[E0132]: 6:16
class A { state y = 1; der y = -y; }
scheme S {
    a: A;
    dynamic {
        method euler2;
        record a.y;
    }
}
