//! Reading one JSON frame of percept values into a netlist's inputs: the
//! input format of `trc eval`, and of any host that drives a netlist.

use serde_json::{Map, Value};
use trc_diagnostics::{Diagnostic, nearest_names};

use trc_ir::{InputKind, NameCodes, Netlist, Table};

/// The longest frame line accepted, in bytes, not counting its newline: a
/// reader holds one line in memory, so without a bound a stream with no
/// newline could exhaust it.
pub const MAX_LINE_BYTES: usize = 16 * 1024 * 1024;

/// The text of one frame line (its newline removed), or E0305 if it is not
/// UTF-8. The error's span is the first invalid byte, as a position in
/// `String::from_utf8_lossy(bytes)` (the text to show with it): the lossy
/// text keeps the valid prefix byte for byte and puts U+FFFD where the
/// invalid bytes were.
pub fn line_text(bytes: &[u8]) -> Result<&str, Box<Diagnostic>> {
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        Box::new(
            Diagnostic::error(match e.error_len() {
                Some(_) => format!(
                    "this frame is not valid UTF-8: invalid byte 0x{:02X}",
                    bytes[at]
                ),
                None => {
                    "this frame is not valid UTF-8: a character cut short at the end of the line"
                        .to_string()
                }
            })
            .with_code("E0305")
            .with_primary(at..at + char::REPLACEMENT_CHARACTER.len_utf8(), "not UTF-8")
            .with_help(
                "frames are JSON, which is UTF-8 text; check the encoding of what writes them",
            ),
        )
    })
}

/// E0306 for a line longer than [`MAX_LINE_BYTES`]. `shown` is the part of
/// the line to show (its start); the span covers all of it.
pub fn line_too_long(shown: &str) -> Box<Diagnostic> {
    Box::new(
        Diagnostic::error(format!(
            "this frame line is longer than the limit of {} MiB",
            MAX_LINE_BYTES >> 20
        ))
        .with_code("E0306")
        .with_primary(0..shown.len(), "this line has no newline within the limit")
        .with_help("write one frame per line; a frame is a small JSON object of percept values"),
    )
}

/// Fills `values` (one per netlist input) from one frame line: a JSON
/// object whose keys are percept keys. Truth values are numbers in [0, 1] or
/// booleans; numbers must be finite; keys the netlist does not read are
/// ignored. The error is located in `text`.
///
/// Returns the frame's `"time"` (seconds, CONTRACT-2 §5), if it gives one:
/// a finite number, not a percept.
pub fn read_frame(
    netlist: &Netlist,
    text: &str,
    values: &mut [f64],
) -> Result<Option<f64>, Box<Diagnostic>> {
    read_frame_with(netlist, text, values, &mut NameCodes::default())
}

