//! What a run did, counted as it goes: the summary line's `blocked_ticks`,
//! `faults` and `rule_ticks`, and the few facts from which `trc run`
//! explains a run that ended without the goal (which rule led at the end
//! and for how long, what the bot was blocked by, a stall, an oscillation
//! between two rules).
//!
//! Everything here is sized when the run is set up and updated per tick
//! without allocating; the explanation's text is made once, at the end.

use trc_eval::Engine;
use trc_ir::Netlist;

/// Activations below this count as 0 in traces and summaries: a rule with
/// activation 5e-14 (a product T-norm's tail, a Łukasiewicz rounding) is
/// not listed as active, leads nothing and is no reason for a command.
pub const ACTIVATION_FLOOR: f64 = 1e-9;

/// A command whose magnitude is below this moves nothing one can see: the
/// bot covers under 0.1 mm per tick at Botworld's default speed.
pub const STILL_COMMAND: f64 = 1e-3;

/// A stretch of still commands at least this long (ticks) is a stall worth
/// saying (5 s at Botworld's default dt).
pub const STALL_TICKS: u64 = 50;

/// Switches of the leading rule between the same two rules, one after the
/// other, that make an oscillation worth saying.
pub const OSCILLATION_SWITCHES: u64 = 20;

const NONE: u32 = u32::MAX;

/// A stretch of ticks: from `start`, `len` ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stretch {
    pub start: u64,
    pub len: u64,
}

/// The longest stall: the stretch, and the two most active leaf rules at
/// its first tick (block index and activation), if any.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stall {
    pub stretch: Stretch,
    pub rules: [Option<(u32, f64)>; 2],
}

/// An episode of the leading rule switching back and forth between `a`
/// and `b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Oscillation {
    pub a: u32,
    pub b: u32,
    pub switches: u64,
    pub stretch: Stretch,
}

/// The run's counts (see the module docs).
#[derive(Debug, Clone)]
pub struct Stats {
    /// Ticks whose motion was blocked.
    pub blocked_ticks: u64,
    /// Faults of all ticks (`Engine::faults`, CONTRACT-2 §4).
    pub faults: u64,
    /// Per block: the ticks on which it had the greatest activation of its
    /// instance (the first on a tie; none when all are below the floor).
    pub rule_ticks: Vec<u64>,
    /// Per contact of the environment: the blocked ticks it stopped.
    pub blocked_by: Vec<u64>,
    /// Blocks that call no sub-sequence: the rules whose actions act.
    leaf: Vec<bool>,
    /// Per instance: this tick's greatest activation and its block.
    best: Vec<(f64, u32)>,
    touched: Vec<u32>,
    ticks: u64,
    /// The leaf rule with the greatest activation (first on a tie) this
    /// tick, since when, and the one it took over from.
    lead: u32,
    lead_since: u64,
    prev_lead: u32,
    /// The current back-and-forth between `prev_lead` and `lead`.
    alternation: Option<Oscillation>,
    longest_oscillation: Option<Oscillation>,
    still: Option<Stall>,
    longest_stall: Option<Stall>,
}

impl Stats {
    /// Counts for a run of `netlist` in an environment with `contacts`
    /// things that can block a move.
    pub fn new(netlist: &Netlist, contacts: usize) -> Stats {
        let mut leaf = vec![true; netlist.blocks.len()];
        for instance in &netlist.instances {
            if let Some(caller) = instance.caller {
                leaf[caller as usize] = false;
            }
        }
        Stats {
            blocked_ticks: 0,
            faults: 0,
            rule_ticks: vec![0; netlist.blocks.len()],
            blocked_by: vec![0; contacts],
            leaf,
            best: vec![(0.0, NONE); netlist.instances.len()],
            touched: Vec::with_capacity(netlist.instances.len()),
            ticks: 0,
            lead: NONE,
            lead_since: 0,
            prev_lead: NONE,
            alternation: None,
            longest_oscillation: None,
            still: None,
            longest_stall: None,
        }
    }

