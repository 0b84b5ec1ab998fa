/// Tubes as lumped L-R-C elements, dead ends and volumes, after the authors' library
/// (`shared/reference/cocovila.md` §1d).
///
/// A tube of diameter `d` and length `l` has the round-channel resistance (law `RRa`), the
/// inertance `L = rho l / A` and the capacitance `C = A l (beta + beta_t)`, where `beta` is the
/// compressibility of the oil with its air at the tube's mean pressure and `beta_t` that of
/// its wall. The forms place the inertance and the capacitance differently, which fixes the
/// causality (the letters are the library's):
///
/// | form | elements | the neighbours give | it gives (states) |
/// |---|---|---|---|
/// | TubeG | L-R-C | `p1`, `Q2` | `Q1`, `p2` |
/// | TubeH | C-R-L | `Q1`, `p2` | `p1`, `Q2` |
/// | TubeY | L/2-R/2-C-R/2-L/2 | `p1`, `p2` | `Q1`, `Q2` (and the middle `p3`) |
/// | TubeZ | C/2-L-R-C/2 | `Q1`, `Q2` | `p1`, `p2` (and the middle `Q3`) |
///
/// In a static process the states' derivatives are zero, which gives each tube's steady
/// state `Q1 = Q2`, `p1 - p2 = kr (RL + RT |Q|) Q` (TubeZ has none: its pressures are not
/// fixed by its flows).
package hydraulics.tubes;

use hydraulics.fluid.*;
use hydraulics.resistors.*;

/// What every tube form shares: geometry, wall, fluid, the round-channel law.
class Tube extends RRa {
    /// inner diameter
    param d: m = 0.02;
    /// length
    param l: m = 1;
    /// local loss coefficient of the ends (a straight tube has none)
    param zeta: 1 = 0;
    /// wall thickness
    param s: m = 2e-3;
    /// modulus of elasticity of the wall (steel)
    param E: Pa = 2.1e11;
    /// correction of the steady resistance in dynamics
    param kr: 1 = 1;
    /// number of similar segments (for the correction factors kC, kL)
    param nc: 1 = 1;
    /// the library's correction factors: (pi/2) (2/pi)^(1/nc) and pi (2/pi)^(2/nc)
    param k1: 1 = pi / 2 * (2 / pi)^(1 / nc);
    param k2: 1 = pi * (2 / pi)^(2 / nc);
    param A: m2 = pi * d^2 / 4;
    param r: m = d / 2;
    /// compressibility of the wall
    param beta_t: 1/Pa = 2 / E * (((r + s)^2 + r^2) / ((r + s)^2 - r^2) + 0.3);
    /// inertance
    var L: kg/m4 = rho * l / A;
    /// capacitance
    var C: m3/Pa = A * l * (beta + beta_t);
}

/// TubeG (L-R-C): `p1` and `Q2` from the neighbours; states `Q1` and `p2`.
/// `dQ1/dt = (p1 - p2 - kr (RL + RT |Q1|) Q1) / (kL L)`, `dp2/dt = (Q1 - Q2) / (kC C)`,
/// `kL = kC = k1`.
class TubeG extends Tube {
    pole p1: Pa;
    pole Q2: m3/s;
    state Q1: m3/s = 0;
    state p2: Pa = 0;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    der Q1 = (p1 - p2 - kr * (RL + RT * abs(Q1)) * Q1) / (k1 * L);
    der p2 = (Q1 - Q2) / (k1 * C);
}

/// TubeH (C-R-L): `Q1` and `p2` from the neighbours; states `p1` and `Q2`.
/// `dQ2/dt = (p1 - p2 - kr (RL + RT |Q2|) Q2) / (kL L)`, `dp1/dt = (Q1 - Q2) / (kC C)`,
/// `kL = kC = k1`.
class TubeH extends Tube {
    pole Q1: m3/s;
    pole p2: Pa;
    state p1: Pa = 0;
    state Q2: m3/s = 0;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    der Q2 = (p1 - p2 - kr * (RL + RT * abs(Q2)) * Q2) / (k1 * L);
    der p1 = (Q1 - Q2) / (k1 * C);
}

