// The square root of a pressure that turns negative: not a number from t = 1.
class Falling {
    state p: Pa = 1;
    pole q;
    der p = -1;
    q = sqrt(p);
}

scheme Nan {
    f: Falling;
    dynamic {
        step 1e-3;
        until 2;
        record f.q each 10;
    }
}
