//! The hydraulic line library against independent expectations: every resistance law's steady
//! pressure drop recomputed from its formula at the mean-pressure fluid properties, the wave
//! speed of a long line, the volume balance of a line, RK4 against BDF, and every element of
//! the library used by some scheme.

use std::collections::BTreeSet;

use multipole_model::process::Method;
use multipole_plan::PlanProcess;
use multipole_run::{DynamicOptions, run_dynamic, run_static};
use multipole_tests::{column, load_scheme, out_path, read_csv, repo_root, spec_files};

/// HLP46 at 40 °C with its entrained air, from the formulas of `shared/reference/cocovila.md`
/// §1d (the smooth viscosity cap as documented in `docs/components.md`).
struct Oil {
    nu0: f64,
    rho0: f64,
    af: f64,
    bf: f64,
    air: f64,
}

impl Oil {
    fn hlp46_40() -> Oil {
        let t = 40.0;
        Oil {
            nu0: 46e-6,
            rho0: 875.0 / (1.0 + (4.0 + 0.1 * t) * 1e-4 * (t - 15.0)),
            af: 14.0 - 0.1 * (t - 20.0),
            bf: (18.4 - 0.1 * (t - 20.0)) * 1e8,
            air: 0.02,
        }
    }

    /// Viscosity, density and compressibility at the gauge pressure `p` (polytropic exponent 1).
    fn at(&self, p: f64) -> (f64, f64, f64) {
        let pp = p.max(0.0);
        let beta = 1.0 / (self.af * pp + self.bf) + self.air * 1e5 / (p.max(-0.9e5) + 1e5).powi(2);
        let rho = self.rho0 * (1.0 + beta * pp);
        let grow = (1.0 + 1.5 * self.air) * (1.0 + 3e-8 * pp) - 1.0;
        let nu = self.nu0 * (1.0 + grow / (1.0 + (grow / 1.5).powi(4)).powf(0.25));
        (nu, rho, beta)
    }
}

/// A resistance law with its parameters, as the test scheme sets them.
enum Law {
    /// Round channel: d, l, local loss zeta (AL = 75, lambda = 0.04).
    A { d: f64, l: f64, zeta: f64 },
    /// Annular slot: d, l, height, eccentricity factor (mu = 0.7 unused in RL).
    B { d: f64, l: f64, dlt: f64, ke: f64 },
    /// Round orifice.
    C { d: f64 },
    /// Non-round orifice.
    D { a: f64, mu: f64 },
    /// Local resistance.
    E { d: f64, zeta: f64 },
    /// Linear nominal.
    G { dpn: f64, qn: f64 },
    /// Square-law nominal.
    H { dpn: f64, qn: f64 },
    /// Radial slot, height y0 + y.
    Rad { dr: f64, d1: f64, dlt: f64 },
}

impl Law {
    /// `(RL, RT)` at viscosity `nu` and density `rho`.
    fn coefficients(&self, nu: f64, rho: f64) -> (f64, f64) {
        let pi = std::f64::consts::PI;
        match *self {
            Law::A { d, l, zeta } => {
                let zeta_a = if zeta != 0.0 { 1.0 + zeta } else { 0.0 };
                (
                    2.0 * 75.0 * l * nu * rho / (pi * d.powi(4)),
                    8.0 * rho * (zeta_a + 0.04 * l / d) / (pi * pi * d.powi(4)),
                )
            }
            Law::B { d, l, dlt, ke } => (
                12.0 * nu * rho * l / (pi * dlt.powi(3) * d * ke),
                rho / (2.0 * (0.7 * pi * d * dlt * ke).powi(2)),
            ),
            Law::C { d } => (0.0, 8.0 * rho / (0.49 * pi * pi * d.powi(4))),
            Law::D { a, mu } => (0.0, rho / (2.0 * mu * mu * a * a)),
            Law::E { d, zeta } => (0.0, 8.0 * zeta * rho / (pi * pi * d.powi(4))),
            Law::G { dpn, qn } => (dpn / qn, 0.0),
            Law::H { dpn, qn } => (0.0, dpn / (qn * qn)),
            Law::Rad { dr, d1, dlt } => {
                let (lr, dm) = ((dr - d1) / 2.0, (dr + d1) / 2.0);
                (
                    12.0 * nu * rho * lr / (pi * dlt.powi(3) * dm * 2.0),
                    rho / (2.0 * (0.7 * pi * dm * dlt * 2.0).powi(2)),
                )
            }
        }
    }
}

