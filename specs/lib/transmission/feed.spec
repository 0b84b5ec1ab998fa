/// The transmission's feeding and flushing circuit and its lines
/// (`shared/reference/transmission-models.md` §1.3, §1.4, §2.3, §2.11 to §2.13): the feed
/// pump, the filter, heater, cooler and directional valve as resistors, the check valve, the
/// hoses, and the two interface elements the paper names.
package transmission.feed;

use hydraulics.fluid.*;
use hydraulics.resistors.*;
use hydraulics.tubes.*;
use hydraulics.junctions.*;
use transmission.drive.*;

/// Constant displacement feed pump PC (§2.3: the main pump's formulas 8 to 15, and 18 to 21 in
/// dynamics, with a constant displacement): it draws from the tank at `p2` and delivers
/// `Q = V om - dQ` at `p1`; `V = V1 / (2 pi)` with `V1 = 10e-6` m3, the moment it takes from the
/// engine `M = V dp / eta_hm + M0`.
class FeedPumpBase extends Displacement {
    param V1: m3 = 10e-6;
    param M0: N*m = 0.02;
    /// delivered flow
    pole Q: m3/s;
    /// moment on the shaft (the main pump's `M2`)
    pole M: N*m;
    V = V1 / (2 * pi);
    Q = V * om - dQ;
    M = V * dp / eta_hm + M0;
}

/// The feed pump PC in steady state: leakage `dQ = dp / RL`.
class FeedPump extends FeedPumpBase, Leakage {}

/// The feed pump PC in dynamics: the loss flow with its inertia (`LossFlow`).
class FeedPumpDyn extends FeedPumpBase, LossFlow {}

/// Filter ResH_FIL_Q (eq. 74-76): a linear resistor through its nominal point,
/// `p1 = p2 + RL Q1`, `RL = dpN / QN` (2e5 Pa at 1e-3 m3/s).
class Filter extends ResHForm, RRg {
    param dpN: Pa = 2e5;
    param QN: m3/s = 1e-3;
}

/// Heater ResH_HE_Q (eq. 74-76): linear, 2e5 Pa at 1e-3 m3/s, as the filter.
class Heater extends Filter {}

/// Cooler ResH_CO_Q (eq. 74-76): linear, 2e5 Pa at 1e-3 m3/s, as the filter. The directional
/// valve sends the feed flow through the heater or the cooler; the steady state has one of
/// them in the line.
class Cooler extends Filter {}

/// Directional valve ResH_DV_Q (eq. 77-79): a square-law resistor through its nominal point,
/// `p1 = p2 + RT Q1 |Q1|`, `RT = dpN / QN^2` (1e5 Pa at 1e-3 m3/s; the text prints `pn/Qn`).
class DirectionalValve extends ResHForm, RRh {
    param dpN: Pa = 1e5;
    param QN: m3/s = 1e-3;
}

/// Check valve (eq. 80, 81) in steady state, open from `p1` to `p2`: its spring holds a fixed
/// drop, `p2 = p1 - dp` while the flow `Q1 = Q2` is forward. A valve held shut by a reverse
/// pressure passes nothing; the steady state here is the open valve's.
class CheckValveSt {
    /// pressure drop of the open valve (its spring)
    param dp: Pa = 1e5;
    pole p1: Pa;
    pole p2: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    Q1 = Q2;
    p2 = p1 - dp;
}

/// What the two hose forms share: a tube (`hydraulics.tubes.Tube`: law RRa, inertance, and the
/// capacitance `A l (beta + beta_t)`) of a flexible hose. The wall model of the authors' hose
/// paper (2018) was not recovered; the wall compliance `beta_t` here is that of a wire-braided
/// hose, whose effective bulk modulus lies near 5e8 Pa (about 2e-9 1/Pa, three to four times
/// the oil's own compressibility). Each hose end has a fitting (`zeta` 2 per hose).
class Hose extends Tube {
    param d: m = 0.02;
    param l: m = 2;
    param zeta: 1 = 2;
    /// compressibility of the hose wall (the hose's expansion under pressure)
    param beta_t: 1/Pa = 2e-9;
}

/// Hose HoseH_p (C-R-L, the tube form TubeH): the inlet flow `Q1` and the outlet pressure `p2`
/// come from the neighbours, it gives the inlet pressure `p1` (its state, the one the authors'
/// model iterates) and the outlet flow `Q2`. In steady state it is the resistor
/// `p1 - p2 = kr (RL + RT |Q|) Q`.
class HoseH_p extends Hose {
    pole Q1: m3/s;
    pole p2: Pa;
    state p1: Pa = 0;
    state Q2: m3/s = 0;
    pm = (p1 + p2) / 2;
    der Q2 = (p1 - p2 - kr * (RL + RT * abs(Q2)) * Q2) / (k1 * L);
    der p1 = (Q1 - Q2) / (k1 * C);
}

