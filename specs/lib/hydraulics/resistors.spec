/// Hydraulic resistors: the resistance laws of the authors' library and the three resistor
/// forms (`shared/reference/cocovila.md` §1d).
///
/// Every law gives the coefficients of `p1 - p2 = (RL + RT * |Q|) * Q` at the fluid
/// properties of the element's mean pressure. A form says how the law is written:
/// `ResG` and `ResH` compute the pressure drop from the flow (the planner takes either
/// pressure from the other), `ResY` computes the flow from the two pressures. A concrete
/// resistor is a form and a law: `ResG` (round channel), `ResG_c` (round orifice), ...;
/// `class MyValve extends ResHForm, RRh {}` makes another.
package hydraulics.resistors;

use hydraulics.fluid.*;

/// The coefficients of a resistance law: `dp = (RL + RT * |Q|) * Q`.
class Resistance {
    /// laminar (linear) resistance
    var RL: Pa*s/m3;
    /// turbulent (square-law) resistance
    var RT: Pa*s^2/m^6;
}

/// RRa, round channel (a straight pipe with local losses at its ends):
/// `RL = 2 AL l nu rho / (pi d^4)`, `RT = 8 rho (zeta_a + lam l / d) / (pi^2 d^4)`,
/// `zeta_a = 1 + zeta` when `zeta` is not 0, else 0.
class RRa extends Resistance, Fluid {
    /// inner diameter
    param d: m = 0.01;
    /// length
    param l: m = 0.1;
    /// laminar friction factor (64 for ideal Hagen-Poiseuille flow)
    param AL: 1 = 75;
    /// turbulent friction factor
    param lam: 1 = 0.04;
    /// local loss coefficient of the ends
    param zeta: 1 = 2;
    param zeta_a: 1 = if zeta != 0 then 1 + zeta else 0;
    param kRL: 1/m3 = 2 * AL * l / (pi * d^4);
    param kRT: 1/m4 = 8 * (zeta_a + lam * l / d) / (pi^2 * d^4);
    RL = kRL * nu * rho;
    RT = kRT * rho;
}

/// RRb, circular axial (annular) slot of height `dlt` around a diameter `d`:
/// `RL = 12 nu rho l / (pi dlt^3 d kE)`, `RT = rho / (2 (mu pi d dlt kE)^2)`.
class RRb extends Resistance, Fluid {
    /// diameter of the slot
    param d: m = 0.01;
    /// length of the slot
    param l: m = 0.01;
    /// height of the slot
    param dlt: m = 1e-5;
    /// eccentricity factor, 1 + 1.5 e^2 (1 to 2.5)
    param kE: 1 = 1;
    /// discharge coefficient
    param mu: 1 = 0.7;
    RL = 12 * nu * rho * l / (pi * dlt^3 * d * kE);
    RT = rho / (2 * (mu * pi * d * dlt * kE)^2);
}

/// RRc, round orifice of diameter `d`: `RL = 0`, `RT = 8 rho / (mu^2 pi^2 d^4)`.
class RRc extends Resistance, Fluid {
    /// diameter
    param d: m = 1e-3;
    /// discharge coefficient
    param mu: 1 = 0.7;
    RL = 0;
    RT = 8 * rho / (mu^2 * pi^2 * d^4);
}

/// RRd, non-round orifice of area `A`: `RL = 0`, `RT = rho / (2 mu^2 A^2)`.
class RRd extends Resistance, Fluid {
    /// opening area
    param A: m2 = 1e-6;
    /// discharge coefficient
    param mu: 1 = 0.7;
    RL = 0;
    RT = rho / (2 * mu^2 * A^2);
}

/// RRe, local resistance of coefficient `zeta` in a channel of diameter `d`:
/// `RL = 0`, `RT = 8 zeta rho / (pi^2 d^4)`.
class RRe extends Resistance, Fluid {
    /// diameter of the channel
    param d: m = 0.01;
    /// local loss coefficient
    param zeta: 1 = 2;
    RL = 0;
    RT = 8 * zeta * rho / (pi^2 * d^4);
}

/// RRg, a device with a linear characteristic through its nominal point (filters, heaters,
/// coolers): `RL = dpN / QN`, `RT = 0`. Independent of the fluid.
class RRg extends Resistance {
    /// nominal pressure drop
    param dpN: Pa = 1e5;
    /// nominal flow
    param QN: m3/s = 1e-3;
    RL = dpN / QN;
    RT = 0;
}

/// RRh, a device with a square-law characteristic through its nominal point (directional
/// valves): `RL = 0`, `RT = dpN / QN^2`. Independent of the fluid.
class RRh extends Resistance {
    /// nominal pressure drop
    param dpN: Pa = 5e5;
    /// nominal flow
    param QN: m3/s = 1e-3;
    RL = 0;
    RT = dpN / QN^2;
}

