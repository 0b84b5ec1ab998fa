/// The transmission's pressure relief valves, PRV1 (feeding) and PRV2 (flushing), in steady
/// state and in dynamics (`shared/reference/transmission-models.md` §2.6 to §2.8: the paper's
/// equations 38 to 64): a conical poppet on a sharp seat, its flow opening, and the spring
/// retainer (a radial slot) behind it.
package transmission.relief;

use hydraulics.fluid.*;
use hydraulics.resistors.*;

/// What the relief valve has in steady state and in dynamics: its geometry, spring, friction and
/// retainer (the radial slot `RRrad` from `dr` to `d1r`, its height `y0 + lift`). The flow `Q`
/// enters at `p1`, passes the opening into the retainer chamber and the retainer's slot to `p3`
/// (the tank).
class ReliefValveBase extends RRrad {
    /// seat (small) diameter
    param d1: m = 0.004;
    /// poppet (large) diameter
    param d2: m = 0.005;
    /// discharge coefficient of the opening
    param mu_o: 1 = 0.8;
    /// poppet half-cone angle (the paper's beta)
    param cone: deg = 15;
    /// jet angle to the axis (the paper's theta)
    param jet: deg = 45;
    /// spring wire diameter
    param ds: m = 0.0009;
    /// spring coil diameter
    param Ds: m = 0.014;
    /// active coils
    param ns: 1 = 8;
    /// shear modulus of the spring (the paper's value: ten times steel's)
    param G: Pa = 8e11;
    /// spring preload deflection (0.005 m feeding, 0.0022 m flushing)
    param fV0: m = 0.005;
    param Ffr0: N = 0;
    param kfr: m2 = 1e-8;
    /// retainer diameter
    param dr: m = 0.02;
    /// inner diameter of the retainer's slot (the poppet's)
    param d1r: m = 0.005;
    param c: N/m = G * ds^4 / (8 * Ds^3 * ns);
    param As: m2 = pi * d1^2 / 4;
    param Ar: m2 = pi * (dr^2 - d2^2) / 4;
    param sb: 1 = sin(radians(cone));
    param cb: 1 = cos(radians(cone));
    pole p1: Pa;
    pole p3: Pa;
    pole Q: m3/s;
}

/// A relief valve in steady state: a conical poppet on a sharp seat, its flow opening, and the
/// spring retainer (a radial slot) behind it. The flow `Q` enters at `p1`, passes the opening
/// into the retainer chamber at `p2` and the retainer's slot to `p3` (the tank).
///
/// Opening (52, 53), in the paper's direction (the lift from the flow): `A = Q / (mu_o
/// sqrt(2 dp / rho))`, `lift = (d1 - sqrt(d1^2 - 4 A cos(cone) / pi)) / (2 sin(cone)
/// cos(cone))`, the inverse of the conical poppet's area `pi d1 y sin(cone) (1 - y sin(cone)
/// cos(cone) / d1)`; `dp = p1 - p2` is iterated (`dpe`).
/// Poppet (38-44): `p1 = p3 + F1 / As` with `F1 = c (fV0 + lift) + F2 + Ffr - Fr - Fj`, the seat
/// area `As = pi d1^2 / 4`, the spring rate `c = G ds^4 / (8 Ds^3 ns)`, the retainer forces
/// `Fr = p2 Ar` (opening) and `F2 = p3 Ar` (closing) on `Ar = pi (dr^2 - d2^2) / 4`, the jet
/// force `Fj = 2 mu_o A dp cos(jet)` (opening), friction `Ffr = Ffr0 + kfr dp`.
/// Retainer (64): the radial slot `RRrad` from `dr` to `d1r`, its height `y0 + lift`.
/// The area law holds while the cone is in the seat, `lift <= (d2 - d1) / (2 tan(cone))`
/// (1.87 mm); the lift is not limited to it.
class ReliefValveSt extends ReliefValveBase {
    /// pressure in the retainer chamber
    var p2: Pa;
    /// poppet lift
    var lift: m;
    /// opening area
    var Aopen: m2;
    /// pressure drop across the opening
    var dp: Pa;
    /// `dp` where the loop is broken
    split dpe: Pa = dp start 1e6;
    dp = p1 - p2;
    rel (Aopen, lift) from (Q, dpe, rho) {
        Aopen = Q / (mu_o * sqrt(2 * dpe / rho));
        lift = (d1 - sqrt(d1^2 - 4 * Aopen * cb / pi)) / (2 * sb * cb);
    }
    pm = (p1 + p3) / 2;
    y = lift;
    p2 - p3 = (RL + RT * abs(Q)) * Q;
    p1 = p3 + (c * (fV0 + lift) + p3 * Ar + Ffr0 + kfr * dpe - p2 * Ar
        - 2 * mu_o * Aopen * dpe * cos(radians(jet))) / As;
}

