/// The hydraulic generator with variable flow direction (Dąbek and Osiński): a double-acting
/// cylinder driven back and forth feeds a rectifier of four check valves (A to P, B to P, T to
/// A, T to B), which drives a hydraulic motor from P to the tank line T; relief valves guard
/// both chambers (A to T, B to T). The network is incompressible and without line losses, so
/// at every instant the pressures of A, B and P solve a nonlinear algebraic system: the
/// planner tears it and Newton solves it at every evaluation. Three scenarios, as in the
/// paper: without inertia, with inertia, with inertia at a higher frequency. Run one with
/// `multipole run specs/schemes/generator.spec --scheme NAME`.
use hydraulics.basic.*;
use hydraulics.junctions.*;
use hydraulics.rectifier.*;

/// Scenario 1: no inertia, 1 Hz, 5 s; the motor's torques balance at every instant.
scheme GeneratorNoInertia {
    /// the driven cylinder: x = -X cos(2 pi f t), X = 0.05 m, f = 1 Hz
    cyl: Cylinder(Dp = 0.04, Dr = 0.02, X = 0.05);
    /// node A (cap side): the cylinder, the check valve from T, the check valve to P, the
    /// relief valve to T
    a: IEH4_22;
    /// node B (rod side), the same
    b: IEH4_22;
    /// node P: the two check valves into the motor
    p: IEH3_21;
    tank: PressureSource(p0 = 5e5);
    cAP: CheckValve;
    cBP: CheckValve;
    cTA: CheckValve;
    cTB: CheckValve;
    rA: ReliefValve;
    rB: ReliefValve;
    motor: RigidMotor;
    load: ViscousLoad(c = 2e-3);
    connect cyl.QA = a.Q1;
    connect cTA.Q = a.Q2;
    connect cAP.Q = a.Q3;
    connect rA.Q = a.Q4;
    connect a.p2 = cTA.p2;
    connect a.p3 = cAP.p1;
    connect a.p4 = rA.p1;
    connect cyl.QB = b.Q1;
    connect cTB.Q = b.Q2;
    connect cBP.Q = b.Q3;
    connect rB.Q = b.Q4;
    connect b.p2 = cTB.p2;
    connect b.p3 = cBP.p1;
    connect b.p4 = rB.p1;
    connect cAP.p2 = p.p1;
    connect cBP.p2 = p.p2;
    connect motor.p1 = p.p3;
    connect cAP.Q = p.Q1;
    connect cBP.Q = p.Q2;
    connect motor.Q = p.Q3;
    connect tank.p = cTA.p1 = cTB.p1 = motor.p2 = rA.p2 = rB.p2;
    connect motor.om = load.om;
    connect motor.Mload = load.M;
    dynamic {
        method rk4;
        step 0.0001;
        until 5;
        iterate max 100 method newton;
        input cyl.v = sine(amplitude = 2 * pi * 1 * cyl.X, freq = 1);
        record cyl.v, cyl.x, motor.om, motor.Q, motor.Qideal, motor.dp, a.p1, b.p1, p.p3,
            cAP.Q, cBP.Q, cTA.Q, cTB.Q, rA.Q, rB.Q, rA.dp, rB.dp every 1e-3;
        plot "cylinder velocity" cyl.v against time;
        plot "motor speed" motor.om against time;
        plot "motor flow" motor.Q against time;
    }
}

