// A loop whose relaxed fixed point diverges (|G'| = 2 at adjust 1) while Newton converges:
// x = 3 - 2 y, y = x, so x = 1.
class Steep {
    param a = 3;
    pole x;
    pole y;
    split ye = y start 0;
    x = a - 2 * ye;
    y = x;
}

scheme Fixed {
    s: Steep;
    static {
        sweep s.a over [3, 6];
        iterate method fixed adjust 1 max 60;
        record s.x;
    }
}

scheme Newton {
    s: Steep;
    static {
        sweep s.a over [3, 6];
        iterate method newton;
        record s.x;
    }
}
