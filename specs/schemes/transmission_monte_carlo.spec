// A Monte Carlo study of the transmission's steady state (docs/transmission.md) at 1500 rpm: the
// pump's leakage resistance and the two relief valves' spring preloads each normal with a standard
// deviation of 5 % of its nominal value, 1,000 samples. Each sample ramps the load from 0 to
// 1200 N m in 13 points (a cold start at 1200 N m does not converge: each point warm-starts from
// the one before). sample.csv gives the mean, standard deviation and percentiles over the sample
// of the actuator speed and the efficiencies at each load; its rows at 1200 N m answer the study.
//
//     multipole run specs/schemes/transmission_monte_carlo.spec
use "transmission_steady.spec";

scheme TransmissionMonteCarlo extends TransmissionSteady {
    static {
        sweep acr.M2 from 0 to 1200 points 13;
        // Nominal values: the library's RL, the scheme's fV0.
        sweep pv.RL random normal(1.8e12, 0.09e12) points 1000 seed 2026;
        sweep prv1.fV0 random normal(0.005, 0.00025) points 1000 seed 2026;
        sweep prv2.fV0 random normal(0.0022, 0.00011) points 1000 seed 2026;
        record acr.om2 in rpm, ec.eHS, ec.eG, pv.p1 in MPa;
    }
}
