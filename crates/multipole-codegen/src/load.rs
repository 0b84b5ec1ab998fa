//! The front end as the generator runs it: a scheme's flat model and verified plans from
//! `.spec` texts (the same front end as `multipole run`, so the same programs).

use multipole_model::{FlatModel, Library, ParsedFile, flatten};
use multipole_plan::{Goal, Plan, PlanOptions, PlanProcess, synthesize, verify};
use multipole_syntax::{Diagnostic, FileId, Severity, parse_file};

/// The errors among `diags` (warnings never stop a solver that `multipole run` runs), every
/// one, as text; `None` when there are none.
fn errors(diags: &[Diagnostic], path: Option<&str>) -> Option<String> {
    let text: Vec<String> = diags
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| match path {
            Some(p) => format!("{p}: {}", d.message),
            None => d.message.clone(),
        })
        .collect();
    (!text.is_empty()).then(|| text.join("\n"))
}

/// The flat model of `scheme` (its name, or the end of its qualified name) from `files`, and
/// the plans of its static and dynamic processes.
pub fn load<S: AsRef<str>>(
    files: &[(S, S)],
    scheme: &str,
) -> Result<(FlatModel, Option<Plan>, Option<Plan>), String> {
    let mut parsed = Vec::new();
    for (i, (path, text)) in files.iter().enumerate() {
        let (ast, diags) = parse_file(FileId(i as u32), text.as_ref());
        if let Some(e) = errors(&diags, Some(path.as_ref())) {
            return Err(e);
        }
        if let Some(ast) = ast {
            parsed.push(ParsedFile {
                file: FileId(i as u32),
                ast,
            });
        }
    }
    let (library, diags) = Library::new(parsed);
    if let Some(e) = errors(&diags, None) {
        return Err(e);
    }
    let qualified = (0..files.len())
        .flat_map(|i| library.schemes_in(FileId(i as u32)))
        .find(|q| q == scheme || q.ends_with(&format!(".{scheme}")))
        .ok_or_else(|| format!("no scheme `{scheme}`"))?;
    let (model, diags) = flatten(&library, &qualified);
    let model = match (model, errors(&diags, None)) {
        (Some(m), None) => m,
        (_, Some(e)) => return Err(e),
        (None, None) => return Err(format!("`{scheme}` cannot be flattened")),
    };
    let (statics, dynamic) = plans(&model, scheme)?;
    Ok((model, statics, dynamic))
}

/// The plans of `model`'s static and dynamic processes, each verified.
fn plans(model: &FlatModel, scheme: &str) -> Result<(Option<Plan>, Option<Plan>), String> {
    let plan = |process: PlanProcess| -> Result<Plan, String> {
        let (plan, diags) = synthesize(
            model,
            &PlanOptions {
                process,
                goal: Goal::Process,
            },
        );
        match (plan, errors(&diags, None)) {
            (Some(p), None) => match verify(&p) {
                Ok(()) => Ok(p),
                Err(problems) => Err(format!(
                    "internal error: the planner made an invalid plan: {}",
                    problems.join("; ")
                )),
            },
            (_, Some(e)) => Err(e),
            (None, None) => Err(format!("no plan for `{scheme}`")),
        }
    };
    let statics = model
        .static_process
        .is_some()
        .then(|| plan(PlanProcess::Static))
        .transpose()?;
    let dynamic = model
        .dynamic_process
        .is_some()
        .then(|| plan(PlanProcess::Dynamic))
        .transpose()?;
    Ok((statics, dynamic))
}
