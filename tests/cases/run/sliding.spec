// A relay without hysteresis: `on` below 0, `off` above it, and the state driven towards 0
// from either side, so that it slides on the threshold, the relay turning at every step.
class Relay {
    state x = 1;
    mode on = false {
        on x < 0;
        off x > 0;
    }
    der x = -1 + 2 * on;
}

scheme Sliding {
    r: Relay;
    dynamic {
        method rk4;
        step 1e-3;
        until 3;
        record r.x, r.on every 1e-2;
    }
}
