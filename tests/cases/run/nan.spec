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

// The same through the piecewise functions, which must pass the NaN on (f64::max would drop
// it): clamp, max and interp of the square root.
class FallingClamped {
    state p: Pa = 1;
    pole q;
    der p = -1;
    q = clamp(sqrt(p), 0, 2) + max(sqrt(p), -1) + interp(sqrt(p), [0, 1], [0, 1]);
}

scheme NanClamped {
    f: FallingClamped;
    dynamic {
        step 1e-3;
        until 2;
        record f.q each 10;
    }
}

// A parameter that is not a number, looked up in a table at check time.
class Looked {
    param t = 0 / 0;
    param y = interp(t, [0, 1], [0, 1]);
    state x = 0;
    der x = y;
}

scheme NanTable {
    l: Looked;
    dynamic {
        until 1;
        record l.x;
    }
}
