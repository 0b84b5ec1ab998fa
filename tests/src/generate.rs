//! Generated schemes for benchmarks and scaling tests.

/// A chain of `n` components: volumes joined by resistors, and every fifth joint a pair of
/// resistors in series around a node (an algebraic loop of four relations between two volumes).
/// A pressure source feeds the first volume; a tank drains the last. The dynamic process
/// records a few pressures and needs every state derivative.
pub fn resistor_volume_chain(n: usize) -> String {
    let mut s = String::from(
        "class ResH {\n    param R: Pa*s/m3 = 1e9;\n    pole p1: Pa;\n    pole p2: Pa;\n    pole Q: m3/s;\n    p1 - p2 = R * Q;\n}\n\
         class Node {\n    pole pa: Pa;\n    pole pb: Pa;\n    pole Qa: m3/s;\n    pole Qb: m3/s;\n    pa = pb;\n    Qa = Qb;\n}\n\
         class Volume {\n    param C: m3/Pa = 1e-12;\n    pole Qin: m3/s;\n    pole Qout: m3/s;\n    state p: Pa = 1e5;\n    der p = (Qin - Qout) / C;\n}\n\
         class Source {\n    param p0: Pa = 2e5;\n    pole p: Pa;\n    p = p0;\n}\n\
         class Tank {\n    pole p: Pa;\n    p = 0;\n}\n\
         scheme Chain {\n    src: Source;\n    tank: Tank;\n",
    );
    let mut connects = String::new();
    let mut count = 2;
    let mut vol = 0;
    s.push_str("    v0: Volume;\n    rs: ResH;\n");
    connects.push_str(
        "    connect src.p = rs.p1;\n    connect rs.p2 = v0.p;\n    connect rs.Q = v0.Qin;\n",
    );
    count += 2;
    let mut k = 0;
    while count < n {
        let next = vol + 1;
        if k % 5 == 4 {
            // Volume - ResH - Node - ResH - Volume: a loop.
            s.push_str(&format!(
                "    a{k}: ResH;\n    m{k}: Node;\n    b{k}: ResH;\n    v{next}: Volume;\n"
            ));
            connects.push_str(&format!(
                "    connect v{vol}.p = a{k}.p1;\n    connect v{vol}.Qout = a{k}.Q = m{k}.Qa;\n    connect a{k}.p2 = m{k}.pa;\n    connect m{k}.pb = b{k}.p1;\n    connect m{k}.Qb = b{k}.Q = v{next}.Qin;\n    connect b{k}.p2 = v{next}.p;\n"
            ));
            count += 4;
        } else {
            s.push_str(&format!("    r{k}: ResH;\n    v{next}: Volume;\n"));
            connects.push_str(&format!(
                "    connect v{vol}.p = r{k}.p1;\n    connect v{vol}.Qout = r{k}.Q = v{next}.Qin;\n    connect r{k}.p2 = v{next}.p;\n"
            ));
            count += 2;
        }
        vol = next;
        k += 1;
    }
    s.push_str("    rt: ResH;\n");
    connects.push_str(&format!(
        "    connect v{vol}.p = rt.p1;\n    connect v{vol}.Qout = rt.Q;\n    connect rt.p2 = tank.p;\n"
    ));
    s.push_str(&connects);
    s.push_str(&format!(
        "    dynamic {{\n        method bdf;\n        until 1;\n        record v0.p, v{vol}.p every 1e-3;\n    }}\n}}\n"
    ));
    s
}

/// A stiff chain: a pressure step from a source through `n` small volumes joined by laminar
/// resistors into a tank, with time constants from 2 µs (each volume with its resistor) to about
/// a millisecond (the whole chain). `method` and `step` as in the language.
pub fn stiff_chain(n: usize, method: &str, step: f64, until: f64) -> String {
    chain_written(n, method, step, until, false)
}

/// [`stiff_chain`] with its pressures joined as issue 20 writes them, three ends a connection
/// (`connect r{i}.p2 = v{i}.p = r{i+1}.p1;`): the same model.
pub fn stiff_chain_joined(n: usize, method: &str, step: f64, until: f64) -> String {
    chain_written(n, method, step, until, true)
}

