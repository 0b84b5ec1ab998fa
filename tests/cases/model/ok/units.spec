// Dimensional analysis that must not warn: bare numbers beside any unit, numbers with units,
// angles in rad and deg (converted with `radians`), the square root of an area and roots that
// a product makes whole, `der` in the state's unit per second, limits, modes, relation blocks,
// tables, `degC` in an empirical formula whose constants carry their units, and `%`.
class Units {
    param d: m = 0.01;
    param rho: kg/m3 = 870;
    param temp: degC = 40;
    param alpha: deg = 30;
    param share: % = 50;
    param eta: 1 = 0.9;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    pole om: rad/s;
    input n: rpm = 1500;
    state x: m = 0;
    state v: m/s = 0;
    var A: m2 = pi * d^2 / 4;
    var D: m = sqrt(4 * A / pi);
    var dp: Pa = p1 - p2;
    var u: m/s = sqrt(2 / rho) * dp / sqrt(sqrt(dp^2 + 1e6));
    var nu: m2/s = 1e-4 * exp(-0.03 [1/K] * (temp - 40));
    var beta: 1/Pa = 1 / (1.6e9 [Pa] - 8e6 [Pa/K] * (temp - 20));
    var s: 1 = sin(radians(alpha)) + cos(0.5) * eta + share / 100 [%];
    var lift: m = d * tan(radians(alpha));
    var phi: rad = atan2(Q, 1e-3);
    Q = 0.7 * A * u * s + 1e-9 [m3/(s*Pa)] * dp;
    om = pi * n / 30 [rpm*s/rad];
    der x = v;
    der v = (dp * A - 10 [N/m] * x) / 1 [kg];
    limit x in [0, 2 * d];
    mode open = false { on p1 > 2e5; off p1 < 1.5e5 + p2; }
    rel (F) from (dp, A) {
        let f = dp * A;
        if f > 0 {
            F = min(f, 100);
        } else {
            F = max(f, -100 [N]);
        }
    }
    pole F: N;
    var k: N/m = interp(x, [0 [m], 0.001, 0.002], [1 [N/m], 2, 3]) + interp(x, [0, 1], [1, 2]) * 1 [N/m];
}
