/// A design study after the authors' `28TubeG_p1_step_3D` demo: a line of 28 TubeG segments of
/// 0.5 m (d = 20 mm, steel wall 2 mm), HLP46 at 40 °C, closed by a laminar resistor to the
/// tank. The inlet pressure steps from 100 bar by `dp` at 5 ms (rising over 2 ms), and the
/// study sweeps the step's height over 0 to 20 bar in 5 values: one transient per height, the
/// outlet pressure over time and height as a surface, the peak outlet pressure against the
/// height. The dimensions are this example's; the demo's are not in the reference.
use hydraulics.basic.*;
use hydraulics.tubes.*;

scheme LineStepSweep {
    /// the inlet pressure step's height
    param dp: Pa = 1e6;
    inlet: PressureSource(p0 = 1e7);
    t: TubeG[28](d = 0.02, l = 0.5);
    out: ResL(dpn = 1e7, Qn = 5e-4);
    tank: Tank;
    connect inlet.p = t[1].p1;
    for i in 1..27 {
        connect t[i].b = t[i + 1].a;
    }
    connect t[28].p2 = out.p1;
    connect t[28].Q2 = out.Q;
    connect out.p2 = tank.p;
    dynamic {
        sweep dp from 0 to 2e6 points 5;
        method rk4;
        step 1e-5;
        until 0.05;
        init steady;
        input inlet.p0 = step(before = 1e7, after = 1e7 + dp, at = 0.005, rise = 0.002);
        record t[1].p1 in bar, t[14].p2 in bar, t[28].p2 in bar every 1e-4;
        plot "outlet pressure" t[28].p2 in bar against time;
        summary max t[28].p2 in bar, time_of_max t[28].p2, final t[28].p2 in bar;
        plot "peak outlet pressure" max t[28].p2 in bar against dp in bar;
        surface "outlet pressure over time and step" t[28].p2 in bar against time, dp in bar;
    }
}
