//! FMI 2.0 export: the crate of an FMU (a `cdylib` of the standalone solver, its C functions
//! exported by `multipole_runtime::fmi2_export!`) and its `modelDescription.xml`, from the
//! FMI 2.0 standard (chapter 2.2, the model description schema; 3 and 4, Model Exchange and
//! Co-Simulation).

use std::fmt::Write;

use multipole_runtime::process::InitMode;
use multipole_runtime::{Bundle, DynamicOptions, Solver, VarId, VarKind};

use crate::{HEADER, snake};

/// Why a scheme cannot be an FMU: what it lacks or has that an FMU cannot carry.
pub fn refusal(bundle: &Bundle) -> Option<String> {
    let name = &bundle.model.name;
    let Some(p) = &bundle.model.dynamic_process else {
        return Some(format!(
            "`{name}` has no dynamic process: an FMU is a transient (add a `dynamic {{ ... }}` block)"
        ));
    };
    if !p.sweeps.is_empty() {
        return Some(format!(
            "`{name}`'s dynamic process sweeps {} variable(s): an FMU is one transient (the importer sets its parameters); make a scheme without the sweep",
            p.sweeps.len()
        ));
    }
    None
}

/// The causality, variability and initial of a variable in the description, or `None` for
/// a variable the FMU does not show.
fn role(
    bundle: &Bundle,
    v: VarId,
    recorded: &[VarId],
) -> Option<(&'static str, &'static str, Option<&'static str>)> {
    let model = &bundle.model;
    let var = model.var(v);
    let p = model.dynamic_process.as_ref()?;
    let input = p.inputs.iter().any(|i| i.var == v);
    let output = recorded.contains(&v);
    Some(match var.kind {
        VarKind::Param | VarKind::Input | VarKind::Split if !input => {
            if model.structural.binary_search(&v).is_ok() {
                ("local", "constant", Some("exact"))
            } else if var.definition.is_some() {
                ("calculatedParameter", "fixed", Some("calculated"))
            } else if var.kind == VarKind::Param || var.kind == VarKind::Input {
                ("parameter", "fixed", Some("exact"))
            } else {
                return None;
            }
        }
        VarKind::Input => ("input", "continuous", None),
        VarKind::State => {
            let initial = if p.init == InitMode::Given {
                "exact"
            } else {
                "calculated"
            };
            (
                if output { "output" } else { "local" },
                "continuous",
                Some(initial),
            )
        }
        _ if output => ("output", "continuous", Some("calculated")),
        _ => return None,
    })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A real number as the description writes it (the shortest text that reads back exactly).
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// The `modelDescription.xml` of the FMU `id` of `bundle` (its GUID from `data`, the bundle's
/// bytes): every parameter (those defined by others as calculated parameters), every input of
/// the dynamic process, every state and its derivative, and what the process records (as
/// outputs), with their units, start values and the model structure.
pub fn model_description(bundle: &Bundle, id: &str, data: &[u8]) -> Result<String, String> {
    let model = &bundle.model;
    let p = model
        .dynamic_process
        .as_ref()
        .ok_or_else(|| format!("`{}` has no dynamic process", model.name))?;
    let prog = bundle
        .dynamic
        .as_ref()
        .ok_or_else(|| format!("`{}` has no dynamic program", model.name))?;
    let recorded: Vec<VarId> = p
        .records
        .iter()
        .flat_map(|r| r.vars.iter().copied())
        .collect();
    // The start values of the inputs and of what is calculated: the transient at time 0.
    let solver = Solver::new(bundle.clone(), None, None)?;
    let mut st = solver
        .transient(DynamicOptions::default())
        .map_err(|e| format!("the initial state cannot be found: {e}"))?;
    let (until, every) = (p.until, multipole_runtime::record_interval(p));
    let mut units: Vec<String> = Vec::new();
    let mut vars = String::new();
    let mut index = 0usize;
    // (index in the list, variable) of each shown state, for its derivative.
    let mut state_index: Vec<(VarId, usize)> = Vec::new();
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for (i, var) in model.vars.iter().enumerate() {
        let v = VarId(i as u32);
        let Some((causality, variability, initial)) = role(bundle, v, &recorded) else {
            continue;
        };
        index += 1;
        let start = match (causality, initial) {
            ("input", _) => Some(st.value(v).map_err(|e| e.to_string())?),
            (_, Some("exact")) => var.value,
            _ => None,
        };
        let _ = write!(
            vars,
            "    <ScalarVariable name=\"{}\" valueReference=\"{i}\" causality=\"{causality}\" variability=\"{variability}\"",
            escape(&var.name)
        );
        if let Some(init) = initial {
            let _ = write!(vars, " initial=\"{init}\"");
        }
        vars.push_str(">\n      <Real");
        if let Some(u) = &var.unit {
            let _ = write!(vars, " unit=\"{}\"", escape(u));
            if !units.iter().any(|x| x.as_str() == &**u) {
                units.push(u.to_string());
            }
        }
        if let Some(s) = start {
            let _ = write!(vars, " start=\"{}\"", real(s));
        }
        vars.push_str("/>\n    </ScalarVariable>\n");
        if var.kind == VarKind::State {
            state_index.push((v, index));
        }
        if causality == "output" {
            outputs.push(index);
        }
        // What the standard lists as initial unknowns: calculated outputs and states, and
        // calculated parameters (the derivatives follow).
        if causality == "calculatedParameter" || initial == Some("calculated") {
            initial_unknowns.push(index);
        }
    }
    // The derivatives, in the program's order of states.
    let mut derivatives = Vec::new();
    for (k, (slot, _)) in prog.derivatives.iter().enumerate() {
        let Some(state) = prog.var_of(*slot) else {
            return Err(format!(
                "internal error: the state slot {slot} holds no variable"
            ));
        };
        let Some(&(_, of)) = state_index.iter().find(|(s, _)| *s == state) else {
            return Err(format!(
                "internal error: the state `{}` is not in the description",
                model.var(state).name
            ));
        };
        index += 1;
        let var = model.var(state);
        let vr = multipole_runtime::fmi2::value_reference_of_derivative(model.vars.len(), k);
        let _ = write!(
            vars,
            "    <ScalarVariable name=\"der({})\" valueReference=\"{vr}\" causality=\"local\" variability=\"continuous\" initial=\"calculated\">\n      <Real derivative=\"{of}\"",
            escape(&var.name)
        );
        if let Some(u) = &var.unit {
            let du = format!("{u}/s");
            let _ = write!(vars, " unit=\"{}\"", escape(&du));
            if !units.contains(&du) {
                units.push(du);
            }
        }
        vars.push_str("/>\n    </ScalarVariable>\n");
        derivatives.push(index);
        initial_unknowns.push(index);
    }
    initial_unknowns.sort_unstable();
    initial_unknowns.dedup();
    units.sort();
    let guid = multipole_runtime::fmi2::guid(data);
    // As `Stepper::event_indicator_count`: one per mode, two per stop.
    let indicators =
        model.modes.len() + 2 * model.states.iter().filter(|s| s.limit.is_some()).count();
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        out,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{guid}\" description=\"The scheme {} as an FMU\" generationTool=\"multipole\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"{indicators}\">",
        escape(&model.name),
        escape(&model.name)
    );
    let _ = writeln!(
        out,
        "  <ModelExchange modelIdentifier=\"{id}\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\" canNotUseMemoryManagementFunctions=\"true\" completedIntegratorStepNotNeeded=\"false\"/>"
    );
    let _ = writeln!(
        out,
        "  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\" canNotUseMemoryManagementFunctions=\"true\"/>"
    );
    if !units.is_empty() {
        out.push_str("  <UnitDefinitions>\n");
        for u in &units {
            let _ = writeln!(out, "    <Unit name=\"{}\"/>", escape(u));
        }
        out.push_str("  </UnitDefinitions>\n");
    }
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(until),
        real(every)
    );
    out.push_str("  <ModelVariables>\n");
    out.push_str(&vars);
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for (tag, list) in [
        ("Outputs", &outputs),
        ("Derivatives", &derivatives),
        ("InitialUnknowns", &initial_unknowns),
    ] {
        if list.is_empty() {
            continue;
        }
        let _ = writeln!(out, "    <{tag}>");
        for i in list.iter() {
            let _ = writeln!(out, "      <Unknown index=\"{i}\"/>");
        }
        let _ = writeln!(out, "    </{tag}>");
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(out)
}

