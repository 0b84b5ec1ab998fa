/// Two laminar resistors in series between a swept pressure source and a tank.
/// The flow is p0 / (R1 + R2) and the middle pressure p0 * R2 / (R1 + R2).
use hydraulics.basic.*;

/// A junction of two resistors: equal pressures, one flow.
class Series {
    pole pa: Pa;
    pole pb: Pa;
    pole Qa: m3/s;
    pole Qb: m3/s;
    pa = pb;
    Qa = Qb;
}

scheme ResistorNetwork {
    src: PressureSource(p0 = 1e5);
    r1: ResL(dpn = 1e5, Qn = 1e-3);
    mid: Series;
    r2: ResL(dpn = 3e5, Qn = 1e-3);
    tank: Tank;
    connect src.p = r1.p1;
    connect r1.p2 = mid.pa;
    connect r1.Q = mid.Qa;
    connect mid.pb = r2.p1;
    connect mid.Qb = r2.Q;
    connect r2.p2 = tank.p;
    static {
        sweep src.p0 from 0 to 2e6 points 21;
        sweep r2.dpn over [1e5, 3e5];
        record r1.Q, mid.pa;
        plot "flow" r1.Q against src.p0;
        plot "middle pressure" mid.pa against src.p0;
    }
}
