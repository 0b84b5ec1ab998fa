/// The transmission's mechanical and displacement components in steady state
/// (`shared/reference/transmission-models.md` §2.1 to §2.5, §2.9, §2.10, §2.14): the diesel
/// engine, the variable pump and motor with their volumetric and hydro-mechanical losses, the
/// swash-plate control cylinders, the speed reducer, the rotary actuator, the efficiency
/// calculator. Groundwork for the transmission's steady state: parameter values are the
/// paper's where it gives them and the reference's plausibility calibration (§4.3) where the
/// paper lost them.
package transmission.drive;

/// Diesel engine MD (eq. 1-4): speed `om = om0 - kd Md` (a linear droop), `om0 = pi n / 30`,
/// the developed moment `Md = M / eta + M0` for the load moment `M` of the pumps, power
/// `Pmd = Md om`.
class Engine {
    /// speed at zero load
    input n: rpm = 1500;
    /// droop (the reference's calibration; the paper's value is lost)
    param kd: rad/(s*N*m) = 0.15;
    param eta = 0.9;
    param M0: N*m = 2;
    /// the pumps' moment
    pole M: N*m;
    pole om: rad/s;
    var om0: rad/s = pi * n / 30;
    var Md: N*m = M / eta + M0;
    pole Pmd: W;
    Pmd = Md * om;
    om = om0 - kd * Md;
}

/// What the pumps and the motor share (eq. 8-12, 15): the leakage through a lumped laminar
/// resistance, `dQ = dp / RL`, and the hydro-mechanical efficiency `eta_hm = 1 - kp dp - kom
/// om`, for a displacement `V` per radian that the subclass gives. `p1` is the high-pressure
/// port, `p2` the low-pressure one.
class Displacement {
    /// displacement per revolution (at the largest angle, for a variable machine)
    param V1: m3 = 56e-6;
    /// lumped laminar resistance of the leakage (the reference's calibration)
    param RL: Pa*s/m3 = 1.8e12;
    param kp: 1/Pa = 3e-9;
    param kom: s/rad = 1e-4;
    /// idle moment
    param M0: N*m = 0.1;
    /// high-pressure port
    pole p1: Pa;
    /// low-pressure port
    pole p2: Pa;
    pole om: rad/s;
    /// displacement per radian
    var V: m3/rad;
    var dp: Pa = p1 - p2;
    var dQ: m3/s = dp / RL;
    var eta_hm = 1 - kp * dp - kom * om;
}

/// What the variable pump and the variable motor add (eq. 7, 17): the displacement at a swash
/// angle `alpha`, `V = V1 / (2 pi) tan(alpha) / tan(alpha_max)`, and the swash plate's friction
/// reduced to the control piston, `Fsp = i ksp n_eff (pi d^2 / 4) p1`, with `n_eff` pistons
/// pressing on the plate: all 9, as in the reference's control-start check (§4.3; with half of
/// them the pump piston reaches its 5 deg stop before 1200 N m).
class Displacer extends Displacement {
    param alpha_max: deg = 35;
    /// force ratio from the swash plate to the control piston
    param i = 0.85;
    /// friction coefficient of the swash plate
    param ksp = 0.03;
    /// pistons pressing on the swash plate
    param n_eff = 9;
    /// effective piston diameter
    param d: m = 0.0206;
    /// swash angle
    pole alpha: deg;
    /// the swash plate's friction force on the control piston
    pole Fsp: N;
    V = V1 / (2 * pi) * tan(radians(alpha)) / tan(radians(alpha_max));
    Fsp = i * ksp * n_eff * (pi * d^2 / 4) * p1;
}

/// Variable pump PV2_Q (eq. 13, 14, 16): outlet flow `Q1 = V om - dQ`, inlet flow `Q2 = V om`,
/// moment `M1 = V dp / eta_hm + M0 + M2` (with the feed pump's `M2`), power `Ppv = M1 om`.
class Pump extends Displacer {
    pole Q1: m3/s;
    pole Q2: m3/s;
    /// the feed pump's moment
    pole M2: N*m;
    pole M1: N*m;
    pole Ppv: W;
    Ppv = M1 * om;
    Q1 = V * om - dQ;
    Q2 = V * om;
    M1 = V * dp / eta_hm + M0 + M2;
}

