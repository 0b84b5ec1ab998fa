//! Rendering diagnostics with codespan-reporting: file, line, column, the source line and a caret.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label, Severity as CsSeverity};
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term::{self, termcolor};

use multipole_syntax::{Diagnostic, Severity};

use crate::load::Sources;

/// Renders the diagnostics to standard error, errors first within each file's order.
/// Returns whether any was an error.
pub fn emit(sources: &Sources, diags: &[Diagnostic]) -> bool {
    let mut files = SimpleFiles::new();
    for (name, text) in &sources.files {
        files.add(name.as_str(), text.as_str());
    }
    let choice = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        termcolor::ColorChoice::Auto
    } else {
        termcolor::ColorChoice::Never
    };
    let writer = termcolor::StandardStream::stderr(choice);
    let config = term::Config::default();
    let mut sorted: Vec<&Diagnostic> = diags.iter().collect();
    sorted.sort_by_key(|d| (d.primary.file, d.primary.start, d.severity));
    let n = sources.files.len() as u32;
    for d in &sorted {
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
            .with_notes(d.notes.clone());
        let _ = term::emit_to_write_style(&mut writer.lock(), &config, &files, &cs);
    }
    diags.iter().any(Diagnostic::is_error)
}
