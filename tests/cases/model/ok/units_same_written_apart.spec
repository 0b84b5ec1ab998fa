// Connected poles whose units are one quantity at one scale, written so that their scales
// differ in the last bits (`cm3/ms` is 1.0000000000000002e-3 m3/s, `L/s` is 1e-3): the
// connection agrees, as `units::same` compares scales within 1e-12. The check of bindings
// finds them not exactly equal in its single pass and leaves the answer to that comparison.
class Pump { param q: L/s = 0.5; pole Q: L/s; Q = q; }
class Sink { param R: Pa*ms/cm3 = 1e9; pole Q: cm3/ms; pole p: Pa; p = R * Q; }
class Meter { pole Q: L/s; var flow: L/s = 2 * Q; }
scheme S {
    pump: Pump;
    sink: Sink;
    meter: Meter;
    connect pump.Q = sink.Q = meter.Q;
}
