// error[E0203]: 6:5
// The only relation for x has x twice: the relaxed fixed point cannot iterate it.
class Implicit {
    param c = 2;
    pole x;
    x + x^3 = c;
}
scheme Untearable {
    i: Implicit;
    static {
        iterate method fixed;
        record i.x;
    }
}
