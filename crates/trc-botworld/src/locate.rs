//! Finds where a value sits in a RON text, so that validation errors can
//! point at the offending field.
//!
//! ron reports positions only for its own (syntax and shape) errors; the
//! values it returns carry none. This is a small, forgiving scanner over the
//! already-parsed text that records the byte span of every value under a
//! path such as `bot.radius`, `bars[1].name` or `size[0]`. It never fails:
//! on text it does not understand it simply records less.

use std::collections::HashMap;
use trc_diagnostics::Span;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Tok {
    Open(u8),
    Close,
    Comma,
    Colon,
    Atom,
}

/// Byte spans of the values of a RON text, by path.
#[derive(Debug, Default)]
pub(crate) struct Locations {
    spans: HashMap<String, Span>,
}

impl Locations {
    pub(crate) fn scan(text: &str) -> Locations {
        let toks = tokenize(text);
        let mut locations = Locations::default();
        let mut scanner = Scanner {
            text,
            toks: &toks,
            out: &mut locations,
        };
        scanner.value(0, String::new(), 0);
        locations
    }

    /// The span of the value at `path`, else of the nearest enclosing value
    /// that was written out (a defaulted field has no span of its own).
    pub(crate) fn find(&self, path: &str) -> Option<Span> {
        let mut path = path;
        loop {
            if let Some(span) = self.spans.get(path) {
                return Some(span.clone());
            }
            if path.is_empty() {
                return None;
            }
            path = parent(path);
        }
    }
}

/// `bars[0].name` → `bars[0]` → `bars` → ``.
fn parent(path: &str) -> &str {
    match path.rfind(['.', '[']) {
        Some(i) => &path[..i],
        None => "",
    }
}

fn tokenize(text: &str) -> Vec<(Tok, Span)> {
    let bytes = text.as_bytes();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        match c {
            b' ' | b'\t' | b'\n' | b'\r' => i += 1,
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                let mut depth = 0usize;
                while i < bytes.len() {
                    if bytes[i] == b'/' && bytes.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/') {
                        depth = depth.saturating_sub(1);
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            }
            b'"' | b'\'' => {
                i += 1;
                while i < bytes.len() && bytes[i] != c {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i = (i + 1).min(bytes.len());
                toks.push((Tok::Atom, start..i));
            }
            b'r' if matches!(bytes.get(i + 1), Some(b'#' | b'"')) => {
                let mut hashes = 0;
                i += 1;
                while bytes.get(i) == Some(&b'#') {
                    hashes += 1;
                    i += 1;
                }
                if bytes.get(i) == Some(&b'"') {
                    i += 1;
                    'raw: while i < bytes.len() {
                        if bytes[i] == b'"' && (1..=hashes).all(|k| bytes.get(i + k) == Some(&b'#'))
                        {
                            i += 1 + hashes;
                            break 'raw;
                        }
                        i += 1;
                    }
                }
                toks.push((Tok::Atom, start..i.min(bytes.len())));
            }
            b'(' | b'[' | b'{' => {
                i += 1;
                toks.push((Tok::Open(c), start..i));
            }
            b')' | b']' | b'}' => {
                i += 1;
                toks.push((Tok::Close, start..i));
            }
            b',' => {
                i += 1;
                toks.push((Tok::Comma, start..i));
            }
            b':' => {
                i += 1;
                toks.push((Tok::Colon, start..i));
            }
            _ => {
                while i < bytes.len()
                    && !matches!(
                        bytes[i],
                        b' ' | b'\t'
                            | b'\n'
                            | b'\r'
                            | b'('
                            | b')'
                            | b'['
                            | b']'
                            | b'{'
                            | b'}'
                            | b','
                            | b':'
                            | b'"'
                            | b'/'
                    )
                {
                    i += 1;
                }
                if i == start {
                    i += 1;
                }
                toks.push((Tok::Atom, start..i));
            }
        }
    }
    toks
}

struct Scanner<'a> {
    text: &'a str,
    toks: &'a [(Tok, Span)],
    out: &'a mut Locations,
}

const MAX_DEPTH: usize = 256;

impl Scanner<'_> {
    fn tok(&self, i: usize) -> Option<Tok> {
        self.toks.get(i).map(|t| t.0)
    }

    fn span(&self, i: usize) -> Span {
        self.toks
            .get(i)
            .map_or(self.text.len()..self.text.len(), |t| t.1.clone())
    }

    /// Scans one value starting at token `i`; returns the index after it.
    fn value(&mut self, i: usize, path: String, depth: usize) -> usize {
        match self.tok(i) {
            Some(Tok::Atom) => {
                if self.tok(i + 1) == Some(Tok::Open(b'(')) {
                    // A named struct or an enum variant: `World(...)`, `Some(1.0)`.
                    let start = self.span(i).start;
                    self.group(i + 1, path, start, depth)
                } else {
                    self.out.spans.insert(path, self.span(i));
                    i + 1
                }
            }
            Some(Tok::Open(_)) => {
                let start = self.span(i).start;
                self.group(i, path, start, depth)
            }
            Some(_) => i + 1,
            None => i,
        }
    }

    /// Scans a bracketed group whose opening token is at `i`.
    fn group(&mut self, i: usize, path: String, start: usize, depth: usize) -> usize {
        let is_struct = self.tok(i) == Some(Tok::Open(b'('))
            && self.tok(i + 1) == Some(Tok::Atom)
            && self.tok(i + 2) == Some(Tok::Colon);
        let mut j = i + 1;
        let mut index = 0usize;
        let end = loop {
            match self.tok(j) {
                None => break self.text.len(),
                Some(Tok::Close) => break self.span(j).end,
                Some(Tok::Comma | Tok::Colon) => j += 1,
                Some(_) if depth >= MAX_DEPTH => j += 1,
                Some(_) => {
                    let child = if is_struct
                        && self.tok(j) == Some(Tok::Atom)
                        && self.tok(j + 1) == Some(Tok::Colon)
                    {
                        let key = self.text.get(self.span(j)).unwrap_or("").to_string();
                        j += 2;
                        join(&path, &key)
                    } else {
                        let child = format!("{path}[{index}]");
                        index += 1;
                        child
                    };
                    let next = self.value(j, child, depth + 1);
                    j = next.max(j + 1);
                }
            }
        };
        self.out.spans.insert(path, start..end);
        j + 1
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_values() {
        let text = "// c\n(\n size: (20.0, 3.0),\n bot: (position: (2.0, 3.0), radius: 0.25),\n bars: [(name: \"a\", length: 2.0), (name: \"b\")],\n)";
        let loc = Locations::scan(text);
        let at = |p: &str| &text[loc.find(p).unwrap()];
        assert_eq!(at("size[1]"), "3.0");
        assert_eq!(at("bot.radius"), "0.25");
        assert_eq!(at("bot.position"), "(2.0, 3.0)");
        assert_eq!(at("bars[1].name"), "\"b\"");
        assert_eq!(at("bars[1].length"), "(name: \"b\")");
        assert!(at("tolerances").starts_with('('));
    }

    #[test]
    fn never_panics_on_junk() {
        for text in [
            "",
            "(",
            ")",
            "(a: [",
            "\"",
            "r#\"",
            "/*",
            "é(ü: ç)",
            "(a:)",
            "((((",
            "a(b(c",
        ] {
            let _ = Locations::scan(text).find("a.b");
        }
    }
}
