//! Rendering diagnostics with codespan-reporting: file, line, column, the source line and a caret.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label, Severity as CsSeverity};
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term::{self, termcolor};

use std::io::Write;

use multipole_syntax::{Code, Diagnostic, FileId, Severity, Span};

use crate::load::Sources;

/// `--deny-warnings`: every warning is shown and counted as an error.
pub static DENY_WARNINGS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Renders the diagnostics to standard error, errors first within each file's order.
/// Returns whether any was an error (or, with `--deny-warnings`, a warning).
pub fn emit(sources: &Sources, diags: &[Diagnostic]) -> bool {
    if diags.is_empty() {
        // Nothing to show: the files' line tables (a scan of every text) are not needed.
        return false;
    }
    if DENY_WARNINGS.load(std::sync::atomic::Ordering::Relaxed)
        && diags.iter().any(|d| d.severity == Severity::Warning)
    {
        let denied: Vec<Diagnostic> = diags
            .iter()
            .cloned()
            .map(|mut d| {
                if d.severity == Severity::Warning {
                    d.severity = Severity::Error;
                    d.notes
                        .push("an error because of `--deny-warnings`".to_string());
                }
                d
            })
            .collect();
        return emit(sources, &denied);
    }
    let texts = texts_of(sources, diags.iter().flat_map(spans));
    let mut files = SimpleFiles::new();
    for (i, text) in texts.iter().enumerate() {
        let name = sources.name(FileId(i as u32));
        files.add(name, text.as_deref().unwrap_or(""));
    }
    // A file released and changed since it was parsed is shown without its lines.
    let shown = |file: FileId| matches!(texts.get(file.0 as usize), Some(Ok(_)));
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
        for span in spans(d) {
            if let Some(Err(why)) = texts.get(span.file.0 as usize) {
                notes.push(format!(
                    "{why}: at its bytes {}..{}, whose lines are not shown",
                    span.start, span.end
                ));
            }
        }
        let mut labels = Vec::new();
        if shown(d.primary.file) {
            labels.push(
                Label::primary(d.primary.file.0 as usize, d.primary.range())
                    .with_message(d.primary_label.clone()),
            );
        }
        for l in &d.labels {
            if shown(l.span.file) {
                labels.push(
                    Label::secondary(l.span.file.0 as usize, l.span.range())
                        .with_message(l.message.clone()),
                );
            }
        }
        let excerpt = match texts.get(d.primary.file.0 as usize) {
            Some(Ok(text)) => Excerpt::of(sources.name(d.primary.file).to_string(), text, d),
            _ => None,
        };
        if let Some(x) = &excerpt {
            for l in &mut labels {
                l.range = x.range(l.range.clone());
            }
        }
        let cs = CsDiagnostic::new(severity)
            .with_code(d.code.as_str())
            .with_message(d.message.clone())
            .with_labels(labels)
            .with_notes(notes);
        let _ = match &excerpt {
            Some(x) => term::emit_to_write_style(&mut writer, &config, x, &cs),
            None => term::emit_to_write_style(&mut writer, &config, &files, &cs),
        };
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

/// A line longer than this is shown around the diagnostic's place, not whole: a sum of
/// thousands of terms on one line (E0001) printed the whole line, 26 KB for 2,000 terms.
const LONG_LINE: usize = 240;

/// What of a long line a diagnostic is shown against, where all its places are on that line:
/// the text from a little before its primary place, with `…` where the line goes on, numbered
/// with the line's own line and columns (`codespan_reporting`'s `Files`).
struct Excerpt {
    name: String,
    text: String,
    /// The line's number, 1-based.
    line: usize,
    /// The characters of the line before the excerpt.
    column: usize,
    /// Where the excerpt starts in the file, and the length of its `…` in front.
    start: usize,
    prefix: usize,
}

impl Excerpt {
    const BEFORE: usize = 60;

    fn of(name: String, text: &str, d: &Diagnostic) -> Option<Excerpt> {
        let at = (d.primary.start as usize).min(text.len());
        let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
        let on_line = |s: Span| {
            s.file == d.primary.file
                && (s.start as usize) >= line_start
                && (s.end as usize) <= line_end
        };
        if line_end - line_start <= LONG_LINE || !spans(d).all(on_line) {
            return None;
        }
        let floor = |mut i: usize| {
            while !text.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let start = floor(at.saturating_sub(Excerpt::BEFORE).max(line_start));
        let end = floor((start + LONG_LINE).min(line_end));
        let prefix = if start > line_start { "… " } else { "" };
        let suffix = if end < line_end { " …" } else { "" };
        let (line, column) = line_col(text, start);
        Some(Excerpt {
            name,
            text: format!("{prefix}{}{suffix}", &text[start..end]),
            line,
            column: column - 1,
            start,
            prefix: prefix.len(),
        })
    }

    /// A range of the file as a range of the excerpt, cut to what it shows.
    fn range(&self, r: std::ops::Range<usize>) -> std::ops::Range<usize> {
        let shown = self.text.len() - self.prefix;
        let at = |i: usize| self.prefix + i.saturating_sub(self.start).min(shown);
        at(r.start)..at(r.end)
    }
}

impl<'a> codespan_reporting::files::Files<'a> for Excerpt {
    type FileId = usize;
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, _: usize) -> Result<&'a str, codespan_reporting::files::Error> {
        Ok(&self.name)
    }

    fn source(&'a self, _: usize) -> Result<&'a str, codespan_reporting::files::Error> {
        Ok(&self.text)
    }

    fn line_index(&'a self, _: usize, _: usize) -> Result<usize, codespan_reporting::files::Error> {
        Ok(0)
    }

    fn line_number(
        &'a self,
        _: usize,
        _: usize,
    ) -> Result<usize, codespan_reporting::files::Error> {
        Ok(self.line)
    }

    fn column_number(
        &'a self,
        _: usize,
        _: usize,
        byte: usize,
    ) -> Result<usize, codespan_reporting::files::Error> {
        let byte = byte.clamp(self.prefix, self.text.len());
        Ok(self.column + self.text[self.prefix..byte].chars().count() + 1)
    }

    fn line_range(
        &'a self,
        _: usize,
        _: usize,
    ) -> Result<std::ops::Range<usize>, codespan_reporting::files::Error> {
        Ok(0..self.text.len())
    }
}

/// Where a diagnostic points: its primary span, then its labels'.
fn spans(d: &Diagnostic) -> impl Iterator<Item = Span> + '_ {
    std::iter::once(d.primary).chain(d.labels.iter().map(|l| l.span))
}