#[test]
fn every_resistor_and_tube_drops_the_pressure_its_law_gives_at_the_mean_pressure() {
    let path = repo_root().join("tests/cases/run/resistor_laws.spec");
    let (model, plan) = load_scheme(&path, "ResistorLaws", PlanProcess::Static);
    let csv = out_path("resistor_laws.csv");
    run_static(&model, &plan, &csv).unwrap();
    let (head, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 9 * 3 * 2);
    let tube = Law::A {
        d: 0.012,
        l: 2.0,
        zeta: 0.0,
    };
    let laws = [
        (
            "a",
            Law::A {
                d: 0.01,
                l: 0.5,
                zeta: 2.0,
            },
        ),
        (
            "b",
            Law::B {
                d: 0.02,
                l: 0.005,
                dlt: 2e-4,
                ke: 1.5,
            },
        ),
        ("c", Law::C { d: 3e-3 }),
        ("d", Law::D { a: 1e-5, mu: 0.65 }),
        ("e", Law::E { d: 0.01, zeta: 3.0 }),
        ("g", Law::G { dpn: 2e5, qn: 5e-4 }),
        ("h", Law::H { dpn: 3e5, qn: 5e-4 }),
        (
            "rad",
            Law::Rad {
                dr: 0.015,
                d1: 0.005,
                dlt: 1e-4 + 2e-4,
            },
        ),
    ];
    let mut elements: Vec<(String, &Law)> = Vec::new();
    for form in ["h", "g", "y"] {
        for (suffix, law) in &laws {
            elements.push((format!("{form}{suffix}"), law));
        }
        elements.push((format!("t{form}"), &tube));
    }
    let oil = Oil::hlp46_40();
    let mut flows = BTreeSet::new();
    for (name, law) in &elements {
        let (p1, p2, q) = (
            column(&head, &format!("{name}.p1")),
            column(&head, &format!("{name}.p2")),
            column(&head, &format!("{name}.Q1")),
        );
        for r in &rows {
            let (nu, rho, _) = oil.at((r[p1] + r[p2]) / 2.0);
            let (rl, rt) = law.coefficients(nu, rho);
            let dp = r[p1] - r[p2];
            let expected = (rl + rt * r[q].abs()) * r[q];
            assert!(
                (dp - expected).abs() <= 1e-9 * dp.abs().max(1.0),
                "{name}: dp = {dp}, the law gives {expected} at Q = {}",
                r[q]
            );
            flows.insert((r[q].signum() as i32, name.clone()));
        }
    }
    // Both flow directions were tried through every element.
    for (name, _) in &elements {
        assert!(
            flows.contains(&(1, name.clone())),
            "{name}: no positive flow"
        );
        assert!(
            flows.contains(&(-1, name.clone())),
            "{name}: no negative flow"
        );
    }
}

