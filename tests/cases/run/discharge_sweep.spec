// The volume discharge swept over the resistor's nominal flow (so over R = dpn / Qn) and the
// initial pressure: one transient per point, p(t) = p0 exp(-t / (R C)) at each.
use hydraulics.basic.*;

scheme DischargeSweep {
    vol: Volume(V = 1e-3, beta = 6.1e-10, p = 1e7);
    r: ResL(dpn = 2e5, Qn = 1e-4);
    tank: Tank;
    none: FlowSource(Q0 = 0);
    connect none.Q = vol.Qin;
    connect vol.p = r.p1;
    connect vol.Qout = r.Q;
    connect r.p2 = tank.p;
    dynamic {
        sweep r.Qn over [1e-4, 2e-4, 4e-4];
        sweep vol.p from 5e6 to 1e7 points 2;
        method rk4;
        step 1e-5;
        until 0.005;
        record vol.p in MPa every 1e-4;
        plot "pressure" vol.p in bar against time;
        summary max vol.p in MPa, min vol.p, final vol.p, mean vol.p, rms vol.p, time_of_min vol.p,
            final r.Q in l/min;
        plot "end pressure" final vol.p in bar, mean vol.p in bar against r.Qn;
        surface "pressure over time and flow" vol.p in bar against time, r.Qn in l/min;
    }
}
