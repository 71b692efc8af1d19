//! Diagnostics as plain data.
//!
//! Every phase of trc (parsing, resolution, lowering, world loading, frame
//! reading) reports problems as [`Diagnostic`] values carrying byte ranges into
//! the text they concern. Nothing here renders or prints: only the CLI knows
//! how a diagnostic looks on a terminal, so that libraries stay free of I/O and
//! tests can assert on the data itself.

use std::fmt;
use std::ops::Range;

/// A byte range into one source text.
pub type Span = Range<usize>;

/// How serious a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    Note,
    Warning,
    Error,
}

/// A span with an optional message; the primary label marks where the problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Label {
    pub span: Span,
    pub message: String,
    pub primary: bool,
}

/// One problem found in one text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    pub severity: Severity,
    /// A stable code such as `E0101`; documented in `docs/diagnostics.md`.
    pub code: Option<&'static str>,
    pub message: String,
    pub labels: Vec<Label>,
    /// Extra lines, printed as `= note: ...`.
    pub notes: Vec<String>,
    /// What to do about it, printed as `= help: ...`.
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn error(message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            code: None,
            message: message.into(),
            labels: Vec::new(),
            notes: Vec::new(),
            help: None,
        }
    }

    pub fn warning(message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(message)
        }
    }

    pub fn with_code(mut self, code: &'static str) -> Self {
        self.code = Some(code);
        self
    }

    /// Adds the primary label: the place the problem is.
    pub fn with_primary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: true,
        });
        self
    }

    /// Adds a secondary label: a place that explains the problem.
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: false,
        });
        self
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// The span of the first primary label, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels
            .iter()
            .find(|l| l.primary)
            .map(|l| l.span.clone())
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.code {
            Some(code) => write!(f, "{code}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for Diagnostic {}

/// Line and column (both from 1, column in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = text.floor_char_boundary(offset);
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = text[line_start..offset].chars().count() + 1;
    (line, col)
}

/// Byte offset of a 1-based line and column (column in characters); clamps to the text.
pub fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut start = 0;
    for _ in 1..line {
        match text[start..].find('\n') {
            Some(i) => start += i + 1,
            None => return text.len(),
        }
    }
    let line_text = &text[start..];
    let line_end = line_text.find('\n').unwrap_or(line_text.len());
    line_text[..line_end]
        .char_indices()
        .nth(col.saturating_sub(1))
        .map_or(start + line_end, |(i, _)| start + i)
}

/// Up to three known names closest to `name`, best first, for "did you mean"
/// hints: ranked by edit distance (Damerau–Levenshtein, so a transposed or
/// doubled letter is one edit) to what was typed, and only those within a
/// third of its length (at least one edit), as rustc suggests names. A
/// name that merely shares a suffix (`bar_bearing` for `is_grabing`) is
/// far in edits and is not offered.
pub fn nearest_names<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let within = (name.chars().count() / 3).max(1);
    let mut scored: Vec<(usize, &str)> = known
        .into_iter()
        .map(|k| {
            // A difference of case alone counts as one edit.
            let distance = if k.eq_ignore_ascii_case(name) && k != name {
                1
            } else {
                strsim::damerau_levenshtein(name, k)
            };
            (distance, k)
        })
        .filter(|&(distance, k)| distance <= within && k != name)
        .collect();
    scored.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.cmp(b.1)));
    scored.dedup_by(|a, b| a.1 == b.1);
    scored.into_iter().take(3).map(|(_, k)| k).collect()
}

/// Every known name, nearest `name` first, for a "the choices are" list
/// when none is near enough to suggest: names containing what was typed
/// come first (`bar_bearing` and `zone_bearing` for `bearing`), then by
/// edit distance, ties in the given order.
pub fn ranked_names<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut all: Vec<&str> = known.into_iter().collect();
    all.sort_by_cached_key(|k| (!k.contains(name), strsim::damerau_levenshtein(name, k)));
    all
}

/// Formats names as "`a`, `b` or `c`".
pub fn quote_list(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match quoted.len() {
        0 => String::new(),
        1 => quoted[0].clone(),
        n => format!("{} or {}", quoted[..n - 1].join(", "), quoted[n - 1]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranked_names_put_what_contains_the_typed_name_first() {
        let known = [
            "is_grabbing",
            "obstacle_ahead",
            "zone_bearing",
            "bar_bearing",
        ];
        assert_eq!(
            ranked_names("bearing", known),
            [
                "bar_bearing",
                "zone_bearing",
                "is_grabbing",
                "obstacle_ahead"
            ]
        );
    }

    #[test]
    fn line_col_counts_from_one_in_characters() {
        let text = "ab\nçd\n";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 3), (2, 1));
        assert_eq!(line_col(text, 5), (2, 2));
        assert_eq!(offset_of(text, 2, 2), 5);
        assert_eq!(line_col(text, 100), (3, 1));
    }

    #[test]
    fn nearest_names_ranks_by_similarity() {
        let known = ["facing_bar", "at_bar_center", "is_grabbing"];
        assert_eq!(nearest_names("facing_baar", known), vec!["facing_bar"]);
        // The typo: only the name a letter away, not those that
        // share `_b…ing` with it.
        let botworld = ["is_grabbing", "bar_bearing", "zone_bearing", "bar_distance"];
        assert_eq!(nearest_names("is_grabing", botworld), vec!["is_grabbing"]);
        assert_eq!(
            nearest_names("facnig_bar", ["facing_bar"]),
            vec!["facing_bar"]
        );
        assert_eq!(nearest_names("Move", ["move", "rotate"]), vec!["move"]);
        assert!(nearest_names("zzz", known).is_empty());
        assert_eq!(quote_list(&["a", "b", "c"]), "`a`, `b` or `c`");
    }
}
