//! Finds an element of a netlist file by its path (`blocks`, 3, `enable`),
//! to locate a validation error at the element's line rather than at 1:1.
//!
//! RON and JSON nest the same way for this purpose: brackets `( [ {` open a
//! level, elements are separated by commas, and a struct's fields are
//! `name: value` (JSON quotes the name). A small scan that skips strings and
//! comments and counts depth is enough; no full parse is needed, because the
//! file has already been parsed successfully when validation runs.

/// One step of a path into a netlist file: a field, or an element of a list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    Field(&'static str),
    Index(usize),
}

/// The 1-based line and column (in characters) of the element at `path`, or
/// `None` if the text does not have that shape.
pub fn line_col(text: &str, path: &[Step]) -> Option<(usize, usize)> {
    // Elements start at ASCII bytes in any text that parsed; in any other
    // text, step back to a character boundary rather than slice inside one.
    let at = text.floor_char_boundary(offset(text, path)?);
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    Some((line, text[line_start..at].chars().count() + 1))
}

/// The byte offset of the value at `path`.
fn offset(text: &str, path: &[Step]) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut at = skip_trivia(bytes, 0);
    for step in path {
        let open = container(bytes, at)?;
        let elements = elements(bytes, open);
        at = match *step {
            Step::Field(name) => elements.iter().find(|e| e.key == Some(name))?.value,
            Step::Index(i) => elements.get(i)?.value,
        };
    }
    Some(at)
}

/// One element of a list or struct: its field name, if any, and where its
/// value starts.
struct Element<'a> {
    key: Option<&'a str>,
    value: usize,
}

/// The opening bracket of the container starting at `at`, skipping a RON
/// struct or variant name (`Netlist(`, `Some(`) before it.
fn container(bytes: &[u8], at: usize) -> Option<usize> {
    let mut i = at;
    while i < bytes.len() && is_ident(bytes[i]) {
        i += 1;
    }
    let i = skip_trivia(bytes, i);
    matches!(bytes.get(i), Some(b'(' | b'[' | b'{')).then_some(i)
}

/// The elements of the container opened at `open`.
fn elements(bytes: &[u8], open: usize) -> Vec<Element<'_>> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut i = open + 1;
    // Whether the next token at depth 0 starts an element.
    let mut fresh = true;
    while i < bytes.len() {
        i = skip_trivia(bytes, i);
        let Some(&c) = bytes.get(i) else { break };
        match c {
            b'(' | b'[' | b'{' => {
                if depth == 0 && fresh {
                    out.push(Element {
                        key: None,
                        value: i,
                    });
                    fresh = false;
                }
                depth += 1;
                i += 1;
            }
            b')' | b']' | b'}' => {
                if depth == 0 {
                    break;
                }
                depth -= 1;
                i += 1;
            }
            b',' if depth == 0 => {
                fresh = true;
                i += 1;
            }
            _ => {
                let start = i;
                let (end, name) = token(bytes, i);
                i = end.max(i + 1);
                if depth == 0 && fresh {
                    fresh = false;
                    // `name: value` (`"name": value` in JSON) is a field.
                    let colon = skip_trivia(bytes, i);
                    if let Some(name) = name
                        && bytes.get(colon) == Some(&b':')
                    {
                        i = colon + 1;
                        let value = skip_trivia(bytes, i);
                        out.push(Element {
                            key: Some(name),
                            value,
                        });
                    } else {
                        out.push(Element {
                            key: None,
                            value: start,
                        });
                    }
                }
            }
        }
    }
    out
}

/// The end of the token at `i` (a string, a name, a number or one other
/// character), and its text if it can be a field name.
fn token(bytes: &[u8], i: usize) -> (usize, Option<&str>) {
    let text = |a: usize, b: usize| std::str::from_utf8(&bytes[a..b]).ok();
    match bytes[i] {
        b'"' => {
            let mut j = i + 1;
            while j < bytes.len() && bytes[j] != b'"' {
                j += if bytes[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(bytes.len());
            (end, text(i + 1, j.min(bytes.len())))
        }
        c if is_ident(c) => {
            let mut j = i;
            while j < bytes.len() && is_ident(bytes[j]) {
                j += 1;
            }
            (j, text(i, j))
        }
        _ => (i + 1, None),
    }
}

/// Letters, digits, `_`, and the characters of numbers (`-1.5e-3`).
fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'-' | b'+')
}

/// Skips whitespace and RON comments (`// …` and nested `/* … */`).
fn skip_trivia(bytes: &[u8], mut i: usize) -> usize {
    loop {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        match (bytes.get(i), bytes.get(i + 1)) {
            (Some(b'/'), Some(b'/')) => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            (Some(b'/'), Some(b'*')) => {
                let mut depth = 0usize;
                while i < bytes.len() {
                    if bytes[i..].starts_with(b"/*") {
                        depth += 1;
                        i += 2;
                    } else if bytes[i..].starts_with(b"*/") {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            }
            _ => return i,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Step::*;

    #[test]
    fn finds_elements_in_ron_and_json() {
        let ron = "(\n  // a comment, with (brackets\n  a: \"x, ) y\",\n  nodes: [\n    Const(0.0),\n    Percept(1),\n  ],\n  blocks: [(id: \"s.1\", enable: 3)],\n)";
        assert_eq!(line_col(ron, &[Field("a")]), Some((3, 6)));
        assert_eq!(line_col(ron, &[Field("nodes"), Index(1)]), Some((6, 5)));
        assert_eq!(
            line_col(ron, &[Field("blocks"), Index(0), Field("enable")]),
            Some((8, 32))
        );
        assert_eq!(line_col(ron, &[Field("nodes"), Index(2)]), None);
        let json = "{\n \"nodes\": [\n  {\"Const\": 0.0},\n  {\"Percept\": 1}\n ]\n}";
        assert_eq!(line_col(json, &[Field("nodes"), Index(1)]), Some((4, 3)));
        assert_eq!(line_col(json, &[Field("nodes"), Index(0)]), Some((3, 3)));
    }

    proptest::proptest! {
        /// Locating runs after a successful parse, but must not panic on
        /// any text: it is only a better place to point at.
        #[test]
        fn never_panics(text in "[(\\[{}\\]),:\"/*a-z0-9 \n\\\\é]{0,60}", i in 0usize..4) {
            let _ = line_col(&text, &[Field("a"), Index(i), Field("b")]);
            let _ = line_col(&text, &[Index(i), Index(0)]);
        }
    }
}
