//! The interface between the runner and a simulated world, and Botworld's
//! implementation of it.

use trc_botworld::{Commands, PerceptArg, PerceptKind};
use trc_ir::ArgValue;

/// The kind of value a percept delivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A truth value in [0, 1].
    Truth,
    /// Any finite number.
    Number,
}

/// One action channel of a world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorldChannel {
    pub name: &'static str,
    /// Shown in traces only when the program uses it (Botworld's `release`).
    pub optional: bool,
}

/// One field of a world's state snapshot, as traces show it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StateValue {
    Number(f64),
    /// An index into [`World::labels`] (e.g. the name of the held bar).
    Label(usize),
    /// Nothing (JSON `null`, an empty CSV cell, `-` in a table).
    Null,
}

/// A world a T-R program can run in. Everything with names happens once at
/// binding time; the per-tick methods ([`World::sense`], [`World::apply`],
/// [`World::snapshot`]) work on ids and indices only.
pub trait World {
    /// A resolved percept, cheap to copy.
    type Percept: Copy;

    /// Every percept name the world knows (for "did you mean" hints).
    fn percept_names(&self) -> Vec<&'static str>;
    /// Resolves a percept with its arguments once. `Err` explains why.
    fn bind_percept(&self, name: &str, args: &[ArgValue]) -> Result<(Self::Percept, Kind), String>;
    /// The percept's current value.
    fn sense(&self, percept: Self::Percept) -> f64;
    /// The world's action channels, in the order [`World::apply`] takes them.
    fn channels(&self) -> &'static [WorldChannel];
    /// Applies one tick's blended commands (one per channel) for `dt`;
    /// returns whether motion was blocked.
    fn apply(&mut self, commands: &[f64]) -> bool;
    /// Seconds per tick.
    fn dt(&self) -> f64;
    /// Names of the state fields, `group.field` (e.g. `bot.x`), in order.
    fn state_fields(&self) -> &'static [&'static str];
    /// Names that [`StateValue::Label`] indexes; fixed for a run.
    fn labels(&self) -> Vec<String>;
    /// Writes the current state, one value per [`World::state_fields`].
    fn snapshot(&self, out: &mut [StateValue]);
}

/// Botworld as a runner world.
#[derive(Debug, Clone)]
pub struct Botworld(pub trc_botworld::World);

const BOT_CHANNELS: [WorldChannel; 4] = [
    WorldChannel {
        name: "move",
        optional: false,
    },
    WorldChannel {
        name: "rotate",
        optional: false,
    },
    WorldChannel {
        name: "grab",
        optional: false,
    },
    WorldChannel {
        name: "release",
        optional: true,
    },
];

const BOT_FIELDS: [&str; 4] = ["bot.x", "bot.y", "bot.heading", "bot.holding"];

impl World for Botworld {
    type Percept = trc_botworld::PerceptId;

    fn percept_names(&self) -> Vec<&'static str> {
        trc_botworld::World::percept_names()
            .iter()
            .map(|(n, _)| *n)
            .collect()
    }

    fn bind_percept(&self, name: &str, args: &[ArgValue]) -> Result<(Self::Percept, Kind), String> {
        let args: Vec<PerceptArg> = args
            .iter()
            .map(|a| match a {
                ArgValue::Number(x) => PerceptArg::Number(*x),
                ArgValue::Name(n) => PerceptArg::Name(n.clone()),
            })
            .collect();
        let (id, kind) = self.0.resolve_percept(name, &args)?;
        Ok((
            id,
            match kind {
                PerceptKind::Truth => Kind::Truth,
                PerceptKind::Numeric => Kind::Number,
            },
        ))
    }

    fn sense(&self, percept: Self::Percept) -> f64 {
        self.0.sense(percept)
    }

    fn channels(&self) -> &'static [WorldChannel] {
        &BOT_CHANNELS
    }

    fn apply(&mut self, commands: &[f64]) -> bool {
        self.0.step(&Commands::from_channels(commands)).blocked
    }

    fn dt(&self) -> f64 {
        self.0.dt()
    }

    fn state_fields(&self) -> &'static [&'static str] {
        &BOT_FIELDS
    }

    fn labels(&self) -> Vec<String> {
        self.0.bars().iter().map(|b| b.name.clone()).collect()
    }

    fn snapshot(&self, out: &mut [StateValue]) {
        let bot = self.0.bot_state();
        out[0] = StateValue::Number(bot.position.x);
        out[1] = StateValue::Number(bot.position.y);
        out[2] = StateValue::Number(bot.heading);
        out[3] = self.0.holding().map_or(StateValue::Null, StateValue::Label);
    }
}
