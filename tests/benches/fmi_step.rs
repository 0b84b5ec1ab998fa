//! The FMI layer's cost: the long line (`specs/schemes/long_line.spec`, RK4 at 1e-5 s, with the
//! generated code `generated/long_line.rs`) advanced in Co-Simulation steps of 1 ms over 0.3 s,
//! through the FMI 2.0 functions an FMU exports (`multipole_runtime::fmi2`: `fmi2DoStep` and
//! an `fmi2GetReal` of the six recorded variables after each) against the same through the
//! crate's API (`Stepper::advance` and `Stepper::value`); each the best of seven runs, interleaved,
//! in one run: `cargo bench -p multipole-tests --bench fmi_step`. Prints both times and the
//! overhead, and checks that both give the same values.

#![allow(unsafe_code)]

use std::sync::OnceLock;
use std::time::Instant;

// The module has more than this benchmark uses.
#[allow(dead_code)]
#[path = "generated/long_line.rs"]
mod long_line;

use multipole_runtime::{DynamicOptions, Solver, fmi2};

static SOLVER: OnceLock<Solver> = OnceLock::new();
static DATA: OnceLock<Vec<u8>> = OnceLock::new();

fn make() -> Result<Solver, String> {
    Ok(SOLVER.get().unwrap().clone())
}

fn main() {
    let bundle = multipole_tests::bundle_of("specs/schemes/long_line.spec", "LongLine");
    let data = DATA.get_or_init(|| bundle.to_bytes().unwrap());
    let solver = Solver::new(bundle, None, Some(long_line::NATIVE)).unwrap();
    let recorded: Vec<_> = solver.model().dynamic_process.as_ref().unwrap().records[0]
        .vars
        .clone();
    SOLVER.set(solver.clone()).unwrap();
    let (h, steps) = (1e-3, 300);
    let api = || {
        let started = Instant::now();
        let mut st = solver.transient(DynamicOptions::default()).unwrap();
        let mut last = Vec::new();
        for _ in 0..steps {
            st.advance(h).unwrap();
            last = recorded.iter().map(|v| st.value(*v).unwrap()).collect();
        }
        (started.elapsed().as_secs_f64(), last)
    };
    let guid = std::ffi::CString::new(fmi2::guid(data)).unwrap();
    let vrs: Vec<u32> = recorded.iter().map(|v| v.0).collect();
    let through_fmi = || {
        let started = Instant::now();
        // SAFETY: the component is made here and freed once; the arrays have their lengths.
        unsafe {
            let c = fmi2::fmi2Instantiate(
                c"bench".as_ptr(),
                fmi2::CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
                make,
                data,
            );
            assert!(!c.is_null());
            assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2::OK);
            assert_eq!(fmi2::fmi2EnterInitializationMode(c), fmi2::OK);
            assert_eq!(fmi2::fmi2ExitInitializationMode(c), fmi2::OK);
            let mut values = vec![0.0; vrs.len()];
            for k in 0..steps {
                let t = k as f64 * h;
                assert_eq!(fmi2::fmi2DoStep(c, t, h, 1), fmi2::OK);
                let s = fmi2::fmi2GetReal(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr());
                assert_eq!(s, fmi2::OK);
            }
            fmi2::fmi2FreeInstance(c);
            (started.elapsed().as_secs_f64(), values)
        }
    };
    // Interleaved, so that neither pays the other's warm-up: the best of seven each.
    let (mut api_best, mut fmi_best) = ((f64::INFINITY, Vec::new()), (f64::INFINITY, Vec::new()));
    for _ in 0..7 {
        let a = api();
        if a.0 < api_best.0 {
            api_best = a;
        }
        let f = through_fmi();
        if f.0 < fmi_best.0 {
            fmi_best = f;
        }
    }
    let ((t_api, v_api), (t_fmi, v_fmi)) = (api_best, fmi_best);
    println!("long line, 300 steps of 1 ms (100 RK4 steps each), generated code:");
    println!("  the crate's API (Stepper::advance):   {t_api:.4} s");
    println!("  the FMI 2.0 functions (fmi2DoStep):   {t_fmi:.4} s");
    println!(
        "  overhead of the FMI layer: {:+.2} %",
        (t_fmi / t_api - 1.0) * 100.0
    );
    // Both step on the run's grid: the same bits.
    assert_eq!(v_api, v_fmi);
}
