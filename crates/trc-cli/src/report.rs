//! Rendering diagnostics: the only place that knows how they look.
//!
//! codespan-reporting draws rustc-style messages (`error[E0001]: ...`,
//! ` --> FILE:LINE:COL`, the source line, carets, `= help:`). Colour is used
//! only when stderr is a terminal and `NO_COLOR` is unset, so piped output and
//! snapshots are plain text.

use std::io::IsTerminal;
use std::ops::Range;

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label, LabelStyle, Severity};
use codespan_reporting::files::{Error as FilesError, Files};
use codespan_reporting::term::{self, Chars, Config, termcolor};
use trc_diagnostics::{Diagnostic, Severity as TrcSeverity};

/// A text that diagnostics point into, with the number of its first line
/// (so one line of a stream can be reported at its real line number).
pub struct Source<'a> {
    pub name: String,
    pub text: &'a str,
    pub first_line: usize,
    line_starts: Vec<usize>,
}

impl<'a> Source<'a> {
    pub fn at_line(name: impl Into<String>, text: &'a str, first_line: usize) -> Self {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Source {
            name: name.into(),
            text,
            first_line,
            line_starts,
        }
    }
}

impl<'a> Files<'a> for Source<'_> {
    type FileId = ();
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, (): ()) -> Result<&'a str, FilesError> {
        Ok(&self.name)
    }

    fn source(&'a self, (): ()) -> Result<&'a str, FilesError> {
        Ok(self.text)
    }

    fn line_index(&'a self, (): (), byte_index: usize) -> Result<usize, FilesError> {
        Ok(self
            .line_starts
            .binary_search(&byte_index)
            .unwrap_or_else(|next| next - 1))
    }

    fn line_number(&'a self, (): (), line_index: usize) -> Result<usize, FilesError> {
        Ok(line_index + self.first_line)
    }

    fn line_range(&'a self, (): (), line_index: usize) -> Result<Range<usize>, FilesError> {
        let start = *self
            .line_starts
            .get(line_index)
            .ok_or(FilesError::LineTooLarge {
                given: line_index,
                max: self.line_starts.len() - 1,
            })?;
        let end = self
            .line_starts
            .get(line_index + 1)
            .copied()
            .unwrap_or(self.text.len());
        Ok(start..end)
    }
}

fn convert(d: &Diagnostic, text_len: usize) -> CsDiagnostic<()> {
    let severity = match d.severity {
        TrcSeverity::Error => Severity::Error,
        TrcSeverity::Warning => Severity::Warning,
        TrcSeverity::Note => Severity::Note,
    };
    let clamp =
        |r: &Range<usize>| r.start.min(text_len)..r.end.min(text_len).max(r.start.min(text_len));
    let labels = d
        .labels
        .iter()
        .map(|l| {
            let style = if l.primary {
                LabelStyle::Primary
            } else {
                LabelStyle::Secondary
            };
            Label::new(style, (), clamp(&l.span)).with_message(l.message.clone())
        })
        .collect();
    let mut notes: Vec<String> = d.notes.iter().map(|n| format!("note: {n}")).collect();
    if let Some(h) = &d.help {
        notes.push(format!("help: {h}"));
    }
    let mut cs = CsDiagnostic::new(severity)
        .with_message(d.message.clone())
        .with_labels(labels)
        .with_notes(notes);
    if let Some(code) = d.code {
        cs = cs.with_code(code);
    }
    cs
}

fn config() -> Config {
    Config {
        chars: Chars::ascii(),
        ..Config::default()
    }
}

/// Renders diagnostics as plain text (for tests and for non-terminal output).
pub fn render_to_string(source: &Source<'_>, diagnostics: &[Diagnostic]) -> String {
    let mut out = String::new();
    for d in diagnostics {
        let cs = convert(d, source.text.len());
        match term::emit_into_string(&config(), source, &cs) {
            Ok(s) => out.push_str(&s),
            Err(_) => out.push_str(&format!("{}: {d}\n", source.name)),
        }
    }
    out
}

/// Prints diagnostics to stderr, coloured only on a terminal without `NO_COLOR`.
pub fn emit(source: &Source<'_>, diagnostics: &[Diagnostic]) {
    let colour = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    if !colour {
        eprint!("{}", render_to_string(source, diagnostics));
        return;
    }
    let stream = termcolor::StandardStream::stderr(termcolor::ColorChoice::Always);
    let mut lock = stream.lock();
    for d in diagnostics {
        let cs = convert(d, source.text.len());
        if term::emit_to_write_style(&mut lock, &config(), source, &cs).is_err() {
            eprintln!("{}: {d}", source.name);
        }
    }
}
