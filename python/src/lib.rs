//! The `trc` Python module's native half, `trc._trc` (CONTRACT-2 §9).
//!
//! `compile`/`compile_source` give a [`Program`]: a netlist and the options
//! it is evaluated with. A program makes [`Controller`]s, each an engine
//! (`trc_eval::engine`, so the JIT where it takes the netlist) and its own
//! [`State`]. Errors become Python exceptions whose text is the CLI's
//! rendering of the same diagnostic (`trc-report`), so a message reads the
//! same in a terminal and in a traceback.
//!
//! Nothing here may panic on what Python passes in: every input is checked
//! before it reaches an engine, which assumes validated inputs. PyO3 turns
//! a panic that still happens into a Python exception rather than an abort.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyMapping, PyString};
use serde_json::Value;
use trc_diagnostics::{Diagnostic, offset_of};
use trc_eval::{Blend, Engine, EvalOptions, Mode, State, TNorm};
use trc_ir::{FieldKind, Input, InputKind, NameCodes, Netlist, Table};

create_exception!(trc, TrcError, PyException, "Base class of trc's errors.");
create_exception!(
    trc,
    CompileError,
    TrcError,
    "A program that does not compile; the message is the CLI's, located in the source."
);
create_exception!(
    trc,
    CompileWarning,
    pyo3::exceptions::PyUserWarning,
    "What `trc compile` warns of (unused items, dead rules, a crisp cut to a point), located."
);
create_exception!(
    trc,
    InputError,
    TrcError,
    "Percept values a step cannot take: missing, out of range or not finite."
);

/// Seconds between steps when `step` is given no `time`: `trc eval`'s
/// frame spacing, so a program sees the same clock in both.
const DEFAULT_DT: f64 = 0.1;

/// The diagnostics' text as the CLI prints it to a pipe (no colour).
fn rendered(name: &str, text: &str, diagnostics: &[Diagnostic]) -> String {
    let source = trc_report::Source::at_line(name, text, 1);
    trc_report::render_to_string(&source, diagnostics)
        .trim_end()
        .to_string()
}

fn compile_error(name: &str, text: &str, diagnostics: &[Diagnostic]) -> PyErr {
    CompileError::new_err(rendered(name, text, diagnostics))
}

/// E0303 for `input`, missing from a step's `percepts`: as `trc eval`
/// says it, naming the key given that is most likely it misspelt.
fn missing_percept(netlist: &Netlist, percepts: &Bound<'_, PyAny>, input: &Input) -> PyErr {
    let missing = Diagnostic::error(format!("percept `{}` is missing from this step", input.key))
        .with_code("E0303");
    let given: Vec<String> = percepts
        .call_method0("keys")
        .and_then(|keys| keys.try_iter()?.map(|k| k?.extract::<String>()).collect())
        .unwrap_or_default();
    let unread = trc_ir::rows::unread_keys(netlist, given.iter().map(String::as_str));
    if let Some(typo) = trc_diagnostics::nearest_names(&input.key, unread).first() {
        return input_error(missing.with_help(format!(
            "this step gives `{typo}`, which the program does not read: did you mean `{}`?",
            input.key
        )));
    }
    let wanted = match input.kind {
        InputKind::Truth => "a truth value in [0, 1]",
        InputKind::Number => "a number",
    };
    input_error(missing.with_help(format!(
        "every step must give every percept the program reads (`inputs`); add \"{}\": {wanted}",
        input.key
    )))
}

/// An input error, rendered like the CLI's frame errors but with no source
/// to point into (a step's values are not text).
fn input_error(d: Diagnostic) -> PyErr {
    InputError::new_err(rendered("<step>", "", &[d]))
}

/// The names each option takes, one table for `compile`'s keywords and for
/// the gym header's values ([`check_option`]).
const MODES: [(&str, Mode); 2] = [("crisp", Mode::Crisp), ("fuzzy", Mode::Fuzzy)];
const TNORMS: [(&str, TNorm); 3] = [
    ("min", TNorm::Min),
    ("product", TNorm::Product),
    ("lukasiewicz", TNorm::Lukasiewicz),
];
const BLENDS: [(&str, Blend); 3] = [
    ("sum", Blend::Sum),
    ("average", Blend::Average),
    ("max", Blend::Max),
];

