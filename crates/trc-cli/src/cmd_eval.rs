//! `trc eval`: percept frames in (JSON lines on stdin), activations and
//! blended commands out (one JSON line per frame, flushed per line), so that a
//! foreign simulator or a robot can drive the circuit through a pipe.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use serde_json::{Map, Value};
use trc_diagnostics::Diagnostic;
use trc_netlist::ir::{InputKind, Netlist};
use trc_netlist::{EvalOptions, FastEvaluator};

use crate::cli::EvalCmdArgs;
use crate::program::{ignore_broken_pipe, load};
use crate::{CmdResult, Failure};

const STDIN: &str = "<stdin>";

pub fn run(args: &EvalCmdArgs) -> CmdResult {
    let options = args.eval.options()?;
    let netlist = load(&args.program, args.entry.as_deref())?;
    let stdin = std::io::stdin().lock();
    let stdout = std::io::stdout().lock();
    eval_stream(&netlist, options, stdin, stdout)?;
    Ok(ExitCode::SUCCESS)
}

/// Reads frames from `input` and writes one result line per frame to `output`.
pub fn eval_stream(
    netlist: &Netlist,
    options: EvalOptions,
    input: impl BufRead,
    mut output: impl Write,
) -> Result<(), Failure> {
    let mut evaluator = FastEvaluator::new(netlist, options);
    let mut values = vec![0.0; netlist.inputs.len()];
    let mut line = String::new();
    let mut input = input;
    let mut line_no = 0;
    loop {
        line.clear();
        let n = input
            .read_line(&mut line)
            .map_err(|e| Failure::message(format!("error: cannot read frames from stdin: {e}")))?;
        if n == 0 {
            return Ok(());
        }
        line_no += 1;
        let text = line.trim_end_matches(['\n', '\r']);
        if text.trim().is_empty() {
            continue;
        }
        read_frame(netlist, text, &mut values).map_err(|d| Failure::Diagnostics {
            name: STDIN.to_string(),
            text: text.to_string(),
            first_line: line_no,
            diagnostics: vec![*d],
        })?;
        evaluator.eval(&values);
        let record = result_line(netlist, &evaluator);
        let written = output
            .write_all(record.as_bytes())
            .and_then(|()| output.flush());
        if let Err(e) = written {
            return ignore_broken_pipe(e);
        }
    }
}

/// `{"active":{...},"commands":{...}}` and a newline.
fn result_line(netlist: &Netlist, evaluator: &FastEvaluator<'_>) -> String {
    let mut active = Map::new();
    for (block, a) in evaluator.active() {
        active.insert(block.id.clone(), json_number(a));
    }
    let mut commands = Map::new();
    for (channel, &v) in netlist.channels.iter().zip(evaluator.commands()) {
        commands.insert(channel.key.clone(), json_number(v));
    }
    let mut record = Map::new();
    record.insert("active".into(), Value::Object(active));
    record.insert("commands".into(), Value::Object(commands));
    let mut text = Value::Object(record).to_string();
    text.push('\n');
    text
}

/// A finite f64 as JSON; `-0.0` is written as `0.0`.
pub fn json_number(v: f64) -> Value {
    serde_json::Number::from_f64(v + 0.0).map_or(Value::Null, Value::Number)
}

/// Fills `values` (one per netlist input) from one frame line.
fn read_frame(netlist: &Netlist, text: &str, values: &mut [f64]) -> Result<(), Box<Diagnostic>> {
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
            let at = trc_diagnostics::offset_of(text, 1, e.column().max(1));
            return Err(Box::new(
                Diagnostic::error(format!("this frame is not valid JSON: {e}"))
                    .with_code("E0302")
                    .with_primary(at.min(text.len())..(at + 1).min(text.len()), "here")
                    .with_help(
                        "each line must be one JSON object; NaN and infinities are not JSON",
                    ),
            ));
        }
    };
    for (input, slot) in netlist.inputs.iter().zip(values.iter_mut()) {
        let key_span = find_key(text, &input.key);
        let Some(value) = frame.get(&input.key) else {
            return Err(Box::new(
                Diagnostic::error(format!(
                    "percept `{}` is missing from this frame",
                    input.key
                ))
                .with_code("E0303")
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
                    .with_primary(key_span.unwrap_or(0..text.len()), "this value")
                    .with_help(match input.kind {
                        InputKind::Truth => "truth values are numbers from 0 to 1, or true/false",
                        InputKind::Number => "numeric percepts are finite numbers",
                    }),
            ));
        }
        *slot = v;
    }
    Ok(())
}

/// The span of `"key"` in a frame's text, for pointing at a bad value.
fn find_key(text: &str, key: &str) -> Option<std::ops::Range<usize>> {
    let quoted = format!("\"{key}\"");
    text.find(&quoted).map(|i| i..i + quoted.len())
}
