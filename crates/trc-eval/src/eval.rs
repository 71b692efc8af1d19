//! Evaluating a netlist: crisp or fuzzy, with a choice of T-norm and blending.
//!
//! [`Engine`] is the one interface every evaluator implements: set up once
//! from a validated netlist, then [`Engine::step`] per tick, with whatever
//! survives a tick in a [`State`] the caller owns and passes in.
//!
//! [`Evaluator`] is the reference engine: one pass over the gates in
//! topological order into a value buffer allocated once, then per-channel
//! blending. It does no hashing or string work per tick.

use crate::state::{Leaf, Persist, State, held_at};
use trc_ir::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Every truth value entering the circuit is cut to 0 or 1.
    #[default]
    Crisp,
    /// Truth values pass unchanged.
    Fuzzy,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TNorm {
    /// min(a, b), dual max(a, b).
    #[default]
    Min,
    /// a·b, dual a + b − ab.
    Product,
    /// max(0, a + b − 1), dual min(1, a + b).
    Lukasiewicz,
}

/// The norms are written so that 1 and 0 are *exact* identities and
/// annihilators in floating point (`T(a, 1) = a`, `S(a, 1) = 1`, ...), as they
/// are mathematically. Lowering folds those identities, so without this a
/// folded gate and an evaluated one could differ by a rounding error, which
/// `somewhat` (√x near 0) would magnify far beyond 1e-9.
impl TNorm {
    #[inline]
    pub fn and(self, a: f64, b: f64) -> f64 {
        match self {
            // A plain comparison, not `f64::min`, whose NaN handling costs a
            // longer dependency chain (values are never NaN here); written
            // as the `a < b ? a : b` that is one `minsd`.
            TNorm::Min => {
                if a < b {
                    a
                } else {
                    b
                }
            }
            TNorm::Product => a * b,
            TNorm::Lukasiewicz => {
                if a == 1.0 {
                    b
                } else if b == 1.0 {
                    a
                } else {
                    let s = a + b - 1.0;
                    if s > 0.0 { s } else { 0.0 }
                }
            }
        }
    }

    #[inline]
    pub fn or(self, a: f64, b: f64) -> f64 {
        match self {
            TNorm::Min => {
                if a > b {
                    a
                } else {
                    b
                }
            }
            TNorm::Product => {
                if a == 1.0 || b == 1.0 {
                    1.0
                } else {
                    a + b - a * b
                }
            }
            TNorm::Lukasiewicz => {
                let s = a + b;
                if s < 1.0 { s } else { 1.0 }
            }
        }
    }
}

/// An inner gate's value (`Not`, `Very`, `Somewhat`, `And`, `Or`) from its
/// operands' values, or `None` for a leaf: the reference arithmetic, which the
/// fast evaluator's tables are built with too.
#[inline]
pub(crate) fn gate(node: &Node, tnorm: TNorm, value: impl Fn(NodeId) -> f64) -> Option<f64> {
    Some(match *node {
        Node::Not(a) => 1.0 - value(a),
        Node::Very(a) => {
            let x = value(a);
            x * x
        }
        Node::Somewhat(a) => value(a).sqrt(),
        Node::And(a, b) => tnorm.and(value(a), value(b)),
        Node::Or(a, b) => tnorm.or(value(a), value(b)),
        Node::Const(_)
        | Node::Percept(_)
        | Node::Member(..)
        | Node::Cmp(..)
        | Node::Num(_)
        | Node::Value(_)
        | Node::Now
        | Node::Unary(..)
        | Node::Binary(..)
        | Node::Compare(..)
        | Node::MemberOf(..)
        | Node::Held(_)
        | Node::Age(_)
        | Node::Mem(_)
        | Node::MemValue(_)
        | Node::Chain(_)
        | Node::Select(_)
        | Node::Bound(_) => return None,
    })
}