/// `given`'s entry of `table`, else a `ValueError` listing the names, with
/// the nearest as the CLI suggests names.
fn choose<T: Copy>(what: &str, given: &str, table: &[(&str, T)]) -> PyResult<T> {
    if let Some(&(_, v)) = table.iter().find(|(name, _)| *name == given) {
        return Ok(v);
    }
    let names: Vec<&str> = table.iter().map(|(name, _)| *name).collect();
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    let near = match trc_diagnostics::nearest_names(given, names.iter().copied()).first() {
        Some(n) => format!("; did you mean `{n}`?"),
        None => String::new(),
    };
    Err(PyValueError::new_err(format!(
        "unknown {what} `{given}`: expected one of {}{near}",
        quoted.join(", ")
    )))
}

fn check_cut(cut: f64) -> PyResult<f64> {
    // The CLI's `--cut` range: 0 would make every truth value true.
    if !(cut > 0.0 && cut <= 1.0) {
        return Err(PyValueError::new_err(format!(
            "cut must lie in (0, 1], not {cut}"
        )));
    }
    Ok(cut)
}

/// Whether `value` (text, as a program's `// gym.KEY:` header gives it) is
/// one `compile` takes for option `key`: `None`, or the `ValueError`
/// `compile` would raise. For `trc.gym`, which locates it in the header.
#[pyfunction(name = "_check_option")]
fn check_option(key: &str, value: &str) -> PyResult<()> {
    match key {
        "mode" => choose("mode", value, &MODES).map(drop),
        "tnorm" => choose("T-norm", value, &TNORMS).map(drop),
        "blend" => choose("blend", value, &BLENDS).map(drop),
        "cut" => match value.parse::<f64>() {
            Ok(cut) => check_cut(cut).map(drop),
            Err(_) => Err(PyValueError::new_err(format!(
                "cut must be a number in (0, 1], not `{value}`"
            ))),
        },
        other => Err(PyValueError::new_err(format!("unknown option `{other}`"))),
    }
}

/// Up to three of `known` nearest `name`, best first, as the CLI's "did you
/// mean" hints rank them ([`trc_diagnostics::nearest_names`]).
#[pyfunction(name = "_nearest_names")]
fn nearest_names(name: &str, known: Vec<String>) -> Vec<String> {
    trc_diagnostics::nearest_names(name, known.iter().map(String::as_str))
        .into_iter()
        .map(String::from)
        .collect()
}

fn parse_options(mode: &str, tnorm: &str, blend: &str, cut: f64) -> PyResult<EvalOptions> {
    let mode = choose("mode", mode, &MODES)?;
    let tnorm = choose("T-norm", tnorm, &TNORMS)?;
    let blend = choose("blend", blend, &BLENDS)?;
    let cut = check_cut(cut)?;
    Ok(EvalOptions {
        mode,
        tnorm,
        blend,
        cut,
    })
}

/// Compiles `text` (`.tr` source, or a netlist written by `trc compile`
/// when `netlist` is true), as the CLI's `program::load_and_warn` does:
/// `trc check`'s compile-time warnings for a run with `options` become
/// Python warnings ([`CompileWarning`]), the CLI's text as their message.
fn load(
    py: Python<'_>,
    name: &str,
    text: &str,
    netlist: bool,
    entry: Option<&str>,
    options: EvalOptions,
) -> PyResult<Netlist> {
    if netlist {
        let parsed = Netlist::from_text(text).map_err(|e| {
            let at = offset_of(text, e.line.max(1), e.column.max(1));
            let d = Diagnostic::error(format!("not a valid netlist: {}", e.message))
                .with_code("E0007")
                .with_primary(at..at, "here")
                .with_help("netlists are written by `trc compile`; recompile the `.tr` program");
            compile_error(name, text, &[d])
        })?;
        if let Some(entry) = entry
            && entry != parsed.entry
        {
            return Err(CompileError::new_err(format!(
                "error: `{name}` is a netlist compiled for entry `{}`, not `{entry}`",
                parsed.entry
            )));
        }
        return Ok(parsed);
    }
    let file = trc_syntax::parse(text).map_err(|d| compile_error(name, text, &[d]))?;
    let program =
        trc_lower::resolve::resolve(&file, entry).map_err(|d| compile_error(name, text, &d))?;
    let netlist =
        trc_lower::lower::lower(&program, text).map_err(|d| compile_error(name, text, &d))?;
    let warnings =
        trc_check::policy::compile_warnings(&program, &netlist, options.mode, options.cut);
    if !warnings.is_empty() {
        // A C string: drop any NUL the source could carry into the message.
        let message = rendered(name, text, &warnings).replace('\0', "");
        let message = std::ffi::CString::new(message).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<CompileWarning>(), &message, 1)?;
    }
    Ok(netlist)
}

