//! Trace formats: JSON lines, CSV, an aligned table, or the summary only.
//!
//! Every writer streams: one record per tick goes straight to the `Write`
//! it wraps (buffer it yourself), nothing is kept between ticks. Keys and
//! columns come in a fixed order, so the same run prints the same bytes.

use std::io::{self, Write};

use crate::{End, Runner, StateValue, Summary, Tick, World, round9};

/// Receives a run as it happens.
pub trait Sink {
    fn begin<W: World>(&mut self, runner: &Runner<'_, W>) -> io::Result<()>;
    fn tick<W: World>(&mut self, runner: &Runner<'_, W>, tick: &Tick) -> io::Result<()>;
    fn end(&mut self, summary: &Summary) -> io::Result<()>;
}

/// The output formats of `trc run --format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Table,
    Jsonl,
    Csv,
    None,
}

/// A sink that writes one of the [`Format`]s to `out`.
pub struct Writer<O: Write> {
    format: Format,
    out: O,
    /// State fields grouped for JSON: (group, [(field, index)]).
    groups: Vec<(String, Vec<(String, usize)>)>,
}

impl<O: Write> Writer<O> {
    pub fn new(format: Format, out: O) -> Self {
        Writer {
            format,
            out,
            groups: Vec::new(),
        }
    }

    pub fn into_inner(self) -> O {
        self.out
    }
}

/// The human summary: `goal after 361 ticks (36.1 s)`.
pub fn summary_line(s: &Summary) -> String {
    let what = match s.end {
        End::Goal => "goal after",
        End::Ticks => "no goal after",
    };
    let unit = if s.ticks == 1 { "tick" } else { "ticks" };
    format!("{what} {} {unit} ({} s)", s.ticks, s.time)
}

fn num(out: &mut impl Write, v: f64) -> io::Result<()> {
    serde_json::to_writer(&mut *out, &(v + 0.0)).map_err(io::Error::other)
}

fn string(out: &mut impl Write, s: &str) -> io::Result<()> {
    serde_json::to_writer(&mut *out, s).map_err(io::Error::other)
}

impl<O: Write> Sink for Writer<O> {
    fn begin<W: World>(&mut self, runner: &Runner<'_, W>) -> io::Result<()> {
        let fields = runner.world().state_fields();
        self.groups.clear();
        for (i, f) in fields.iter().enumerate() {
            let (group, field) = f.split_once('.').unwrap_or(("state", f));
            match self.groups.iter_mut().find(|(g, _)| g == group) {
                Some((_, members)) => members.push((field.to_string(), i)),
                None => self
                    .groups
                    .push((group.to_string(), vec![(field.to_string(), i)])),
            }
        }
        let channels = runner.world().channels();
        let out = &mut self.out;
        match self.format {
            Format::Csv => {
                out.write_all(b"tick,time")?;
                for f in fields {
                    write!(out, ",{f}")?;
                }
                out.write_all(b",blocked,active")?;
                for &c in runner.shown_channels() {
                    write!(out, ",commands.{}", channels[c].name)?;
                }
                out.write_all(b"\n")
            }
            Format::Table => {
                write!(out, "{:>6} {:>8}", "tick", "time")?;
                for f in fields {
                    let short = f.rsplit('.').next().unwrap_or(f);
                    write!(out, " {short:>8}")?;
                }
                for &c in runner.shown_channels() {
                    write!(out, " {:>7}", channels[c].name)?;
                }
                out.write_all(b"  active\n")
            }
            Format::Jsonl | Format::None => Ok(()),
        }
    }

