// error[E0108]: 7:9
class A { input u = 0; pole y; y = u; }
scheme S {
    a: A;
    dynamic {
        until 1;
        input a.u = pulse(height = 1);
        record a.y;
    }
}