/// Reads a program file as UTF-8, with the CLI's messages.
fn read_text(path: &Path) -> PyResult<String> {
    let shown = path.display();
    let bytes = std::fs::read(path).map_err(|e| {
        let message = format!("cannot read `{shown}`: {e}");
        match e.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
            _ => PyOSError::new_err(message),
        }
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
        let d = Diagnostic::error("the file is not valid UTF-8")
            .with_code("E0006")
            .with_primary(offset..offset + 1, "invalid byte here")
            .with_help("save the file as UTF-8");
        compile_error(&shown.to_string(), &text, &[d])
    })
}

/// A compiled program: what every controller of it shares.
#[pyclass(frozen, module = "trc")]
struct Program {
    netlist: Arc<Netlist>,
    options: EvalOptions,
    /// The printed id of each block, in block order (`trc eval`'s `active` keys).
    block_ids: Arc<[String]>,
    /// Per input, the table whose slot it is (CONTRACT-2 §6), which `step`
    /// may fill from the table's rows rather than by key; `None` for a
    /// percept.
    table_of: Arc<[Option<u32>]>,
}

impl Program {
    fn new(netlist: Netlist, options: EvalOptions) -> Program {
        let block_ids = netlist
            .blocks
            .iter()
            .map(|b| netlist.block_id(b).to_string())
            .collect();
        let mut table_of = vec![None; netlist.inputs.len()];
        for (t, table) in netlist.tables.tables.iter().enumerate() {
            for &i in table.present.iter().chain(&table.values) {
                table_of[i as usize] = Some(t as u32);
            }
        }
        Program {
            netlist: Arc::new(netlist),
            options,
            block_ids,
            table_of: table_of.into(),
        }
    }
}

/// A table's value in a step, as the JSON a `trc eval` frame would give
/// for it, for the rows reader every host shares
/// ([`trc_ir::rows::read_rows`]): lists, tuples and other iterables are
/// arrays, mappings objects, `str` strings, numbers numbers (`bool`s too,
/// which no field takes), `None` null. What JSON cannot say is refused
/// here in the reader's words (E0309, E0311, E0312): a NaN or infinite
/// cell, a cell that is itself a list or a dict, an object of another kind
/// (each used to become its text, which a `name` field took).
fn table_json(value: &Bound<'_, PyAny>, table: &Table) -> PyResult<Value> {
    to_json(value, table, At::Table)
}

/// Where [`to_json`] is in a table's value.
#[derive(Clone, Copy)]
enum At {
    Table,
    Row(usize),
    /// Row, and the field the cell is for if the row has one there.
    Cell(usize, Option<usize>),
}

fn rows_error(e: trc_ir::rows::RowsError) -> PyErr {
    input_error(
        Diagnostic::error(e.message)
            .with_code(e.code)
            .with_help(e.help),
    )
}

