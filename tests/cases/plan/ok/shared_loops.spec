// Two loops that share a variable: x depends on y, y on x and z, z on y.
class Shared {
    param a = 1;
    param b = 2;
    pole x;
    pole y;
    pole z;
    x = 0.5 * y + a;
    y = 0.25 * x + 0.25 * z;
    z = 0.5 * y + b;
}

scheme SharedLoops {
    s: Shared;
    static {
        record s.x, s.y, s.z;
    }
}
