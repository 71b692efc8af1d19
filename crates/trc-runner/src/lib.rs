//! Running a compiled EISA netlist against a world, tick by tick.
//!
//! [`Runner::new`] binds the netlist to a [`World`] once: every input to a
//! world percept (by name and arguments, with a kind check) and every
//! channel to a world channel. [`Runner::step`] then does one tick without
//! string work or allocation: read the percepts, evaluate the circuit, route
//! the blended commands to the world's channels, and — unless the goal holds —
//! apply them for `dt`. [`run`] drives the loop and streams each tick to a
//! [`trace::Sink`]; `docs/running.md` describes the loop and the formats.
//!
//! This crate does no file I/O: callers pass the netlist, the world and a
//! `Write` sink.

pub mod trace;
pub mod world;

pub use world::{Botworld, Kind, StateValue, World, WorldChannel};

use trc_diagnostics::{nearest_names, quote_list};
use trc_netlist::ir::{InputKind, Netlist};
use trc_netlist::{Engine, EvalOptions, Mode, State};

/// Why a netlist cannot run in a world.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BindError(pub String);

impl std::fmt::Display for BindError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BindError {}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The entry sequence's first condition held.
    Goal,
    /// `--ticks` ticks passed without the goal.
    Ticks,
}

/// The summary of a run: with the goal at tick k, `ticks` = k (the number of
/// ticks whose commands acted on the world) and `time` = k·dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub end: End,
    pub ticks: u64,
    pub time: f64,
}

/// What one tick computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    pub tick: u64,
    /// tick·dt, rounded to 1e-9 s.
    pub time: f64,
    /// The goal held: the commands were not applied.
    pub goal: bool,
    /// The commands were applied and motion was blocked.
    pub blocked: bool,
}

/// Rounds to 1e-9, so that times and positions print cleanly.
pub fn round9(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if r.is_finite() { r + 0.0 } else { x }
}

/// A netlist bound to a world, with its buffers.
pub struct Runner<'n, W: World> {
    world: W,
    evaluator: Box<dyn Engine<'n> + 'n>,
    /// What the program keeps from one tick to the next.
    memory: State,
    percepts: Vec<W::Percept>,
    inputs: Vec<f64>,
    /// Netlist channel -> world channel.
    routes: Vec<usize>,
    /// Blended commands per world channel.
    commands: Vec<f64>,
    /// World channels shown in traces.
    shown: Vec<usize>,
    state: Vec<StateValue>,
    labels: Vec<String>,
    tick: u64,
}

impl<'n, W: World> Runner<'n, W> {
    /// Binds `netlist` to `world`.
    pub fn new(netlist: &'n Netlist, world: W, options: EvalOptions) -> Result<Self, BindError> {
        let names = world.percept_names();
        let mut percepts = Vec::with_capacity(netlist.inputs.len());
        for input in &netlist.inputs {
            if !names.contains(&input.name.as_str()) {
                let near = nearest_names(&input.name, names.iter().copied());
                return Err(BindError(if near.is_empty() {
                    format!(
                        "the world has no percept `{}`; its percepts are {}",
                        input.name,
                        quote_list(&names)
                    )
                } else {
                    format!(
                        "the world has no percept `{}`; did you mean {}?",
                        input.name,
                        quote_list(&near)
                    )
                }));
            }
            let (id, kind) = world
                .bind_percept(&input.name, &input.args)
                .map_err(BindError)?;
            match (input.kind, kind) {
                (InputKind::Truth, Kind::Number) => {
                    return Err(BindError(format!(
                        "`{}` is a numeric percept, but the program uses it as a truth value; \
                         compare it (`{} < 1.5`) or use a membership function (`down({}, 1, 2)`)",
                        input.key, input.key, input.key
                    )));
                }
                (InputKind::Number, Kind::Truth) => {
                    return Err(BindError(format!(
                        "`{}` is a truth percept, but the program uses it as a number; \
                         use it as a condition instead",
                        input.key
                    )));
                }
                _ => {}
            }
            percepts.push(id);
        }
        let channels = world.channels();
        let mut routes = Vec::with_capacity(netlist.channels.len());
        for channel in &netlist.channels {
            match channels.iter().position(|c| c.name == channel.key) {
                Some(i) => routes.push(i),
                None => {
                    let base = channel.key.split('(').next().unwrap_or(&channel.key);
                    let known: Vec<&str> = channels.iter().map(|c| c.name).collect();
                    let near = nearest_names(base, known.iter().copied());
                    let hint = if near.is_empty() {
                        format!("its actions are {}", quote_list(&known))
                    } else {
                        format!("did you mean {}?", quote_list(&near))
                    };
                    return Err(BindError(format!(
                        "the world has no primitive action `{}`; {hint}",
                        channel.key
                    )));
                }
            }
        }
        let shown = channels
            .iter()
            .enumerate()
            .filter(|(i, c)| !c.optional || routes.contains(i))
            .map(|(i, _)| i)
            .collect();
        let state = vec![StateValue::Null; world.state_fields().len()];
        let labels = world.labels();
        Ok(Runner {
            evaluator: trc_netlist::engine(netlist, options),
            memory: State::new(netlist),
            inputs: vec![0.0; percepts.len()],
            percepts,
            routes,
            commands: vec![0.0; channels.len()],
            shown,
            state,
            labels,
            world,
            tick: 0,
        })
    }

