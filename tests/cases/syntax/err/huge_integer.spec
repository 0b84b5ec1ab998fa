// error[E0002]: 5:43
class A { param x = 1; }
scheme S {
    a: A;
    static { sweep a.x from 0 to 1 points 99999999999; }
}
