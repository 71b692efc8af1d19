//! A table's rows as a host gives them (CONTRACT-2 §6), read into its
//! slots: a JSON array of at most `max` rows, each an array in field order
//! or an object keyed by field name. One reader for every host that takes
//! rows as data (`trc eval`'s frames, the Python module's steps), so that
//! they accept the same rows, code them alike and refuse the same ones
//! with the same words; each host locates the error in its own input.

use serde_json::Value;

use crate::{Cell, FieldKind, NameCodes, Table, Tables};

/// Why a table's rows do not fit it: a frame error's code, message and
/// help, and what its label says where the host points.
#[derive(Debug, Clone, PartialEq)]
pub struct RowsError {
    /// E0303 (missing), E0309 (not an array), E0310 (too many rows), E0311
    /// (a row of the wrong shape) or E0312 (a field of the wrong type).
    pub code: &'static str,
    pub message: String,
    pub help: String,
    /// The label of the host's span: the whole frame for a missing table
    /// (`"in this frame"`), else the table's value.
    pub label: &'static str,
}

impl RowsError {
    /// Whether the error is about the whole frame (the table is missing)
    /// rather than the table's value.
    pub fn is_missing(&self) -> bool {
        self.code == "E0303"
    }
}

/// The keys of a host's frame (or step) that the netlist reads nowhere:
/// neither an input, nor a table, nor `"time"`. A host names the one
/// nearest a missing percept, since a misspelt key is the usual reason one
/// is missing (`is_grabing` for `is_grabbing`).
pub fn unread_keys<'k>(
    netlist: &crate::Netlist,
    keys: impl IntoIterator<Item = &'k str>,
) -> Vec<&'k str> {
    keys.into_iter()
        .filter(|&k| {
            k != "time"
                && !netlist.inputs.iter().any(|i| i.key == k)
                && !netlist.tables.tables.iter().any(|t| t.name == k)
        })
        .collect()
}

/// Fills `table`'s slots of `values` (one per netlist input) from `rows`,
/// the frame's value for the table (`None` when the frame lacks it); slots
/// past the last row hold no row (presence 0, fields 0). `name` fields'
/// texts are coded with `names`, kept across a run's frames.
pub fn read_rows(
    table: &Table,
    tables: &Tables,
    rows: Option<&Value>,
    values: &mut [f64],
    names: &mut NameCodes,
) -> Result<(), RowsError> {
    let fields: Vec<&str> = table.fields.iter().map(|f| f.name.as_str()).collect();
    let shape = format!("[{}]", fields.join(", "));
    let error = |code, message, help, label| RowsError {
        code,
        message,
        help,
        label,
    };
    let rows = match rows {
        Some(Value::Array(rows)) => rows,
        None => {
            return Err(error(
                "E0303",
                format!("table `{}` is missing from this frame", table.name),
                format!(
                    "every frame must give every table the program reads, as an array of rows \
                     {shape}; \"{}\": [] when it has none",
                    table.name
                ),
                "in this frame",
            ));
        }
        Some(other) => {
            return Err(error(
                "E0309",
                format!(
                    "table `{}` must be an array of rows, found {}",
                    table.name,
                    short_json(other)
                ),
                format!(
                    "write \"{}\": [{shape}, ...], or rows as objects keyed by field",
                    table.name
                ),
                "this value",
            ));
        }
    };
    if rows.len() > table.max as usize {
        return Err(error(
            "E0310",
            format!(
                "table `{}` has {} rows, more than its max of {}",
                table.name,
                rows.len(),
                table.max
            ),
            format!(
                "send at most {} row{} (the nearest first, say), or declare a larger `max`",
                table.max,
                if table.max == 1 { "" } else { "s" }
            ),
            "too many rows",
        ));
    }
    let n = table.fields.len();
    for slot in 0..table.max as usize {
        let Some(row) = rows.get(slot) else {
            table.clear_slot(slot, values);
            continue;
        };
        let wrong_shape = |why: String| {
            error(
                "E0311",
                format!("row {slot} of table `{}` {why}", table.name),
                format!(
                    "a row is {shape} or {{{}}}",
                    fields
                        .iter()
                        .map(|f| format!("\"{f}\": ..."))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                "in this table",
            )
        };
        let cells: Vec<&Value> = match row {
            Value::Array(cells) if cells.len() == n => cells.iter().collect(),
            Value::Array(cells) => {
                return Err(wrong_shape(format!(
                    "has {} values, but the table has {n} field{}",
                    cells.len(),
                    if n == 1 { "" } else { "s" }
                )));
            }
            Value::Object(map) => {
                if let Some(extra) = map.keys().find(|k| !fields.contains(&k.as_str())) {
                    return Err(wrong_shape(format!("has no field `{}`", short(extra))));
                }
                let mut cells = Vec::with_capacity(n);
                for f in &fields {
                    match map.get(*f) {
                        Some(v) => cells.push(v),
                        None => return Err(wrong_shape(format!("lacks field `{f}`"))),
                    }
                }
                cells
            }
            other => {
                return Err(wrong_shape(format!(
                    "is {}, not an array or an object",
                    short_json(other)
                )));
            }
        };
        for (f, (field, cell)) in table.fields.iter().zip(cells).enumerate() {
            let v = match cell {
                Value::Number(x) => x.as_f64().map(Cell::Number),
                Value::String(s) => Some(Cell::Text(s)),
                _ => None,
            }
            .and_then(|c| field.code(c, tables, names));
            let Some(v) = v else {
                return Err(wrong_cell(table, slot, f, &short_json(cell)));
            };
            values[table.field_input(slot, f)] = v;
        }
        values[table.present[slot] as usize] = 1.0;
    }
    Ok(())
}

/// E0312: field `f` of row `slot` holds what `found` shows, which the
/// field does not take. Public for a host whose cells can hold what JSON
/// cannot say (Python's NaN), so that it refuses them in the same words.
pub fn wrong_cell(table: &Table, slot: usize, f: usize, found: &str) -> RowsError {
    let field = &table.fields[f];
    let want = match &field.kind {
        FieldKind::Number => "a finite number".to_string(),
        FieldKind::Name => "a string".to_string(),
        FieldKind::Enum(names) => {
            let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
            format!("one of {}", quoted.join(", "))
        }
    };
    RowsError {
        code: "E0312",
        message: format!(
            "field `{}` of row {slot} of table `{}` must be {want}, found {found}",
            field.name, table.name
        ),
        help: format!("give `{}` {want}", field.name),
        label: "in this table",
    }
}

/// A JSON value as an error shows it, cut to a readable length.
fn short_json(v: &Value) -> String {
    short(&v.to_string())
}

fn short(s: &str) -> String {
    const MAX: usize = 40;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        let cut: String = s.chars().take(MAX).collect();
        format!("{cut}…")
    }
}