/// A relief valve in dynamics (VPC_pl_rel_dyn, eq. 46-51, with its flow opening and retainer,
/// eq. 56-64): the poppet (mass `m`) lifts by `lift` under
/// `m dv/dt = (pc - p3) As + (p2 - p3) Ar + Fj - c (fV0 + lift) - Ffr - h v`, with the jet force
/// `Fj = 2 mu_o A dp cos(jet)` and friction `Ffr = (Ffr0 + kfr dp) signv(v, eps)`; it sits on
/// its seat at `lift = 0` and stops where the cone leaves the seat, `(d2 - d1) / (2 tan(cone))`.
/// The opening `A = pi d1 lift sin(cone) (1 - lift sin(cone) cos(cone) / d1)` (the same law as in
/// steady state, here read forwards) and the retainer's slot are in series: their drops
/// `rho Q^2 / (2 (mu_o A)^2)` and `(RL + RT |Q|) Q` add up to `p1 - p3`, which gives `Q`
/// directly (the root of the sum), and the retainer chamber's pressure `p2`. `dp = p1 - p2`.
/// Under the poppet the pressure is `pc`: the line's `p1` behind the damping resistor (ResG, a
/// round channel of `dd` by `ld`) through which the poppet displaces `Qd = As v`. The valve
/// takes `Qin = Q + Qd` from the line. (The paper writes the feeding valve's opening the other
/// way round, the pressure from the flow, RPC_rel_dyn, because its feed node has no volume; with
/// the line's volume a state, both valves take the flow from the pressures, as its RPPC does.)
/// In steady state it is `ReliefValveSt` without the friction (`kfr dp`, 0.01 N).
class ReliefValveDyn extends ReliefValveBase {
    param m: kg = 0.04;
    param h: N*s/m = 250;
    /// half-width of friction's linear zone
    param eps: m/s = 1e-7;
    /// leakage area of the closed valve (keeps the opening's resistance finite)
    param Aleak: m2 = 1e-10;
    /// damping resistor under the poppet: diameter and length
    param dd: m = 0.8e-3;
    param ld: m = 1e-3;
    param ymax: m = (d2 - d1) / (2 * tan(radians(cone)));
    /// what the valve takes from the line: the relief flow and the poppet's displacement
    pole Qin: m3/s;
    state lift: m = 0;
    state v: m/s = 0;
    limit lift in [0, ymax];
    /// opening area
    var Aopen: m2 = pi * d1 * lift * sb * (1 - lift * sb * cb / d1);
    var Ro = rho / (2 * (mu_o * (Aopen + Aleak))^2);
    var dpt: Pa = p1 - p3;
    /// pressure in the retainer chamber
    var p2: Pa = p3 + (RL + RT * abs(Q)) * Q;
    /// pressure drop across the opening
    var dp: Pa = p1 - p2;
    /// the poppet's displacement flow, and the pressure under the poppet
    var Qd: m3/s = As * v;
    var RLd = 2 * 75 * ld * nu * rho / (pi * dd^4);
    var RTd = 8 * rho * (3 + 0.04 * ld / dd) / (pi^2 * dd^4);
    var pc: Pa = p1 - (RLd + RTd * abs(Qd)) * Qd;
    pm = (p1 + p3) / 2;
    y = lift;
    Q = if dpt == 0 then 0 else 2 * dpt / (RL + sqrt(RL^2 + 4 * (RT + Ro) * abs(dpt)));
    Qin = Q + Qd;
    der lift = v;
    der v = ((pc - p3) * As + (p2 - p3) * Ar + 2 * mu_o * Aopen * dp * cos(radians(jet))
        - c * (fV0 + lift) - (Ffr0 + kfr * dp) * clamp(v / eps, -1, 1) - h * v) / m;
}

/// What the poppet's flow opening is in dynamics (eq. 56, 60): the area at a lift `y`,
/// `A = pi d1 y sin(cone) (1 - y sin(cone) cos(cone) / d1)`, with a leakage area `Aleak` that
/// keeps the closed opening's resistance finite; the flow `Q` passes from `p1` to `p2`.
class PoppetOpening extends Fluid {
    param d1: m = 0.004;
    param mu_o: 1 = 0.8;
    param cone: deg = 15;
    param Aleak: m2 = 1e-10;
    param sb: 1 = sin(radians(cone));
    param cb: 1 = cos(radians(cone));
    /// the poppet's lift
    pole y: m;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    var A: m2 = pi * d1 * y * sb * (1 - y * sb * cb / d1) + Aleak;
    var dp: Pa = p1 - p2;
    pm = (p1 + p2) / 2;
}

/// RPC_rel_dyn, the feeding valve's opening in the paper's dynamics (eq. 56-59): the inlet
/// pressure from the flow and the lift, `p1 = p2 + rho Q |Q| / (2 (mu_o A)^2)`.
/// (`ReliefValveDyn` has the opening in the other causality; this class is for a circuit whose
/// node before the valve has no volume.)
class RPC_rel_dyn extends PoppetOpening {
    p1 = p2 + rho * Q * abs(Q) / (2 * (mu_o * A)^2);
}

/// RPPC, the flushing valve's opening in the paper's dynamics (eq. 60-63): the flow from the
/// pressures and the lift, `Q = mu_o A sqrt(2 |dp| / rho) sign(dp)`.
class RPPC extends PoppetOpening {
    Q = if dp == 0 then 0 else mu_o * A * sqrt(2 * abs(dp) / rho) * dp / abs(dp);
}
