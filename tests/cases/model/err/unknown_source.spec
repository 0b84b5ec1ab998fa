// error[E0131]: 7:21
class A { input u = 0; pole y; y = u; }
scheme S {
    a: A;
    dynamic {
        until 1;
        input a.u = square(height = 1);
    }
}
