// error[E0301]: 9:5
// A tank drains below the level where the outflow law holds: `sqrt` of a negative number is
// not a number; the run stops with the equation that computed it, and keeps the rows so far.
class Tank {
    param A = 1;
    state h = 1;
    var q;
    der h = -1 - q / A;
    q = sqrt(h - 0.5);
}

scheme Drain {
    t: Tank;
    dynamic {
        until 1;
        step 0.001;
        record t.h, t.q;
    }
}
