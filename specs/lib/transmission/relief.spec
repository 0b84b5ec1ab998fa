/// The transmission's pressure relief valves, PRV1 (feeding) and PRV2 (flushing), in steady
/// state (`shared/reference/transmission-models.md` §2.6 to §2.8: the paper's equations 38 to
/// 45, 52 to 55 and 64). Groundwork for the transmission's steady state: the valve alone,
/// checked against the reference's own balance.
package transmission.relief;

use hydraulics.resistors.*;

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
class ReliefValveSt extends RRrad {
    /// seat (small) diameter
    param d1: m = 0.004;
    /// poppet (large) diameter
    param d2: m = 0.005;
    /// discharge coefficient of the opening
    param mu_o = 0.8;
    /// poppet half-cone angle (the paper's beta)
    param cone: deg = 15;
    /// jet angle to the axis (the paper's theta)
    param jet: deg = 45;
    /// spring wire diameter
    param ds: m = 0.0009;
    /// spring coil diameter
    param Ds: m = 0.014;
    /// active coils
    param ns = 8;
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
    param sb = sin(radians(cone));
    param cb = cos(radians(cone));
    pole p1: Pa;
    pole p3: Pa;
    pole Q: m3/s;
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