fn to_json(value: &Bound<'_, PyAny>, table: &Table, at: At) -> PyResult<Value> {
    if value.is_none() {
        return Ok(Value::Null);
    }
    if value.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(value.extract()?));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(x) = value.extract::<f64>() {
        return match (serde_json::Number::from_f64(x), at) {
            (Some(n), _) => Ok(Value::Number(n)),
            (None, At::Cell(row, Some(f))) => Err(rows_error(trc_ir::rows::wrong_cell(
                table,
                row,
                f,
                &x.to_string(),
            ))),
            // A row or a table that is a NaN, or a cell where the row has
            // no field: null, which the reader refuses in its own words.
            (None, _) => Ok(Value::Null),
        };
    }
    let kind = || {
        value
            .get_type()
            .name()
            .map_or_else(|_| "this".into(), |n| n.to_string())
    };
    let refused = |code: &'static str, message: String| {
        input_error(
            Diagnostic::error(message)
                .with_code(code)
                .with_help("a table is a list of rows, each a list of cells or a dict"),
        )
    };
    if let At::Cell(row, f) = at {
        return Err(match f {
            Some(f) => rows_error(trc_ir::rows::wrong_cell(
                table,
                row,
                f,
                &format!("a {}", kind()),
            )),
            None => refused(
                "E0311",
                format!(
                    "row {row} of table `{}` has a {} where no field is",
                    table.name,
                    kind()
                ),
            ),
        });
    }
    if let Ok(map) = value.cast::<PyMapping>() {
        let mut out = serde_json::Map::new();
        for item in map.items()?.iter() {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
            let key = match k.cast::<PyString>() {
                Ok(s) => s.to_str()?.to_string(),
                Err(_) => k.str()?.to_string(),
            };
            let inner = match at {
                At::Row(row) => At::Cell(row, table.fields.iter().position(|f| f.name == key)),
                _ => At::Row(0),
            };
            out.insert(key, to_json(&v, table, inner)?);
        }
        return Ok(Value::Object(out));
    }
    if let Ok(items) = value.try_iter() {
        // One more than fits is enough for the reader to refuse too many
        // (E0310, E0311), and an endless iterable cannot hang the step.
        let fits = match at {
            At::Table => table.max as usize,
            _ => table.fields.len(),
        };
        let mut out = Vec::new();
        for (j, item) in items.take(fits + 1).enumerate() {
            let inner = match at {
                At::Table => At::Row(j),
                At::Row(row) => At::Cell(row, (j < table.fields.len()).then_some(j)),
                At::Cell(..) => unreachable!("a cell returned above"),
            };
            out.push(to_json(&item?, table, inner)?);
        }
        return Ok(Value::Array(out));
    }
    Err(match at {
        At::Table => refused(
            "E0309",
            format!(
                "table `{}` must be a list of rows, not a {}",
                table.name,
                kind()
            ),
        ),
        _ => refused(
            "E0311",
            format!(
                "a row of table `{}` must be a list or a dict, not a {}",
                table.name,
                kind()
            ),
        ),
    })
}

#[pymethods]
impl Program {
    /// The percept keys the program reads, in `step_array`'s order. A
    /// table's slots are inputs too: per slot `k`, `NAME[k]` (1 when the
    /// slot holds a row) and `NAME[k].FIELD` (the field's number: an
    /// enumerated value's index, a `name` field's code).
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.netlist.inputs.iter().map(|i| i.key.clone()).collect()
    }

    /// The tables the program reads (CONTRACT-2 §6), in the order it first
    /// reads them (that of their slots in `inputs`):
    /// each `{"name", "max", "fields"}`, a field `{"name", "kind"}` with
    /// kind `"number"`, `"name"` or `"enum"` (and then its `"values"`).
    #[getter]
    fn tables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for t in &self.netlist.tables.tables {
            let fields = PyList::empty(py);
            for f in &t.fields {
                let field = PyDict::new(py);
                field.set_item("name", f.name.as_str())?;
                match &f.kind {
                    FieldKind::Number => field.set_item("kind", "number")?,
                    FieldKind::Name => field.set_item("kind", "name")?,
                    FieldKind::Enum(values) => {
                        field.set_item("kind", "enum")?;
                        field.set_item("values", values.clone())?;
                    }
                }
                fields.append(field)?;
            }
            let table = PyDict::new(py);
            table.set_item("name", t.name.as_str())?;
            table.set_item("max", t.max)?;
            table.set_item("fields", fields)?;
            out.append(table)?;
        }
        Ok(out)
    }

    /// Which inputs are truth values (in [0, 1]) rather than numbers, in
    /// `inputs` order.
    #[getter]
    fn truth_inputs(&self) -> Vec<bool> {
        self.netlist
            .inputs
            .iter()
            .map(|i| i.kind == InputKind::Truth)
            .collect()
    }

    /// The command channels, in the order `step_array` returns them.
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.netlist
            .channels
            .iter()
            .map(|c| c.key.clone())
            .collect()
    }

    /// The entry sequence's name.
    #[getter]
    fn entry(&self) -> String {
        self.netlist.entry.clone()
    }

    #[getter]
    fn mode(&self) -> &'static str {
        match self.options.mode {
            Mode::Crisp => "crisp",
            Mode::Fuzzy => "fuzzy",
        }
    }

    /// A controller with fresh state (memory, registers, timers).
    fn controller(&self) -> Controller {
        let live = Live::new(Arc::clone(&self.netlist), |n| {
            trc_eval::engine(n, self.options)
        });
        let inputs = vec![0.0; self.netlist.inputs.len()];
        Controller {
            inner: Mutex::new(Inner {
                state: State::new(&self.netlist),
                live,
                inputs,
                ticks: 0,
                names: NameCodes::default(),
            }),
            block_ids: Arc::clone(&self.block_ids),
            table_of: Arc::clone(&self.table_of),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "<trc.Program {} ({}): {} inputs, {} channels>",
            self.netlist.entry,
            self.mode(),
            self.netlist.inputs.len(),
            self.netlist.channels.len()
        )
    }
}