/// [`read_frame`], with the codes of `name` fields' texts (CONTRACT-2 §6)
/// kept in `names` across the frames of one run, so that a text has the
/// same code on every tick.
pub fn read_frame_with(
    netlist: &Netlist,
    text: &str,
    values: &mut [f64],
    names: &mut NameCodes,
) -> Result<Option<f64>, Box<Diagnostic>> {
    let frame: Map<String, Value> = match serde_json::from_str::<Value>(text) {
        Ok(Value::Object(map)) => map,
        Ok(_) => {
            return Err(Box::new(
                Diagnostic::error("a frame must be a JSON object")
                    .with_code("E0301")
                    .with_primary(0..text.len(), "not an object")
                    .with_help(
                        r#"write one object per line: {"facing_bar": 0.25, "bar_distance": 3.1}"#,
                    ),
            ));
        }
        Err(e) => {
            // serde_json counts columns in bytes; keep the span on characters.
            let at = text.floor_char_boundary(e.column().max(1) - 1);
            let end = text[at..].chars().next().map_or(at, |c| at + c.len_utf8());
            return Err(Box::new(
                Diagnostic::error(format!("this frame is not valid JSON: {e}"))
                    .with_code("E0302")
                    .with_primary(at..end, "here")
                    .with_help(
                        "each line must be one JSON object; NaN and infinities are not JSON",
                    ),
            ));
        }
    };
    // Keys with arguments are also matched in canonical form, so that a
    // frame may write `near(a, 2.0)` for the netlist's `near(a,2)`; the
    // canonical table is built only when an exact lookup misses.
    let mut canonical: Option<Vec<(String, &Value)>> = None;
    // A table's slots are read from its rows, below, not by key.
    let mut in_table = vec![
        false;
        if netlist.has_tables() {
            values.len()
        } else {
            0
        }
    ];
    for t in &netlist.tables.tables {
        for &i in t.present.iter().chain(&t.values) {
            in_table[i as usize] = true;
        }
    }
    for (k, (input, slot)) in netlist.inputs.iter().zip(values.iter_mut()).enumerate() {
        if in_table.get(k).copied().unwrap_or(false) {
            continue;
        }
        let found = frame.get(&input.key).or_else(|| {
            canonical
                .get_or_insert_with(|| {
                    frame
                        .iter()
                        .filter(|(k, _)| k.contains('('))
                        .map(|(k, v)| (canonical_key(k), v))
                        .collect()
                })
                .iter()
                .find(|(k, _)| *k == input.key)
                .map(|(_, v)| *v)
        });
        let Some(value) = found else {
            let missing = Diagnostic::error(format!(
                "percept `{}` is missing from this frame",
                input.key
            ))
            .with_code("E0303");
            // A key the program does not read, close to the missing one, is
            // most likely it misspelt: point at it.
            let unread = trc_ir::rows::unread_keys(netlist, frame.keys().map(String::as_str));
            if let Some(typo) = nearest_names(&input.key, unread).first() {
                let quoted = serde_json::to_string(typo).unwrap_or_default();
                let span = text
                    .find(&quoted)
                    .map_or(0..text.len(), |at| at..at + quoted.len());
                return Err(Box::new(
                    missing
                        .with_primary(span, "the program reads no percept of this name")
                        .with_help(format!("did you mean `{}`?", input.key)),
                ));
            }
            return Err(Box::new(
                missing
                    .with_primary(0..text.len(), "in this frame")
                    .with_help(format!(
                        "every frame must give every percept the program reads; add \"{}\": {}",
                        input.key,
                        match input.kind {
                            InputKind::Truth => "a truth value in [0, 1]",
                            InputKind::Number => "a number",
                        }
                    )),
            ));
        };
        let v = match (value, input.kind) {
            (Value::Bool(b), InputKind::Truth) => f64::from(u8::from(*b)),
            (Value::Number(n), _) => n.as_f64().unwrap_or(f64::NAN),
            _ => f64::NAN,
        };
        let problem = match input.kind {
            _ if !v.is_finite() && !matches!(value, Value::Number(_)) => Some(match input.kind {
                InputKind::Truth => "must be a number in [0, 1] or a boolean",
                InputKind::Number => "must be a number",
            }),
            _ if !v.is_finite() => Some("must be finite"),
            InputKind::Truth if !(0.0..=1.0).contains(&v) => {
                Some("is a truth value and must lie in [0, 1]")
            }
            _ => None,
        };
        if let Some(problem) = problem {
            return Err(Box::new(
                Diagnostic::error(format!("percept `{}` {problem}, found {value}", input.key))
                    .with_code("E0304")
                    .with_primary(
                        find_key(text, &input.key).unwrap_or(0..text.len()),
                        "this value",
                    )
                    .with_help(match input.kind {
                        InputKind::Truth => "truth values are numbers from 0 to 1, or true/false",
                        InputKind::Number => "numeric percepts are finite numbers",
                    }),
            ));
        }
        *slot = v;
    }
    for table in &netlist.tables.tables {
        read_table(netlist, table, &frame, text, values, names)?;
    }
    let time = match frame.get("time") {
        None => None,
        Some(Value::Number(n)) if n.as_f64().is_some_and(f64::is_finite) => n.as_f64(),
        Some(other) => {
            return Err(Box::new(
                Diagnostic::error(format!("`time` must be a finite number, found {other}"))
                    .with_code("E0307")
                    .with_primary(
                        find_key(text, "time").unwrap_or(0..text.len()),
                        "this value",
                    )
                    .with_help("`time` is the frame's time in seconds, e.g. \"time\": 0.5"),
            ));
        }
    };
    Ok(time)
}

/// Fills a table's slots from its rows (CONTRACT-2 §6), with the reader
/// every host shares ([`trc_ir::rows::read_rows`]), its error located at the
/// table's key (the whole frame when it is missing).
fn read_table(
    netlist: &Netlist,
    table: &Table,
    frame: &Map<String, Value>,
    text: &str,
    values: &mut [f64],
    names: &mut NameCodes,
) -> Result<(), Box<Diagnostic>> {
    trc_ir::rows::read_rows(
        table,
        &netlist.tables,
        frame.get(&table.name),
        values,
        names,
    )
    .map_err(|e| {
        let span = if e.is_missing() {
            0..text.len()
        } else {
            find_key(text, &table.name).unwrap_or(0..text.len())
        };
        Box::new(
            Diagnostic::error(e.message)
                .with_code(e.code)
                .with_primary(span, e.label)
                .with_help(e.help),
        )
    })
}

/// A percept key as the netlist writes it: no spaces, and numbers in the
/// shortest form that reads back (`near(a, 2.0)` -> `near(a,2)`).
pub fn canonical_key(k: &str) -> String {
    let Some(open) = k.find('(') else {
        return k.trim().to_string();
    };
    let name = k[..open].trim();
    let inner = k[open + 1..].trim_end().trim_end_matches(')');
    let args: Vec<String> = inner
        .split(',')
        .map(|a| {
            let a = a.trim();
            match a.parse::<f64>() {
                Ok(v)
                    if v.is_finite() && a.starts_with(|c: char| c == '-' || c.is_ascii_digit()) =>
                {
                    format!("{v}")
                }
                _ => a.to_string(),
            }
        })
        .collect();
    format!("{name}({})", args.join(","))
}

/// The span of `"key"` in a frame's text, for pointing at a bad value.
pub fn find_key(text: &str, key: &str) -> Option<std::ops::Range<usize>> {
    let quoted = format!("\"{key}\"");
    text.find(&quoted).map(|i| i..i + quoted.len())
}

#[cfg(test)]
mod tests {
    use super::canonical_key;

    #[test]
    fn keys_with_arguments_are_canonical() {
        assert_eq!(canonical_key("near(a, 2.0)"), "near(a,2)");
        assert_eq!(canonical_key("near( a ,2)"), "near(a,2)");
        assert_eq!(canonical_key("near(a,0.50)"), "near(a,0.5)");
        assert_eq!(canonical_key("facing_bar(b)"), "facing_bar(b)");
        assert_eq!(canonical_key("is_grabbing"), "is_grabbing");
        assert_eq!(canonical_key("f(-1.0,x2)"), "f(-1,x2)");
    }
}