/// A numeric gate's value, or a leaf that reads numeric gates (`Compare`,
/// `MemberOf`, before the crisp cut), from its operands' values: the
/// reference arithmetic of CONTRACT-2 §4 (see [`UnaryOp::apply`]); `None`
/// for a truth gate or a truth leaf.
#[inline]
pub fn numeric(
    node: &Node,
    inputs: &[f64],
    time: f64,
    value: impl Fn(NodeId) -> f64,
) -> Option<f64> {
    Some(match *node {
        Node::Num(c) => c,
        Node::Value(p) => inputs[p as usize],
        Node::Now => time,
        Node::Unary(op, a) => op.apply(value(a)),
        Node::Binary(op, a, b) => op.apply(value(a), value(b)),
        Node::Compare(a, op, b) => {
            if op.holds(value(a), value(b)) {
                1.0
            } else {
                0.0
            }
        }
        Node::MemberOf(a, mf) => member_of(mf, value(a)),
        _ => return None,
    })
}

/// A membership function of a computed number: 0 for NaN (CONTRACT-2 §4).
#[inline]
pub fn member_of(mf: Membership, x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { mf.eval(x) }
}

/// An action's value as a rule contributes it: a NaN or infinite value is a
/// fault and contributes 0 (CONTRACT-2 §4). Returns the value to multiply the
/// activation by, and whether it was a fault.
#[inline]
pub fn action_value(v: f64) -> (f64, bool) {
    if v.is_finite() {
        (v, false)
    } else {
        (0.0, true)
    }
}

/// What action output `i` contributes per unit of activation `a`:
/// [`action_value`] of its literal or computed value, a fault recorded
/// when the rule is active (`a > 0`). The reference's blend and the fast
/// engines' state-aware blend (`fast/carry.rs`) both go through it.
#[inline]
pub(crate) fn contribution(
    i: usize,
    out: &ActionOutput,
    a: f64,
    value: impl Fn(NodeId) -> f64,
    faults: &mut Vec<Fault>,
) -> f64 {
    match out.value {
        ActionValue::Const(v) => v,
        ActionValue::Node(g) => {
            let raw = value(g);
            let (v, fault) = action_value(raw);
            if fault && a > 0.0 {
                faults.push(Fault {
                    output: i as u32,
                    value: raw,
                });
            }
            v
        }
    }
}

/// The blended command of `channel` from its running sum (or best
/// contribution) `c` and the sum of activations `sum_a`, as every engine
/// finishes it: `sum` clamps to the channel's range, `average` divides,
/// and a declared channel is clamped under every blend. A NaN (∞ − ∞ of two
/// huge contributions) is 0, and ±∞ (their overflowing sum, under
/// `average`) is ±`f64::MAX`: a command is always a finite number.
#[inline]
pub fn settle(blend: Blend, channel: &Channel, c: f64, sum_a: f64) -> f64 {
    let c = match blend {
        Blend::Sum => c.clamp(channel.lo, channel.hi),
        Blend::Average => {
            let c = if sum_a > 0.0 { c / sum_a } else { 0.0 };
            if channel.declared {
                c.clamp(channel.lo, channel.hi)
            } else {
                c
            }
        }
        Blend::Max => {
            if channel.declared {
                c.clamp(channel.lo, channel.hi)
            } else {
                c
            }
        }
    };
    if c.is_nan() {
        0.0
    } else {
        c.clamp(-f64::MAX, f64::MAX)
    }
}

/// An action value that was NaN or infinite in a rule with activation > 0,
/// this tick: CONTRACT-2 §4's fault. The rule contributed 0 instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// The index of the action output in [`Netlist::actions`] (which names
    /// the block and the channel).
    pub output: u32,
    /// The value: NaN, +∞ or −∞.
    pub value: f64,
}