/// TubeY (L/2-R/2-C-R/2-L/2): `p1` and `p2` from the neighbours; states `Q1`, `p3`, `Q2`.
/// Each half has half the resistance and inertance: `kL = k2`, `kC = k1`.
class TubeY extends Tube {
    pole p1: Pa;
    pole p2: Pa;
    state Q1: m3/s = 0;
    state p3: Pa = 0;
    state Q2: m3/s = 0;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    der Q1 = (p1 - p3 - kr * (RL + RT * abs(Q1)) * Q1 / 2) / (k2 * L / 2);
    der p3 = (Q1 - Q2) / (k1 * C);
    der Q2 = (p3 - p2 - kr * (RL + RT * abs(Q2)) * Q2 / 2) / (k2 * L / 2);
}

/// TubeZ (C/2-L-R-C/2): `Q1` and `Q2` from the neighbours; states `p1`, `Q3`, `p2`.
/// Each end has half the capacitance: `kC = k2`, `kL = k1`. No steady state of its own.
class TubeZ extends Tube {
    pole Q1: m3/s;
    pole Q2: m3/s;
    state p1: Pa = 0;
    state Q3: m3/s = 0;
    state p2: Pa = 0;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    der p1 = (Q1 - Q3) / (k2 * C / 2);
    der Q3 = (p1 - p2 - kr * (RL + RT * abs(Q3)) * Q3) / (k1 * L);
    der p2 = (Q3 - Q2) / (k2 * C / 2);
}

/// Tug, a dead-end tube fed at `p1` (a side branch, a "silencer"): states `Q1` and the
/// closed end's pressure `p2`. `dQ1/dt = (p1 - p2 - kr (RL + RT |Q1|) Q1) / L`,
/// `dp2/dt = Q1 / C`; steady state `Q1 = 0`, `p2 = p1`.
class Tug extends Tube {
    pole p1: Pa;
    state Q1: m3/s = 0;
    state p2: Pa = 0;
    /// the open end: flow `Q1` into the tube at `p1`
    port a = (p1, flow Q1);
    pm = (p1 + p2) / 2;
    der Q1 = (p1 - p2 - kr * (RL + RT * abs(Q1)) * Q1) / L;
    der p2 = Q1 / C;
}

/// Tuh, a dead-end tube fed at `p2`: states the closed end's pressure `p1` and `Q2` (flowing
/// out of the tube at `p2`, so negative while it fills). `dQ2/dt = (p1 - p2 - kr (RL + RT |Q2|)
/// Q2) / L`, `dp1/dt = -Q2 / C`; steady state `Q2 = 0`, `p1 = p2`.
class Tuh extends Tube {
    pole p2: Pa;
    state p1: Pa = 0;
    state Q2: m3/s = 0;
    /// the open end: flow `Q2` out of the tube at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    der Q2 = (p1 - p2 - kr * (RL + RT * abs(Q2)) * Q2) / L;
    der p1 = -Q2 / C;
}

/// VeZ, a volume of oil (no wall compliance): flows `Q1` in and `Q2` out from the
/// neighbours; state `p1`, and `p2 = p1`. `C = V beta`, `dp1/dt = (Q1 - Q2) / C`.
class VeZ extends Fluid {
    /// diameter of the volume's cylinder
    param d: m = 0.05;
    /// length of the volume's cylinder
    param l: m = 0.1;
    /// the volume (from `d` and `l` unless given)
    param V: m3 = l * pi * d^2 / 4;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole p2: Pa;
    state p1: Pa = 0;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    /// capacitance
    var C: m3/Pa = V * beta;
    pm = p1;
    p2 = p1;
    der p1 = (Q1 - Q2) / C;
}
