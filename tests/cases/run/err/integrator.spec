// error[E0303]: 8:5
// A state that blows up in finite time (x = 1 / (1 - t)): BDF's step falls below what it can
// take before t = 1, and the run says where.
class Blow {
    state x = 1;
    var y;
    y = x * x;
    der x = y;
}

scheme BlowUp {
    b: Blow;
    dynamic {
        method bdf;
        until 2;
        record b.x;
    }
}
