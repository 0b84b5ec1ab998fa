/// Elements of a hydraulic generator with variable flow direction (Dąbek and Osiński,
/// `shared/seeds/002_ada5a896b71dcd6f.txt`): a cylinder driven back and forth, valves whose
/// opening area follows their pressure drop, a motor with leakage, friction and inertia, and
/// a viscous load. The network is incompressible: every flow is an algebraic function of the
/// pressures, and the pressures are found by Newton at every instant.
package hydraulics.rectifier;

/// Flow through an orifice of area `A` with a laminar transition near zero pressure drop,
/// smooth in `dp`: `Q = Cd A sqrt(2 / rho) dp / (dp^2 + dptr^2)^(1/4)`; for `|dp| >> dptr`
/// this is `Cd A sqrt(2 |dp| / rho) sign(dp)`. Poles `p1`, `p2`, the flow `Q` from 1 to 2.
class SmoothOrifice {
    /// density
    param rho: kg/m3 = 870;
    /// discharge coefficient
    param Cd: 1 = 0.7;
    /// pressure drop of the laminar transition
    param dptr: Pa = 1e3;
    pole p1: Pa;
    pole p2: Pa;
    /// flow from `p1` to `p2`
    pole Q: m3/s;
    /// inlet: flow `Q` into the element at `p1`
    port a = (p1, flow Q);
    /// outlet: flow `Q` out of the element at `p2`
    port b = (p2, flow -Q);
    /// opening area
    var A: m2;
    var dp: Pa = p1 - p2;
    Q = Cd * A * sqrt(2 / rho) * dp / sqrt(sqrt(dp^2 + dptr^2));
}

/// A check valve, open from `p1` to `p2` (the paper's equation 7): closed (`Aleak`) up to the
/// cracking pressure drop `pcrack`, then opening linearly to `Amax` at `pmax`.
class CheckValve extends SmoothOrifice {
    /// cracking pressure drop
    param pcrack: Pa = 3e4;
    /// pressure drop at which it is fully open
    param pmax: Pa = 1.5e5;
    /// fully open area
    param Amax: m2 = 1e-4;
    /// leakage area when closed
    param Aleak: m2 = 1e-10;
    A = Aleak + (Amax - Aleak) * clamp((dp - pcrack) / (pmax - pcrack), 0, 1);
}

/// A pressure relief valve from `p1` to `p2` (the paper's equation 8): leakage area `Sleak`
/// up to the setting `pset`, then opening linearly to `Smax` at `pset + popen`.
class ReliefValve extends SmoothOrifice {
    /// setting: the pressure drop at which it starts to open
    param pset: Pa = 1e7;
    /// pressure rise above the setting that opens it fully
    param popen: Pa = 5e5;
    /// fully open area
    param Smax: m2 = 5e-5;
    /// leakage area when closed
    param Sleak: m2 = 1e-10;
    A = Sleak + (Smax - Sleak) * clamp((dp - pset) / popen, 0, 1);
}

/// A double-acting cylinder with an imposed motion: the piston velocity `v` is an input (a
/// process source drives it), the position `x` its integral. Extending (`v > 0`), the cap
/// chamber takes in `Acap v` from its port and the rod chamber delivers `Arod v` to its port;
/// retracting, the reverse. No leakage. Poles: `QA`, the flow delivered to the cap-side port
/// (negative while it takes in); `QB`, the flow delivered to the rod-side port.
class Cylinder {
    /// piston diameter
    param Dp: m = 0.04;
    /// rod diameter
    param Dr: m = 0.02;
    /// amplitude of the motion
    param X: m = 0.05;
    param Acap: m2 = pi * Dp^2 / 4;
    param Arod: m2 = pi * (Dp^2 - Dr^2) / 4;
    /// piston velocity
    input v: m/s = 0;
    /// piston position, starting at `-X` (at rest at the end of its stroke)
    state x: m = -X;
    pole QA: m3/s;
    pole QB: m3/s;
    /// the pressures at the ports (the motion is imposed, so they do not act on it)
    pole pA: Pa;
    pole pB: Pa;
    /// cap-side port: the cylinder delivers `QA` into it
    port A = (pA, flow -QA);
    /// rod-side port: the cylinder delivers `QB` into it
    port B = (pB, flow -QB);
    der x = v;
    QA = -Acap * v;
    QB = Arod * v;
}

/// What both motors share: flow `Q = D om + KHP dp` from `p1` to `p2` (ideal flow plus
/// Hagen-Poiseuille leakage), ideal torque `D dp`, friction `Mf0 tanh(om / omf)`; `Mload` is
/// the load torque on the shaft (from a load element).
class MotorBase {
    /// displacement per revolution
    param Drev: m3 = 5e-6;
    param D: m3/rad = Drev / (2 * pi);
    /// leakage coefficient (Hagen-Poiseuille)
    param KHP: m3/(s*Pa) = 5e-13;
    /// friction torque scale
    param Mf0: N*m = 0.05;
    /// speed of the friction's transition
    param omf: rad/s = 1;
    pole p1: Pa;
    pole p2: Pa;
    /// flow through the motor, from `p1` to `p2`
    pole Q: m3/s;
    /// inlet: flow `Q` into the motor at `p1`
    port a = (p1, flow Q);
    /// outlet: flow `Q` out of the motor at `p2`
    port b = (p2, flow -Q);
    /// load torque
    pole Mload: N*m;
    var dp: Pa = p1 - p2;
    /// ideal flow
    var Qideal: m3/s;
    var Mfric: N*m = Mf0 * tanh(om / omf);
    /// shaft speed (the load connects here)
    pole om: rad/s;
    Qideal = D * om;
    // The flow from the speed and the pressure drop, in this direction only: solved for the
    // pressure drop it would divide a flow error by the tiny `KHP`.
    rel Q from (Qideal, dp) {
        Q = Qideal + KHP * dp;
    }
}

/// A hydraulic motor with shaft inertia `J`: state `w` (the shaft speed `om`),
/// `J dw/dt = D dp - Mfric - Mload`.
class Motor extends MotorBase {
    /// inertia of the shaft and the load
    param J: kg*m2 = 1e-3;
    state w: rad/s = 0;
    om = w;
    der w = (D * dp - Mfric - Mload) / J;
}

/// A hydraulic motor without inertia: its torques balance at every instant,
/// `D dp = Mfric + Mload`.
class RigidMotor extends MotorBase {
    D * dp = Mfric + Mload;
}

/// A viscous load (the generator): torque `M = c om`, poles `om`, `M`.
class ViscousLoad {
    /// viscous coefficient
    param c: N*m*s/rad = 2e-3;
    pole om: rad/s;
    pole M: N*m;
    M = c * om;
}