/// Scenario 2: shaft inertia 1e-3 kg m2, 1 Hz, 5 s.
scheme GeneratorInertia {
    /// the driven cylinder: x = -X cos(2 pi f t), X = 0.05 m, f = 1 Hz
    cyl: Cylinder(Dp = 0.04, Dr = 0.02, X = 0.05);
    /// node A (cap side): the cylinder, the check valve from T, the check valve to P, the
    /// relief valve to T
    a: IEH4_22;
    /// node B (rod side), the same
    b: IEH4_22;
    /// node P: the two check valves into the motor
    p: IEH3_21;
    tank: PressureSource(p0 = 5e5);
    cAP: CheckValve;
    cBP: CheckValve;
    cTA: CheckValve;
    cTB: CheckValve;
    rA: ReliefValve;
    rB: ReliefValve;
    motor: Motor(J = 1e-3);
    load: ViscousLoad(c = 2e-3);
    connect cyl.QA = a.Q1;
    connect cTA.Q = a.Q2;
    connect cAP.Q = a.Q3;
    connect rA.Q = a.Q4;
    connect a.p2 = cTA.p2;
    connect a.p3 = cAP.p1;
    connect a.p4 = rA.p1;
    connect cyl.QB = b.Q1;
    connect cTB.Q = b.Q2;
    connect cBP.Q = b.Q3;
    connect rB.Q = b.Q4;
    connect b.p2 = cTB.p2;
    connect b.p3 = cBP.p1;
    connect b.p4 = rB.p1;
    connect cAP.p2 = p.p1;
    connect cBP.p2 = p.p2;
    connect motor.p1 = p.p3;
    connect cAP.Q = p.Q1;
    connect cBP.Q = p.Q2;
    connect motor.Q = p.Q3;
    connect tank.p = cTA.p1 = cTB.p1 = motor.p2 = rA.p2 = rB.p2;
    connect motor.om = load.om;
    connect motor.Mload = load.M;
    dynamic {
        method rk4;
        step 0.0001;
        until 5;
        iterate max 100 method newton;
        input cyl.v = sine(amplitude = 2 * pi * 1 * cyl.X, freq = 1);
        record cyl.v, cyl.x, motor.om, motor.Q, motor.Qideal, motor.dp, a.p1, b.p1, p.p3,
            cAP.Q, cBP.Q, cTA.Q, cTB.Q, rA.Q, rB.Q, rA.dp, rB.dp every 1e-3;
        plot "cylinder velocity" cyl.v against time;
        plot "motor speed" motor.om against time;
        plot "motor flow" motor.Q against time;
    }
}

/// Scenario 3: shaft inertia 1e-3 kg m2, 3 Hz, 3 s.
scheme GeneratorHighFrequency {
    /// the driven cylinder: x = -X cos(2 pi f t), X = 0.05 m, f = 3 Hz
    cyl: Cylinder(Dp = 0.04, Dr = 0.02, X = 0.05);
    /// node A (cap side): the cylinder, the check valve from T, the check valve to P, the
    /// relief valve to T
    a: IEH4_22;
    /// node B (rod side), the same
    b: IEH4_22;
    /// node P: the two check valves into the motor
    p: IEH3_21;
    tank: PressureSource(p0 = 5e5);
    cAP: CheckValve;
    cBP: CheckValve;
    cTA: CheckValve;
    cTB: CheckValve;
    rA: ReliefValve;
    rB: ReliefValve;
    motor: Motor(J = 1e-3);
    load: ViscousLoad(c = 2e-3);
    connect cyl.QA = a.Q1;
    connect cTA.Q = a.Q2;
    connect cAP.Q = a.Q3;
    connect rA.Q = a.Q4;
    connect a.p2 = cTA.p2;
    connect a.p3 = cAP.p1;
    connect a.p4 = rA.p1;
    connect cyl.QB = b.Q1;
    connect cTB.Q = b.Q2;
    connect cBP.Q = b.Q3;
    connect rB.Q = b.Q4;
    connect b.p2 = cTB.p2;
    connect b.p3 = cBP.p1;
    connect b.p4 = rB.p1;
    connect cAP.p2 = p.p1;
    connect cBP.p2 = p.p2;
    connect motor.p1 = p.p3;
    connect cAP.Q = p.Q1;
    connect cBP.Q = p.Q2;
    connect motor.Q = p.Q3;
    connect tank.p = cTA.p1 = cTB.p1 = motor.p2 = rA.p2 = rB.p2;
    connect motor.om = load.om;
    connect motor.Mload = load.M;
    dynamic {
        method rk4;
        step 0.0001;
        until 3;
        iterate max 100 method newton;
        input cyl.v = sine(amplitude = 2 * pi * 3 * cyl.X, freq = 3);
        record cyl.v, cyl.x, motor.om, motor.Q, motor.Qideal, motor.dp, a.p1, b.p1, p.p3,
            cAP.Q, cBP.Q, cTA.Q, cTB.Q, rA.Q, rB.Q, rA.dp, rB.dp every 1e-3;
        plot "cylinder velocity" cyl.v against time;
        plot "motor speed" motor.om against time;
        plot "motor flow" motor.Q against time;
    }
}
