/// The generator without inertia (`specs/schemes/generator.spec`) with flow ports and no
/// junctions: nodes A, B and P are connections of ports.
use hydraulics.basic.*;
use hydraulics.rectifier.*;

scheme GenFlow {
    cyl: Cylinder(Dp = 0.04, Dr = 0.02, X = 0.05);
    tank: PressureSource(p0 = 5e5);
    cAP: CheckValve;
    cBP: CheckValve;
    cTA: CheckValve;
    cTB: CheckValve;
    rA: ReliefValve;
    rB: ReliefValve;
    motor: RigidMotor;
    load: ViscousLoad(c = 2e-3);
    connect cyl.A = cTA.b = cAP.a = rA.a;
    connect cyl.B = cTB.b = cBP.a = rB.a;
    connect cAP.b = cBP.b = motor.a;
    connect tank.p = cTA.p1 = cTB.p1 = motor.p2 = rA.p2 = rB.p2;
    connect motor.om = load.om;
    connect motor.Mload = load.M;
    dynamic {
        method rk4;
        step 0.0001;
        until 5;
        iterate max 100 method newton;
        input cyl.v = sine(amplitude = 2 * pi * 1 * cyl.X, freq = 1);
        record cyl.v, cyl.x, motor.om, motor.Q, motor.Qideal, motor.dp, cyl.pA, cyl.pB, motor.p1,
            cAP.Q, cBP.Q, cTA.Q, cTB.Q, rA.Q, rB.Q, rA.dp, rB.dp every 1e-3;
    }
}
