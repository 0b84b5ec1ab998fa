// A small network with the tube forms and junctions the other schemes do not use: a pump
// feeds a TubeZ into a four-port junction (a TubeY to a volume, a dead end, an orifice to
// the tank); the volume feeds a five-port junction (two orifices, a TubeG to a consumer,
// a second dead end). It starts empty (every pressure and flow 0) and fills; the pump's
// flow steps up at 5 ms.
use hydraulics.basic.*;
use hydraulics.tubes.*;
use hydraulics.resistors.*;
use hydraulics.junctions.*;

scheme Network {
    pump: FlowSource(Q0 = 5e-4);
    tz: TubeZ(d = 0.016, l = 2);
    j4: IEH4_13;
    ty: TubeY(d = 0.012, l = 3);
    dead1: Tug(d = 0.012, l = 1.5);
    o1: ResY_c(d = 2e-3);
    vol: VeZ(V = 5e-4);
    j5: IEH5_14;
    o2: ResY_d(A = 2e-6);
    tg: TubeG(d = 0.01, l = 2);
    user: FlowSource(Q0 = 5e-5);
    dead2: Tug(d = 0.01, l = 1);
    o3: ResY_e(d = 3e-3, zeta = 40);
    tank: Tank;
    pumped: VolumeMeter;
    connect pump.Q = tz.Q1 = pumped.Q;
    connect tz.p2 = j4.p1;
    connect tz.Q2 = j4.Q1;
    connect j4.p2 = ty.p1;
    connect j4.Q2 = ty.Q1;
    connect j4.p3 = dead1.p1;
    connect j4.Q3 = dead1.Q1;
    connect j4.p4 = o1.p1;
    connect j4.Q4 = o1.Q1;
    connect ty.p2 = vol.p1;
    connect ty.Q2 = vol.Q1;
    connect vol.p2 = j5.p1;
    connect vol.Q2 = j5.Q1;
    connect j5.p2 = o2.p1;
    connect j5.Q2 = o2.Q1;
    connect j5.p3 = tg.p1;
    connect j5.Q3 = tg.Q1;
    connect tg.Q2 = user.Q;
    connect j5.p4 = dead2.p1;
    connect j5.Q4 = dead2.Q1;
    connect j5.p5 = o3.p1;
    connect j5.Q5 = o3.Q1;
    connect o1.p2 = o2.p2 = o3.p2 = tank.p;
    dynamic {
        method rk4;
        step 2e-6;
        until 0.05;
        init given;
        input pump.Q0 = step(before = 5e-4, after = 8e-4, at = 0.005, rise = 0.001);
        record tz.p1, tz.p2, ty.Q1, ty.Q2, ty.p3, vol.p1, dead1.Q1, dead1.p2, o1.Q1, o2.Q1,
            o3.Q1, tg.Q1, tg.p2, dead2.Q1, dead2.p2, tz.Q3, pumped.V every 5e-5;
    }
}