#[test]
fn every_junction_has_one_pressure_and_balances_its_flows() {
    let path = repo_root().join("tests/cases/run/junctions.spec");
    let (model, plan) = load_scheme(&path, "Junctions", PlanProcess::Static);
    let csv = out_path("junctions.csv");
    run_static(&model, &plan, &csv).unwrap();
    let (head, rows) = read_csv(&csv);
    let r = &rows[0];
    let mut checked = 0;
    for n in 3..=5 {
        for inlets in 1..n {
            let name = format!("j{n}{inlets}");
            let p: Vec<f64> = (1..=n)
                .map(|k| r[column(&head, &format!("{name}.p{k}"))])
                .collect();
            let q: Vec<f64> = (1..=n)
                .map(|k| r[column(&head, &format!("{name}.Q{k}"))])
                .collect();
            let inflow: f64 = q[..inlets].iter().sum();
            let outflow: f64 = q[inlets..].iter().sum();
            assert!((inflow - outflow).abs() <= 1e-9 * inflow, "{name}: {q:?}");
            // Inlet k brings k * 1e-4; each outlet drains p / R with R = 1e6 / 1e-4.
            let given: f64 = (1..=inlets).map(|k| k as f64 * 1e-4).sum();
            assert!((inflow - given).abs() <= 1e-12, "{name}: {q:?}");
            let expected = 1e10 * given / (n - inlets) as f64;
            for pk in &p {
                assert!((pk - expected).abs() <= 1e-9 * expected, "{name}: {p:?}");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 9);
}

/// The time where `y` first rises through `level`, interpolated between rows.
fn rising(rows: &[Vec<f64>], j: usize, level: f64) -> f64 {
    let w = rows
        .windows(2)
        .find(|w| w[0][j] < level && w[1][j] >= level)
        .unwrap_or_else(|| panic!("column {j} never reaches {level}"));
    w[0][0] + (level - w[0][j]) / (w[1][j] - w[0][j]) * (w[1][0] - w[0][0])
}

fn run(scheme: &str, name: &str, method: Option<Method>) -> (Vec<String>, Vec<Vec<f64>>) {
    let path = repo_root().join("specs/schemes").join(scheme);
    let path = if path.exists() {
        path
    } else {
        repo_root().join("tests/cases/run").join(scheme)
    };
    let (model, plan) = load_scheme(&path, name, PlanProcess::Dynamic);
    let tag = match method {
        Some(Method::Bdf) => "bdf",
        _ => "rk4",
    };
    let csv = out_path(&format!("{name}-{tag}.csv"));
    let opts = DynamicOptions {
        method,
        ..DynamicOptions::default()
    };
    run_dynamic(&model, &plan, &csv, &opts).unwrap();
    read_csv(&csv)
}

/// RK4 (the scheme's own step) and BDF agree on every recorded column, to `tol` of the
/// column's largest magnitude.
fn agree(a: &[Vec<f64>], b: &[Vec<f64>], head: &[String], tol: f64) {
    assert_eq!(a.len(), b.len());
    for j in 1..head.len() {
        let scale = a.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x[j] - y[j]).abs() <= tol * scale,
                "{} at t = {}: RK4 {} vs BDF {}",
                head[j],
                x[0],
                x[j],
                y[j]
            );
        }
    }
}

#[test]
fn a_pressure_step_crosses_the_long_line_at_the_speed_of_sound() {
    let (head, rows) = run("long_line.spec", "LongLine", None);
    let (inlet, outlet) = (column(&head, "t[1].p1"), column(&head, "t[20].p2"));
    // The inlet steps from 100 to 120 bar; at the flow-fixed outlet the wave doubles on
    // reflection: the middle of each rise is where the front passes.
    let t_in = rising(&rows, inlet, 1.1e7);
    let p0 = rows[0][outlet];
    let first: Vec<Vec<f64>> = rows.iter().filter(|r| r[0] < 0.045).cloned().collect();
    let peak = first.iter().map(|r| r[outlet]).fold(f64::MIN, f64::max);
    let t_out = rising(&rows, outlet, p0 + (peak - p0) / 2.0);
    // c = 1 / sqrt(rho (beta_m + beta_t)) at the line's mean pressure.
    let (_, rho, beta) = Oil::hlp46_40().at(1.1e7);
    let (r, s, e) = (0.01f64, 2e-3f64, 2.1e11f64);
    let beta_t = 2.0 / e * (((r + s).powi(2) + r * r) / ((r + s).powi(2) - r * r) + 0.3);
    let c = 1.0 / (rho * (beta + beta_t)).sqrt();
    let expected = 20.0 / c;
    let ratio = (t_out - t_in) / expected;
    assert!(
        (ratio - 1.0).abs() <= 0.05,
        "front takes {} s, l/c = {expected} s (c = {c} m/s)",
        t_out - t_in
    );
    let (_, bdf) = run("long_line.spec", "LongLine", Some(Method::Bdf));
    agree(&rows, &bdf, &head, 1e-4);
}

