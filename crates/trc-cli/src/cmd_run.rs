//! `trc run`: the program's circuit stepped against Botworld, one trace
//! record per tick (see `docs/running.md`).

use std::io::Write;
use std::process::ExitCode;

use trc_botworld::World as Botworld;
use trc_runner::trace::{self, Format};
use trc_runner::{End, Runner};

use crate::cli::{RunArgs, TraceFormat};
use crate::program::{ignore_broken_pipe, load_and_warn, read_text, stderr_failed};
use crate::{CmdResult, Failure};

/// Exit code of a run that ended without reaching the goal.
const NO_GOAL: u8 = 3;

pub fn run(args: &RunArgs) -> CmdResult {
    let options = args.eval.options();
    let netlist = load_and_warn(
        &args.program,
        args.entry.as_deref(),
        options.cut,
        args.quiet,
    )?;
    let world = match &args.world {
        None => Botworld::default_world(),
        Some(path) => {
            let text = read_text(path)?;
            Botworld::from_ron(&text)
                .map_err(|d| Failure::located(path.display().to_string(), &text, vec![d]))?
        }
    };
    let mut runner =
        Runner::new(&netlist, trc_runner::Botworld(world.clone()), options).map_err(|e| {
            located_binding_errors(args, &netlist, &world).unwrap_or_else(|| {
                Failure::message(format!(
                    "error: `{}` cannot run in this world: {e}",
                    args.program.display()
                ))
            })
        })?;
    let format = match args.format {
        TraceFormat::Table => Format::Table,
        TraceFormat::Jsonl => Format::Jsonl,
        TraceFormat::Csv => Format::Csv,
        TraceFormat::None => Format::None,
    };
    let stdout = std::io::stdout().lock();
    let mut sink = trace::Writer::new(format, std::io::BufWriter::with_capacity(1 << 16, stdout));
    let summary = match trc_runner::run(&mut runner, args.ticks, &mut sink) {
        Ok(summary) => summary,
        Err(e) => {
            ignore_broken_pipe(e)?;
            // The reader went away (`trc run | head`): finish the run
            // quietly, for the exit code.
            let mut quiet = trace::Writer::new(Format::None, std::io::sink());
            trc_runner::run(&mut runner, args.ticks, &mut quiet)
                .map_err(|e| Failure::message(format!("error: {e}")))?
        }
    };
    if format == Format::Csv {
        writeln!(std::io::stderr(), "{}", trace::summary_line(&summary)).map_err(stderr_failed)?;
    }
    Ok(match summary.end {
        End::Goal => ExitCode::SUCCESS,
        End::Ticks => ExitCode::from(NO_GOAL),
    })
}

/// The binding errors as `trc check --world` reports them, located in the
/// program's source; `None` for a netlist file (no source to point into).
fn located_binding_errors(
    args: &RunArgs,
    netlist: &trc_ir::Netlist,
    world: &Botworld,
) -> Option<Failure> {
    let text = read_text(&args.program).ok()?;
    if crate::program::is_netlist(&args.program, &text) {
        return None;
    }
    let file = trc_syntax::parse(&text).ok()?;
    let uses = trc_check::world::Uses::of(&file);
    let errors = trc_check::world::check(netlist, &trc_runner::Botworld(world.clone()), &uses);
    (!errors.is_empty())
        .then(|| Failure::located(args.program.display().to_string(), &text, errors))
}
