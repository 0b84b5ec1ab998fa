/// The long line of `long_line_flat.spec` as a subsystem: a class `Line` holding an array of
/// segments (TubeG, which has ports) joined by a loop.
use hydraulics.basic.*;
use hydraulics.tubes.*;

class Line {
    param n = 20;
    param len: m = 20;
    t: TubeG[n](d = 0.02, l = len / n);
    port a = t[1].a;
    port b = t[20].b;
    for i in 1..n - 1 {
        connect t[i].b = t[i + 1].a;
    }
}

scheme LongLine {
    inlet: PressureSource(p0 = 1e7);
    outlet: FlowSource(Q0 = 1e-4);
    line: Line;
    connect inlet.p = line.t[1].p1;
    connect line.t[20].Q2 = outlet.Q;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.3;
        init steady;
        input inlet.p0 = step(before = 1e7, after = 1.2e7, at = 0.01, rise = 0.006);
        record line.t[1].p1, line.t[10].p2, line.t[20].p2, line.t[1].Q1, line.t[10].Q1, line.t[20].Q1 every 5e-5;
    }
}
