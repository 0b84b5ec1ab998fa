/// The transmission's mechanical and displacement components
/// (`shared/reference/transmission-models.md` §2.1 to §2.5, §2.9, §2.10, §2.14): the diesel
/// engine, the variable pump and motor with their volumetric and hydro-mechanical losses, the
/// swash-plate control cylinders, the speed reducer, the rotary actuator, the efficiency
/// calculator. Where the paper writes a component's steady state and its dynamics with
/// different formulas, there are two classes on a shared base (`Engine` and `EngineDyn`, ...);
/// where the formulas are the same (the motor, the efficiency), one class serves both.
/// Parameter values are the paper's where it gives them and calibrated where it lost them
/// (`docs/transmission.md`).
package transmission.drive;

/// What the diesel engine MD has in steady state and in dynamics: the speed at zero load
/// `om0 = pi n / 30`, the droop `kd` of its speed governor, its efficiency and idle moment.
class EngineBase {
    /// speed at zero load
    input n: rpm = 1500;
    /// droop (the reference's calibration; the paper's value is lost)
    param kd: rad/(s*N*m) = 0.15;
    param eta: 1 = 0.9;
    param M0: N*m = 2;
    /// the pumps' moment
    pole M: N*m;
    pole Pmd: W;
    var om0: rad/s = pi * n / 30 [rpm*s/rad];
}

/// Diesel engine MD in steady state (eq. 1-4): speed `om = om0 - kd Md` (a linear droop; the
/// full-load curve that would limit `Md` is lost, and the transmission stays far below any
/// diesel's full load), the developed moment `Md = M / eta + M0` for the load moment `M` of the
/// pumps, power `Pmd = Md om`.
class Engine extends EngineBase {
    pole om: rad/s;
    var Md: N*m = M / eta + M0;
    Pmd = Md * om;
    om = om0 - kd * Md;
}

/// Diesel engine MD in dynamics (eq. 5, 6): the governor asks for `Mgov = (om0 - om) / kd`,
/// the developed moment follows it with the time constant `T`, `T dMd/dt = Mgov - Md`, and the
/// shaft (the engine, the main pump and the feed pump, inertia `J`) turns at `om`,
/// `J dom/dt = Md - M / eta - M0`. Its steady state is `Engine`'s.
class EngineDyn extends EngineBase {
    /// inertia of the engine and the pumps (calibrated, `docs/transmission.md`)
    param J: kg*m^2 = 0.027;
    /// time constant of the developed moment (calibrated, `docs/transmission.md`)
    param T: s = 0.03;
    state om: rad/s = 150;
    state Md: N*m = 50;
    var Mgov: N*m = (om0 - om) / kd;
    Pmd = Md * om;
    der Md = (Mgov - Md) / T;
    der om = (Md - M / eta - M0) / J;
}

/// What the pumps and the motor share (eq. 8-12, 15): the leakage through a lumped laminar
/// resistance `RL`, and the hydro-mechanical efficiency `eta_hm = 1 - kp dp - kom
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
    var dp: Pa;
    var eta_hm = 1 - kp * dp - kom * om;
    /// the loss flow
    var dQ: m3/s;
    dp = p1 - p2;
}

/// The leakage in steady state (eq. 12): `dQ = dp / RL`.
class Leakage extends Displacement {
    dQ = dp / RL;
}

/// The loss flow of a pump with the inertia of the oil in its gaps (eq. 18-21): `L d(dQ)/dt =
/// dp - RL dQ`, written with the time constant `tau_q = L / RL`. For a laminar gap of height
/// `h` the constant is `h^2 kE / (12 nu)` whatever its length: 4.5e-7 s for the pistons' gaps
/// (h 1e-5 m, kE 2.5) and 3.6e-7 s for the distribution plate's (h 2e-5 m, kc 0.5) at 40 °C;
/// the lumped value is 5e-7 s. In steady state `dQ = dp / RL`.
class LossFlow extends Displacement {
    /// time constant of the loss flow, L / RL
    param tau_q: s = 5e-7;
    state ql: m3/s = 0;
    dQ = ql;
    der ql = (dp / RL - ql) / tau_q;
}