    /// Counts one evaluated tick: `commands` are the shown channels'
    /// blended commands, `contact` what blocked the move (when blocked).
    pub fn record(
        &mut self,
        engine: &(dyn Engine<'_> + '_),
        commands: impl Iterator<Item = f64>,
        blocked: bool,
        contact: Option<usize>,
    ) {
        let tick = self.ticks;
        self.ticks += 1;
        self.faults += engine.faults().len() as u64;
        if blocked {
            self.blocked_ticks += 1;
            if let Some(n) = contact.and_then(|c| self.blocked_by.get_mut(c)) {
                *n += 1;
            }
        }
        // The leading leaf rule and each instance's greatest activation.
        let mut lead = (0.0, NONE);
        let mut second = (0.0, NONE);
        let blocks = &engine.netlist().blocks;
        let (sparse, dense) = match engine.fired() {
            Some(fired) => (Some(fired.iter().copied()), None),
            None => (None, Some(0..blocks.len() as u32)),
        };
        for b in sparse
            .into_iter()
            .flatten()
            .chain(dense.into_iter().flatten())
        {
            let a = engine.activation(b);
            // Below the floor, or NaN (which no engine should give).
            if a.is_nan() || a < ACTIVATION_FLOOR {
                continue;
            }
            let block = &blocks[b as usize];
            let instance = block.instance as usize;
            let best = &mut self.best[instance];
            if best.1 == NONE {
                self.touched.push(block.instance);
            }
            if best.1 == NONE || a > best.0 {
                *best = (a, b);
            }
            if self.leaf[b as usize] {
                if lead.1 == NONE || a > lead.0 {
                    second = lead;
                    lead = (a, b);
                } else if second.1 == NONE || a > second.0 {
                    second = (a, b);
                }
            }
        }
        for &i in &self.touched {
            let (_, b) = std::mem::replace(&mut self.best[i as usize], (0.0, NONE));
            self.rule_ticks[b as usize] += 1;
        }
        self.touched.clear();
        self.lead_changes(lead.1, tick);
        // A stall: every command still.
        let mut still = true;
        for c in commands {
            still &= c.abs() < STILL_COMMAND;
        }
        match (&mut self.still, still) {
            (Some(s), true) => s.stretch.len += 1,
            (None, true) => {
                let rule = |(a, b): (f64, u32)| (b != NONE).then_some((b, a));
                self.still = Some(Stall {
                    stretch: Stretch {
                        start: tick,
                        len: 1,
                    },
                    rules: [rule(lead), rule(second)],
                });
            }
            (_, false) => self.end_stall(),
        }
    }

    fn lead_changes(&mut self, lead: u32, tick: u64) {
        if lead == self.lead {
            return;
        }
        // Back to the rule before: the back-and-forth goes on.
        let continues = lead == self.prev_lead && lead != NONE && self.lead != NONE;
        match &mut self.alternation {
            Some(o) if continues => {
                o.switches += 1;
                o.stretch.len = tick + 1 - o.stretch.start;
            }
            _ => {
                self.end_oscillation();
                if self.lead != NONE && lead != NONE {
                    self.alternation = Some(Oscillation {
                        a: self.lead,
                        b: lead,
                        switches: 1,
                        stretch: Stretch {
                            start: self.lead_since,
                            len: tick + 1 - self.lead_since,
                        },
                    });
                }
            }
        }
        self.prev_lead = self.lead;
        self.lead = lead;
        self.lead_since = tick;
    }

    fn end_oscillation(&mut self) {
        if let Some(o) = self.alternation.take()
            && self
                .longest_oscillation
                .is_none_or(|l| o.switches > l.switches)
        {
            self.longest_oscillation = Some(o);
        }
    }

    fn end_stall(&mut self) {
        if let Some(s) = self.still.take()
            && self
                .longest_stall
                .is_none_or(|l| s.stretch.len > l.stretch.len)
        {
            self.longest_stall = Some(s);
        }
    }

    /// The leaf rule that led on the last tick and since when (`None` when
    /// no rule was active).
    pub fn lead(&self) -> Option<(u32, Stretch)> {
        (self.lead != NONE).then_some((
            self.lead,
            Stretch {
                start: self.lead_since,
                len: self.ticks - self.lead_since,
            },
        ))
    }

    /// The longest stretch of still commands, if any.
    pub fn stall(&self) -> Option<Stall> {
        let current = self.still;
        match (current, self.longest_stall) {
            (Some(c), Some(l)) if l.stretch.len >= c.stretch.len => Some(l),
            (Some(c), _) => Some(c),
            (None, l) => l,
        }
    }