#[test]
fn the_orifice_line_stores_what_flows_in_minus_what_flows_out() {
    let (head, rows) = run("orifice_line.spec", "OrificeLine", None);
    let (fed, drained) = (column(&head, "fed.V"), column(&head, "drained.V"));
    // Stored volume: the integral of kC * C dp over each capacitance (trapezoids over rows).
    let mut stored = 0.0;
    for (p, c, k) in [
        ("t1.p2", "t1.C", Some("t1.k1")),
        ("t2.p1", "t2.C", Some("t2.k1")),
        ("vol.p1", "vol.C", None),
    ] {
        let (p, c, k) = (
            column(&head, p),
            column(&head, c),
            k.map(|k| column(&head, k)),
        );
        for w in rows.windows(2) {
            let kc = k.map_or(1.0, |k| w[0][k]);
            stored += kc * 0.5 * (w[0][c] + w[1][c]) * (w[1][p] - w[0][p]);
        }
    }
    let last = rows.last().unwrap();
    let net = last[fed] - last[drained];
    assert!(last[fed] > 1e-5, "little flowed in: {}", last[fed]);
    assert!(
        (stored - net).abs() <= 1e-6 * last[fed],
        "stored {stored}, in - out {net}"
    );
    let (_, bdf) = run("orifice_line.spec", "OrificeLine", Some(Method::Bdf));
    agree(&rows, &bdf, &head, 1e-4);
}

#[test]
fn rk4_and_bdf_agree_on_the_silencers_and_the_network() {
    for (scheme, name) in [("silencers.spec", "Silencers"), ("network.spec", "Network")] {
        let (head, rk4) = run(scheme, name, None);
        let (_, bdf) = run(scheme, name, Some(Method::Bdf));
        agree(&rk4, &bdf, &head, 1e-4);
    }
}

#[test]
fn every_hydraulic_element_is_used_by_some_scheme() {
    let root = repo_root();
    let mut classes = BTreeSet::new();
    // A class another class extends is a base (the fluid, the laws, the forms): it is used
    // through its subclasses.
    let mut bases = BTreeSet::new();
    let word = |s: &str| -> String {
        s.trim()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut libs = spec_files(&root.join("specs/lib/hydraulics"));
    libs.extend(spec_files(&root.join("specs/lib/transmission")));
    for f in libs {
        for line in std::fs::read_to_string(&f).unwrap().lines() {
            if let Some(rest) = line.strip_prefix("class ") {
                classes.insert(word(rest));
                if let Some((_, ext)) = rest.split_once(" extends ") {
                    for b in ext.split(',') {
                        bases.insert(word(b));
                    }
                }
            }
        }
    }
    let abstract_ = |c: &str| bases.contains(c);
    let mut used = BTreeSet::new();
    let mut schemes = spec_files(&root.join("specs/schemes"));
    schemes.extend(spec_files(&root.join("tests/cases/run")));
    for f in schemes {
        for line in std::fs::read_to_string(&f).unwrap().lines() {
            let line = line.trim();
            if let Some((_, rest)) = line.split_once(": ")
                && !line.starts_with("//")
            {
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                used.insert(name);
            }
        }
    }
    let unused: Vec<&String> = classes
        .iter()
        .filter(|c| !abstract_(c) && !used.contains(*c))
        .collect();
    assert!(unused.is_empty(), "never instantiated: {unused:?}");
    assert!(classes.len() > 40, "{classes:?}");
}
