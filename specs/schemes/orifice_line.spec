/// A tube, an orifice, a second tube and a volume, draining to the tank through a laminar
/// restrictor: the inlet pressure steps from 50 to 100 bar at 5 ms. Volume meters count what
/// comes in and what goes out, so the stored volume (the capacitances times their pressure
/// rise) can be checked against them.
use hydraulics.basic.*;
use hydraulics.tubes.*;
use hydraulics.resistors.*;

scheme OrificeLine {
    inlet: PressureSource(p0 = 5e6);
    t1: TubeG(d = 0.016, l = 2);
    orifice: ResY_c(d = 4e-3);
    t2: TubeH(d = 0.016, l = 3);
    vol: VeZ(V = 2e-3);
    drain: ResY_g(dpN = 5e6, QN = 5e-4);
    tank: Tank;
    fed: VolumeMeter;
    drained: VolumeMeter;
    connect inlet.p = t1.p1;
    connect t1.p2 = orifice.p1;
    connect t1.Q2 = orifice.Q1;
    connect orifice.p2 = t2.p1;
    connect orifice.Q2 = t2.Q1;
    connect t2.p2 = vol.p1;
    connect t2.Q2 = vol.Q1;
    connect vol.p2 = drain.p1;
    connect vol.Q2 = drain.Q1;
    connect drain.p2 = tank.p;
    connect fed.Q = t1.Q1;
    connect drained.Q = drain.Q1;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.1;
        init steady;
        input inlet.p0 = step(before = 5e6, after = 1e7, at = 0.005, rise = 0.002);
        record t1.p1, t1.p2, t2.p1, vol.p1, t1.Q1, t2.Q1, t2.Q2, drain.Q1,
            fed.V, drained.V, t1.C, t2.C, vol.C, t1.k1, t2.k1 every 1e-5;
        plot "pressures" t1.p1, t1.p2, t2.p1, vol.p1 against time;
        plot "flows" t1.Q1, t2.Q1, t2.Q2, drain.Q1 against time;
        plot "volumes" fed.V, drained.V against time;
    }
}
