/// A 200 m pressure line of 200 segments, written as a subsystem with an array inside: the
/// `Line` class makes its segments from its length and their number, joins each to the next
/// by its ports, and offers its two ends as ports. The inlet pressure steps from 100 to 120 bar
/// at 10 ms; the outlet draws 0.1 l/s. The wave takes l/c, about 0.145 s, to cross the line.
/// Integrated with BDF over the plan's sparse Jacobian (the 400 states are a chain).
use hydraulics.basic.*;
use hydraulics.tubes.*;

/// A line of `n` TubeG segments of equal length `len / n`, diameter `d`; ports `a` (inlet)
/// and `b` (outlet).
class Line {
    /// number of segments (fixes the structure: change it in the file)
    param n = 200;
    /// total length
    param len: m = 200;
    /// inner diameter
    param d: m = 0.02;
    t: TubeG[n](d = d, l = len / n);
    /// inlet: `p1` and `Q1` of the first segment
    port a = t[1].a;
    /// outlet: `p2` and `Q2` of the last segment
    port b = t[n].b;
    for i in 1..n - 1 {
        connect t[i].b = t[i + 1].a;
    }
}

scheme Line200 {
    inlet: PressureSource(p0 = 1e7);
    outlet: FlowSource(Q0 = 1e-4);
    line: Line;
    connect inlet.p = line.t[1].p1;
    connect line.t[200].Q2 = outlet.Q;
    dynamic {
        method bdf;
        until 0.5;
        init steady;
        input inlet.p0 = step(before = 1e7, after = 1.2e7, at = 0.01, rise = 0.006);
        record line.t[1].p1, line.t[100].p2, line.t[200].p2, line.t[1].Q1, line.t[200].Q1 every 5e-4;
        plot "pressures" line.t[1].p1, line.t[100].p2, line.t[200].p2 against time;
        plot "flows" line.t[1].Q1, line.t[200].Q1 against time;
    }
}