    pub fn world(&self) -> &W {
        &self.world
    }

    pub fn world_mut(&mut self) -> &mut W {
        &mut self.world
    }

    pub fn into_world(self) -> W {
        self.world
    }

    /// The evaluator, holding the last tick's activations.
    pub fn evaluator(&self) -> &(dyn Engine<'n> + 'n) {
        &*self.evaluator
    }

    /// The last tick's blended commands, one per world channel.
    pub fn commands(&self) -> &[f64] {
        &self.commands
    }

    /// Indices of the world channels that traces show.
    pub fn shown_channels(&self) -> &[usize] {
        &self.shown
    }

    /// The state at the start of the last tick, one value per state field.
    pub fn state(&self) -> &[StateValue] {
        &self.state
    }

    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The number of ticks stepped so far.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// Whether the last evaluation reached the goal: K1 (after the crisp
    /// cut in crisp mode, raw in fuzzy mode) is at least the cut.
    fn goal(&self) -> bool {
        let options = self.evaluator.options();
        let k1 = self.evaluator.goal();
        match options.mode {
            Mode::Crisp => k1 >= 1.0,
            Mode::Fuzzy => k1 >= options.cut,
        }
    }

    /// One tick: snapshot, sense, evaluate, route; apply unless the goal holds.
    pub fn step(&mut self) -> Tick {
        let tick = self.tick;
        self.world.snapshot(&mut self.state);
        for (slot, &p) in self.inputs.iter_mut().zip(&self.percepts) {
            *slot = self.world.sense(p);
        }
        let time = tick as f64 * self.world.dt();
        self.evaluator.step(&self.inputs, time, &mut self.memory);
        self.commands.fill(0.0);
        for (&route, &v) in self.routes.iter().zip(self.evaluator.commands()) {
            self.commands[route] = v;
        }
        let goal = self.goal();
        let blocked = if goal {
            false
        } else {
            self.tick += 1;
            self.world.apply(&self.commands)
        };
        Tick {
            tick,
            time: round9(tick as f64 * self.world.dt()),
            goal,
            blocked,
        }
    }

    /// The summary after `ticks` ticks ended as `end`.
    fn summary(&self, end: End) -> Summary {
        Summary {
            end,
            ticks: self.tick,
            time: round9(self.tick as f64 * self.world.dt()),
        }
    }
}

/// Runs until the goal or `max_ticks` ticks, streaming every tick and the
/// summary to `sink`.
pub fn run<W: World, S: trace::Sink>(
    runner: &mut Runner<'_, W>,
    max_ticks: u64,
    sink: &mut S,
) -> std::io::Result<Summary> {
    sink.begin(runner)?;
    while runner.ticks() < max_ticks {
        let tick = runner.step();
        sink.tick(runner, &tick)?;
        if tick.goal {
            let summary = runner.summary(End::Goal);
            sink.end(&summary)?;
            return Ok(summary);
        }
    }
    let summary = runner.summary(End::Ticks);
    sink.end(&summary)?;
    Ok(summary)
}
