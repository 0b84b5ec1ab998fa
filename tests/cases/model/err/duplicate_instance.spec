// error[E0123]: 5:5
class A { pole p; }
scheme S {
    a: A;
    a: A;
}