/// Hose HoseH_Q (L-R-C, the tube form TubeG): the inlet pressure `p1` and the outlet flow `Q2`
/// come from the neighbours, it gives the inlet flow `Q1` (its state, the one the authors'
/// model iterates) and the outlet pressure `p2`. In steady state it is the resistor
/// `p1 - p2 = kr (RL + RT |Q|) Q`.
class HoseH_Q extends Hose {
    pole p1: Pa;
    pole Q2: m3/s;
    state Q1: m3/s = 0;
    state p2: Pa = 0;
    pm = (p1 + p2) / 2;
    der Q1 = (p1 - p2 - kr * (RL + RT * abs(Q1)) * Q1) / (k1 * L);
    der p2 = (Q1 - Q2) / (k1 * C);
}

/// The feed node IEH6_1-2_2 (Figure 7): the feed pump's flow `Q1` comes in, the feeding flow
/// `Q2` and the relief valve's flow `Q3 = Q1 - Q2` go out; one pressure.
class FeedNode extends IEH3_12 {}

/// The low-pressure loop node IEH6_3-1_1 (Figure 9): the flushing flow `Q1` and the pump's
/// inlet flow `Q3` go out, the motor's outlet flow `Q2` and the feeding flow `Q4` come in,
/// `Q4 = Q3 - Q2 + Q1`; one pressure.
class LowPressureNode {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    /// flushing flow (out)
    pole Q1: m3/s;
    /// the motor's outlet flow (in)
    pole Q2: m3/s;
    /// the pump's inlet flow (out)
    pole Q3: m3/s;
    /// feeding flow (in)
    pole Q4: m3/s;
    p2 = p1;
    p3 = p1;
    p4 = p1;
    Q4 = Q3 - Q2 + Q1;
}

/// ResG_CV, the feeding line's check valve in dynamics: a round orifice (law RRc) that passes
/// the flow from `p1` to `p2`, `Q = 2 dp / (RL + sqrt(RL^2 + 4 RT |dp|))`, and none back; with
/// `check = 0` it passes both ways (the line without its check valve, for comparison).
class ResG_CV extends RRc {
    param d: m = 6e-3;
    /// 1: reverse flow blocked; 0: no check valve
    param check: 1 = 1;
    pole p1: Pa;
    pole p2: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    var dp: Pa = p1 - p2;
    var Qf: m3/s = if dp == 0 then 0 else 2 * dp / (RL + sqrt(RL^2 + 4 * RT * abs(dp)));
    pm = (p1 + p2) / 2;
    Q1 = if dp > 0 then Qf else (1 - check) * Qf;
    Q2 = Q1;
}

/// A damping resistor ResG (a round channel, law RRa: `d` 0.9 mm, `l` 1 mm in front of the
/// control cylinders) between a line at `p1` and a chamber at `p2`, through which the chamber
/// takes the flow `Q`: `p2 = p1 - (RL + RT |Q|) Q`. Its fluid is the line's (the drop is small
/// against the line's pressure), so the chamber's pressure follows directly from the flow.
class DampingResistor extends RRa {
    param d: m = 0.9e-3;
    param l: m = 1e-3;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    pm = p1;
    p2 = p1 - (RL + RT * abs(Q)) * Q;
}

/// The feed node IEH6_1-2_2 with the volume `V` of the feed line around it (filter housing,
/// heater, fittings): the pressure `p` is its state, `dp/dt = (Q1 - Q2 - Q3) / (V beta)`, with
/// the oil's and its air's compressibility `beta` at `p`. In steady state `Q1 = Q2 + Q3`, as in
/// `FeedNode`.
class FeedNodeDyn extends Fluid {
    param V: m3 = 0.5e-3;
    /// the feed pump's flow (in)
    pole Q1: m3/s;
    /// the feeding flow (out)
    pole Q2: m3/s;
    /// the relief valve's flow (out)
    pole Q3: m3/s;
    state p: Pa = 1.1e6;
    pm = p;
    der p = (Q1 - Q2 - Q3) / (V * beta);
}

/// The low-pressure loop node IEH6_3-1_1 with the volume `V` of the pump's inlet and the lines
/// there: the pressure `p` is its state, `dp/dt = (Q2 + Q4 - Q1 - Q3 - Qc) / (V beta)`, where
/// `Qc` is what the pump's control cylinder takes into its low-pressure chamber. In steady
/// state `Q4 = Q3 - Q2 + Q1`, as in `LowPressureNode`.
class LowPressureNodeDyn extends Fluid {
    param V: m3 = 0.5e-3;
    /// flushing flow (out)
    pole Q1: m3/s;
    /// the motor's outlet flow (in)
    pole Q2: m3/s;
    /// the pump's inlet flow (out)
    pole Q3: m3/s;
    /// feeding flow (in)
    pole Q4: m3/s;
    /// into the pump's control cylinder (out)
    pole Qc: m3/s;
    state p: Pa = 1.1e6;
    pm = p;
    der p = (Q2 + Q4 - Q1 - Q3 - Qc) / (V * beta);
}
