// Every resistance law in every resistor form, and the tubes' steady states, in one static
// sweep. The H chain and the G chain carry the swept flow (both signs); the Y group sits
// between two pressures. The test recomputes each drop from the laws at the mean pressure.
use hydraulics.basic.*;
use hydraulics.resistors.*;
use hydraulics.tubes.*;

class Lift {
    param y0: m = 2e-4;
    pole y: m;
    y = y0;
}

scheme ResistorLaws {
    flow: FlowSource(Q0 = 1e-4);
    base: PressureSource(p0 = 2e7);
    lift: Lift;
    ha: ResH(d = 0.01, l = 0.5);
    hb: ResH_b(d = 0.02, l = 0.005, dlt = 2e-4, kE = 1.5);
    hc: ResH_c(d = 3e-3);
    hd: ResH_d(A = 1e-5, mu = 0.65);
    he: ResH_e(d = 0.01, zeta = 3);
    hg: ResH_g(dpN = 2e5, QN = 5e-4);
    hh: ResH_h(dpN = 3e5, QN = 5e-4);
    hrad: ResH_rad(dr = 0.015, d1 = 0.005, y0 = 1e-4);
    th: TubeH(d = 0.012, l = 2);
    connect flow.Q = ha.Q1;
    connect ha.p2 = hb.p1;
    connect ha.Q2 = hb.Q1;
    connect hb.p2 = hc.p1;
    connect hb.Q2 = hc.Q1;
    connect hc.p2 = hd.p1;
    connect hc.Q2 = hd.Q1;
    connect hd.p2 = he.p1;
    connect hd.Q2 = he.Q1;
    connect he.p2 = hg.p1;
    connect he.Q2 = hg.Q1;
    connect hg.p2 = hh.p1;
    connect hg.Q2 = hh.Q1;
    connect hh.p2 = hrad.p1;
    connect hh.Q2 = hrad.Q1;
    connect hrad.p2 = th.p1;
    connect hrad.Q2 = th.Q1;
    connect th.p2 = base.p;

    inlet: PressureSource(p0 = 2e7);
    sink: FlowSource(Q0 = 1e-4);
    tg: TubeG(d = 0.012, l = 2);
    ga: ResG(d = 0.01, l = 0.5);
    gb: ResG_b(d = 0.02, l = 0.005, dlt = 2e-4, kE = 1.5);
    gc: ResG_c(d = 3e-3);
    gd: ResG_d(A = 1e-5, mu = 0.65);
    ge: ResG_e(d = 0.01, zeta = 3);
    gg: ResG_g(dpN = 2e5, QN = 5e-4);
    gh: ResG_h(dpN = 3e5, QN = 5e-4);
    grad: ResG_rad(dr = 0.015, d1 = 0.005, y0 = 1e-4);
    connect inlet.p = tg.p1;
    connect tg.p2 = ga.p1;
    connect tg.Q2 = ga.Q1;
    connect ga.p2 = gb.p1;
    connect ga.Q2 = gb.Q1;
    connect gb.p2 = gc.p1;
    connect gb.Q2 = gc.Q1;
    connect gc.p2 = gd.p1;
    connect gc.Q2 = gd.Q1;
    connect gd.p2 = ge.p1;
    connect gd.Q2 = ge.Q1;
    connect ge.p2 = gg.p1;
    connect ge.Q2 = gg.Q1;
    connect gg.p2 = gh.p1;
    connect gg.Q2 = gh.Q1;
    connect gh.p2 = grad.p1;
    connect gh.Q2 = grad.Q1;
    connect grad.Q2 = sink.Q;
    connect lift.y = hrad.y = grad.y = yrad.y;

    high: PressureSource(p0 = 1.2e7);
    low: PressureSource(p0 = 1e7);
    ya: ResY(d = 0.01, l = 0.5);
    yb: ResY_b(d = 0.02, l = 0.005, dlt = 2e-4, kE = 1.5);
    yc: ResY_c(d = 3e-3);
    yd: ResY_d(A = 1e-5, mu = 0.65);
    ye: ResY_e(d = 0.01, zeta = 3);
    yg: ResY_g(dpN = 2e5, QN = 5e-4);
    yh: ResY_h(dpN = 3e5, QN = 5e-4);
    yrad: ResY_rad(dr = 0.015, d1 = 0.005, y0 = 1e-4);
    ty: TubeY(d = 0.012, l = 2);
    connect high.p = ya.p1 = yb.p1 = yc.p1 = yd.p1 = ye.p1 = yg.p1 = yh.p1 = yrad.p1 = ty.p1;
    connect low.p = ya.p2 = yb.p2 = yc.p2 = yd.p2 = ye.p2 = yg.p2 = yh.p2 = yrad.p2 = ty.p2;

    static {
        sweep flow.Q0 from -4e-4 to 4e-4 points 9;
        sweep sink.Q0 over [-3e-4, 1e-4, 4e-4];
        sweep high.p0 over [1.2e7, 0.8e7];
        record ha.p1, ha.p2, ha.Q1, hb.p1, hb.p2, hb.Q1, hc.p1, hc.p2, hc.Q1, hd.p1, hd.p2, hd.Q1,
            he.p1, he.p2, he.Q1, hg.p1, hg.p2, hg.Q1, hh.p1, hh.p2, hh.Q1, hrad.p1, hrad.p2, hrad.Q1,
            th.p1, th.p2, th.Q1,
            tg.p1, tg.p2, tg.Q1, ga.p1, ga.p2, ga.Q1, gb.p1, gb.p2, gb.Q1, gc.p1, gc.p2, gc.Q1,
            gd.p1, gd.p2, gd.Q1, ge.p1, ge.p2, ge.Q1, gg.p1, gg.p2, gg.Q1, gh.p1, gh.p2, gh.Q1,
            grad.p1, grad.p2, grad.Q1,
            ya.p1, ya.p2, ya.Q1, yb.p1, yb.p2, yb.Q1, yc.p1, yc.p2, yc.Q1, yd.p1, yd.p2, yd.Q1,
            ye.p1, ye.p2, ye.Q1, yg.p1, yg.p2, yg.Q1, yh.p1, yh.p2, yh.Q1, yrad.p1, yrad.p2, yrad.Q1,
            ty.p1, ty.p2, ty.Q1;
    }
}
