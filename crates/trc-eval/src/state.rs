//! What survives a tick ([`State`], its slots' layout, a timed sequence's
//! [`current_step`]) and CONTRACT-2 §5's steps 2 to 7 of a tick
//! (`docs/netlist.md`, "State"):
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

use trc_ir::*;

/// What survives from one tick to the next: the values CONTRACT-2 §5 keeps
/// per rule (its activation on the previous tick, the start of its stretch,
/// its step and the step's start), the memory registers, and each discrete
/// output's previous value.
///
/// The state is a value of its own, not part of an engine, so that one
/// set-up can drive several controllers, a controller can be restarted by a
/// fresh state, and a run can be replayed from a saved one. Its buffers
/// have a fixed size, taken from the netlist when it is created, so that a
/// step never allocates. A stateless netlist's state is empty.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// [`REGISTER_SLOTS`] per register, then one per memory, then one per
    /// discrete action output.
    slots: Box<[f64]>,
    /// Where the memory starts in `slots`, and how many there are.
    memory: (usize, usize),
}

/// The slots of one register: `p`, the stretch's start, the step, the step's start.
pub const REGISTER_SLOTS: usize = 4;
/// Offsets within a register's slots.
pub(crate) const P: usize = 0;
pub(crate) const START: usize = 1;
pub(crate) const STEP: usize = 2;
pub(crate) const STEP_START: usize = 3;

impl State {
    /// The state before the first tick, sized for `netlist`: no rule was
    /// chosen, no stretch or step has started (NaN, so that an age is NaN and
    /// `age < D` false), every memory at its declared value.
    pub fn new(netlist: &Netlist) -> State {
        let mut slots = vec![0.0; state_slots(netlist)];
        for r in slots[..REGISTER_SLOTS * netlist.registers.len()].chunks_mut(REGISTER_SLOTS) {
            r[START] = f64::NAN;
            r[STEP_START] = f64::NAN;
        }
        let at = REGISTER_SLOTS * netlist.registers.len();
        for (slot, m) in slots[at..].iter_mut().zip(&netlist.memory) {
            *slot = m.init;
        }
        // Discrete outputs' previous values and held bindings: none yet.
        for slot in &mut slots[at + netlist.memory.len()..] {
            *slot = f64::NAN;
        }
        State {
            slots: slots.into_boxed_slice(),
            memory: (at, netlist.memory.len()),
        }
    }

    /// Whether this state was made for a netlist of `netlist`'s layout.
    pub fn fits(&self, netlist: &Netlist) -> bool {
        self.slots.len() == state_slots(netlist)
            && self.memory
                == (
                    REGISTER_SLOTS * netlist.registers.len(),
                    netlist.memory.len(),
                )
    }

    /// The memory registers, in [`Netlist::memory`] order: before a step,
    /// the values that step reads; after it, the values its writes left.
    pub fn memory(&self) -> &[f64] {
        &self.slots[self.memory.0..self.memory.0 + self.memory.1]
    }

    /// All slots, for engines that keep the same state.
    pub(crate) fn slots_mut(&mut self) -> &mut [f64] {
        &mut self.slots
    }

    pub(crate) fn slots(&self) -> &[f64] {
        &self.slots
    }

    /// Where the memory starts in the slots.
    pub(crate) fn memory_start(&self) -> usize {
        self.memory.0
    }
}

/// Setting a state by hand, for analyses that evaluate one tick in a given
/// situation (`trc check` confirms a counterexample that needs a rule held
/// from the previous tick, or a memory value, by evaluating the circuit in
/// that state). A run never needs them: its state comes from its ticks.
impl State {
    /// Register `r` as if its rule's activation on the previous tick were
    /// `p` and its current stretch began at `start` (NaN: none), its
    /// sequence at its first step, begun at `start`.
    pub fn set_register(&mut self, r: trc_ir::RegisterId, p: f64, start: f64) {
        let at = REGISTER_SLOTS * r as usize;
        let slots = &mut self.slots[at..at + REGISTER_SLOTS];
        slots[P] = p;
        slots[START] = start;
        slots[STEP] = 0.0;
        slots[STEP_START] = start;
    }

    /// Memory register `m` (in [`Netlist::memory`] order) as `value`.
    pub fn set_memory(&mut self, m: trc_ir::MemoryId, value: f64) {
        self.slots[self.memory.0 + m as usize] = value;
    }
}

/// How many persistent values `netlist` has: none without CONTRACT-2 §5's
/// registers, memory and discrete actions.
fn state_slots(netlist: &Netlist) -> usize {
    held_at(netlist) + netlist.tables.held.len()
}

/// Where the held bindings (CONTRACT-2 §6) start in the state's slots:
/// after the registers, the memory and the discrete outputs.
pub(crate) fn held_at(netlist: &Netlist) -> usize {
    REGISTER_SLOTS * netlist.registers.len()
        + netlist.memory.len()
        + netlist
            .actions
            .iter()
            .filter(|a| a.discrete.is_some())
            .count()
}

/// A register's current step this tick and whether it started on this
/// tick: CONTRACT-2 §5's timed sequences. A rule that was not chosen on the
/// previous tick (`p < 0.5`) starts at step 0; a chosen one moves to the
/// next step on the first tick on which `now − step_start ≥` the current
/// step's duration (the last step wraps to the first, unless it has no
/// duration and persists).
#[inline]
pub fn current_step(
    register: &Register,
    slots: &[f64],
    time: f64,
    value: impl Fn(NodeId) -> f64,
) -> (u32, bool) {
    if slots[P] < 0.5 {
        return (0, true);
    }
    let step = slots[STEP] as u32;
    let Some(Some(d)) = register.steps.get(step as usize) else {
        return (step, false);
    };
    if time - slots[STEP_START] >= value(*d) {
        let next = step + 1;
        let next = if next as usize >= register.steps.len() {
            0
        } else {
            next
        };
        (next, true)
    } else {
        (step, false)
    }
}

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