/// The model identifier of a scheme's FMU (`VolumeDischarge` -> `volume_discharge`): the
/// name of its binary and of its crate.
pub fn model_identifier(scheme: &str) -> String {
    let s = snake(scheme.rsplit('.').next().unwrap_or(scheme));
    if s.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
        s
    } else {
        format!("fmu_{s}")
    }
}

/// The files of an FMU's crate (a `cdylib` named `id` over the runtime, see
/// [`crate::CrateInput::runtime`]), its `modelDescription.xml` beside them; the scheme is the
/// one of `files`.
pub fn fmu_crate(
    files: &[(String, String)],
    scheme: &str,
    runtime: &str,
) -> Result<Vec<(String, String)>, String> {
    let bundle = crate::bundle(files, scheme)?;
    if let Some(why) = refusal(&bundle) {
        return Err(why);
    }
    let id = model_identifier(scheme);
    let data = bundle.to_bytes()?;
    let (module, data_rs) = crate::scheme_parts(files, scheme)?;
    Ok(vec![
        (
            "Cargo.toml".to_string(),
            format!(
                "# Generated by `multipole fmu`; do not edit.\n[package]\nname = \"{id}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n# Not a member of any workspace.\n[workspace]\n\n[lib]\ncrate-type = [\"cdylib\"]\n\n[dependencies]\nmultipole-runtime = {runtime}\n\n[profile.release]\ncodegen-units = 1\n"
            ),
        ),
        (
            "src/lib.rs".to_string(),
            format!(
                "{HEADER}\n//!\n//! The FMU of `{}`: the FMI 2.0 functions over its solver.\n\npub mod scheme;\n\nmultipole_runtime::fmi2_export!(crate::scheme::solver, crate::scheme::data::DATA);\n",
                bundle.model.name
            ),
        ),
        ("src/scheme.rs".to_string(), module),
        ("src/scheme/data.rs".to_string(), data_rs),
        (
            "modelDescription.xml".to_string(),
            model_description(&bundle, &id, &data)?,
        ),
    ])
}
