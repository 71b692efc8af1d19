//! `trc bench`: how fast one engine ticks the program, on pseudo-random
//! frames generated before timing (a ring of up to 256 frames from a fixed
//! seed, see `trc_baselines::frames::ring_len`), so engines can be compared side
//! by side.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use trc_baselines::frames;
use trc_baselines::interp::{Interpreter, NaiveCircuit, Tree};
use trc_eval::{EvalOptions, Mode, State};
use trc_ir::Netlist;

use crate::cli::{BenchArgs, Engine};
use crate::failure::{CmdResult, Failure};
use crate::program::{
    is_netlist, load_text, parse_source, read_text, resolve_and_lower, write_output,
};

pub fn run(args: &BenchArgs) -> CmdResult {
    let options = args.eval.options();
    let text = read_text(&args.program)?;
    let name = args.program.display().to_string();
    let source = !is_netlist(&args.program, &text);
    if args.engine != Engine::Netlist && !source {
        return Err(Failure::message(format!(
            "error: the `{}` engine needs the `.tr` source, and `{name}` is a netlist\n  \
             = help: pass the program's `.tr` file, or use `--engine netlist`",
            args.engine.name(),
        )));
    }
    // The interpreter and the naive circuit walk the program itself, so a
    // source is parsed once and kept beside its netlist.
    let file = if source {
        Some(parse_source(&name, &text)?)
    } else {
        None
    };
    let (program, netlist) = match &file {
        Some(file) => {
            let (program, netlist) = resolve_and_lower(&name, &text, file, args.entry.as_deref())?;
            (Some(program), netlist)
        }
        None => (
            None,
            load_text(&args.program, &text, args.entry.as_deref())?,
        ),
    };
    let ring_len = frames::ring_len(&netlist);
    let ring = frames::frames(&netlist, ring_len, frames::SEED);
    let width = netlist.inputs.len();
    let mut engine = None;
    let nanos = match (args.engine, &program) {
        (Engine::Netlist, _) => {
            let mut e = trc_eval::engine(&netlist, options);
            let mut state = State::new(&netlist);
            engine = Some(e.name());
            // Every engine reads the same times (tick N at N × dt), so that
            // they are timed on the same work, timers running out included.
            time(args.ticks, args.dt, &ring, width, |f, t| {
                e.step(f, t, &mut state);
                e.commands()[..].first().copied().unwrap_or(0.0) + e.goal()
            })
        }
        (engine, Some(program)) => {
            let tree = Tree::new(program, &netlist)
                .map_err(|e| Failure::message(format!("error: {e}")))?;
            if engine == Engine::Interp {
                let mut e = Interpreter::new(&tree, options);
                time(args.ticks, args.dt, &ring, width, |f, t| {
                    e.eval_at(f, t);
                    e.commands().first().copied().unwrap_or(0.0)
                })
            } else {
                let mut e = NaiveCircuit::new(&tree, options);
                time(args.ticks, args.dt, &ring, width, |f, t| {
                    e.eval_at(f, t);
                    e.commands().first().copied().unwrap_or(0.0)
                })
            }
        }
        (_, None) => unreachable!("a netlist file was refused above for this engine"),
    };
    let mut line = report(args, &netlist, &options, nanos, engine);
    line.push('\n');
    write_output(None, &line)?;
    Ok(ExitCode::SUCCESS)
}

/// Nanoseconds for `ticks` calls of `tick` over the frame ring, tick `i`
/// (counted from the warm-up's first) at `i × dt` seconds.
fn time(
    ticks: u64,
    dt: f64,
    ring: &[f64],
    width: usize,
    mut tick: impl FnMut(&[f64], f64) -> f64,
) -> f64 {
    let count = ring.len() / width.max(1);
    let frame = |i: u64| &ring[(i as usize % count.max(1)) * width..][..width];
    // A short warm-up, so the first timed tick does not pay for cold caches;
    // the timed ticks go on from its time, which never runs backwards.
    let warm = ticks.min(1000);
    for i in 0..warm {
        black_box(tick(frame(i), i as f64 * dt));
    }
    let start = Instant::now();
    for i in warm..warm + ticks {
        black_box(tick(black_box(frame(i)), black_box(i as f64 * dt)));
    }
    start.elapsed().as_nanos() as f64
}

/// The record; `engine` is the engine the netlist runs on, named on the
/// readable line only (the JSON record's fields are the contract's).
fn report(
    args: &BenchArgs,
    netlist: &Netlist,
    options: &EvalOptions,
    nanos: f64,
    engine: Option<&str>,
) -> String {
    let gates = netlist.gate_count();
    let ns_per_tick = nanos / args.ticks as f64;
    let seconds = (nanos / 1e9).max(1e-12);
    let gate_evals_per_sec = gates as f64 * args.ticks as f64 / seconds;
    let mode = match options.mode {
        Mode::Crisp => "crisp",
        Mode::Fuzzy => "fuzzy",
    };
    if args.json {
        let mut map = serde_json::Map::new();
        map.insert("engine".into(), args.engine.name().into());
        map.insert("mode".into(), mode.into());
        map.insert("gates".into(), gates.into());
        map.insert("ticks".into(), args.ticks.into());
        map.insert("ns_per_tick".into(), json_f64(ns_per_tick));
        map.insert("gate_evals_per_sec".into(), json_f64(gate_evals_per_sec));
        serde_json::Value::Object(map).to_string()
    } else {
        format!(
            "{}: {} {mode}, {gates} gates, {} ticks: {ns_per_tick:.1} ns/tick, \
             {:.1} ticks/s, {:.3e} gate evals/s{}",
            args.program.display(),
            args.engine.name(),
            args.ticks,
            1e9 / ns_per_tick.max(1e-9),
            gate_evals_per_sec,
            engine.map_or(String::new(), |e| format!(" ({e} engine)"))
        )
    }
}

fn json_f64(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}
