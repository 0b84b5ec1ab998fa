// warning[W0136]: 16:13
// warning[W0136]: 17:20
// warning[W0136]: 18:32
// warning[W0136]: 21:16
// warning[W0136]: 22:25
// warning[W0136]: 24:17
// warning[W0136]: 28:19
// warning[W0136]: 29:27
// error[E0137]: 30:27
// `der x` has x's unit per second; a limit has the state's unit; a mode's conditions compare like
// units; a split has its partner's unit; a relation block's `let` takes its value's unit and an
// assignment must match its target; a table's first column has the unit of the value read.
class D {
    state v: m/s = 0; pole x: m; pole F: N; param m: kg = 1; pole p: Pa;
    var a: m/s2 = F / m;
    der v = x;
    limit v in [0, 2 [m]];
    mode open = false { on p > 1e5 [N]; off p < 1e5; }
    rel (q) from (x, p) {
        let s = x * 2;
        if s > 1 [s] {
            q = s * p + p;
        } else {
            q = p;
        }
    }
    pole q: Pa*m;
    split pe: m = p start 1;
    var t: Pa = interp(x, [0 [s], 1, 2], [1 [Pa], 2, 3]);
    var u: Pa = interp(x, [0 [mm], 1], [1, 2]) * p;
}
