/// The benchmark of a sweep of transients (`docs/performance.md`): `long_line.spec` with its
/// inlet step's height swept over 64 values, one RK4 transient of 0.3 s at 1e-5 s each.
///
/// A long line: 20 TubeG segments of 1 m (d = 20 mm, steel wall 2 mm), HLP46 at 40 °C.
/// The inlet pressure steps from 100 to 120 bar at 10 ms (rising over 6 ms); the outlet
/// draws a constant 0.1 l/s. The pressure wave reaches the outlet after l/c (about 14.5 ms,
/// c about 1380 m/s from the oil's and the wall's compressibility), reflects from the
/// flow-fixed end, and rings down through the line's resistance.
use hydraulics.basic.*;
use hydraulics.tubes.*;

scheme LongLineSweep {
    /// the inlet step's height
    param dp: Pa = 2e6;
    inlet: PressureSource(p0 = 1e7);
    outlet: FlowSource(Q0 = 1e-4);
    /// The line: 20 segments, each joined to the next by its ports (`b`, the outlet `p2` and
    /// `Q2`, to `a`, the inlet `p1` and `Q1`).
    t: TubeG[20](d = 0.02, l = 1);
    connect inlet.p = t[1].p1;
    for i in 1..19 {
        connect t[i].b = t[i + 1].a;
    }
    connect t[20].Q2 = outlet.Q;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.3;
        init steady;
        sweep dp from 0 to 3e6 points 64;
        input inlet.p0 = step(before = 1e7, after = 1e7 + dp, at = 0.01, rise = 0.006);
        record t[1].p1, t[10].p2, t[20].p2, t[1].Q1, t[10].Q1, t[20].Q1 every 5e-5;
        plot "pressures" t[1].p1, t[10].p2, t[20].p2 against time;
        plot "flows" t[1].Q1, t[10].Q1, t[20].Q1 against time;
    }
}
