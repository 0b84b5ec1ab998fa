// error[E0130]: 5:20
class A { param k = 1; pole p; p = k; }
scheme S {
    a: A;
    static { sweep a.p from 0 to 1 points 3; record a.p; }
}