/// [`stiff_chain`] written as an engineer writes a large one, with arrays and a loop
/// (`r: ResL[n + 1]; v: Volume[n]; for i in 1..n { connect r[i].p2 = v[i].p = r[i + 1].p1; ...
/// }`): the same model, element `r[k]` being `r{k-1}` (the last `rt`) and `v[k]` `v{k-1}`.
pub fn stiff_chain_arrays(n: usize, method: &str, step: f64, until: f64) -> String {
    let mut s = format!("{CHAIN_CLASSES}scheme Stiff {{\n    src: Source;\n    tank: Tank;\n");
    s.push_str(&format!(
        "    r: ResL[{}];\n    v: Volume[{n}];\n    connect src.p = r[1].p1;\n",
        n + 1
    ));
    s.push_str(&format!(
        "    for i in 1..{n} {{\n        connect r[i].p2 = v[i].p = r[i + 1].p1;\n        connect r[i].Q = v[i].Qin;\n        connect v[i].Qout = r[i + 1].Q;\n    }}\n"
    ));
    s.push_str(&format!("    connect r[{}].p2 = tank.p;\n", n + 1));
    s.push_str(&chain_process(n, method, step, until, |i| {
        format!("v[{}]", i + 1)
    }));
    s
}

/// The chain's classes: a laminar resistor, a volume, a pressure source and a tank.
const CHAIN_CLASSES: &str = "class ResL {\n    param R: Pa*s/m3 = 1e9;\n    pole p1: Pa;\n    pole p2: Pa;\n    pole Q: m3/s;\n    p1 - p2 = R * Q;\n}\n\
     class Volume {\n    param C: m3/Pa = 2e-15;\n    pole Qin: m3/s;\n    pole Qout: m3/s;\n    state p: Pa = 0;\n    der p = (Qin - Qout) / C;\n}\n\
     class Source {\n    param p0: Pa = 1e7;\n    pole p: Pa;\n    p = p0;\n}\n\
     class Tank {\n    pole p: Pa;\n    p = 0;\n}\n";

/// The chain's dynamic process, recording five volumes' pressures (`volume(i)` names the
/// volume numbered `i` from 0), and the scheme's end.
fn chain_process(
    n: usize,
    method: &str,
    step: f64,
    until: f64,
    volume: impl Fn(usize) -> String,
) -> String {
    let recorded: Vec<String> = (0..n)
        .step_by((n / 5).max(1))
        .map(|i| format!("{}.p", volume(i)))
        .collect();
    format!(
        "    dynamic {{\n        method {method};\n        step {step:?};\n        until {until:?};\n        record {} every 1e-4;\n    }}\n}}\n",
        recorded.join(", ")
    )
}

fn chain_written(n: usize, method: &str, step: f64, until: f64, joined: bool) -> String {
    let mut s = format!("{CHAIN_CLASSES}scheme Stiff {{\n    src: Source;\n    tank: Tank;\n");
    for i in 0..n {
        s.push_str(&format!("    r{i}: ResL;\n    v{i}: Volume;\n"));
    }
    s.push_str("    rt: ResL;\n    connect src.p = r0.p1;\n");
    for i in 0..n {
        let next = if i + 1 < n {
            format!("r{}", i + 1)
        } else {
            "rt".to_string()
        };
        if joined {
            s.push_str(&format!(
                "    connect r{i}.p2 = v{i}.p = {next}.p1;\n    connect r{i}.Q = v{i}.Qin;\n    connect v{i}.Qout = {next}.Q;\n"
            ));
            continue;
        }
        s.push_str(&format!(
            "    connect r{i}.p2 = v{i}.p;\n    connect r{i}.Q = v{i}.Qin;\n"
        ));
        s.push_str(&format!(
            "    connect v{i}.p = {next}.p1;\n    connect v{i}.Qout = {next}.Q;\n"
        ));
    }
    s.push_str("    connect rt.p2 = tank.p;\n");
    s.push_str(&chain_process(n, method, step, until, |i| format!("v{i}")));
    s
}

