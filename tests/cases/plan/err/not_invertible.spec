// error[E0204]: 6:5
// The flow is imposed, but the equation holds the pressure under `abs`.
class Valve {
    pole dp: Pa;
    pole Q: m3/s;
    Q = 1e-6 * abs(dp);
}
class FlowSource { param Q0: m3/s = 1e-5; pole Q: m3/s; Q = Q0; }
scheme Backwards {
    v: Valve;
    pump: FlowSource;
    connect v.Q = pump.Q;
    static { record v.dp; }
}
