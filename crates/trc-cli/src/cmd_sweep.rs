//! `trc sweep`: the program from many random starts, in parallel, summed up
//! per mode (see `docs/running.md`).

use std::io::{IsTerminal, Write};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use trc_eval::EvalOptions;
use trc_runner::{BotworldEnvironment, End, Runner};
use trc_sweep::{ModeSummary, Outcome};

use crate::cli::{EvalArgs, ModeArg, SweepArgs};
use crate::failure::{CmdResult, Failure};
use crate::program::load_world;
use crate::program::{ignore_broken_pipe, load_and_warn, write_output_with};

pub fn run(args: &SweepArgs) -> CmdResult {
    let mut modes: Vec<ModeArg> = Vec::new();
    for &m in &args.mode {
        if !modes.contains(&m) {
            modes.push(m);
        }
    }
    let options: Vec<EvalOptions> = modes
        .iter()
        .map(|&mode| {
            EvalArgs {
                mode,
                tnorm: args.tnorm,
                blend: args.blend,
                cut: args.cut,
            }
            .options()
        })
        .collect();
    // Crisp mode's warnings (a membership function cut to a point) apply
    // when the sweep runs crisp at all.
    let warn_mode = if options.iter().any(|o| o.mode == trc_eval::Mode::Crisp) {
        trc_eval::Mode::Crisp
    } else {
        trc_eval::Mode::Fuzzy
    };
    let mut loaded = load_and_warn(
        &args.program,
        args.entry.as_deref(),
        warn_mode,
        args.cut,
        false,
    )?;
    let (world, world_name) = load_world(args.world.as_deref())?;
    // Bind once here, where the errors can be located in the source; the
    // runs bind again, each to its own world.
    let uses = loaded.file.take().map(|file| trc_syntax::Uses::of(&file));
    for &o in &options {
        Runner::new_in(
            &loaded.netlist,
            BotworldEnvironment(world.clone()),
            o,
            uses.as_ref(),
            Some(&world_name),
        )
        .map_err(|errors| Failure::located(&loaded.name, &loaded.text, errors))?;
    }
    let starts = trc_sweep::starts(&world, args.seed, args.starts)
        .map_err(|e| Failure::message(format!("error: {e}")))?;
    let jobs = match args.jobs {
        Some(j) => j as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let total = args.starts * options.len() as u64;
    // A bar only where someone watches: piped or redirected, stderr stays
    // clean for the table and the logs.
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::new(total).with_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        )
    } else {
        ProgressBar::hidden()
    };
    let outcomes = trc_sweep::sweep(
        &loaded.netlist,
        &world,
        &options,
        &starts,
        args.ticks,
        jobs,
        &|| bar.inc(1),
    )
    .map_err(|e| Failure::message(format!("error: {e}")))?;
    bar.finish_and_clear();

    if let Some(path) = &args.csv {
        write_output_with(Some(path), |out| write_csv(out, &modes, &outcomes))?;
    }
    let mut table = format!(
        "{}: {} starts from seed {}, at most {} ticks each\n\n",
        loaded.name, args.starts, args.seed, args.ticks
    );
    table.push_str(
        "                      ticks to goal        blocked    command step\n\
         mode     runs   goal  median     p90    ticks  runs     max  median\n",
    );
    for (m, mode) in modes.iter().enumerate() {
        let mine: Vec<&Outcome> = outcomes.iter().filter(|o| o.mode == m).collect();
        table.push_str(&row(mode_name(*mode), &trc_sweep::summarise(&mine)));
    }
    table.push_str(
        "\ngoal: runs that reached the goal; ticks to goal over those runs (median, 90th\n\
         percentile); blocked ticks over all runs, and how many runs had any; command step:\n\
         the largest |command(t) - command(t-1)| on any channel, in any run (max) and the\n\
         median over the runs of each run's largest.\n",
    );
    let mut out = std::io::stdout().lock();
    out.write_all(table.as_bytes())
        .and_then(|()| out.flush())
        .or_else(ignore_broken_pipe)?;
    Ok(ExitCode::SUCCESS)
}

fn mode_name(mode: ModeArg) -> &'static str {
    match mode {
        ModeArg::Crisp => "crisp",
        ModeArg::Fuzzy => "fuzzy",
    }
}

fn row(mode: &str, s: &ModeSummary) -> String {
    let ticks = |t: Option<u64>| t.map_or("-".to_string(), |t| t.to_string());
    format!(
        "{:<6} {:>6} {:>5.1}% {:>7} {:>7} {:>8} {:>5} {:>7.3} {:>7.3}\n",
        mode,
        s.runs,
        100.0 * s.goals as f64 / s.runs.max(1) as f64,
        ticks(s.median_ticks),
        ticks(s.p90_ticks),
        s.blocked_ticks,
        s.blocked_runs,
        s.max_step,
        s.median_step,
    )
}

/// One row per run, mode by mode, each in start order.
fn write_csv(out: &mut dyn Write, modes: &[ModeArg], outcomes: &[Outcome]) -> std::io::Result<()> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(out);
    w.write_record([
        "mode",
        "start",
        "x",
        "y",
        "heading",
        "end",
        "ticks",
        "blocked_ticks",
        "max_step",
    ])?;
    for o in outcomes {
        let end = match o.end {
            End::Goal => "goal",
            End::Ticks => "ticks",
        };
        w.write_record([
            mode_name(modes[o.mode]).to_string(),
            o.start.index.to_string(),
            o.start.x.to_string(),
            o.start.y.to_string(),
            o.start.heading.to_string(),
            end.to_string(),
            o.ticks.to_string(),
            o.blocked_ticks.to_string(),
            o.max_step.to_string(),
        ])?;
    }
    w.flush()
}
