//! CONTRACT-2 §5's steps 2 to 7 of a tick (`docs/netlist.md`, "State"):
//! each register's step, which discrete calls fire, the activation each
//! output acts with, the memory writes, the discrete outputs' previous
//! values and the registers' update, then the held bindings of CONTRACT-2
//! §6 (a chosen rule keeps the values it was bound to).
//!
//! One piece of code for every engine, generic over how it reads a gate's
//! value and a block's activation: the reference reads its value buffer,
//! the fast engines their activations and a small tape of the few gates
//! this code reads (step durations, discrete and written values). So the
//! engines are equal on the state by construction; only step 1, the gates
//! reading the state as leaves, is each engine's own.
//!
//! One exception, for speed: state of `or_while` and `min_time` alone
//! ([`Persist::is_plain`]), whose end of tick is step 7 alone. The fast
//! engines run it as [`Persist::update_plain`] (the same
//! `end_register`, without the loops over what is not there), and the
//! JIT's crisp table and fuzzy code compile it (`fast/jit.rs`,
//! `Emit::end_register`, the same step operation for operation), checked
//! against the reference slot by slot by `plain_registers_are_the_reference`
//! in `trc-baselines`' `state.rs`.
//!
//! Public (but hidden) so that `trc-baselines`' interpreter carries the
//! same state with the same code, which keeps its benchmark about walking a
//! tree against running compiled code.

use crate::eval::{P, REGISTER_SLOTS, START, STEP, STEP_START, State, current_step, held_at};
use trc_ir::*;

/// The scratch of steps 2 to 7, sized once for a netlist so that a tick
/// never allocates.
#[doc(hidden)]
#[derive(Debug, Clone)]
pub struct Persist {
    /// Per register, its step this tick and whether the step (or the
    /// rule's stretch) started on it.
    step: Vec<u32>,
    started: Vec<bool>,
    /// Per action output, whether a discrete one fires this tick.
    fire: Vec<bool>,
    /// Per action output, the slot of a discrete one's previous value
    /// (`u32::MAX` for the others).
    prev_slot: Vec<u32>,
    /// Where the memory starts in the state's slots.
    memory: usize,
    /// Per register, its block and whether it runs a timed sequence; the
    /// discrete outputs, in output order. So that a tick's loops visit
    /// only what keeps state, not every action output.
    registers: Vec<(BlockId, bool)>,
    timed: Vec<u32>,
    discrete: Vec<u32>,
    /// Where the held bindings (CONTRACT-2 §6) start in the state's slots.
    held: usize,
    /// The registers of instances called with numeric or `name` run-time
    /// arguments, each with its `fresh` gate ([`Register::fresh`]).
    fresh: Vec<(u32, NodeId)>,
}

impl Persist {
    pub fn new(netlist: &Netlist) -> Persist {
        let registers = netlist.registers.len();
        Persist {
            step: vec![0; registers],
            started: vec![false; registers],
            // Only discrete outputs fire: none without state.
            fire: vec![
                false;
                if netlist.is_stateful() {
                    netlist.actions.len()
                } else {
                    0
                }
            ],
            prev_slot: prev_slots(netlist),
            memory: REGISTER_SLOTS * registers,
            registers: netlist
                .registers
                .iter()
                .map(|r| (r.block, !r.steps.is_empty()))
                .collect(),
            timed: (0..registers as u32)
                .filter(|&r| !netlist.registers[r as usize].steps.is_empty())
                .collect(),
            discrete: (0..netlist.actions.len() as u32)
                .filter(|&i| netlist.actions[i as usize].discrete.is_some())
                .collect(),
            held: held_at(netlist),
            fresh: (0..registers as u32)
                .filter_map(|r| Some((r, netlist.registers[r as usize].fresh?)))
                .collect(),
        }
    }

