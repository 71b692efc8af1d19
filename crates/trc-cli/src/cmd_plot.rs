//! `trc plot`: a picture of a run from its JSON-lines trace, and the same
//! picture for `trc run --plot` from the run itself (see `docs/running.md`).

use std::path::Path;
use std::process::ExitCode;

use trc_botworld::World;
use trc_plot::{Record, Trace};
use trc_runner::trace::Sink;
use trc_runner::{Environment, Runner, StateValue, Summary, Tick};

use crate::cli::PlotArgs;
use crate::failure::{CmdResult, Failure};
use crate::program::{check_output_dir, load_world, read_text, write_output_with};

pub fn run(args: &PlotArgs) -> CmdResult {
    check_picture(&args.output)?;
    let (world, _) = load_world(args.world.as_deref())?;
    let name = args.trace.display().to_string();
    let text = read_text(&args.trace)?;
    let trace = Trace::from_jsonl(&text).map_err(|d| Failure::located(name, &text, vec![d]))?;
    write_picture(&args.output, &trace, &world)?;
    Ok(ExitCode::SUCCESS)
}

/// Whether `out` names a PNG (`.png`) rather than an SVG (`.svg`, or no
/// extension at all, as `/dev/stdout` has); any other extension is an
/// error, since writing SVG under a `.pdf` or `.jpg` name would give a
/// file no viewer opens as such.
pub fn is_png(out: &Path) -> Result<bool, Failure> {
    match out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
    {
        None => Ok(false),
        Some(e) if e == "svg" => Ok(false),
        Some(e) if e == "png" => Ok(true),
        Some(e) => Err(Failure::message(format!(
            "error: cannot draw `{}`: a picture is SVG or PNG, not `.{e}`\n  \
             = help: name it `.svg` or `.png`",
            out.display()
        ))),
    }
}

/// What can be said of picture `out` before a run makes it: its format
/// and its directory, so that `trc run --plot` does not find out only
/// after the whole run.
pub fn check_picture(out: &Path) -> Result<(), Failure> {
    is_png(out)?;
    check_output_dir(out)
}

/// Draws `trace` in `world` to `out`: PNG when its name ends in `.png`,
/// else SVG; written whole or not at all.
pub fn write_picture(out: &Path, trace: &Trace, world: &World) -> Result<(), Failure> {
    let bytes = if is_png(out)? {
        trc_plot::png(trace, world)
    } else {
        trc_plot::svg(trace, world).map(String::into_bytes)
    }
    .map_err(|e| Failure::message(format!("error: cannot draw `{}`: {e}", out.display())))?;
    write_output_with(Some(out), |w| w.write_all(&bytes))
}

/// A [`Sink`] that keeps what the picture needs of each tick. Every rule of
/// the netlist gets a row, in rule order, active or not.
pub struct Recorder {
    pub trace: Trace,
    /// Indices of `bot.x`, `bot.y`, `bot.heading` among the state fields.
    pose: Option<[usize; 3]>,
    started: bool,
}

impl Recorder {
    pub fn new() -> Self {
        Recorder {
            trace: Trace::default(),
            pose: None,
            started: false,
        }
    }
}

impl Sink for Recorder {
    fn begin<E: Environment>(&mut self, runner: &Runner<'_, E>) -> std::io::Result<()> {
        // `trc run` starts a second, quiet pass when stdout closes: the
        // recording goes on where it was.
        if self.started {
            return Ok(());
        }
        self.started = true;
        let netlist = runner.evaluator().netlist();
        let rules = netlist
            .blocks
            .iter()
            .map(|b| netlist.block_id(b).to_string())
            .collect();
        let channels = runner.environment().channels();
        let shown = runner
            .shown_channels()
            .iter()
            .map(|&c| channels[c].name.to_string())
            .collect();
        self.trace = Trace::new(rules, shown);
        let fields = runner.environment().state_fields();
        let find = |f: &str| fields.iter().position(|g| *g == f);
        self.pose = match (find("bot.x"), find("bot.y"), find("bot.heading")) {
            (Some(x), Some(y), Some(h)) => Some([x, y, h]),
            _ => None,
        };
        Ok(())
    }

    fn tick<E: Environment>(&mut self, runner: &Runner<'_, E>, tick: &Tick) -> std::io::Result<()> {
        let state = runner.state();
        // Rounded as the jsonl trace rounds them, so that `trc run --plot`
        // and `trc plot` of the same run's trace draw the same picture.
        let number = |i: usize| match state[i] {
            StateValue::Number(v) => trc_runner::round9(v),
            _ => 0.0,
        };
        let [x, y, heading] = self.pose.map_or([0.0; 3], |p| p.map(number));
        let evaluator = runner.evaluator();
        // `active()` hands out references into the netlist's blocks: the
        // index is the reference's place in that slice.
        let base = evaluator.netlist().blocks.as_ptr().addr();
        let size = std::mem::size_of::<trc_ir::EisaBlock>().max(1);
        let active = evaluator
            .active()
            .map(|(block, a)| ((std::ptr::from_ref(block).addr() - base) / size, a))
            .collect();
        let commands = runner
            .shown_channels()
            .iter()
            .map(|&c| runner.commands()[c])
            .collect();
        self.trace.records.push(Record {
            tick: tick.tick,
            time: tick.time,
            x,
            y,
            heading,
            blocked: tick.blocked,
            active,
            commands,
        });
        Ok(())
    }

    fn end<E: Environment>(&mut self, _: &Runner<'_, E>, summary: &Summary) -> std::io::Result<()> {
        self.trace.end = Some(
            match summary.end {
                trc_runner::End::Goal => "goal",
                trc_runner::End::Ticks => "ticks",
            }
            .to_string(),
        );
        Ok(())
    }
}

/// Two sinks fed the same run: the trace `trc run` prints and a recorder.
pub struct Tee<'a, A, B>(pub &'a mut A, pub Option<&'a mut B>);

impl<A: Sink, B: Sink> Sink for Tee<'_, A, B> {
    fn begin<E: Environment>(&mut self, runner: &Runner<'_, E>) -> std::io::Result<()> {
        if let Some(b) = self.1.as_deref_mut() {
            b.begin(runner)?;
        }
        self.0.begin(runner)
    }

    fn tick<E: Environment>(&mut self, runner: &Runner<'_, E>, tick: &Tick) -> std::io::Result<()> {
        if let Some(b) = self.1.as_deref_mut() {
            b.tick(runner, tick)?;
        }
        self.0.tick(runner, tick)
    }

    fn end<E: Environment>(
        &mut self,
        runner: &Runner<'_, E>,
        summary: &Summary,
    ) -> std::io::Result<()> {
        if let Some(b) = self.1.as_deref_mut() {
            b.end(runner, summary)?;
        }
        self.0.end(runner, summary)
    }
}
