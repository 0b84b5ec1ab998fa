// A volume discharging through a laminar resistor into a tank: p(t) = p0 exp(-t / (R C)).
use hydraulics.basic.*;

scheme Discharge {
    vol: Volume(V = 1e-3, beta = 6.1e-10, p = 1e7);
    r: ResL(dpn = 2e5, Qn = 1e-4);
    tank: Tank;
    none: FlowSource(Q0 = 0);
    connect none.Q = vol.Qin;
    connect vol.p = r.p1;
    connect vol.Qout = r.Q;
    connect r.p2 = tank.p;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.005;
        record vol.p every 1e-4;
    }
}
