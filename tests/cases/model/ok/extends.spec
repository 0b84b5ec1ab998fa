/// Inheritance: a pump and a motor share the displacement formulas of a base.
package demo.machines;

/// A displacement machine; the volume per radian follows from the volume per revolution.
class Displacement {
    param V1: m3 = 56e-6;
    param eta: 1 = 0.95;
    var V: m3/rad = V1 / (2 * pi);
    pole om: rad/s;
    pole p1: Pa;
    pole p2: Pa;
}

class Pump extends Displacement {
    pole Q: m3/s;
    pole M: N*m;
    Q = V * om * eta;
    M = V * (p1 - p2) / eta;
}

class Motor extends Displacement {
    param V1: m3 = 28e-6;
    pole Q: m3/s;
    pole M: N*m;
    om = Q * eta / V;
    M = V * (p1 - p2) * eta;
}

class Shaft {
    param om0: rad/s = 157;
    pole om: rad/s;
    om = om0;
}

class Load {
    param M0: N*m = 50;
    pole M: N*m;
    M = M0;
}

class Tank {
    pole p: Pa;
    p = 0;
}

scheme Drive {
    shaft: Shaft;
    pump: Pump;
    motor: Motor(eta = 0.9);
    load: Load;
    tank: Tank;
    connect shaft.om = pump.om;
    connect pump.Q = motor.Q;
    connect pump.p1 = motor.p1;
    connect pump.p2 = motor.p2 = tank.p;
    connect motor.M = load.M;
    static {
        record motor.om, pump.p1;
    }
}