type BoxedEngine<'n> = Box<dyn Engine<'n> + 'n>;

self_cell::self_cell!(
    /// An engine and the netlist it borrows, owned together so a Python
    /// object can hold them.
    struct Live {
        owner: Arc<Netlist>,
        #[not_covariant]
        dependent: BoxedEngine,
    }
);

struct Inner {
    live: Live,
    state: State,
    /// The input buffer, reused by every step.
    inputs: Vec<f64>,
    /// Steps taken, for the default time.
    ticks: u64,
    /// The codes of the `name` fields' texts seen so far (CONTRACT-2 §6),
    /// as `trc eval` keeps them for a run.
    names: NameCodes,
}

impl Inner {
    fn netlist(&self) -> &Netlist {
        self.live.borrow_owner()
    }

    /// Checks `self.inputs` as `trc eval` checks a frame, then steps.
    fn step(&mut self, time: Option<f64>) -> PyResult<()> {
        let netlist = Arc::clone(self.live.borrow_owner());
        for (input, &v) in netlist.inputs.iter().zip(&self.inputs) {
            let problem = match input.kind {
                _ if !v.is_finite() => Some("must be finite"),
                InputKind::Truth if !(0.0..=1.0).contains(&v) => {
                    Some("is a truth value and must lie in [0, 1]")
                }
                _ => None,
            };
            if let Some(problem) = problem {
                return Err(input_error(
                    Diagnostic::error(format!("percept `{}` {problem}, not {v}", input.key))
                        .with_code("E0304"),
                ));
            }
        }
        let time = time.unwrap_or(self.ticks as f64 * DEFAULT_DT);
        if !time.is_finite() {
            return Err(PyValueError::new_err(format!(
                "time must be finite, not {time}"
            )));
        }
        let Inner {
            live,
            state,
            inputs,
            ticks,
            ..
        } = self;
        live.with_dependent_mut(|_, engine| engine.step(inputs, time, state));
        *ticks += 1;
        Ok(())
    }

    fn commands(&self) -> Vec<f64> {
        self.live
            .with_dependent(|_, engine| engine.commands().to_vec())
    }
}

/// One running controller: an engine and its state.
#[pyclass(frozen, module = "trc")]
struct Controller {
    // A mutex because a Python object may be shared between threads; a
    // step holds it for well under a microsecond.
    inner: Mutex<Inner>,
    block_ids: Arc<[String]>,
    table_of: Arc<[Option<u32>]>,
}

impl Controller {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Inner>> {
        self.inner.lock().map_err(|_| {
            TrcError::new_err("this controller failed in an earlier step; make a new one")
        })
    }
}

