// A volume filled at a constant flow and drained by a valve with hysteresis: it opens above
// `pon`, closes below `poff`, so the pressure saws between the two.
class ReliefVolume {
    param C: m3/Pa = 1e-12;
    param Qin: m3/s = 1e-4;
    param pon: Pa = 2e5;
    param poff: Pa = 1.5e5;
    param R: Pa*s/m3 = 1e9;
    state p: Pa = 0;
    mode open = false {
        on p > pon;
        off p < poff;
    }
    var Qout: m3/s = open * p / R;
    der p = (Qin - Qout) / C;
}

scheme Relief {
    v: ReliefVolume;
    dynamic {
        method rk4;
        step 1e-6;
        until 0.02;
        record v.p, v.open every 1e-5;
    }
}
