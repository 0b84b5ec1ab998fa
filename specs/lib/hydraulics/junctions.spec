/// Hydraulic interface elements (junctions), after the authors' IEH elements: every port
/// has the same pressure and the flows balance. `IEH<n>_<i><o>` has `n` ports; ports `1` to `i`
/// bring flow in, the other `o` take it out: `Q1 + ... + Qi = Q(i+1) + ... + Qn`. The
/// equations have no direction: the planner computes whichever pressure and flow the
/// neighbours leave open.
package hydraulics.junctions;

/// 3 ports, 1 in and 2 out: `Q1 = Q2 + Q3`, all pressures equal.
class IEH3_12 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    /// port `a1` brings flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow -Q2);
    port a3 = (p3, flow -Q3);
    p2 = p1;
    p3 = p1;
    Q1 = Q2 + Q3;
}

/// 3 ports, 2 in and 1 out: `Q1 + Q2 = Q3`, all pressures equal.
class IEH3_21 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    /// ports `a1` to `a2` bring flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow Q2);
    port a3 = (p3, flow -Q3);
    p2 = p1;
    p3 = p1;
    Q1 + Q2 = Q3;
}

/// 4 ports, 1 in and 3 out: `Q1 = Q2 + Q3 + Q4`, all pressures equal.
class IEH4_13 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    /// port `a1` brings flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow -Q2);
    port a3 = (p3, flow -Q3);
    port a4 = (p4, flow -Q4);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    Q1 = Q2 + Q3 + Q4;
}

/// 4 ports, 2 in and 2 out: `Q1 + Q2 = Q3 + Q4`, all pressures equal.
class IEH4_22 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    /// ports `a1` to `a2` bring flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow Q2);
    port a3 = (p3, flow -Q3);
    port a4 = (p4, flow -Q4);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    Q1 + Q2 = Q3 + Q4;
}

/// 4 ports, 3 in and 1 out: `Q1 + Q2 + Q3 = Q4`, all pressures equal.
class IEH4_31 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    /// ports `a1` to `a3` bring flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow Q2);
    port a3 = (p3, flow Q3);
    port a4 = (p4, flow -Q4);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    Q1 + Q2 + Q3 = Q4;
}

/// 5 ports, 1 in and 4 out: `Q1 = Q2 + Q3 + Q4 + Q5`, all pressures equal.
class IEH5_14 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole p5: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    pole Q5: m3/s;
    /// port `a1` brings flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow -Q2);
    port a3 = (p3, flow -Q3);
    port a4 = (p4, flow -Q4);
    port a5 = (p5, flow -Q5);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    p5 = p1;
    Q1 = Q2 + Q3 + Q4 + Q5;
}

/// 5 ports, 2 in and 3 out: `Q1 + Q2 = Q3 + Q4 + Q5`, all pressures equal.
class IEH5_23 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole p5: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    pole Q5: m3/s;
    /// ports `a1` to `a2` bring flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow Q2);
    port a3 = (p3, flow -Q3);
    port a4 = (p4, flow -Q4);
    port a5 = (p5, flow -Q5);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    p5 = p1;
    Q1 + Q2 = Q3 + Q4 + Q5;
}

/// 5 ports, 3 in and 2 out: `Q1 + Q2 + Q3 = Q4 + Q5`, all pressures equal.
class IEH5_32 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole p5: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    pole Q5: m3/s;
    /// ports `a1` to `a3` bring flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow Q2);
    port a3 = (p3, flow Q3);
    port a4 = (p4, flow -Q4);
    port a5 = (p5, flow -Q5);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    p5 = p1;
    Q1 + Q2 + Q3 = Q4 + Q5;
}

/// 5 ports, 4 in and 1 out: `Q1 + Q2 + Q3 + Q4 = Q5`, all pressures equal.
class IEH5_41 {
    pole p1: Pa;
    pole p2: Pa;
    pole p3: Pa;
    pole p4: Pa;
    pole p5: Pa;
    pole Q1: m3/s;
    pole Q2: m3/s;
    pole Q3: m3/s;
    pole Q4: m3/s;
    pole Q5: m3/s;
    /// ports `a1` to `a4` bring flow in, the others take it out
    port a1 = (p1, flow Q1);
    port a2 = (p2, flow Q2);
    port a3 = (p3, flow Q3);
    port a4 = (p4, flow Q4);
    port a5 = (p5, flow -Q5);
    p2 = p1;
    p3 = p1;
    p4 = p1;
    p5 = p1;
    Q1 + Q2 + Q3 + Q4 = Q5;
}
