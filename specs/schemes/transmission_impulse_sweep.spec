// A design study of the transmission's transient (docs/transmission.md): the paper's load impulse
// (100 N m, raised at t = 0 over 10 ms, held 1 s, lowered over 10 ms) with its height swept over
// 10 values from 100 to 1000 N m, one whole transient with BDF per height, from the equilibrium at
// the base load. Each height's peak pump pressure and lowest actuator speed are in summary.csv
// and drawn against the height; every figure of the transient has one curve per height.
//
//     multipole run specs/schemes/transmission_impulse_sweep.spec
use "transmission_dynamic.spec";

scheme TransmissionImpulseSweep extends TransmissionDynamic {
    /// The impulse's height above the base load.
    param impulse: N*m = 200;

    dynamic extends {
        method bdf;
        input acr.M2 = pulse(base = 100, height = impulse, at = 0, rise = 0.01, hold = 1, fall = 0.01);
        sweep impulse from 100 to 1000 points 10;
        summary max pv.p1 in MPa, min acr.om2 in rpm, max prv1.Q in l/min;
        plot "peak pump pressure" max pv.p1 in MPa against impulse;
        plot "lowest actuator speed" min acr.om2 in rpm against impulse;
        surface "pump pressure over time and impulse" pv.p1 in MPa against time, impulse;
    }
}
