//! The command line, as clap derives it: the argument types only (`main`
//! dispatches them to the `cmd_*` modules).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use trc_eval::{Blend, EvalOptions, Mode, TNorm};

#[derive(Debug, Parser)]
#[command(
    name = "trc",
    version,
    about = "Compile and run Teleo-Reactive programs, crisp or fuzzy, as EISA circuits",
    long_about = "trc compiles Teleo-Reactive (T-R) programs (ordered `condition -> action` rules) \
                  into flat EISA netlists and evaluates them, crisp or fuzzy.\n\n\
                  PROGRAM is a `.tr` source or a netlist written by `trc compile` (RON or JSON).",
    after_help = "Examples:\n  \
                  trc run programs/bar_grab.tr\n  \
                  trc compile programs/bar_grab.tr\n  \
                  trc run programs/bar_grab.tr --format none --plot run.svg\n  \
                  trc sweep programs/bar_grab.tr --starts 20\n  \
                  trc eval --help"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compile a program to its EISA netlist (RON or JSON).
    #[command(after_help = "Examples:\n  \
        trc compile programs/bar_grab.tr\n  \
        trc compile programs/bar_grab.tr --format json -o bar_grab.json")]
    Compile(CompileArgs),
    /// Evaluate the circuit on percept frames: JSON lines on stdin, one result line each.
    #[command(
        after_help = "Each input line is a JSON object of percept values (numbers, or \
        booleans for truth values); each output line is\n{\"active\":{RULE:ACTIVATION,...},\"commands\":{CHANNEL:VALUE,...}}.\n\n\
        Example:\n  \
        echo '{\"is_grabbing\":0,\"at_bar_center\":0,\"facing_bar\":0,' \\\n    \
        '\"on_bar_midline\":0,\"facing_midline_zone\":0.25}' \\\n    \
        | trc eval programs/bar_grab.tr --mode fuzzy"
    )]
    Eval(EvalCmdArgs),
    /// Draw the program's circuit as Graphviz DOT: EISA blocks or the naive circuit.
    #[command(after_help = "Examples:\n  \
        trc dot programs/bar_grab.tr | dot -Tsvg -o bar_grab.svg\n  \
        trc dot programs/bar_grab.tr --form naive -o bar_grab_naive.dot\n\n\
        See docs/circuits.md for the two forms.")]
    Dot(DotArgs),
    /// Count the circuit's rules, gates and wires, in EISA and naive form.
    #[command(after_help = "Examples:\n  \
        trc stats programs/bar_grab.tr\n  \
        trc stats programs/bar_grab.tr --json\n\n\
        See docs/circuits.md for how gates and wires are counted and the JSON fields.")]
    Stats(StatsArgs),
    /// Run the program against Botworld and print a trace, one record per tick.
    #[command(
        after_help = "Exit status: 0 when the goal was reached, 3 when --ticks ran out first.\n\n\
        Examples:\n  \
        trc run programs/bar_grab.tr\n  \
        trc run programs/bar_grab.tr --mode fuzzy --format jsonl\n  \
        trc run programs/guarded_bar_grab.tr --world programs/worlds/obstacle.ron --format none\n  \
        trc run programs/bar_grab.tr --format csv > trace.csv"
    )]
    Run(RunArgs),
    /// List a world's percepts (truth values and numbers), tables and action channels, with ranges.
    #[command(after_help = "Examples:\n  \
        trc percepts\n  \
        trc percepts --world programs/worlds/obstacle.ron --json")]
    Percepts(PerceptsArgs),
    /// Static checks: completeness, dead rules, unused items, and a world's percepts and actions.
    #[command(
        after_help = "Exit status: 0 when clean or with warnings only (1 with \
        --deny-warnings), 1 on errors.\n\n\
        Examples:\n  \
        trc check programs/bar_grab.tr\n  \
        trc check programs/fetch.tr --world programs/botworld.ron --deny-warnings\n\n\
        Every diagnostic is explained in docs/checks.md."
    )]
    Check(CheckArgs),
    /// Measure tick speed: the netlist, a tree-walking interpreter or the naive circuit.
    #[command(after_help = "Examples:\n  \
        trc bench programs/bar_grab.tr\n  \
        trc bench programs/bar_grab.tr --mode fuzzy --engine interp --json\n\n\
        See docs/performance.md for the engines and the figures.")]
    Bench(BenchArgs),
    /// Draw a run: the world map with the path coloured by rule, activations and commands.
    #[command(
        after_help = "The picture is SVG (OUT ending in `.svg`, or no extension) or PNG (`.png`); see docs/running.md.\n\n\
        Examples:\n  \
        trc run programs/bar_grab.tr --format jsonl > run.jsonl; trc plot run.jsonl -o run.svg\n  \
        trc run programs/bar_grab.tr --mode fuzzy --format none --plot fuzzy.png"
    )]
    Plot(PlotArgs),
    /// Run the program from many random collision-free starts, in parallel, and summarise.
    #[command(
        after_help = "Every start is derived from --seed and its number, so the same seed \
        gives the same results whatever --jobs.\n\n\
        Examples:\n  \
        trc sweep programs/bar_grab.tr --starts 50\n  \
        trc sweep programs/bar_grab.tr --starts 20 --mode fuzzy --seed 7 --csv runs.csv"
    )]
    Sweep(SweepArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NetlistFormat {
    Ron,
    Json,
}

#[derive(Debug, Args)]
pub struct CompileArgs {
    /// The `.tr` program (or a netlist, to convert between formats).
    pub program: PathBuf,
    /// Write the netlist here instead of stdout (a file is written whole or not at all;
    /// a symlink is followed; a FIFO or device is written into).
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// The netlist's format.
    #[arg(long, value_enum, default_value_t = NetlistFormat::Ron)]
    pub format: NetlistFormat,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
    /// Do not print `trc check`'s warnings.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    Crisp,
    Fuzzy,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TNormArg {
    Min,
    Product,
    Lukasiewicz,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BlendArg {
    Sum,
    Average,
    Max,
}

/// How the circuit is evaluated; shared by `eval`, `run` and `bench`.
#[derive(Debug, Clone, Args)]
pub struct EvalArgs {
    /// Crisp cuts every truth value entering the circuit to 0 or 1; fuzzy passes them on.
    #[arg(long, value_enum, default_value_t = ModeArg::Crisp)]
    pub mode: ModeArg,
    /// The T-norm for `&` and activations, with its dual S-norm for `|`.
    #[arg(long, value_enum, default_value_t = TNormArg::Min)]
    pub tnorm: TNormArg,
    /// How contributions to one channel are combined.
    #[arg(long, value_enum, default_value_t = BlendArg::Sum)]
    pub blend: BlendArg,
    /// Crisp threshold in (0, 1]: a truth value >= X counts as true.
    #[arg(long, value_name = "X", default_value_t = 1.0, value_parser = parse_cut)]
    pub cut: f64,
}

/// Parses `--cut`: a number in (0, 1]. A value outside is bad usage, so clap
/// reports it with the flag's name and exits 2, as for any other bad flag.
pub fn parse_cut(text: &str) -> Result<f64, String> {
    let cut: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if cut > 0.0 && cut <= 1.0 {
        Ok(cut)
    } else {
        Err(format!(
            "{text} is outside (0, 1]; the cut is the truth value from which a crisp \
             condition counts as true, and the default is 1.0"
        ))
    }
}

impl EvalArgs {
    pub fn options(&self) -> EvalOptions {
        EvalOptions {
            mode: match self.mode {
                ModeArg::Crisp => Mode::Crisp,
                ModeArg::Fuzzy => Mode::Fuzzy,
            },
            tnorm: match self.tnorm {
                TNormArg::Min => TNorm::Min,
                TNormArg::Product => TNorm::Product,
                TNormArg::Lukasiewicz => TNorm::Lukasiewicz,
            },
            blend: match self.blend {
                BlendArg::Sum => Blend::Sum,
                BlendArg::Average => Blend::Average,
                BlendArg::Max => Blend::Max,
            },
            cut: self.cut,
        }
    }
}

#[derive(Debug, Args)]
pub struct EvalCmdArgs {
    /// The program: a `.tr` source or a compiled netlist.
    pub program: PathBuf,
    #[command(flatten)]
    pub eval: EvalArgs,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
    /// Seconds between frames that give no "time": frame N (from 0) is at N × dt.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.1, value_parser = positive_seconds)]
    pub dt: f64,
}

/// A finite number of seconds above 0.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormArg {
    /// One EISA block per rule, chained Quelch -> Enable (Katz, figure 4).
    Eisa,
    /// One n-ary conjunction per rule (Katz, figure 2b).
    Naive,
}

#[derive(Debug, Args)]
pub struct DotArgs {
    /// The program: a `.tr` source or a compiled netlist.
    pub program: PathBuf,
    /// Which circuit to draw.
    #[arg(long, value_enum, default_value_t = FormArg::Eisa)]
    pub form: FormArg,
    /// Write the DOT text here instead of stdout (a file is written whole or not at all;
    /// a symlink is followed; a FIFO or device is written into).
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
}

#[derive(Debug, Args)]
pub struct StatsArgs {
    /// The program: a `.tr` source or a compiled netlist.
    pub program: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TraceFormat {
    /// Aligned columns, one line a tick, then a summary line.
    Table,
    /// One JSON object per tick, then a summary object.
    Jsonl,
    /// A header row and one row per tick (the summary goes to stderr).
    Csv,
    /// Only the summary line.
    None,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The program: a `.tr` source or a compiled netlist.
    pub program: PathBuf,
    /// The Botworld file (RON); default: the embedded world.
    #[arg(long, value_name = "WORLD.ron")]
    pub world: Option<PathBuf>,
    #[command(flatten)]
    pub eval: EvalArgs,
    /// Stop after N ticks without the goal (0: no tick at all).
    #[arg(long, value_name = "N", default_value_t = 5000)]
    pub ticks: u64,
    /// The trace format.
    #[arg(long, value_enum, default_value_t = TraceFormat::Table)]
    pub format: TraceFormat,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
    /// Do not print `trc check`'s warnings, nor why a run missed the goal.
    #[arg(short, long)]
    pub quiet: bool,
    /// Also draw the run here, as `trc plot` does (SVG for `.svg`, PNG for `.png`).
    #[arg(long, value_name = "OUT.svg")]
    pub plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A trace written by `trc run --format jsonl`.
    pub trace: PathBuf,
    /// The picture: SVG (`.svg`, or no extension) or PNG (`.png`), another extension refused
    /// (a file is written whole or not at all; a symlink is followed; a FIFO or device is
    /// written into).
    #[arg(short, long, value_name = "OUT.svg")]
    pub output: PathBuf,
    /// The Botworld file the run used; default: the embedded world.
    #[arg(long, value_name = "WORLD.ron")]
    pub world: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The program: a `.tr` source or a compiled netlist.
    pub program: PathBuf,
    /// The Botworld file (RON); default: the embedded world.
    #[arg(long, value_name = "WORLD.ron")]
    pub world: Option<PathBuf>,
    /// How many random starts (each mode runs from the same ones).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub starts: u64,
    /// The seed the starts are derived from.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// The modes to run, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [ModeArg::Crisp, ModeArg::Fuzzy])]
    pub mode: Vec<ModeArg>,
    /// Threads to run on (default: one per core).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..1024))]
    pub jobs: Option<u64>,
    /// Write one CSV row per run here.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: Option<PathBuf>,
    /// Stop each run after N ticks without the goal.
    #[arg(long, value_name = "N", default_value_t = 5000)]
    pub ticks: u64,
    /// The T-norm for `&` and activations, with its dual S-norm for `|`.
    #[arg(long, value_enum, default_value_t = TNormArg::Min)]
    pub tnorm: TNormArg,
    /// How contributions to one channel are combined.
    #[arg(long, value_enum, default_value_t = BlendArg::Sum)]
    pub blend: BlendArg,
    /// Crisp threshold in (0, 1]: a truth value >= X counts as true.
    #[arg(long, value_name = "X", default_value_t = 1.0, value_parser = parse_cut)]
    pub cut: f64,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
}

#[derive(Debug, Args)]
pub struct PerceptsArgs {
    /// The Botworld file (RON); default: the embedded world.
    #[arg(long, value_name = "WORLD.ron")]
    pub world: Option<PathBuf>,
    /// One JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The program: a `.tr` source (a netlist gets the logic checks only).
    pub program: PathBuf,
    /// Also check the program against this Botworld file.
    #[arg(long, value_name = "WORLD.ron")]
    pub world: Option<PathBuf>,
    /// Exit 1 when there are warnings, not only on errors.
    #[arg(long)]
    pub deny_warnings: bool,
    /// The crisp threshold the logic checks assume, in (0, 1].
    #[arg(long, value_name = "X", default_value_t = 1.0, value_parser = parse_cut)]
    pub cut: f64,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
}

/// `trc bench --ticks` when not given.
pub const DEFAULT_TICKS: u64 = 100_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Engine {
    /// The compiled EISA netlist, by the fast evaluator (as `run` and `eval` use it).
    Netlist,
    /// A tree-walking interpreter over the program, as T-R systems run today.
    Interp,
    /// The naive semantic circuit (Katz, figure 2b): O(n²) gates per instance.
    Naive,
}

impl Engine {
    pub fn name(self) -> &'static str {
        match self {
            Engine::Netlist => "netlist",
            Engine::Interp => "interp",
            Engine::Naive => "naive",
        }
    }
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The program: a `.tr` source (any engine) or a compiled netlist (`netlist` only).
    pub program: PathBuf,
    #[command(flatten)]
    pub eval: EvalArgs,
    /// How many ticks to time.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_TICKS,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub ticks: u64,
    /// Which engine evaluates the program.
    #[arg(long, value_enum, default_value_t = Engine::Netlist)]
    pub engine: Engine,
    /// One JSON object instead of a readable line.
    #[arg(long)]
    pub json: bool,
    /// The entry sequence (default: the one marked `main`, else the only one).
    #[arg(long, value_name = "NAME")]
    pub entry: Option<String>,
    /// Seconds between ticks: tick N (from 0, the warm-up first) is at N × dt,
    /// so that `min_time` timers and timed steps run out and restart as in a run.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.1, value_parser = positive_seconds)]
    pub dt: f64,
}
