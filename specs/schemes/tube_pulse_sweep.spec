/// A design study after the authors' `1TubeZ_3D` demo: one TubeZ (2 m, d = 20 mm) at 100 bar,
/// fed by a flow pulse at its inlet and draining through a laminar resistor to a 100 bar
/// line, the pulse's height swept over 0 to 1.5e-4 m3/s in 15 values. One transient per height: the inlet
/// pressure over time and height as a surface, its peak against the height. The dimensions are
/// this example's.
use hydraulics.basic.*;
use hydraulics.tubes.*;

scheme TubePulseSweep {
    /// the flow pulse's height
    param h: m3/s = 1e-4;
    src: FlowSource(Q0 = 0);
    t: TubeZ(d = 0.02, l = 2, p1 = 1e7, p2 = 1e7);
    out: ResL(dpn = 5e5, Qn = 1e-4);
    tank: PressureSource(p0 = 1e7);
    connect src.Q = t.Q1;
    connect t.p2 = out.p1;
    connect t.Q2 = out.Q;
    connect out.p2 = tank.p;
    dynamic {
        sweep h from 0 to 1.5e-4 points 15;
        method rk4;
        step 1e-5;
        until 0.1;
        input src.Q0 = pulse(base = 0, height = h, at = 0.01, rise = 0.002, hold = 0.03, fall = 0.002);
        record t.p1 in bar, t.p2 in bar, t.Q3 in l/min every 2e-4;
        plot "inlet pressure" t.p1 in bar against time;
        summary max t.p1 in bar, max t.Q3 in l/min, final t.p1 in bar;
        plot "peak inlet pressure" max t.p1 in bar against h in l/min;
        surface "inlet pressure over time and pulse" t.p1 in bar against time, h in l/min;
    }
}
