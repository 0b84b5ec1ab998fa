//! Rendering diagnostics with codespan-reporting: file, line, column, the source line and a caret.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label, Severity as CsSeverity};
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term::{self, termcolor};

use std::io::Write;

use multipole_syntax::{Code, Diagnostic, Severity};

use crate::load::Sources;

/// Renders the diagnostics to standard error, errors first within each file's order.
/// Returns whether any was an error.
pub fn emit(sources: &Sources, diags: &[Diagnostic]) -> bool {
    if diags.is_empty() {
        // Nothing to show: the files' line tables (a scan of every text) are not needed.
        return false;
    }
    let mut files = SimpleFiles::new();
    for (name, text) in &sources.files {
        files.add(name.as_str(), text.as_str());
    }
    let choice = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        termcolor::ColorChoice::Auto
    } else {
        termcolor::ColorChoice::Never
    };
    // Buffered: a diagnostic is many small writes.
    let mut writer = termcolor::BufferedStandardStream::stderr(choice);
    let config = term::Config::default();
    let mut sorted: Vec<&Diagnostic> = diags.iter().collect();
    sorted.sort_by_key(|d| (d.primary.file, d.primary.start, d.severity));
    let n = sources.files.len() as u32;
    let (mut hidden_errors, mut hidden_warnings) = (0usize, 0usize);
    for d in &sorted {
        if sources.shown.get() >= MAX_SHOWN {
            match d.severity {
                Severity::Error => hidden_errors += 1,
                Severity::Warning => hidden_warnings += 1,
            }
            continue;
        }
        sources.shown.set(sources.shown.get() + 1);
        let mut notes = d.notes.clone();
        // A class or package not found: say where it was looked for (once).
        if matches!(d.code, Code::UnknownClass | Code::UnknownImport)
            && !sources.told_where.replace(true)
        {
            notes.push(sources.roots.describe());
        }
        let severity = match d.severity {
            Severity::Error => CsSeverity::Error,
            Severity::Warning => CsSeverity::Warning,
        };
        let mut labels = Vec::new();
        if d.primary.file.0 < n {
            labels.push(
                Label::primary(d.primary.file.0 as usize, d.primary.range())
                    .with_message(d.primary_label.clone()),
            );
        }
        for l in &d.labels {
            if l.span.file.0 < n {
                labels.push(
                    Label::secondary(l.span.file.0 as usize, l.span.range())
                        .with_message(l.message.clone()),
                );
            }
        }
        let cs = CsDiagnostic::new(severity)
            .with_code(d.code.as_str())
            .with_message(d.message.clone())
            .with_labels(labels)
            .with_notes(notes);
        let _ = term::emit_to_write_style(&mut writer, &config, &files, &cs);
    }
    if hidden_errors + hidden_warnings > 0 {
        let _ = writeln!(
            writer,
            "... and {hidden_errors} more errors and {hidden_warnings} more warnings, not shown (the first {MAX_SHOWN} diagnostics are)\n"
        );
    }
    let _ = writer.flush();
    diags.iter().any(Diagnostic::is_error)
}

/// The most diagnostics shown in one run; the rest are counted, as rustc does with its own.
pub const MAX_SHOWN: usize = 100;

/// A run's failure as a diagnostic: its code, its message (what, when, the last values), and
/// the equations that computed what failed (the first as the primary place, each with its
/// instance in the scheme).
pub fn run_failure(
    model: &multipole_model::FlatModel,
    plan: &multipole_plan::Plan,
    e: &multipole_run::RunError,
) -> Diagnostic {
    use multipole_plan::Origin;
    let mut d = Diagnostic::new(e.code(), multipole_syntax::Span::NONE, e.to_string());
    for name in e.vars().into_iter().take(4) {
        // A derivative that is not a number is named `der x`: its place is x's `der`.
        let Some(v) = model.var_by_name(name.strip_prefix("der ").unwrap_or(name)) else {
            continue;
        };
        // What computes it: its step's relation, or, for a state, its `der`.
        let (span, inst, what) = match plan.origin_of(v) {
            Some(Origin::Relation(r)) => {
                let rel = &model.relations[r.index()];
                (rel.span, rel.instance, "is computed here")
            }
            Some(Origin::Split(x) | Origin::Steady(x) | Origin::Definition(x)) => {
                (model.var(x).span, model.var(x).instance, "is computed here")
            }
            None => match model.states.iter().find(|s| s.var == v) {
                Some(s) => (s.der_span, model.var(v).instance, "changes by this `der`"),
                None => continue,
            },
        };
        let inst = &model.instances[inst.0 as usize];
        let label = format!("`{name}` {what} (in `{}`)", inst.name);
        if d.primary.is_none() {
            d.primary = span;
            d.primary_label = label;
        } else {
            d = d.with_label(span, label);
        }
        if !inst.span.is_none() {
            d = d.with_label(inst.span, format!("the instance `{}`", inst.name));
        }
    }
    d
}
