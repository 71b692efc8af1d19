//! `trc run`: the program's circuit stepped against Botworld, one trace
//! record per tick (see `docs/running.md`).

use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use trc_runner::trace::{self, Format, Sink};
use trc_runner::{BotworldEnvironment, End, Environment, Runner, Summary, Tick};

use crate::cli::{RunArgs, TraceFormat};
use crate::cmd_plot::{Recorder, Tee, check_picture, write_picture};
use crate::failure::{CmdResult, Failure};
use crate::program::{ignore_broken_pipe, load_and_warn, load_world, stderr_failed};

/// Exit code of a run that ended without reaching the goal.
const NO_GOAL: u8 = 3;

pub fn run(args: &RunArgs) -> CmdResult {
    if let Some(out) = &args.plot {
        check_picture(out)?;
    }
    let options = args.eval.options();
    let mut loaded = load_and_warn(
        &args.program,
        args.entry.as_deref(),
        options.mode,
        options.cut,
        args.quiet,
    )?;
    let (world, world_name) = load_world(args.world.as_deref())?;
    // The picture needs the world as it was before the run moved the bot.
    let plot_world = args.plot.as_ref().map(|_| world.clone());
    // The index is all the run needs of the syntax tree, which goes now
    // rather than stay in memory for the whole run.
    let uses = loaded.file.take().map(|file| trc_syntax::Uses::of(&file));
    let mut runner = Runner::new_in(
        &loaded.netlist,
        BotworldEnvironment(world),
        options,
        uses.as_ref(),
        Some(&world_name),
    )
    .map_err(|errors| Failure::located(&loaded.name, &loaded.text, errors))?;
    if !args.quiet {
        trc_report::emit(
            &trc_report::Source::at_line(loaded.name.as_str(), &loaded.text, 1),
            runner.warnings(),
        )
        .map_err(stderr_failed)?;
    }
    let format = match args.format {
        TraceFormat::Table => Format::Table,
        TraceFormat::Jsonl => Format::Jsonl,
        TraceFormat::Csv => Format::Csv,
        TraceFormat::None => Format::None,
    };
    // A table on the terminal is its own progress; anything else on a
    // terminal's stderr gets a bar once the run has taken a while.
    let progress = std::io::stderr().is_terminal()
        && (format != Format::Table || !std::io::stdout().is_terminal());
    let stdout = std::io::stdout().lock();
    let writer = trace::Writer::new(format, std::io::BufWriter::with_capacity(1 << 16, stdout));
    let mut sink = Progress::new(writer, args.ticks, progress);
    let mut recorder = args.plot.as_ref().map(|_| Recorder::new());
    let summary = match trc_runner::run(
        &mut runner,
        args.ticks,
        &mut Tee(&mut sink, recorder.as_mut()),
    ) {
        Ok(summary) => summary,
        Err(e) => {
            ignore_broken_pipe(e)?;
            // The reader went away (`trc run | head`): finish the run
            // quietly, for the exit code (and the picture).
            let quiet = trace::Writer::new(Format::None, std::io::sink());
            let mut quiet = Progress::new(quiet, args.ticks, progress);
            trc_runner::run(
                &mut runner,
                args.ticks,
                &mut Tee(&mut quiet, recorder.as_mut()),
            )
            .map_err(|e| Failure::message(format!("error: {e}")))?
        }
    };
    drop(sink);
    if let (Some(out), Some(recorder), Some(world)) = (&args.plot, &recorder, &plot_world) {
        write_picture(out, &recorder.trace, world)?;
    }
    let mut stderr = std::io::stderr().lock();
    if format == Format::Csv {
        writeln!(stderr, "{}", trace::summary_line(&summary)).map_err(stderr_failed)?;
    }
    if summary.end == End::Ticks && !args.quiet {
        for line in runner.explain() {
            writeln!(stderr, "note: {line}").map_err(stderr_failed)?;
        }
    }
    Ok(match summary.end {
        End::Goal => ExitCode::SUCCESS,
        End::Ticks => ExitCode::from(NO_GOAL),
    })
}

/// A run taking longer than this shows a progress bar (on a terminal).
const PROGRESS_AFTER: Duration = Duration::from_secs(1);

/// Ticks between looks at the clock: a look costs far more than a tick.
const PROGRESS_EVERY: u64 = 1 << 14;

/// A sink that passes everything on and, when `enabled`, shows a progress
/// bar on stderr once the run has lasted [`PROGRESS_AFTER`], cleared at
/// the end (so a short run prints nothing extra).
struct Progress<S> {
    inner: S,
    total: u64,
    enabled: bool,
    started: Instant,
    next_look: u64,
    bar: Option<ProgressBar>,
}

impl<S> Progress<S> {
    fn new(inner: S, total: u64, enabled: bool) -> Self {
        Progress {
            inner,
            total,
            enabled,
            started: Instant::now(),
            next_look: PROGRESS_EVERY,
            bar: None,
        }
    }

    fn look(&mut self, ticks: u64) {
        self.next_look = ticks + PROGRESS_EVERY;
        if self.bar.is_none() && self.started.elapsed() >= PROGRESS_AFTER {
            let bar = ProgressBar::new(self.total);
            if let Ok(style) = ProgressStyle::with_template(
                "{bar:40} {human_pos}/{human_len} ticks, {per_sec:0}, eta {eta}",
            ) {
                bar.set_style(style);
            }
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(ticks);
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl<S: Sink> Sink for Progress<S> {
    fn begin<E: Environment>(&mut self, runner: &Runner<'_, E>) -> std::io::Result<()> {
        self.inner.begin(runner)
    }

    fn tick<E: Environment>(&mut self, runner: &Runner<'_, E>, tick: &Tick) -> std::io::Result<()> {
        if self.enabled && runner.ticks() >= self.next_look {
            self.look(runner.ticks());
        }
        self.inner.tick(runner, tick)
    }

    fn end<E: Environment>(
        &mut self,
        runner: &Runner<'_, E>,
        summary: &Summary,
    ) -> std::io::Result<()> {
        self.finish();
        self.inner.end(runner, summary)
    }
}