impl Fault {
    /// `"NaN"`, `"inf"` or `"-inf"`, as `trc eval` prints it.
    pub fn label(&self) -> &'static str {
        if self.value.is_nan() {
            "NaN"
        } else if self.value > 0.0 {
            "inf"
        } else {
            "-inf"
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Blend {
    /// Σ A·v, clamped to [−1, 1].
    #[default]
    Sum,
    /// Σ A·v / Σ A; 0 when Σ A = 0.
    Average,
    /// A·v of the most activated contribution, the first in rule order on a tie.
    Max,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalOptions {
    pub mode: Mode,
    pub tnorm: TNorm,
    pub blend: Blend,
    /// Crisp mode's threshold, in (0, 1]: a value ≥ cut becomes 1, else 0.
    pub cut: f64,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            mode: Mode::Crisp,
            tnorm: TNorm::Min,
            blend: Blend::Sum,
            cut: 1.0,
        }
    }
}

impl EvalOptions {
    /// The crisp cut of a truth value entering the circuit (identity in fuzzy mode).
    #[inline]
    pub fn cut(&self, v: f64) -> f64 {
        match self.mode {
            Mode::Fuzzy => v,
            Mode::Crisp => {
                if v >= self.cut {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// One evaluator of a netlist: set up once from a validated netlist, then
/// stepped tick after tick without allocating. `Send`, so a controller can
/// run on a thread of its own.
///
/// A tick is, in order: every leaf from `inputs` (cut to 0 or 1 in crisp
/// mode), every gate, each instance's EISA chain from its first rule
/// (`A = T(E, K)`, `E' = T(E, ¬K)`), then the commands blended from the
/// actions of the activated blocks in rule order; `state` is read during the
/// tick and written at its end. The results of the last step are read with
/// [`Engine::activation`], [`Engine::commands`] and [`Engine::goal`].
pub trait Engine<'n>: Send {
    /// The netlist the engine was set up for.
    fn netlist(&self) -> &'n Netlist;

    fn options(&self) -> EvalOptions;

    /// The engine's name, as `trc bench` and the benches print it:
    /// `reference`, `jit` or `chain`.
    fn name(&self) -> &'static str;

    /// The state before the first tick, for this engine's netlist.
    fn state(&self) -> State {
        State::new(self.netlist())
    }

    /// Evaluates one tick on `inputs` (one value per [`Netlist::inputs`],
    /// already validated: truth values in [0, 1], numbers finite) at `time`
    /// (seconds), reading and updating `state`, which must have been made
    /// for this netlist ([`State::new`] or [`Engine::state`]).
    fn step(&mut self, inputs: &[f64], time: f64, state: &mut State);

    /// Block `block`'s activation in the last step.
    fn activation(&self, block: BlockId) -> f64;

    /// The blocks that can have activation > 0 in the last step, in block
    /// order, when the engine knows them (a crisp walk records the rules it
    /// fired); `None` for every block.
    fn fired(&self) -> Option<&[u32]> {
        None
    }

    /// The blended command of each channel, in [`Netlist::channels`] order.
    fn commands(&self) -> &[f64];

    /// The entry sequence's goal condition K1 (after the crisp cut).
    fn goal(&self) -> f64;

    /// The faults of the last step, in action-output order (CONTRACT-2 §4).
    fn faults(&self) -> &[Fault];
}

impl<'n> dyn Engine<'n> + '_ {
    /// Every block with activation > 0 in the last step, in rule order.
    pub fn active(&self) -> impl Iterator<Item = (&'n EisaBlock, f64)> + '_ {
        active(self)
    }
}

/// Every block with activation > 0 in `engine`'s last step, in rule order.
fn active<'a, 'n: 'a, E: Engine<'n> + ?Sized>(
    engine: &'a E,
) -> impl Iterator<Item = (&'n EisaBlock, f64)> + 'a {
    let blocks = &engine.netlist().blocks;
    let (sparse, dense) = match engine.fired() {
        Some(fired) => (Some(fired.iter().map(|&b| b as usize)), None),
        None => (None, Some(0..blocks.len())),
    };
    sparse
        .into_iter()
        .flatten()
        .chain(dense.into_iter().flatten())
        .map(move |b| (&blocks[b], engine.activation(b as BlockId)))
        .filter(|(_, a)| *a > 0.0)
}

/// The reference engine: evaluates one netlist tick after tick, reusing its
/// buffers.
#[derive(Debug, Clone)]
pub struct Evaluator<'n> {
    netlist: &'n Netlist,
    options: EvalOptions,
    values: Vec<f64>,
    commands: Vec<f64>,
    sum_a: Vec<f64>,
    best_a: Vec<f64>,
    faults: Vec<Fault>,
    /// CONTRACT-2 §5's steps 2 to 7, the code every engine shares.
    persist: Persist,
    /// Whether the netlist keeps state (CONTRACT-2 §5), decided once: a
    /// stateless program takes part 1's path every tick.
    stateful: bool,
    /// CONTRACT-2 §6: per row chain, the combination it picked this tick;
    /// per action output, the gate that selects its channel (`u32::MAX`
    /// for none; empty without tables).
    picks: Vec<u32>,
    gate_of: Vec<u32>,
    /// Where the held bindings start in the state's slots.
    held_at: usize,
}

impl<'n> Evaluator<'n> {
    pub fn new(netlist: &'n Netlist, options: EvalOptions) -> Self {
        let channels = netlist.channels.len();
        Evaluator {
            netlist,
            options,
            values: vec![0.0; netlist.nodes.len()],
            commands: vec![0.0; channels],
            sum_a: vec![0.0; channels],
            best_a: vec![0.0; channels],
            faults: Vec::with_capacity(fault_capacity(netlist)),
            persist: Persist::new(netlist),
            stateful: netlist.is_stateful(),
            picks: vec![0; netlist.tables.chains.len()],
            held_at: held_at(netlist),
            gate_of: if netlist.tables.gated.is_empty() {
                Vec::new()
            } else {
                let mut g = vec![u32::MAX; netlist.actions.len()];
                for out in &netlist.tables.gated {
                    g[out.output as usize] = out.when;
                }
                g
            },
        }
    }

    fn eval(&mut self, inputs: &[f64], time: f64, slots: &[f64], memory: usize) {
        let opts = self.options;
        let t = opts.tnorm;
        for (i, node) in self.netlist.nodes.iter().enumerate() {
            let v = match *node {
                // A register holds an activation and a truth memory 0 or 1,
                // which the cut leaves as they are, but for the sign of a
                // −0 (a hand-made memory's `init`): cut like every truth
                // value entering the circuit, so that the fast engines,
                // which read them as truth percepts, give the same bits.
                // Ages and numeric memory are numbers, never cut.
                Node::Held(_) | Node::Mem(_) => opts.cut(
                    Leaf::of(node)
                        .expect("a state leaf")
                        .read(slots, memory, time),
                ),
                Node::Age(_) | Node::MemValue(_) => Leaf::of(node)
                    .expect("a state leaf")
                    .read(slots, memory, time),
                Node::Bound(b) => slots[self.held_at + b as usize],
                Node::Const(c) => opts.cut(c),
                Node::Percept(p) => opts.cut(inputs[p as usize]),
                Node::Member(p, mf) => opts.cut(mf.eval(inputs[p as usize])),
                Node::Cmp(p, op, th) => {
                    if op.holds(inputs[p as usize], th) {
                        1.0
                    } else {
                        0.0
                    }
                }
                Node::MemberOf(..) => opts
                    .cut(numeric(node, inputs, time, |g| self.values[g as usize]).expect("a leaf")),
                // The maximum over the combinations, and the first that
                // reaches it: the EISA chain's pick (CONTRACT-2 §6). Its
                // conditions are cut already.
                Node::Chain(c) => {
                    let conds = &self.netlist.tables.chains[c as usize].conds;
                    let (best, pick) = first_max(conds.len(), |k| self.values[conds[k] as usize]);
                    self.picks[c as usize] = pick as u32;
                    best
                }
                Node::Select(s) => {
                    let sel = &self.netlist.tables.selectors[s as usize];
                    self.values[sel.values[self.picks[sel.chain as usize] as usize] as usize]
                }
                _ => match gate(node, t, |g| self.values[g as usize]) {
                    Some(v) => v,
                    None => numeric(node, inputs, time, |g| self.values[g as usize])
                        .expect("a numeric gate"),
                },
            };
            self.values[i] = v;
        }
    }

    fn blend(&mut self) {
        let blend = self.options.blend;
        self.commands.fill(0.0);
        self.sum_a.fill(0.0);
        // 0, not −1: an inactive rule (A = 0) never wins the max, so a
        // channel no rule drives is +0, not the −0 of `0 · v` for v < 0.
        self.best_a.fill(0.0);
        self.faults.clear();
        let stateful = self.stateful;
        for (i, out) in self.netlist.actions.iter().enumerate() {
            let a = self.values[self.netlist.blocks[out.block as usize].activate as usize];
            let mut a = if stateful {
                self.persist.acting(self.netlist, i, out, a)
            } else {
                a
            };
            // An output whose channel an enumerated variable selects acts
            // only while the variable has that channel's value.
            if let Some(&g) = self.gate_of.get(i)
                && g != u32::MAX
                && self.values[g as usize] < 0.5
            {
                a = 0.0;
            }
            let values = &self.values;
            let v = contribution(i, out, a, |g| values[g as usize], &mut self.faults);
            let c = out.channel as usize;
            match blend {
                Blend::Sum | Blend::Average => {
                    self.commands[c] += a * v;
                    self.sum_a[c] += a;
                }
                Blend::Max => {
                    if a > self.best_a[c] {
                        self.best_a[c] = a;
                        self.commands[c] = a * v;
                    }
                }
            }
        }
        for ((c, &s), channel) in self
            .commands
            .iter_mut()
            .zip(&self.sum_a)
            .zip(&self.netlist.channels)
        {
            *c = settle(blend, channel, *c, s);
        }
    }

    /// The value of gate `node` in the last evaluation.
    pub fn value(&self, node: NodeId) -> f64 {
        self.values[node as usize]
    }
}

impl<'n> Engine<'n> for Evaluator<'n> {
    fn netlist(&self) -> &'n Netlist {
        self.netlist
    }

    fn options(&self) -> EvalOptions {
        self.options
    }

    fn name(&self) -> &'static str {
        "reference"
    }

    fn step(&mut self, inputs: &[f64], time: f64, state: &mut State) {
        debug_assert!(state.fits(self.netlist), "a state made for this netlist");
        self.eval(inputs, time, state.slots(), state.memory_start());
        // A stateful program whose rules only write memory has no action
        // output, and must still update.
        if !self.stateful {
            self.blend();
            return;
        }
        let (net, values) = (self.netlist, &self.values);
        let value = |g: NodeId| values[g as usize];
        let act = |b: BlockId| values[net.blocks[b as usize].activate as usize];
        self.persist.select(net, time, state, value, act);
        self.blend();
        let values = &self.values;
        let value = |g: NodeId| values[g as usize];
        let act = |b: BlockId| values[net.blocks[b as usize].activate as usize];
        self.persist.update(net, time, state, value, act);
    }

    fn activation(&self, block: BlockId) -> f64 {
        self.values[self.netlist.blocks[block as usize].activate as usize]
    }

    fn commands(&self) -> &[f64] {
        &self.commands
    }

    fn goal(&self) -> f64 {
        self.values[self.netlist.goal as usize]
    }

    fn faults(&self) -> &[Fault] {
        &self.faults
    }
}

/// A row chain's value and pick (CONTRACT-2 §6) over its `n ≥ 1`
/// conditions' values `value(k)`: the maximum, and the first combination
/// that reaches it. Strict `>`, so a later equal value (and `+0` after
/// `−0`) never displaces an earlier one: the EISA chain's first maximal
/// stage quelches the rest. Every engine folds with this one function (the
/// JIT emits the same comparisons), so they agree on ties by construction.
#[inline(always)]
pub(crate) fn first_max(n: usize, value: impl Fn(usize) -> f64) -> (f64, usize) {
    let (mut best, mut pick) = (value(0), 0);
    for k in 1..n {
        let v = value(k);
        if v > best {
            (best, pick) = (v, k);
        }
    }
    (best, pick)
}

/// The most faults one tick can have: one per computed action value, so
/// that recording them never allocates.
pub fn fault_capacity(netlist: &Netlist) -> usize {
    netlist
        .actions
        .iter()
        .filter(|a| matches!(a.value, ActionValue::Node(_)))
        .count()
}
