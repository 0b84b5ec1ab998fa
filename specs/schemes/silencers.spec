/// A pressure line with a dead-end side branch (a "silencer") at each end: the inlet pressure
/// pulsates at 100 Hz around 100 bar; the side branches are 3.5 m long, near a quarter of the
/// wavelength, so they take up much of the pulsation. Compare the outlet with and without
/// them by setting their lengths to a few centimetres.
use hydraulics.basic.*;
use hydraulics.tubes.*;
use hydraulics.resistors.*;
use hydraulics.junctions.*;

scheme Silencers {
    inlet: PressureSource(p0 = 1e7);
    jin: IEH3_12;
    branch_in: Tug(d = 0.02, l = 3.5);
    t1: TubeG(d = 0.016, l = 2);
    t2: TubeG(d = 0.016, l = 2);
    t3: TubeG(d = 0.016, l = 2);
    jout: IEH3_21;
    branch_out: Tuh(d = 0.02, l = 3.5);
    load: ResY_h(dpN = 5e6, QN = 4e-4);
    tank: Tank;
    connect inlet.p = jin.p1;
    connect jin.p2 = t1.p1;
    connect jin.Q2 = t1.Q1;
    connect jin.p3 = branch_in.p1;
    connect jin.Q3 = branch_in.Q1;
    connect t1.p2 = t2.p1;
    connect t1.Q2 = t2.Q1;
    connect t2.p2 = t3.p1;
    connect t2.Q2 = t3.Q1;
    connect t3.p2 = jout.p1;
    connect t3.Q2 = jout.Q1;
    connect jout.p2 = branch_out.p2;
    connect jout.Q2 = branch_out.Q2;
    connect jout.p3 = load.p1;
    connect jout.Q3 = load.Q1;
    connect load.p2 = tank.p;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.2;
        init steady;
        input inlet.p0 = sine(offset = 1e7, amplitude = 1e6, freq = 100);
        record inlet.p, t3.p2, branch_in.p2, branch_out.p1, jin.Q1, load.Q1, branch_in.Q1,
            branch_out.Q2 every 5e-5;
        plot "pressures" inlet.p, t3.p2 against time;
        plot "side branches" branch_in.p2, branch_out.p1 against time;
        plot "flows" jin.Q1, load.Q1, branch_in.Q1, branch_out.Q2 against time;
    }
}
