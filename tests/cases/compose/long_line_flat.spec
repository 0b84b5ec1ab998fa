/// A long line: 20 TubeG segments of 1 m (d = 20 mm, steel wall 2 mm), HLP46 at 40 °C.
/// The inlet pressure steps from 100 to 120 bar at 10 ms (rising over 6 ms); the outlet
/// draws a constant 0.1 l/s. The pressure wave reaches the outlet after l/c (about 14.5 ms,
/// c about 1380 m/s from the oil's and the wall's compressibility), reflects from the
/// flow-fixed end, and rings down through the line's resistance.
use hydraulics.basic.*;
use hydraulics.tubes.*;

scheme LongLine {
    inlet: PressureSource(p0 = 1e7);
    outlet: FlowSource(Q0 = 1e-4);
    t1: TubeG(d = 0.02, l = 1);
    t2: TubeG(d = 0.02, l = 1);
    t3: TubeG(d = 0.02, l = 1);
    t4: TubeG(d = 0.02, l = 1);
    t5: TubeG(d = 0.02, l = 1);
    t6: TubeG(d = 0.02, l = 1);
    t7: TubeG(d = 0.02, l = 1);
    t8: TubeG(d = 0.02, l = 1);
    t9: TubeG(d = 0.02, l = 1);
    t10: TubeG(d = 0.02, l = 1);
    t11: TubeG(d = 0.02, l = 1);
    t12: TubeG(d = 0.02, l = 1);
    t13: TubeG(d = 0.02, l = 1);
    t14: TubeG(d = 0.02, l = 1);
    t15: TubeG(d = 0.02, l = 1);
    t16: TubeG(d = 0.02, l = 1);
    t17: TubeG(d = 0.02, l = 1);
    t18: TubeG(d = 0.02, l = 1);
    t19: TubeG(d = 0.02, l = 1);
    t20: TubeG(d = 0.02, l = 1);
    connect inlet.p = t1.p1;
    connect t1.p2 = t2.p1;
    connect t1.Q2 = t2.Q1;
    connect t2.p2 = t3.p1;
    connect t2.Q2 = t3.Q1;
    connect t3.p2 = t4.p1;
    connect t3.Q2 = t4.Q1;
    connect t4.p2 = t5.p1;
    connect t4.Q2 = t5.Q1;
    connect t5.p2 = t6.p1;
    connect t5.Q2 = t6.Q1;
    connect t6.p2 = t7.p1;
    connect t6.Q2 = t7.Q1;
    connect t7.p2 = t8.p1;
    connect t7.Q2 = t8.Q1;
    connect t8.p2 = t9.p1;
    connect t8.Q2 = t9.Q1;
    connect t9.p2 = t10.p1;
    connect t9.Q2 = t10.Q1;
    connect t10.p2 = t11.p1;
    connect t10.Q2 = t11.Q1;
    connect t11.p2 = t12.p1;
    connect t11.Q2 = t12.Q1;
    connect t12.p2 = t13.p1;
    connect t12.Q2 = t13.Q1;
    connect t13.p2 = t14.p1;
    connect t13.Q2 = t14.Q1;
    connect t14.p2 = t15.p1;
    connect t14.Q2 = t15.Q1;
    connect t15.p2 = t16.p1;
    connect t15.Q2 = t16.Q1;
    connect t16.p2 = t17.p1;
    connect t16.Q2 = t17.Q1;
    connect t17.p2 = t18.p1;
    connect t17.Q2 = t18.Q1;
    connect t18.p2 = t19.p1;
    connect t18.Q2 = t19.Q1;
    connect t19.p2 = t20.p1;
    connect t19.Q2 = t20.Q1;
    connect t20.Q2 = outlet.Q;
    dynamic {
        method rk4;
        step 1e-5;
        until 0.3;
        init steady;
        input inlet.p0 = step(before = 1e7, after = 1.2e7, at = 0.01, rise = 0.006);
        record t1.p1, t10.p2, t20.p2, t1.Q1, t10.Q1, t20.Q1 every 5e-5;
        plot "pressures" t1.p1, t10.p2, t20.p2 against time;
        plot "flows" t1.Q1, t10.Q1, t20.Q1 against time;
    }
}