/// Each file's text, by file id, where one of `spans` points into it (a released file is read
/// again only then), and empty elsewhere; for a released file that changed, why it cannot be
/// shown.
pub(crate) fn texts_of(
    sources: &Sources,
    spans: impl Iterator<Item = Span>,
) -> Vec<Result<std::borrow::Cow<'_, str>, String>> {
    let mut needed = vec![false; sources.len()];
    for s in spans {
        if let Some(n) = needed.get_mut(s.file.0 as usize) {
            *n = true;
        }
    }
    let text = |(i, needed)| match needed {
        true => sources.text(FileId(i as u32)),
        false => Ok("".into()),
    };
    needed.into_iter().enumerate().map(text).collect()
}

/// `multipole check --units`: each statement whose units were not fully checked, at its
/// place, with the members it reads that have no unit; then the share checked.
pub fn unit_coverage(
    sources: &Sources,
    coverage: &multipole_model::units::check::Coverage,
) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let mut gaps: Vec<_> = coverage.gaps.iter().collect();
    gaps.sort_by_key(|g| (g.span.file, g.span.start));
    let mut names: Vec<&str> = Vec::new();
    let texts = texts_of(sources, gaps.iter().map(|g| g.span));
    for g in gaps {
        let Some(Ok(text)) = texts.get(g.span.file.0 as usize) else {
            continue;
        };
        let file = sources.name(g.span.file);
        let (line, col) = line_col(text, g.span.start as usize);
        let list: Vec<String> = g.names.iter().map(|n| format!("`{n}`")).collect();
        let _ = writeln!(
            out,
            "{file}:{line}:{col}: not fully checked: {} {} no unit",
            list.join(", "),
            if g.names.len() == 1 { "has" } else { "have" }
        );
        names.extend(g.names.iter().map(String::as_str));
    }
    names.sort_unstable();
    names.dedup();
    let share = if coverage.total == 0 {
        100.0
    } else {
        100.0 * coverage.checked as f64 / coverage.total as f64
    };
    let _ = writeln!(
        out,
        "units: {} of {} statements fully checked ({share:.1} %); {} name(s) would need a unit to check the rest",
        coverage.checked,
        coverage.total,
        names.len()
    );
    out
}

/// The 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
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
    let mut d = Diagnostic::new(
        multipole_run::code(e),
        multipole_syntax::Span::NONE,
        e.to_string(),
    );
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
                (model.var_span(x), model.var(x).instance, "is computed here")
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