/// Variable motor MH3 (eq. 22-24): inlet pressure from the load moment,
/// `p1 = p2 + (M + M0) / (V eta_hm)`; outlet flow `Q2 = Q1 - dQ`; speed `om = Q2 / V`.
class Motor extends Displacer {
    param V1: m3 = 54.8e-6;
    pole Q1: m3/s;
    pole Q2: m3/s;
    /// the load moment on the shaft
    pole M: N*m;
    p1 = p2 + (M + M0) / (V * eta_hm);
    Q2 = Q1 - dQ;
    om = Q2 / V;
}

/// Swash-plate control cylinder (eq. 25-33, steady state): the pressure difference of the
/// controlled machine acts on the rod annulus, `Fh = (p1 - p2) A2`, against friction
/// `Ffr = Ffr0 + kfr (p1 - p2)`, the swash plate's friction `Fsp` and the spring,
/// `y = clamp((Fh - Ffr - Fsp - c y0) / c, ymin, ymax)`, `c = G d^4 / (8 D^3 ns)`.
class ControlCylinder {
    param dcy: m = 0.04;
    param d2: m = 0.035;
    param r: m = 0.08;
    param i = 0.85;
    param Ffr0: N = 30;
    param kfr: m2 = 5e-7;
    /// spring preload deflection (calibrated per cylinder, §4.3)
    param y0: m = 1e-3;
    param G: Pa = 8e11;
    param ds: m = 0.0034;
    param Ds: m = 0.024;
    param ns = 5;
    param alpha_max: deg = 35;
    param c: N/m = G * ds^4 / (8 * Ds^3 * ns);
    param A2: m2 = pi * (dcy^2 - d2^2) / 4;
    pole p1: Pa;
    pole p2: Pa;
    /// the swash plate's friction force on the piston
    pole Fsp: N;
    pole alpha: deg;
    var y: m;
    var F: N = (p1 - p2) * A2 - (Ffr0 + kfr * (p1 - p2)) - Fsp;
}

/// The pump's control cylinder SPP_PIS: the angle falls from `alpha_max` as the piston moves,
/// `alpha = alpha_max - atan(y / (i r))`, down to the stop `alpha_min`.
class PumpControl extends ControlCylinder {
    param alpha_min: deg = 5;
    y = clamp((F - c * y0) / c, 0, i * r * tan(radians(alpha_max - alpha_min)));
    alpha = alpha_max - degrees(atan(y / (i * r)));
}

/// The motor's control cylinder SPM_PIS: the angle rises from its stop `alpha_min`,
/// `alpha = atan(y / (i r))`, up to `alpha_max`.
class MotorControl extends ControlCylinder {
    param alpha_min: deg = 12;
    y = clamp((F - c * y0) / c, i * r * tan(radians(alpha_min)), i * r * tan(radians(alpha_max)));
    alpha = degrees(atan(y / (i * r)));
}

/// Speed reducer TrrH (eq. 65, 66): `om2 = i om1`, `M1 = i M2 / eta + M10`.
class Reducer {
    param i = 0.2;
    param eta = 0.95;
    param M10: N*m = 0.1;
    pole om1: rad/s;
    pole om2: rad/s;
    pole M1: N*m;
    pole M2: N*m;
    om2 = i * om1;
    M1 = i * M2 / eta + M10;
}

/// Rotary actuator AcrH (eq. 69-71): `om2 = om1`, `M1 = M2 / eta + M10`, power `Pac = M2 om2`
/// for the external load `M2`.
class Actuator {
    param eta = 0.95;
    param M10: N*m = 1;
    /// the external load
    input M2: N*m = 0;
    pole om1: rad/s;
    pole om2: rad/s;
    pole M1: N*m;
    pole Pac: W;
    Pac = M2 * om2;
    om2 = om1;
    M1 = M2 / eta + M10;
}

/// Efficiency calculator EC (eq. 82, 83): `eHS = Pac / Ppv`, `eG = Pac / Pmd`.
class Efficiency {
    pole Pac: W;
    pole Ppv: W;
    pole Pmd: W;
    var eHS = Pac / Ppv;
    var eG = Pac / Pmd;
}
