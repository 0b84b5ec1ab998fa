// A sweep of transients with a point that fails: x = exp(k t) passes 2, where ln(2 - x) is not
// a number, only for k = 2 (point 2 of 3), after t = ln 2 / 2. The other points run to the end.

class V {
    param k: 1/s = 1;
    state x: 1 = 1;
    der x = k * x;
    var y: 1 = ln(2 - x);
}

scheme FailingPoint {
    v: V;
    dynamic {
        sweep v.k over [0.1, 2, 0.2];
        method rk4;
        step 1e-3;
        until 1;
        record v.x, v.y every 0.1;
    }
}
