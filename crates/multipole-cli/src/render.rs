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
