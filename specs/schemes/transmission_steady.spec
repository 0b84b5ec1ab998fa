// The hydraulic closed-loop rotary transmission with automatic control in steady state: the
// paper's Figure 2 (Grossschmidt and Harf 2021) with the static process of its Figures 4 to 10.
// The load moment on the rotary actuator is swept from 0 to 1200 N m at the engine speeds
// 1000, 1500 and 2000 rpm. Instances are named after the paper's components; `docs/
// transmission.md` gives the calibration of the values the paper lost, the loops and their
// split variables, and the comparison with the paper's numbers.
use hydraulics.basic.*;
use hydraulics.resistors.*;
use transmission.drive.*;
use transmission.relief.*;
use transmission.feed.*;

scheme TransmissionSteady {
    /// The oil of every element that has fluid properties: HLP46 at 40 °C with 8 % entrained
    /// air (the paper's, R31); shared, so every element with a `grade`, `temp` or `air`
    /// reads these; `--set temp=60` runs the circuit warm.
    shared param grade = 46;
    shared param temp: degC = 40;
    shared param air = 0.08;
    /// The control pistons' friction against their last motion: 1 for a load swept upwards
    /// (the paper's eq. 29), -1 for the state a falling load ends in (`--set dir=-1`).
    param dir = 1;
    // The drive: diesel engine, main pump with its control cylinder, hoses, motor with its
    // control cylinder, speed reducer, rotary actuator, efficiency calculator.
    md: Engine(n = 1500);
    pv: Pump(V1 = 56e-6);
    spp: PumpControl(y0 = 1.3e-3, dir = dir);
    h1: HoseH_p;
    mh: Motor(V1 = 54.8e-6);
    spm: MotorControl(y0 = -7.3e-3, dir = dir);
    h2: HoseH_p;
    trr: Reducer;
    acr: Actuator;
    ec: Efficiency;
    // The feeding and flushing circuit: feed pump, filter, directional valve, heater, the feed
    // node with the feeding relief valve, the low-pressure loop node, the flushing resistor
    // and the flushing relief valve.
    pc: FeedPump;
    fil: Filter;
    dv: DirectionalValve;
    he: Heater;
    ieh_feed: FeedNode;
    prv1: ReliefValveSt(fV0 = 0.005, y0 = 3e-3);
    ieh_low: LowPressureNode;
    resy: ResY_c(d = 1.65e-3, mu = 0.7);
    prv2: ReliefValveSt(fV0 = 0.0022, y0 = 0.75e-3);
    tank: Tank;

    connect md.om = pv.om = pc.om;
    connect md.M = pv.M1;
    connect md.Pmd = ec.Pmd;
    connect pv.M2 = pc.M;
    connect pv.Ppv = ec.Ppv;
    connect pv.alpha = spp.alpha;
    connect pv.Fsp = spp.Fsp;
    connect pv.p1 = spp.p1 = h1.p1;
    connect pv.p2 = spp.p2 = ieh_low.p3;
    connect pv.Q1 = h1.Q1;
    connect pv.Q2 = ieh_low.Q3;
    connect h1.p2 = mh.p1 = spm.p1;
    connect h1.Q2 = mh.Q1;
    connect mh.alpha = spm.alpha;
    connect mh.Fsp = spm.Fsp;
    connect mh.p2 = spm.p2 = h2.p1;
    connect mh.Q2 = h2.Q1;
    connect h2.p2 = ieh_low.p2;
    connect h2.Q2 = ieh_low.Q2;
    connect mh.om = trr.om1;
    connect mh.M = trr.M1;
    connect trr.om2 = acr.om1;
    connect trr.M2 = acr.M1;
    connect acr.Pac = ec.Pac;

    connect pc.p2 = tank.p = prv1.p3 = prv2.p3;
    connect pc.p1 = fil.p1;
    connect pc.Q = fil.Q1;
    connect fil.p2 = dv.p1;
    connect fil.Q2 = dv.Q1;
    connect dv.p2 = he.p1;
    connect dv.Q2 = he.Q1;
    connect he.p2 = ieh_feed.p1;
    connect he.Q2 = ieh_feed.Q1;
    connect ieh_feed.p2 = ieh_low.p4;
    connect ieh_feed.Q2 = ieh_low.Q4;
    connect ieh_feed.p3 = prv1.p1;
    connect ieh_feed.Q3 = prv1.Q;
    connect ieh_low.p1 = resy.p1;
    connect ieh_low.Q1 = resy.Q1;
    connect resy.p2 = prv2.p1;
    connect resy.Q2 = prv2.Q;

    // The figures in the paper's units: MPa and bar, l/min, rpm, mm, kW.
    static {
        sweep acr.M2 from 0 to 1200 points 121;
        sweep md.n over [1000, 1500, 2000];
        record pv.Q1, pv.p2, mh.p1, mh.p2, mh.Q1, mh.Q2, pc.Q, pc.p1, pc.M, ec.eG;
        plot "actuator speed" acr.om2 in rpm against acr.M2;
        plot "engine speed" md.om in rpm against acr.M2;
        plot "engine moment" md.Md against acr.M2;
        plot "pump flow" pv.Q1 in l/min against acr.M2;
        plot "pump outlet pressure" pv.p1 in MPa against acr.M2;
        plot "piston displacements" spp.y in mm, spm.y in mm against acr.M2;
        plot "swash angles" pv.alpha, mh.alpha against acr.M2;
        plot "feed node flows" ieh_feed.Q1 in l/min, ieh_feed.Q2 in l/min, ieh_feed.Q3 in l/min
            against acr.M2;
        plot "feeding and flushing pressures" prv1.p1 in bar, prv2.p1 in bar against acr.M2;
        plot "low-pressure node flows" ieh_low.Q1 in l/min, ieh_low.Q2 in l/min, ieh_low.Q3 in l/min,
            ieh_low.Q4 in l/min against acr.M2;
        plot "powers" md.Pmd in kW, pv.Ppv in kW, acr.Pac in kW against acr.M2;
        plot "efficiency" ec.eHS, ec.eG against acr.M2;
    }
}