    /// The back-and-forth between two rules with the most switches.
    pub fn oscillation(&self) -> Option<Oscillation> {
        match (self.alternation, self.longest_oscillation) {
            (Some(c), Some(l)) if l.switches >= c.switches => Some(l),
            (Some(c), _) => Some(c),
            (None, l) => l,
        }
    }

    /// Ticks evaluated.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// What a user can act on after a run that ended without the goal, a
    /// line each: the rule that led at the end and for how long, what
    /// blocked the bot, a stall, an oscillation. `contacts` names what
    /// [`Stats::blocked_by`] counts.
    pub fn explain(&self, netlist: &Netlist, contacts: &[String]) -> Vec<String> {
        let rule = |b: u32| {
            let block = &netlist.blocks[b as usize];
            format!(
                "`{}` ({} -> {})",
                netlist.block_id(block),
                block.condition,
                block.action
            )
        };
        let id = |b: u32| netlist.block_id(&netlist.blocks[b as usize]).to_string();
        let ticks = |n: u64| {
            if n == 1 {
                "1 tick".to_string()
            } else {
                format!("{n} ticks")
            }
        };
        let mut lines = Vec::new();
        let oscillation = self
            .oscillation()
            .filter(|o| o.switches >= OSCILLATION_SWITCHES);
        let oscillation_line = |o: &Oscillation| {
            format!(
                "oscillated between `{}` and `{}`: {} switches in ticks {}–{}",
                id(o.a),
                id(o.b),
                o.switches,
                o.stretch.start,
                o.stretch.start + o.stretch.len - 1
            )
        };
        // An oscillation that lasts to the end is what the end was: the
        // rule that happened to lead the last swing ("led the last 1 tick")
        // says nothing, so the oscillation comes first in its place.
        let to_the_end = oscillation
            .as_ref()
            .filter(|o| o.stretch.start + o.stretch.len == self.ticks);
        match (to_the_end, self.lead()) {
            (Some(o), _) => lines.push(oscillation_line(o)),
            (None, Some((b, s))) => lines.push(format!(
                "rule {} led the last {} (from tick {})",
                rule(b),
                ticks(s.len),
                s.start
            )),
            (None, None) if self.ticks > 0 => {
                lines.push("no rule was active on the last tick".into())
            }
            (None, None) => {}
        }
        if self.blocked_ticks > 0 {
            let mut by: Vec<(u64, usize)> = self
                .blocked_by
                .iter()
                .enumerate()
                .filter(|(_, n)| **n > 0)
                .map(|(i, n)| (*n, i))
                .collect();
            by.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
            let what: Vec<String> = by
                .iter()
                .take(3)
                .filter_map(|&(n, i)| Some(format!("{n} against {}", contacts.get(i)?)))
                .collect();
            let against = if what.is_empty() {
                String::new()
            } else {
                format!(": {}", what.join(", "))
            };
            lines.push(format!(
                "blocked on {} of {}{against}",
                self.blocked_ticks,
                ticks(self.ticks)
            ));
        }
        if let Some(s) = self.stall()
            && s.stretch.len >= STALL_TICKS
        {
            let active: Vec<String> = s
                .rules
                .iter()
                .flatten()
                .map(|&(b, a)| format!("`{}` ({})", id(b), short(a)))
                .collect();
            let with = match active.len() {
                0 => ", no rule active".to_string(),
                1 => format!(", led by {}", active[0]),
                _ => format!(", led by {}", active.join(" and ")),
            };
            lines.push(format!(
                "stalled: every command below {STILL_COMMAND} for {} (ticks {}–{}){with}",
                ticks(s.stretch.len),
                s.stretch.start,
                s.stretch.start + s.stretch.len - 1
            ));
        }
        if to_the_end.is_none()
            && let Some(o) = &oscillation
        {
            lines.push(oscillation_line(o));
        }
        lines
    }
}

/// An activation in three significant digits, never rounded to `0.000`.
pub fn short(a: f64) -> String {
    if a == 0.0 || (1e-3..1e4).contains(&a.abs()) {
        format!("{a:.3}")
    } else {
        format!("{a:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn short_never_rounds_a_small_activation_to_zero() {
        assert_eq!(short(0.25), "0.250");
        assert_eq!(short(1.0), "1.000");
        assert_eq!(short(5e-14), "5.00e-14");
        assert_eq!(short(9.67e-4), "9.67e-4");
        assert_eq!(short(0.0), "0.000");
    }
}