    /// Steps 2 and 3: each register's step this tick, and which discrete
    /// outputs fire. `value` reads a gate of this tick, `act` a block's
    /// activation.
    ///
    /// First, a register whose instance's run-time arguments changed this
    /// tick (its `fresh` gate is 1) is reset, as an inactive instance's is
    /// (CONTRACT-2 §5, "Instances"): the instance is a new one. Its rule's
    /// `p` was already read as 0 by the gates (`Held ∧ ¬fresh`); the reset
    /// makes steps 2 to 7 (steps, discrete calls, writes, the stretch's
    /// start) see it so too.
    #[inline]
    pub fn select(
        &mut self,
        net: &Netlist,
        time: f64,
        state: &mut State,
        value: impl Fn(NodeId) -> f64,
        act: impl Fn(BlockId) -> f64,
    ) {
        for &(r, f) in &self.fresh {
            if value(f) >= 0.5 {
                let at = REGISTER_SLOTS * r as usize;
                reset_register(&mut state.slots_mut()[at..at + REGISTER_SLOTS]);
            }
        }
        let slots = state.slots();
        // Only a timed sequence's steps and starts are read before the
        // update (by its outputs and writes); a register without one stays
        // at step 0 and [`Self::update`] tests `p < 0.5` itself, which is
        // what `current_step` would give.
        for &r in &self.timed {
            let r = r as usize;
            let at = REGISTER_SLOTS * r;
            let (step, started) = current_step(
                &net.registers[r],
                &slots[at..at + REGISTER_SLOTS],
                time,
                &value,
            );
            self.step[r] = step;
            self.started[r] = started;
        }
        for &i in &self.discrete {
            let i = i as usize;
            let out = &net.actions[i];
            let Some(leader) = out.discrete else {
                continue;
            };
            if leader as usize != i {
                self.fire[i] = self.fire[leader as usize];
                continue;
            }
            let block = &net.blocks[out.block as usize];
            let r = block
                .register
                .expect("a discrete output's block keeps a register") as usize;
            let chosen = act(out.block) >= 0.5;
            let in_step = out.step.is_none_or(|k| self.step[r] == k);
            let begun =
                slots[REGISTER_SLOTS * r + P] < 0.5 || (out.step.is_some() && self.started[r]);
            let changed = || {
                net.actions[i..]
                    .iter()
                    .enumerate()
                    .take_while(|(_, o)| o.discrete == Some(leader))
                    .any(|(j, o)| {
                        let now = match o.value {
                            ActionValue::Const(v) => v,
                            ActionValue::Node(g) => value(g),
                        };
                        now.to_bits() != slots[self.prev_slot[i + j] as usize].to_bits()
                    })
            };
            self.fire[i] = chosen && in_step && (begun || changed());
        }
    }

    /// Step 4's activation of output `i` (`out`), whose block's activation
    /// is `a`: 0 outside its step, 1 or 0 for a discrete one, else `a`.
    #[inline]
    pub fn acting(&self, net: &Netlist, i: usize, out: &ActionOutput, a: f64) -> f64 {
        if out.discrete.is_some() {
            return if self.fire[i] { 1.0 } else { 0.0 };
        }
        match out.step {
            Some(k) => {
                let r = net.blocks[out.block as usize].register;
                if r.is_some_and(|r| self.step[r as usize] == k) {
                    a
                } else {
                    0.0
                }
            }
            None => a,
        }
    }

    /// Steps 5 to 7, the end of a tick: memory writes in rule order,
    /// discrete outputs' values, then each register from its block's
    /// activation.
    #[inline]
    pub fn update(
        &self,
        net: &Netlist,
        time: f64,
        state: &mut State,
        value: impl Fn(NodeId) -> f64,
        act: impl Fn(BlockId) -> f64,
    ) {
        let slots = state.slots_mut();
        let memory = self.memory;
        for w in &net.writes {
            let r = w.register as usize;
            let chosen = act(net.registers[r].block) >= 0.5;
            let begun = match w.step {
                None => slots[REGISTER_SLOTS * r + P] < 0.5,
                Some(k) => self.step[r] == k && self.started[r],
            };
            if !(chosen && begun) {
                continue;
            }
            let v = match w.value {
                ActionValue::Const(v) => v,
                ActionValue::Node(g) => value(g),
            };
            if v.is_finite() {
                slots[memory + w.memory as usize] = v;
            }
        }
        for &i in &self.discrete {
            slots[self.prev_slot[i as usize] as usize] = match net.actions[i as usize].value {
                ActionValue::Const(v) => v,
                ActionValue::Node(g) => value(g),
            };
        }
        for (r, &(block, timed)) in self.registers.iter().enumerate() {
            let s = &mut slots[REGISTER_SLOTS * r..REGISTER_SLOTS * (r + 1)];
            let started = if timed { self.started[r] } else { s[P] < 0.5 };
            end_register(s, act(block), started, self.step[r], time);
        }
        // A rule chosen this tick holds the values it was bound to
        // (CONTRACT-2 §5.3 with §6): each held binding's slot takes its
        // selector's value, after the registers' update.
        for (k, h) in net.tables.held.iter().enumerate() {
            if act(net.registers[h.register as usize].block) >= 0.5 {
                slots[self.held + k] = value(h.value);
            }
        }
    }
}