/// What the variable pump and the variable motor add (eq. 7, 17): the displacement at a swash
/// angle `alpha`, `V = V1 / (2 pi) tan(alpha) / tan(alpha_max)`, and the swash plate's friction
/// reduced to the control piston, `Fsp = i ksp n_eff (pi d^2 / 4) p1`, with `n_eff` pistons
/// pressing on the plate: all 9, as in the reference's control-start check (§4.3; with half of
/// them the pump piston reaches its 5 deg stop before 1200 N m).
class Displacer extends Displacement {
    param alpha_max: deg = 35;
    /// force ratio from the swash plate to the control piston
    param i: 1 = 0.85;
    /// friction coefficient of the swash plate
    param ksp: 1 = 0.03;
    /// pistons pressing on the swash plate
    param n_eff: 1 = 9;
    /// effective piston diameter
    param d: m = 0.0206;
    /// swash angle
    pole alpha: deg;
    /// the swash plate's friction force on the control piston
    pole Fsp: N;
    V = V1 / (2 * pi) * tan(radians(alpha)) / tan(radians(alpha_max));
    Fsp = i * ksp * n_eff * (pi * d^2 / 4) * p1;
}

/// What the variable pump PV2_Q is in steady state and in dynamics (eq. 13, 14, 16): outlet flow
/// `Q1 = V om - dQ`, inlet flow `Q2 = V om`, moment `M1 = V dp / eta_hm + M0 + M2` (with the
/// feed pump's `M2`), power `Ppv = M1 om`.
class PumpBase extends Displacer {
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

/// Variable pump PV2_Q in steady state: the leakage `dQ = dp / RL` (`Leakage`).
class Pump extends PumpBase, Leakage {}

/// Variable pump PV2_Q in dynamics: the loss flow with its inertia (`LossFlow`, eq. 18-21).
class PumpDyn extends PumpBase, LossFlow {}

/// Variable motor MH3 (eq. 22-24): inlet pressure from the load moment,
/// `p1 = p2 + (M + M0) / (V eta_hm)`; outlet flow `Q2 = Q1 - dQ` with the leakage
/// `dQ = (p1 - p2) / RL`; speed `om = Q2 / V`. As `eta_hm = 1 - kp dp - kom om` depends on the
/// drop `dp` and, through the leakage, so does `om`, the drop is the root of a quadratic,
/// `dp (b0 - a2 dp) = K` with `K = (M + M0) / V`, `b0 = 1 - kom Q1 / V`,
/// `a2 = kp - kom / (V RL)`: `dp = 2 K / (b0 + sqrt(b0^2 - 4 a2 K))`, computed directly (in the
/// form multiplied through by `V`).
class Motor extends Displacer, Leakage {
    param V1: m3 = 54.8e-6;
    pole Q1: m3/s;
    pole Q2: m3/s;
    /// the load moment on the shaft
    pole M: N*m;
    /// `dp (b0 - a2 dp) = K` multiplied by `V`: `W = V b0`, `A = V a2`, `M + M0 = V K`
    var W = V - kom * Q1;
    var A = kp * V - kom / RL;
    dp = 2 * (M + M0) / (W + sqrt(W^2 - 4 * A * (M + M0)));
    Q2 = Q1 - dQ;
    om = Q2 / V;
}

/// What both swash-plate control cylinders share, in steady state and in dynamics (eq. 25-28):
/// the pressure difference of the controlled machine acts on the rod annulus,
/// `Fh = (p1 - p2) A2`, against the spring `c (y0 + y)`, `c = G d^4 / (8 D^3 ns)`, the force of
/// the swash plate `Fsp` (from the pump or the motor) and friction `Ffr0 + kfr |p1 - p2|`.
class SwashControl {
    param dcy: m = 0.04;
    param d2: m = 0.035;
    param r: m = 0.08;
    param i: 1 = 0.85;
    param Ffr0: N = 30;
    param kfr: m2 = 5e-7;
    /// spring preload deflection (calibrated per cylinder, §4.3)
    param y0: m = 1e-3;
    param G: Pa = 8e11;
    param ds: m = 0.0034;
    param Ds: m = 0.024;
    param ns: 1 = 5;
    param alpha_max: deg = 35;
    param c: N/m = G * ds^4 / (8 * Ds^3 * ns);
    param A2: m2 = pi * (dcy^2 - d2^2) / 4;
    pole p1: Pa;
    pole p2: Pa;
    /// the swash plate's force on the piston
    pole Fsp: N;
    pole alpha: deg;
}

/// Swash-plate control cylinder in steady state (eq. 29, 30): friction opposes the piston's
/// last motion, `y = clamp((Fh - dir Ffr - Fsp - c y0) / c, ymin, ymax)`. With `dir` 1 (the
/// paper's eq. 29, a load swept upwards) the pressure pushed the piston out against friction;
/// with `dir` -1 the falling pressure let it come back, and friction holds it out (the state a
/// falling load ends in). The loop through the machine it controls (its angle sets the
/// machine's pressure) is broken at the pressure difference, `dpe`.
class ControlCylinder extends SwashControl {
    /// the direction of the piston's last motion: 1 out, -1 back
    param dir: 1 = 1;
    var y: m;
    var dp: Pa = p1 - p2;
    /// `dp` where the loop through the controlled machine is broken
    split dpe: Pa = dp start 1e6;
    var F: N = dpe * A2 - dir * (Ffr0 + kfr * dpe) - Fsp;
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

/// Swash-plate control cylinder in dynamics (eq. 34-37): the piston and the swash plate (mass
/// `m = mv + ms / 3`) move under `m dv/dt = Fh - Fsp - c (y0 + y) - Ffr - h v`, with Coulomb
/// friction in a linear zone, `Ffr = (Ffr0 + kfr |p1 - p2|) signv(v, eps)`,
/// `signv(v, eps) = clamp(v / eps, -1, 1)`. `p1` and `p2` are the chambers' pressures (behind
/// their damping resistors); the high-pressure chamber takes `Qh = A2 v`, the low-pressure one
/// `Ql = -A2 v`. The swash plate's force `Fsp`
/// acts as a load of fixed direction, as in steady state (the reference's eq. 34 counts it as
/// friction; `docs/transmission.md` says why not here).
class ControlCylinderDyn extends SwashControl {
    param mv: kg = 0.5;
    param ms: kg = 0.06;
    param h: N*s/m = 200;
    /// half-width of friction's linear zone
    param eps: m/s = 1e-7;
    param m: kg = mv + ms / 3;
    /// the flow into the high-pressure chamber, `A2 v`
    pole Qh: m3/s;
    /// the flow into the low-pressure chamber, `-A2 v`
    pole Ql: m3/s;
    state y: m = 0;
    state v: m/s = 0;
    var Fh: N = (p1 - p2) * A2;
    var Ffr: N = (Ffr0 + kfr * abs(p1 - p2)) * clamp(v / eps, -1, 1);
    der y = v;
    der v = (Fh - Fsp - c * (y0 + y) - Ffr - h * v) / m;
    Qh = A2 * v;
    Ql = -A2 * v;
}

/// The pump's control cylinder SPP_PIS in dynamics, between its stops `0` and
/// `i r tan(alpha_max - alpha_min)`: `alpha = alpha_max - atan(y / (i r))`.
class PumpControlDyn extends ControlCylinderDyn {
    param alpha_min: deg = 5;
    param ymax: m = i * r * tan(radians(alpha_max - alpha_min));
    limit y in [0, ymax];
    alpha = alpha_max - degrees(atan(y / (i * r)));
}

/// The motor's control cylinder SPM_PIS in dynamics, between its stops
/// `i r tan(alpha_min)` and `i r tan(alpha_max)`: `alpha = atan(y / (i r))`.
class MotorControlDyn extends ControlCylinderDyn {
    param alpha_min: deg = 12;
    param ymin: m = i * r * tan(radians(alpha_min));
    param ymax: m = i * r * tan(radians(alpha_max));
    limit y in [ymin, ymax];
    alpha = degrees(atan(y / (i * r)));
}

/// What the speed reducer TrrH has in steady state and in dynamics: the ratio `i`, efficiency,
/// idle moment; input shaft `om1`, `M1`, output moment `M2`.
class ReducerBase {
    param i: 1 = 0.2;
    param eta: 1 = 0.95;
    param M10: N*m = 0.1;
    pole om1: rad/s;
    pole M1: N*m;
    pole M2: N*m;
}

/// Speed reducer TrrH in steady state (eq. 65, 66): `om2 = i om1`, `M1 = i M2 / eta + M10`.
class Reducer extends ReducerBase {
    pole om2: rad/s;
    om2 = i * om1;
    M1 = i * M2 / eta + M10;
}

/// Speed reducer TrrH in dynamics (eq. 67, 68): the output shaft (inertia `J`, with the motor's
/// rotor) is driven through an elastic coupling of compliance `e` with damping `hom`; its
/// moment `Ms` follows `e dMs/dt = i om1 - om2`, and `J dom2/dt = Ms + hom (i om1 - om2) - M2`.
/// The input moment is `M1 = i (Ms + hom (i om1 - om2)) / eta + M10`.
class ReducerDyn extends ReducerBase {
    /// compliance of the coupling
    param e: rad/(N*m) = 3e-5;
    param J: kg*m^2 = 0.002;
    /// damping of the coupling (not in the paper; calibrated, `docs/transmission.md`)
    param hom: N*m*s/rad = 0.5;
    state om2: rad/s = 20;
    state Ms: N*m = 100;
    /// the moment the coupling transmits
    var Mt: N*m = Ms + hom * (i * om1 - om2);
    M1 = i * Mt / eta + M10;
    der Ms = (i * om1 - om2) / e;
    der om2 = (Mt - M2) / J;
}

/// What the rotary actuator AcrH has in steady state and in dynamics: efficiency, idle moment,
/// the external load `M2` (the disturbance), its power `Pac = M2 om2`.
class ActuatorBase {
    param eta: 1 = 0.95;
    param M10: N*m = 1;
    /// the external load
    input M2: N*m = 0;
    pole om1: rad/s;
    pole Pac: W;
}

/// Rotary actuator AcrH in steady state (eq. 69-71): `om2 = om1`, `M1 = M2 / eta + M10`.
class Actuator extends ActuatorBase {
    pole om2: rad/s;
    pole M1: N*m;
    Pac = M2 * om2;
    om2 = om1;
    M1 = M2 / eta + M10;
}

/// Rotary actuator AcrH in dynamics (eq. 72, 73): its input moment `M1` builds up through the
/// compliance `e`, `e dM1/dt = (om1 - om2) - hM (M1 - M2 / eta - M10)`, and its rotor (inertia
/// `J`) turns at `om2`, `J dom2/dt = eta (M1 - M10) - M2 + hom (om1 - om2)`.
class ActuatorDyn extends ActuatorBase {
    param e: rad/(N*m) = 3e-5;
    param J: kg*m^2 = 1;
    param hom: N*m*s/rad = 0.01;
    param hM: rad/(N*m*s) = 0.15;
    state om2: rad/s = 20;
    state M1: N*m = 100;
    Pac = M2 * om2;
    der M1 = ((om1 - om2) - hM * (M1 - M2 / eta - M10)) / e;
    der om2 = (eta * (M1 - M10) - M2 + hom * (om1 - om2)) / J;
}

/// Efficiency calculator EC (eq. 82, 83): `eHS = Pac / Ppv`, `eG = Pac / Pmd`.
class Efficiency {
    pole Pac: W;
    pole Ppv: W;
    pole Pmd: W;
    var eHS = Pac / Ppv;
    var eG = Pac / Pmd;
}