/// Circular radial slot between diameters `d1` and `dr` (a poppet's seat or a spring
/// retainer), of height `y0 + y`, where `y` is a pole (a displacement from outside):
/// `RL = 12 nu rho lr / (pi dlt^3 dm kE)`, `RT = rho / (2 (mu pi dm dlt kE)^2)`,
/// `lr = (dr - d1) / 2`, `dm = (dr + d1) / 2`.
class RRrad extends Resistance, Fluid {
    /// outer diameter
    param dr: m = 0.015;
    /// inner diameter
    param d1: m = 0.005;
    /// slot height at y = 0
    param y0: m = 1e-3;
    /// eccentricity factor
    param kE: 1 = 2;
    /// discharge coefficient
    param mu: 1 = 0.7;
    param lr: m = (dr - d1) / 2;
    param dm: m = (dr + d1) / 2;
    /// displacement that widens the slot
    pole y: m;
    var dlt: m = y0 + y;
    RL = 12 * nu * rho * lr / (pi * dlt^3 * dm * kE);
    RT = rho / (2 * (mu * pi * dm * dlt * kE)^2);
}

/// The G form: flows `Q1 = Q2`, pressure drop from the flow,
/// `p1 - p2 = (RL + RT |Q1|) Q1` (in the library: inputs `p1`, `Q2`; outputs `Q1`, `p2e`).
/// `p2e` is a split of `p2`: connect it instead of `p2` to have a loop broken there.
class ResGForm extends Resistance, MeanPressure {
    pole p1: Pa;
    pole p2: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    /// `p2`, iterated where a loop runs through it
    split p2e: Pa = p2;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    Q1 = Q2;
    p1 - p2 = (RL + RT * abs(Q1)) * Q1;
}

/// The H form: the same law, written for the inlet pressure (in the library: inputs `Q1`,
/// `p2`; outputs `Q2`, `p1e`). `p1e` is a split of `p1`.
class ResHForm extends Resistance, MeanPressure {
    pole p1: Pa;
    pole p2: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    /// `p1`, iterated where a loop runs through it
    split p1e: Pa = p1;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    pm = (p1 + p2) / 2;
    Q2 = Q1;
    p1 - p2 = (RL + RT * abs(Q1)) * Q1;
}

/// The Y form: the flow from the two pressures (inputs `p1`, `p2`; outputs `Q1 = Q2`),
/// `Q = 2 dp / (RL + sqrt(RL^2 + 4 RT |dp|))`, the root of the law for any `RL`, `RT`.
class ResYForm extends Resistance, MeanPressure {
    pole p1: Pa;
    pole p2: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    /// inlet: flow `Q1` into the element at `p1`
    port a = (p1, flow Q1);
    /// outlet: flow `Q2` out of the element at `p2`
    port b = (p2, flow -Q2);
    var dp: Pa = p1 - p2;
    pm = (p1 + p2) / 2;
    Q1 = if dp == 0 then 0 else 2 * dp / (RL + sqrt(RL^2 + 4 * RT * abs(dp)));
    Q2 = Q1;
}

/// ResG form with the RRa law (round channel (the tube law)).
class ResG extends ResGForm, RRa {}

/// ResG form with the RRb law (circular axial slot).
class ResG_b extends ResGForm, RRb {}

/// ResG form with the RRc law (round orifice).
class ResG_c extends ResGForm, RRc {}

/// ResG form with the RRd law (non-round orifice).
class ResG_d extends ResGForm, RRd {}

/// ResG form with the RRe law (local resistance).
class ResG_e extends ResGForm, RRe {}

/// ResG form with the RRg law (linear nominal characteristic).
class ResG_g extends ResGForm, RRg {}

/// ResG form with the RRh law (square-law nominal characteristic).
class ResG_h extends ResGForm, RRh {}

/// ResG form with the RRrad law (circular radial slot).
class ResG_rad extends ResGForm, RRrad {}

/// ResH form with the RRa law (round channel (the tube law)).
class ResH extends ResHForm, RRa {}

/// ResH form with the RRb law (circular axial slot).
class ResH_b extends ResHForm, RRb {}

/// ResH form with the RRc law (round orifice).
class ResH_c extends ResHForm, RRc {}

/// ResH form with the RRd law (non-round orifice).
class ResH_d extends ResHForm, RRd {}

/// ResH form with the RRe law (local resistance).
class ResH_e extends ResHForm, RRe {}

/// ResH form with the RRg law (linear nominal characteristic).
class ResH_g extends ResHForm, RRg {}

/// ResH form with the RRh law (square-law nominal characteristic).
class ResH_h extends ResHForm, RRh {}

/// ResH form with the RRrad law (circular radial slot).
class ResH_rad extends ResHForm, RRrad {}

/// ResY form with the RRa law (round channel (the tube law)).
class ResY extends ResYForm, RRa {}

/// ResY form with the RRb law (circular axial slot).
class ResY_b extends ResYForm, RRb {}

/// ResY form with the RRc law (round orifice).
class ResY_c extends ResYForm, RRc {}

/// ResY form with the RRd law (non-round orifice).
class ResY_d extends ResYForm, RRd {}

/// ResY form with the RRe law (local resistance).
class ResY_e extends ResYForm, RRe {}

/// ResY form with the RRg law (linear nominal characteristic).
class ResY_g extends ResYForm, RRg {}

/// ResY form with the RRh law (square-law nominal characteristic).
class ResY_h extends ResYForm, RRh {}

/// ResY form with the RRrad law (circular radial slot).
class ResY_rad extends ResYForm, RRrad {}