impl Persist {
    /// Whether steps 2 to 7 are the registers' update alone: no timed
    /// sequence, discrete output, memory write or held binding (`or_while`
    /// and `min_time` only), so that [`Self::update_plain`] may replace
    /// [`Self::select`] and [`Self::update`].
    pub fn is_plain(&self, net: &Netlist) -> bool {
        self.timed.is_empty()
            && self.discrete.is_empty()
            && net.writes.is_empty()
            && net.tables.held.is_empty()
            && self.fresh.is_empty()
    }

    /// [`Self::select`] then [`Self::update`] when [`Self::is_plain`]: the
    /// first does nothing then (no timed sequence, no discrete output), the
    /// second only step 7, each register from its block's activation `act`
    /// (its step 0, its step started with its stretch) — the same
    /// [`end_register`], without the loops over what is not there.
    #[inline]
    pub fn update_plain(&self, time: f64, state: &mut State, act: impl Fn(BlockId) -> f64) {
        let slots = state.slots_mut();
        for (s, &(block, _)) in slots.chunks_exact_mut(REGISTER_SLOTS).zip(&self.registers) {
            let started = s[P] < 0.5;
            end_register(s, act(block), started, 0, time);
        }
    }
}

/// Step 7 for one register, its slots `s`: with activation `a` ≥ 0.5 the
/// stretch starts now if `p < 0.5`, and the step `step` with it if it
/// `started`; otherwise the stretch and step reset. Then `p` = `a`.
#[inline(always)]
fn end_register(s: &mut [f64], a: f64, started: bool, step: u32, time: f64) {
    if a >= 0.5 {
        if s[P] < 0.5 {
            s[START] = time;
        }
        if started {
            s[STEP] = step as f64;
            s[STEP_START] = time;
        }
    } else {
        s[START] = f64::NAN;
        s[STEP] = 0.0;
        s[STEP_START] = f64::NAN;
    }
    s[P] = a;
}

/// A register as an inactive instance leaves it: `p` 0, no stretch, step 0.
#[inline]
fn reset_register(s: &mut [f64]) {
    s[P] = 0.0;
    s[START] = f64::NAN;
    s[STEP] = 0.0;
    s[STEP_START] = f64::NAN;
}

/// Each action output's slot for its previous value: discrete ones after
/// the registers and memory, in output order; `u32::MAX` for the others.
fn prev_slots(netlist: &Netlist) -> Vec<u32> {
    let mut next = REGISTER_SLOTS * netlist.registers.len() + netlist.memory.len();
    netlist
        .actions
        .iter()
        .map(|a| {
            if a.discrete.is_some() {
                next += 1;
                (next - 1) as u32
            } else {
                u32::MAX
            }
        })
        .collect()
}

/// A gate that reads the state as a leaf, as it reads it: `Held` and `Mem`
/// are truth values, `Age` and `MemValue` numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Leaf {
    Held(RegisterId),
    Age(RegisterId),
    Mem(MemoryId),
    MemValue(MemoryId),
}

impl Leaf {
    pub fn of(node: &Node) -> Option<Leaf> {
        Some(match *node {
            Node::Held(r) => Leaf::Held(r),
            Node::Age(r) => Leaf::Age(r),
            Node::Mem(m) => Leaf::Mem(m),
            Node::MemValue(m) => Leaf::MemValue(m),
            _ => return None,
        })
    }

    /// The leaf's value at `time` from the state's `slots`, the memory
    /// starting at `memory`: step 1's reading, before the crisp cut (which
    /// the truth leaves get, like every truth value entering the circuit).
    #[inline]
    pub fn read(self, slots: &[f64], memory: usize, time: f64) -> f64 {
        match self {
            Leaf::Held(r) => slots[REGISTER_SLOTS * r as usize + P],
            Leaf::Age(r) => time - slots[REGISTER_SLOTS * r as usize + START],
            Leaf::Mem(m) | Leaf::MemValue(m) => slots[memory + m as usize],
        }
    }

    pub fn is_truth(self) -> bool {
        matches!(self, Leaf::Held(_) | Leaf::Mem(_))
    }
}

/// Register `r`'s `p` and the age of its stretch at `time`, in `state`:
/// what `Held(r)` and `Age(r)` read (before the crisp cut of `p`).
pub fn held_and_age(state: &State, r: RegisterId, time: f64) -> (f64, f64) {
    let slots = state.slots();
    (
        Leaf::Held(r).read(slots, 0, time),
        Leaf::Age(r).read(slots, 0, time),
    )
}