/// A chain of `n` classes, each extending the one before and adding one parameter, and a
/// scheme with one instance of the last (its value the sum of all: `x = p0 + ... `, by
/// parameters defined from the one before).
pub fn inheritance_chain(n: usize) -> String {
    let mut s = String::from("class C0 {\n    param p0 = 1;\n    pole x;\n    x = p0;\n}\n");
    for i in 1..n {
        s.push_str(&format!(
            "class C{i} extends C{} {{\n    param p{i} = p{} + 1;\n}}\n",
            i - 1,
            i - 1
        ));
    }
    s.push_str(&format!(
        "scheme Chain {{\n    c: C{};\n    static {{ record c.x, c.p{}; }}\n}}\n",
        n - 1,
        n - 1
    ));
    s
}

/// A `k` by `k` mesh of volumes, each joined to its four neighbours by laminar resistors (a
/// pattern that is not banded): a pressure source feeds the corner (0, 0) through a resistor,
/// a tank drains the opposite corner; ports without a neighbour are closed. `method` as in
/// the language; `until` simulated.
pub fn mesh(k: usize, method: &str, until: f64) -> String {
    let mut s = String::from(
        "class Node {\n    param C: m3/Pa = 1e-12;\n    pole Q1: m3/s;\n    pole Q2: m3/s;\n    pole Q3: m3/s;\n    pole Q4: m3/s;\n    state p: Pa = 0;\n    der p = (Q1 + Q2 + Q3 + Q4) / C;\n}\n\
         class Link {\n    param R: Pa*s/m3 = 1e9;\n    pole p1: Pa;\n    pole p2: Pa;\n    pole Q1: m3/s;\n    pole Q2: m3/s;\n    Q1 = (p2 - p1) / R;\n    Q2 = (p1 - p2) / R;\n}\n\
         class Plug {\n    pole Q: m3/s;\n    Q = 0;\n}\n\
         class Source {\n    param p0: Pa = 1e7;\n    pole p: Pa;\n    p = p0;\n}\n\
         class Tank {\n    pole p: Pa;\n    p = 0;\n}\n\
         scheme Mesh {\n    src: Source;\n    tank: Tank;\n    lin: Link;\n    lout: Link;\n",
    );
    // The node's pressure is its state, connected like a pole.
    let mut connects = String::new();
    let node = |i: usize, j: usize| format!("n{i}_{j}");
    for i in 0..k {
        for j in 0..k {
            s.push_str(&format!("    {}: Node;\n", node(i, j)));
        }
    }
    // Port 1: to the right, 2: down, 3: to the left, 4: up.
    for i in 0..k {
        for j in 0..k {
            if j + 1 < k {
                s.push_str(&format!("    h{i}_{j}: Link;\n"));
                connects.push_str(&format!(
                    "    connect h{i}_{j}.p1 = {}.p;\n    connect h{i}_{j}.p2 = {}.p;\n    connect h{i}_{j}.Q1 = {}.Q1;\n    connect h{i}_{j}.Q2 = {}.Q3;\n",
                    node(i, j),
                    node(i, j + 1),
                    node(i, j),
                    node(i, j + 1)
                ));
            }
            if i + 1 < k {
                s.push_str(&format!("    v{i}_{j}: Link;\n"));
                connects.push_str(&format!(
                    "    connect v{i}_{j}.p1 = {}.p;\n    connect v{i}_{j}.p2 = {}.p;\n    connect v{i}_{j}.Q1 = {}.Q2;\n    connect v{i}_{j}.Q2 = {}.Q4;\n",
                    node(i, j),
                    node(i + 1, j),
                    node(i, j),
                    node(i + 1, j)
                ));
            }
        }
    }
    // The corners: the source into (0, 0)'s left port, the tank from (k-1, k-1)'s right port.
    connects.push_str(&format!(
        "    connect src.p = lin.p1;\n    connect lin.p2 = {0}.p;\n    connect lin.Q2 = {0}.Q3;\n",
        node(0, 0)
    ));
    connects.push_str(&format!(
        "    connect lout.p1 = {0}.p;\n    connect lout.p2 = tank.p;\n    connect lout.Q1 = {0}.Q1;\n",
        node(k - 1, k - 1)
    ));
    // Every other port without a neighbour is plugged.
    for i in 0..k {
        for j in 0..k {
            let open = [
                (1, j + 1 == k && i + 1 != k),
                (2, i + 1 == k),
                (3, j == 0 && i != 0),
                (4, i == 0),
            ];
            for (port, plug) in open {
                if plug {
                    s.push_str(&format!("    plug{i}_{j}_{port}: Plug;\n"));
                    connects.push_str(&format!(
                        "    connect plug{i}_{j}_{port}.Q = {}.Q{port};\n",
                        node(i, j)
                    ));
                }
            }
        }
    }
    s.push_str(&connects);
    s.push_str(&format!(
        "    dynamic {{\n        method {method};\n        until {until:?};\n        record {}.p, {}.p, {}.p every {:?};\n    }}\n}}\n",
        node(0, 0),
        node(k / 2, k / 2),
        node(k - 1, k - 1),
        until / 100.0
    ));
    s
}

