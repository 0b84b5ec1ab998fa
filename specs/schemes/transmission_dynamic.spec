// The hydraulic closed-loop rotary transmission with automatic control in dynamics: the
// paper's Figure 11 (Grossschmidt and Harf 2021) with the transient of its Figures 12 to 17.
// The engine runs at 1500 rpm; the load on the rotary actuator starts at 100 N m, rises by
// 200 N m over 0.01 s, holds for 1 s and falls back over 0.01 s; 3 s are simulated from the
// steady state at 100 N m. The paper integrates with RK4 at 1e-6 s (this scheme's method);
// `--method bdf` is the fast alternative. `--set cv.check=0` takes out the check valve of the
// feeding line. Instances are named as in `transmission_steady.spec`; `docs/transmission.md`
// gives the dynamic calibration and the comparison with the paper.
use hydraulics.basic.*;
use hydraulics.resistors.*;
use hydraulics.tubes.*;
use hydraulics.junctions.*;
use transmission.drive.*;
use transmission.relief.*;
use transmission.feed.*;

scheme TransmissionDynamic {
    /// The oil of every element that has fluid properties: HLP46 at 40 °C with 8 % entrained
    /// air (the paper's, R31); shared, so every element with a `grade`, `temp` or `air`
    /// reads these; `--set temp=60` runs the circuit warm.
    shared param grade = 46;
    shared param temp: degC = 40;
    shared param air = 0.08;
    // The drive: engine, pump with its control cylinder and its damping resistors, the
    // high-pressure hose, the motor with its control cylinder, the low-pressure hose, reducer,
    // actuator. The junctions jp, jm, jo join the cylinders' lines to the main lines.
    md: EngineDyn(n = 1500, om = 146.3, Md = 71.6);
    pv: PumpDyn(V1 = 56e-6, ql = 4.64e-6);
    spp: PumpControlDyn(y0 = 1.3e-3, y = 7.5e-3);
    rp1: DampingResistor;
    rp2: DampingResistor;
    jp: IEH3_12;
    h1: HoseH_p(p1 = 9.448e6, Q2 = 1.0155e-3);
    jm: IEH3_12;
    mh: Motor(V1 = 54.8e-6);
    spm: MotorControlDyn(y0 = -7.3e-3, y = 0.01593);
    rm1: DampingResistor;
    rm2: DampingResistor;
    jo: IEH3_21;
    h2: HoseH_p(p1 = 1.161e6, Q2 = 1.0109e-3);
    trr: ReducerDyn(om2 = 69.27, Ms = 106.3);
    acr: ActuatorDyn(om2 = 69.27, M1 = 106.3);
    // The feeding and flushing circuit: feed pump, filter, directional valve, heater, the feed
    // node (with its line's volume) and its relief valve, the check valve of the feeding line,
    // the low-pressure node (with its volume), the flushing resistor, the flushing valve's inlet
    // chamber and the flushing relief valve.
    pc: FeedPumpDyn(ql = 6.7e-7);
    fil: Filter;
    dv: DirectionalValve;
    he: Heater;
    ieh_feed: FeedNodeDyn(p = 1.102e6);
    prv1: ReliefValveDyn(fV0 = 0.005, y0 = 3e-3, lift = 1.5e-3);
    cv: ResG_CV;
    ieh_low: LowPressureNodeDyn(p = 1.098e6);
    resy: ResY_c(d = 1.65e-3, mu = 0.7);
    vf: VeZ(V = 20e-6, p1 = 5.416e5);
    prv2: ReliefValveDyn(fV0 = 0.0022, y0 = 0.75e-3, lift = 0.5e-3);
    tank: Tank;

    connect md.om = pv.om = pc.om;
    connect md.M = pv.M1;
    connect pv.M2 = pc.M;
    connect pv.alpha = spp.alpha;
    connect pv.Fsp = spp.Fsp;
    connect pv.p1 = jp.p1;
    connect pv.Q1 = jp.Q1;
    connect jp.p2 = h1.p1;
    connect jp.Q2 = h1.Q1;
    connect jp.p3 = rp1.p1;
    connect jp.Q3 = rp1.Q = spp.Qh;
    connect rp1.p2 = spp.p1;
    connect spp.p2 = rp2.p2;
    connect rp2.Q = spp.Ql = ieh_low.Qc;
    connect pv.p2 = rp2.p1 = ieh_low.p;
    connect pv.Q2 = ieh_low.Q3;

    connect h1.p2 = jm.p1;
    connect h1.Q2 = jm.Q1;
    connect jm.p2 = mh.p1;
    connect jm.Q2 = mh.Q1;
    connect jm.p3 = rm1.p1;
    connect jm.Q3 = rm1.Q = spm.Qh = jo.Q2;
    connect rm1.p2 = spm.p1;
    connect spm.p2 = rm2.p2;
    connect rm2.Q = spm.Ql;
    connect mh.alpha = spm.alpha;
    connect mh.Fsp = spm.Fsp;
    connect mh.p2 = jo.p1;
    connect mh.Q2 = jo.Q1;
    connect jo.p2 = rm2.p1;
    connect jo.p3 = h2.p1;
    connect jo.Q3 = h2.Q1;
    connect h2.p2 = ieh_low.p;
    connect h2.Q2 = ieh_low.Q2;
    connect mh.om = trr.om1;
    connect mh.M = trr.M1;
    connect trr.om2 = acr.om1;
    connect trr.M2 = acr.M1;

    connect pc.p2 = tank.p = prv1.p3 = prv2.p3;
    connect pc.p1 = fil.p1;
    connect pc.Q = fil.Q1;
    connect fil.p2 = dv.p1;
    connect fil.Q2 = dv.Q1;
    connect dv.p2 = he.p1;
    connect dv.Q2 = he.Q1;
    connect he.p2 = ieh_feed.p = prv1.p1 = cv.p1;
    connect he.Q2 = ieh_feed.Q1;
    connect ieh_feed.Q3 = prv1.Qin;
    connect ieh_feed.Q2 = cv.Q1;
    connect cv.p2 = ieh_low.p;
    connect cv.Q2 = ieh_low.Q4;
    connect ieh_low.p = resy.p1;
    connect ieh_low.Q1 = resy.Q1;
    connect resy.p2 = vf.p1;
    connect resy.Q2 = vf.Q1;
    connect vf.Q2 = prv2.Qin;
    connect vf.p2 = prv2.p1;

    dynamic {
        method rk4;
        step 1e-6;
        /// For `--method bdf`: as close to RK4 at 1e-6 s as the default 1e-9 and 1e-12, in
        /// half the time (`docs/performance.md`).
        tolerance rel 1e-6 abs 1e-9;
        until 3;
        init equilibrium;
        input acr.M2 = pulse(base = 100, height = 200, at = 0, rise = 0.01, hold = 1, fall = 0.01);
        record acr.M2, pv.p2, mh.p1, mh.p2, pv.Q2, pc.Q, prv1.Q, prv2.Q, prv1.lift, prv2.lift, spp.Fh, spp.Fsp,
            spm.Fh, spm.Fsp every 1e-3;
        plot "load and actuator speed" acr.M2, acr.om2 against time;
        plot "piston displacements" spp.y in mm, spm.y in mm against time;
        plot "swash angles" pv.alpha, mh.alpha against time;
        plot "engine speed" md.om in rpm against time;
        plot "engine moment" md.Md against time;
        plot "pump flow" pv.Q1 in l/min against time;
        plot "pump pressure" pv.p1 in MPa against time;
        plot "low-pressure node flows" ieh_low.Q1 in l/min, ieh_low.Q2 in l/min, ieh_low.Q3 in l/min,
            ieh_low.Q4 in l/min against time;
        plot "feeding and flushing pressures" ieh_feed.p in bar, vf.p1 in bar against time;
        plot "feed node flows" ieh_feed.Q1 in l/min, ieh_feed.Q3 in l/min, ieh_feed.Q2 in l/min
            against time;
    }
}