#[pymethods]
impl Controller {
    /// One tick on `percepts` (a mapping from every key in `inputs` to a
    /// number; truth values in [0, 1] or booleans; a table as its rows
    /// under its name, or slot by slot under its keys in `inputs`); returns
    /// `{channel: command}`. `time` defaults to 0.1 s per step taken.
    #[pyo3(signature = (percepts, *, time = None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        percepts: &Bound<'py, PyAny>,
        time: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if percepts.cast::<PyMapping>().is_err() && !percepts.hasattr("keys")? {
            let kind = percepts
                .get_type()
                .name()
                .map_or_else(|_| "this".into(), |n| n.to_string());
            return Err(PyTypeError::new_err(format!(
                "step takes a mapping from percept names to values (a dict), not {kind}; \
                 for values in `inputs` order use step_array"
            )));
        }
        let mut inner = self.lock()?;
        let netlist = Arc::clone(inner.live.borrow_owner());
        // Tables given as rows: their slots are filled here, not by key.
        let mut by_rows = vec![false; netlist.tables.tables.len()];
        for (t, table) in netlist.tables.tables.iter().enumerate() {
            let rows = match percepts.get_item(table.name.as_str()) {
                Ok(v) => Some(table_json(&v, table)?),
                Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyError>(py) => None,
                Err(e) => return Err(e),
            };
            // Without its rows, a table may be given slot by slot, as
            // `step_array` reads it; with neither, it is missing.
            if rows.is_none() {
                let first = &netlist.inputs[table.present[0] as usize].key;
                match percepts.get_item(first.as_str()) {
                    Ok(_) => continue,
                    Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyError>(py) => {}
                    Err(e) => return Err(e),
                }
            }
            let Inner { inputs, names, .. } = &mut *inner;
            trc_ir::rows::read_rows(table, &netlist.tables, rows.as_ref(), inputs, names)
                .map_err(rows_error)?;
            by_rows[t] = true;
        }
        let filled = |k: usize| self.table_of[k].is_some_and(|t| by_rows[t as usize]);
        for (k, (input, slot)) in netlist
            .inputs
            .iter()
            .zip(inner.inputs.iter_mut())
            .enumerate()
        {
            if filled(k) {
                continue;
            }
            let value = match percepts.get_item(input.key.as_str()) {
                Ok(v) => v,
                Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyError>(py) => {
                    return Err(missing_percept(&netlist, percepts, input));
                }
                Err(e) => return Err(e),
            };
            *slot = value.extract::<f64>().map_err(|_| {
                input_error(
                    Diagnostic::error(format!(
                        "percept `{}` must be a number, not {}",
                        input.key,
                        value
                            .get_type()
                            .name()
                            .map_or_else(|_| "this".into(), |n| n.to_string())
                    ))
                    .with_code("E0304"),
                )
            })?;
        }
        inner.step(time)?;
        let out = PyDict::new(py);
        let commands = inner.commands();
        for (channel, v) in netlist.channels.iter().zip(commands) {
            out.set_item(channel.key.as_str(), v)?;
        }
        Ok(out)
    }

    /// One tick on a row of values in `inputs` order (any 1-D sequence of
    /// numbers; float64 and float32 arrays are read in place); returns a
    /// float64 array of commands in `channels` order.
    #[pyo3(signature = (row, *, time = None))]
    fn step_array<'py>(
        &self,
        py: Python<'py>,
        row: &Bound<'py, PyAny>,
        time: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut inner = self.lock()?;
        let expected = inner.inputs.len();
        let wrong_length = |n: usize| {
            input_error(
                Diagnostic::error(format!(
                    "this row has {n} values; the program reads {expected} percepts"
                ))
                .with_code("E0303")
                .with_help("give one value per entry of `inputs`, in that order"),
            )
        };
        if let Ok(array) = row.extract::<PyReadonlyArray1<'py, f64>>() {
            if array.len() != expected {
                return Err(wrong_length(array.len()));
            }
            // A strided view has no slice; its elements are copied one by one.
            match array.as_slice() {
                Ok(values) => inner.inputs.copy_from_slice(values),
                Err(_) => {
                    let view = array.as_array();
                    for (slot, v) in inner.inputs.iter_mut().zip(view.iter()) {
                        *slot = *v;
                    }
                }
            }
        } else if let Ok(array) = row.extract::<PyReadonlyArray1<'py, f32>>() {
            // Gymnasium's observations are float32.
            if array.len() != expected {
                return Err(wrong_length(array.len()));
            }
            let view = array.as_array();
            for (slot, v) in inner.inputs.iter_mut().zip(view.iter()) {
                *slot = f64::from(*v);
            }
        } else {
            let values: Vec<f64> = row.extract().map_err(|_| {
                input_error(
                    Diagnostic::error("a row must be a 1-D sequence of numbers")
                        .with_code("E0304")
                        .with_help("pass a numpy array or a list of floats in `inputs` order"),
                )
            })?;
            if values.len() != expected {
                return Err(wrong_length(values.len()));
            }
            inner.inputs.copy_from_slice(&values);
        }
        inner.step(time)?;
        Ok(inner
            .live
            .with_dependent(|_, engine| PyArray1::from_slice(py, engine.commands())))
    }

    /// The activation of every rule with activation > 0 in the last step,
    /// keyed by rule id as `trc eval` prints it (`main.2`, ...); empty
    /// before the first step.
    #[getter]
    fn active<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.lock()?;
        let out = PyDict::new(py);
        if inner.ticks == 0 {
            return Ok(out);
        }
        inner.live.with_dependent(|_, engine| -> PyResult<()> {
            for (b, id) in self.block_ids.iter().enumerate() {
                let a = engine.activation(b as trc_ir::BlockId);
                if a > 0.0 {
                    out.set_item(id.as_str(), a)?;
                }
            }
            Ok(())
        })?;
        Ok(out)
    }

    /// The memory the next step reads (CONTRACT-2 §5), by name: truth
    /// registers as `bool`, numeric ones as `float`; the declared initial
    /// values before the first step; empty when the program declares none.
    #[getter]
    fn memory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.lock()?;
        let out = PyDict::new(py);
        let netlist = inner.netlist();
        for (m, &v) in netlist.memory.iter().zip(inner.state.memory()) {
            match m.kind {
                trc_ir::InputKind::Truth => out.set_item(m.name.as_str(), v >= 0.5)?,
                trc_ir::InputKind::Number => out.set_item(m.name.as_str(), v)?,
            }
        }
        Ok(out)
    }

    /// The commands of the last step, in `channels` order (zeros before the
    /// first).
    #[getter]
    fn commands<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let inner = self.lock()?;
        if inner.ticks == 0 {
            return Ok(PyArray1::zeros(py, inner.netlist().channels.len(), false));
        }
        Ok(PyArray1::from_vec(py, inner.commands()))
    }

    /// Back to fresh state, as a new controller would start, without
    /// setting up the engine again.
    fn reset(&self) -> PyResult<()> {
        let mut inner = self.lock()?;
        inner.state = State::new(inner.netlist());
        inner.ticks = 0;
        inner.names = NameCodes::default();
        Ok(())
    }
}

