// warning[W0136]: 15:24
// warning[W0136]: 16:16
// warning[W0136]: 17:21
// warning[W0136]: 17:30
// warning[W0136]: 18:19
// warning[W0136]: 19:25
// error[E0137]: 20:26
// warning[W0117]: 21:16
// `exp`, `ln` and the trigonometric functions need a dimensionless argument; a square root that
// leaves a fractional power must meet one that makes it whole; a power of a dimensioned value
// needs a constant exponent; `radians` converts from `deg`; a number's unit must be known.
class F {
    param x: m = 2; param y: m = 3; param k = 2;
    pole r: m;
    var e: m = x * exp(x);
    var w: m = sqrt(x);
    var z: m2 = x ^ k * y ^ (2 - k);
    var l: 1 = ln(x / 2) + 0;
    var v: 1 = atan2(x, 2 [s]);
    var a: rad = radians(z / x ^ 2 * 1 [rad]);
    r = x + 1 [furlong];
}
