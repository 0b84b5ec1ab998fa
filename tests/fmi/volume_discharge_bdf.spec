/// The volume discharge of `specs/schemes/volume_discharge.spec`, integrated by BDF with no
/// step given: its FMU's Co-Simulation integrates each communication step with BDF.
/// The pressure falls as exp(-t / (R * C)), with R = dpn / Qn and C = V * beta.
use hydraulics.basic.*;

scheme VolumeDischargeBdf {
    vol: Volume(V = 1e-3, p = 1e7);
    r: ResL(dpn = 2e5, Qn = 1e-4);
    tank: Tank;
    flow_in: FlowSource(Q0 = 0);
    connect flow_in.Q = vol.Qin;
    connect vol.p = r.p1;
    connect vol.Qout = r.Q;
    connect r.p2 = tank.p;
    dynamic {
        method bdf;
        until 0.01;
        record vol.p, r.Q every 1e-4;
    }
}