/// Compiles the program at `path`: `.tr` source, or a netlist (`.ron`,
/// `.json`) written by `trc compile`.
#[pyfunction]
#[pyo3(signature = (path, *, mode = "crisp", tnorm = "min", blend = "sum", cut = 1.0, entry = None))]
fn compile(
    py: Python<'_>,
    path: PathBuf,
    mode: &str,
    tnorm: &str,
    blend: &str,
    cut: f64,
    entry: Option<&str>,
) -> PyResult<Program> {
    let options = parse_options(mode, tnorm, blend, cut)?;
    let text = read_text(&path)?;
    let netlist = match path.extension().and_then(|e| e.to_str()) {
        Some("ron" | "json") => true,
        Some("tr") => false,
        _ => matches!(text.trim_start().chars().next(), Some('(' | '{')),
    };
    let netlist = load(
        py,
        &path.display().to_string(),
        &text,
        netlist,
        entry,
        options,
    )?;
    Ok(Program::new(netlist, options))
}

/// Compiles `.tr` source text; `name` is what messages call it.
#[pyfunction]
#[pyo3(signature = (text, *, mode = "crisp", tnorm = "min", blend = "sum", cut = 1.0, entry = None, name = "<string>"))]
// One argument per Python keyword argument of CONTRACT-2 §9's signature.
#[allow(clippy::too_many_arguments)]
fn compile_source(
    py: Python<'_>,
    text: &str,
    mode: &str,
    tnorm: &str,
    blend: &str,
    cut: f64,
    entry: Option<&str>,
    name: &str,
) -> PyResult<Program> {
    let options = parse_options(mode, tnorm, blend, cut)?;
    let netlist = load(py, name, text, false, entry, options)?;
    Ok(Program::new(netlist, options))
}

#[pymodule]
#[pyo3(name = "_trc")]
fn trc_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(compile_source, m)?)?;
    m.add_function(wrap_pyfunction!(check_option, m)?)?;
    m.add_function(wrap_pyfunction!(nearest_names, m)?)?;
    m.add_class::<Program>()?;
    m.add_class::<Controller>()?;
    m.add("TrcError", py.get_type::<TrcError>())?;
    m.add("CompileError", py.get_type::<CompileError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("CompileWarning", py.get_type::<CompileWarning>())?;
    Ok(())
}