    fn tick<W: World>(&mut self, runner: &Runner<'_, W>, tick: &Tick) -> io::Result<()> {
        let channels = runner.world().channels();
        let state = runner.state();
        let labels = runner.labels();
        let netlist = runner.evaluator().netlist();
        let out = &mut self.out;
        match self.format {
            Format::None => Ok(()),
            Format::Jsonl => {
                write!(out, "{{\"tick\":{},\"time\":", tick.tick)?;
                num(out, tick.time)?;
                for (group, members) in &self.groups {
                    out.write_all(b",")?;
                    string(out, group)?;
                    out.write_all(b":{")?;
                    for (k, (field, i)) in members.iter().enumerate() {
                        if k > 0 {
                            out.write_all(b",")?;
                        }
                        string(out, field)?;
                        out.write_all(b":")?;
                        match state[*i] {
                            StateValue::Number(v) => num(out, round9(v))?,
                            StateValue::Label(l) => string(out, &labels[l])?,
                            StateValue::Null => out.write_all(b"null")?,
                        }
                    }
                    out.write_all(b"}")?;
                }
                out.write_all(b",\"active\":{")?;
                for (k, (block, a)) in runner.evaluator().active().enumerate() {
                    if k > 0 {
                        out.write_all(b",")?;
                    }
                    string(out, &netlist.block_id(block).to_string())?;
                    out.write_all(b":")?;
                    num(out, a)?;
                }
                out.write_all(b"},\"commands\":{")?;
                for (k, &c) in runner.shown_channels().iter().enumerate() {
                    if k > 0 {
                        out.write_all(b",")?;
                    }
                    string(out, channels[c].name)?;
                    out.write_all(b":")?;
                    num(out, runner.commands()[c])?;
                }
                out.write_all(b"}")?;
                if tick.blocked {
                    out.write_all(b",\"blocked\":true")?;
                }
                out.write_all(b"}\n")
            }
            Format::Csv => {
                write!(out, "{},", tick.tick)?;
                num(out, tick.time)?;
                for v in state {
                    out.write_all(b",")?;
                    match *v {
                        StateValue::Number(v) => num(out, round9(v))?,
                        // Labels are identifiers: no commas or quotes.
                        StateValue::Label(l) => out.write_all(labels[l].as_bytes())?,
                        StateValue::Null => {}
                    }
                }
                write!(out, ",{},", tick.blocked)?;
                for (k, (block, a)) in runner.evaluator().active().enumerate() {
                    if k > 0 {
                        out.write_all(b";")?;
                    }
                    write!(out, "{}=", netlist.block_id(block))?;
                    num(out, a)?;
                }
                for &c in runner.shown_channels() {
                    out.write_all(b",")?;
                    num(out, runner.commands()[c])?;
                }
                out.write_all(b"\n")
            }
            Format::Table => {
                write!(out, "{:>6} {:>8.3}", tick.tick, tick.time)?;
                for v in state {
                    match *v {
                        StateValue::Number(v) => write!(out, " {:>8.3}", v + 0.0)?,
                        StateValue::Label(l) => write!(out, " {:>8}", labels[l])?,
                        StateValue::Null => write!(out, " {:>8}", "-")?,
                    }
                }
                for &c in runner.shown_channels() {
                    write!(out, " {:>7.3}", runner.commands()[c] + 0.0)?;
                }
                out.write_all(b" ")?;
                let mut any = false;
                for (block, a) in runner.evaluator().active() {
                    any = true;
                    if a == 1.0 {
                        write!(out, " {}", netlist.block_id(block))?;
                    } else {
                        write!(out, " {}={:.3}", netlist.block_id(block), a)?;
                    }
                }
                if !any {
                    out.write_all(b" -")?;
                }
                if tick.blocked {
                    out.write_all(b"  (blocked)")?;
                }
                if tick.goal {
                    out.write_all(b"  (goal)")?;
                }
                out.write_all(b"\n")
            }
        }
    }

    fn end(&mut self, summary: &Summary) -> io::Result<()> {
        let out = &mut self.out;
        match self.format {
            Format::Jsonl => {
                let end = match summary.end {
                    End::Goal => "goal",
                    End::Ticks => "ticks",
                };
                write!(
                    out,
                    "{{\"end\":\"{end}\",\"ticks\":{},\"time\":",
                    summary.ticks
                )?;
                num(out, summary.time)?;
                out.write_all(b"}\n")?;
            }
            // CSV stays a pure table: the CLI prints the summary on stderr.
            Format::Csv => {}
            Format::Table | Format::None => writeln!(out, "{}", summary_line(summary))?,
        }
        out.flush()
    }
}