/// The cells of [`cell_chain`]: a laminar resistor into a volume, with ports.
const CELL: &str = "class Cell {\n    param R: Pa*s/m3 = 1e9;\n    param C: m3/Pa = 1e-12;\n    pole pin: Pa;\n    pole Qin: m3/s;\n    pole Qout: m3/s;\n    state p: Pa = 1e5;\n    port a = (pin, flow Qin);\n    port b = (p, flow -Qout);\n    pin - p = R * Qin;\n    der p = (Qin - Qout) / C;\n}\n\
class Source {\n    param p0: Pa = 2e5;\n    pole p: Pa;\n    p = p0;\n}\n\
class ResH {\n    param R: Pa*s/m3 = 1e9;\n    pole p1: Pa;\n    pole p2: Pa;\n    pole Q: m3/s;\n    p1 - p2 = R * Q;\n}\n\
class Tank {\n    pole p: Pa;\n    p = 0;\n}\n";

/// A chain of `n` cells (a resistor into a volume each) from a pressure source to a tank,
/// written flat when `nested` is false (`n` instances and their connections, one by one), or
/// as an array of `n` cells inside a subsystem inside a subsystem, joined by a loop over their
/// ports. Both flatten to the same model; scheme `Cells`.
pub fn cell_chain(n: usize, nested: bool) -> String {
    let mut s = String::from(CELL);
    if nested {
        s.push_str(&format!(
            "class Inner {{\n    param n = {n};\n    c: Cell[n];\n    for i in 1..n - 1 {{\n        connect c[i].b = c[i + 1].a;\n    }}\n}}\n\
             class Outer {{\n    inner: Inner;\n}}\n\
             scheme Cells {{\n    src: Source;\n    rt: ResH;\n    tank: Tank;\n    o: Outer;\n    connect src.p = o.inner.c[1].pin;\n    connect o.inner.c[{n}].p = rt.p1;\n    connect o.inner.c[{n}].Qout = rt.Q;\n    connect rt.p2 = tank.p;\n"
        ));
        s.push_str(&format!(
            "    dynamic {{\n        method bdf;\n        until 1;\n        record o.inner.c[1].p, o.inner.c[{n}].p every 1e-3;\n    }}\n}}\n"
        ));
    } else {
        s.push_str("scheme Cells {\n    src: Source;\n    rt: ResH;\n    tank: Tank;\n");
        for i in 1..=n {
            s.push_str(&format!("    c{i}: Cell;\n"));
        }
        s.push_str("    connect src.p = c1.pin;\n");
        for i in 1..n {
            let j = i + 1;
            s.push_str(&format!(
                "    connect c{i}.p = c{j}.pin;\n    connect c{i}.Qout = c{j}.Qin;\n"
            ));
        }
        s.push_str(&format!(
            "    connect c{n}.p = rt.p1;\n    connect c{n}.Qout = rt.Q;\n    connect rt.p2 = tank.p;\n"
        ));
        s.push_str(&format!(
            "    dynamic {{\n        method bdf;\n        until 1;\n        record c1.p, c{n}.p every 1e-3;\n    }}\n}}\n"
        ));
    }
    s
}
