// Every construct of the language at least once.
package demo.all;

use demo.all.*;

/// A base with shared formulas.
///
/// Second doc line.
class Base {
    /// nominal drop
    param dpn: Pa = 2e5;
    param Qn: m^3/s = 1e-3;
    param k = dpn / Qn * 2;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
}

class Valve extends Base {
    input u: 1 = 0.5;
    var R: Pa*s/m3 = dpn / Qn;
    var dp: Pa;
    var g;
    dp = p1 - p2;
    p1 - p2 = R * Q * u;
    g = if dp > 0 && u >= 0.1 || !(u < 0) then sqrt(abs(dp)) else -dp ^ 2 / dpn ^ 1.5;
    rel (y, z) from (dp, u) {
        let a = dp * 2;
        let n = 0;
        repeat 10 {
            n = n + 1;
            if n >= 3 {
                break;
            }
        }
        if a > 1 {
            y = a;
        } else if a < -1 {
            y = -a;
        } else {
            y = 0;
        }
        z = interp(u, [0, 0.5, 1], [0, 1e-3, 2.5e-3]) + n;
    }
    var y;
    var z;
}

class Mass {
    param m: kg = 1;
    param c: N/m = 100;
    param ymax: m = 0.01;
    pole F: N;
    state y: m = 0;
    state v: m/s;
    der y = v;
    der v = (F - c * y) / m - signv(v, 1e-7);
    limit y in [0, ymax];
    split Fe: N = F start 0;
    mode open = false {
        on y > 0.5 * ymax;
        off y < 0.1 * ymax;
    }
}

class Source {
    param p0: Pa = 1e5;
    pole p: Pa;
    p = p0;
}

class ForceSource {
    param F0: N = 0;
    pole F: N;
    F = F0;
}

class Sink {
    param Q0: m3/s = 1e-4;
    pole Q: m3/s;
    Q = Q0;
}

/// Everything wired together.
scheme All {
    use demo.all.Valve;
    src: Source(p0 = 2e5);
    v: Valve(dpn = 1e5, u = 0.8);
    snk: Sink;
    m: Mass(y = 0.001, m = 2,);
    f: ForceSource(F0 = 1);
    connect src.p = v.p1;
    connect v.Q = snk.Q;
    connect m.F = f.F;
    static {
        sweep src.p0 from 1e5 to 2e5 points 11;
        sweep v.u over [0.2, 0.5, 1];
        record v.Q, v.p2;
        plot "flow" v.Q against src.p0;
    }
    dynamic {
        method rk4;
        step 1e-6;
        until 3;
        init steady;
        tolerance rel 1e-6 abs 1e-9;
        input v.u = pulse(base = 0.1, height = 0.5, at = 1, rise = 0.01, hold = 1, fall = 0.01);
        record m.y, m.v every 1e-3;
        record v.Q each 10;
        plot "position" m.y against time;
    }
}
