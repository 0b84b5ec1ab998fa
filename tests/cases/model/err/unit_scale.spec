// error[E0137]: 12:9
// error[E0137]: 13:10
// error[E0137]: 14:9
// error[E0137]: 15:20
// Values are kept in their declared units: `bar` read where `Pa` is meant, `rpm` where `rad/s`
// is meant, `degC` where `K` is meant, an angle in `deg` given to `sin`, are wrong by a factor
// (or an offset) and are errors, as on a connection.
class S {
    pole p: Pa; param p0: bar = 100;
    pole om: rad/s; input n: rpm = 1500;
    pole T: K; param temp: degC = 40;
    p = p0;
    om = 2 * n;
    T = temp;
    var f: 1 = sin(alpha); param alpha: deg = 30;
}
