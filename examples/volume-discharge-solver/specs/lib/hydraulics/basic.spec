/// Basic hydraulic elements: ideal sources, a laminar resistor, a volume, a tank.
/// Pressures are gauge pressures in Pa, flows in m3/s.
package hydraulics.basic;

/// An ideal pressure source: pole `p` (output) equals `p0`.
class PressureSource {
    /// the pressure it holds
    param p0: Pa = 1e5;
    pole p: Pa;
    p = p0;
}

/// An ideal flow source: pole `Q` (output) equals `Q0`.
class FlowSource {
    /// the flow it delivers
    param Q0: m3/s = 1e-4;
    pole Q: m3/s;
    Q = Q0;
}

/// A tank at atmospheric pressure: pole `p` is 0 (gauge).
class Tank {
    pole p: Pa;
    p = 0;
}

/// A laminar resistor with a nominal point: `p1 - p2 = R * Q`, `R = dpn / Qn`.
/// Any one of `p1`, `p2`, `Q` can be computed from the other two.
class ResL {
    /// nominal pressure drop
    param dpn: Pa = 2e5;
    /// nominal flow
    param Qn: m3/s = 1e-3;
    pole p1: Pa;
    pole p2: Pa;
    pole Q: m3/s;
    /// inlet: flow `Q` into the element at `p1`
    port a = (p1, flow Q);
    /// outlet: flow `Q` out of the element at `p2`
    port b = (p2, flow -Q);
    var R: Pa*s/m3 = dpn / Qn;
    p1 - p2 = R * Q;
}

/// A volume of oil: `dp/dt = (Qin - Qout) / C`, with the capacitance `C = V * beta`.
/// Pole `p` is its state; `Qin` and `Qout` are inputs from its neighbours.
class Volume {
    /// the volume
    param V: m3 = 1e-3;
    /// compressibility of the oil
    param beta: 1/Pa = 6.1e-10;
    pole Qin: m3/s;
    pole Qout: m3/s;
    state p: Pa = 0;
    /// inlet: flow `Qin` into the volume at `p`
    port a = (p, flow Qin);
    /// outlet: flow `Qout` out of the volume at `p`
    port b = (p, flow -Qout);
    der p = (Qin - Qout) / (V * beta);
}

/// A volume meter: its state `V` integrates the flow `Q` through it (pole `Q`, read only).
class VolumeMeter {
    pole Q: m3/s;
    state V: m3 = 0;
    der V = Q;
}
