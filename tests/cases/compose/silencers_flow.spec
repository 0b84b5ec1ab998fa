/// The silencer scheme (`specs/schemes/silencers.spec`) with flow ports and no junctions: the
/// inlet node joins three ports, the outlet node three.
use hydraulics.basic.*;
use hydraulics.tubes.*;
use hydraulics.resistors.*;

/// A pressure source that also names the flow it delivers.
class Supply extends PressureSource {
    pole Q: m3/s;
    port b = (p, flow -Q);
}

scheme SilencersFlow {
    inlet: Supply(p0 = 1e7);
    branch_in: Tug(d = 0.02, l = 3.5);
    t: TubeG[3](d = 0.016, l = 2);
    branch_out: Tuh(d = 0.02, l = 3.5);
    load: ResY_h(dpN = 5e6, QN = 4e-4);
    tank: Tank;
    connect inlet.b = t[1].a = branch_in.a;
    for i in 1..2 {
        connect t[i].b = t[i + 1].a;
    }
    connect t[3].b = branch_out.b = load.a;
    connect load.p2 = tank.p;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.2;
        init steady;
        input inlet.p0 = sine(offset = 1e7, amplitude = 1e6, freq = 100);
        record inlet.p, t[3].p2, branch_in.p2, branch_out.p1, inlet.Q, load.Q1, branch_in.Q1,
            branch_out.Q2 every 5e-5;
    }
}
