//! The fast engines: the netlist compiled once into machine code ([`JitEngine`])
//! or into tapes that a tick runs without allocation, hashing or strings
//! ([`ChainEngine`]), and [`engine`], which picks the fastest that accepts a
//! netlist.
//!
//! Why a module here and not a crate of its own: the tapes are a private
//! layout of [`Netlist`] with the same inputs and outputs as the reference
//! [`Evaluator`], which the engines are kept equal to by the property tests
//! in `trc-baselines` (`tests/baselines/engines_match.rs`). A separate crate
//! would have to export the tapes' internals for no user.
//!
//! [`Norm`], [`Blender`] and [`BlockOutputs`] are public only so that
//! `trc-baselines`' interpreter blends with the very code the engines use,
//! which keeps the benchmark's comparison about walking, not blending.
//!
//! The T-norm and the crisp cut are type and const parameters of every
//! loop ([`Norm`], `CRISP`), so the six combinations are six monomorphised
//! evaluators and the dispatch happens once per tick, not per gate.
//!
//! [`engine`] tries, in order:
//! - [`JitEngine`]: the netlist compiled to machine code with Cranelift:
//!   crisp walks as branches from rule to rule (or, for a crisp program of
//!   at most a dozen leaves, a decision table over the leaves' bits whose
//!   index is generated code: `table`), fuzzy programs as straight-line
//!   code (in chunks of blocks). [`engine`] takes it for every crisp
//!   netlist it compiles, for fuzzy ones up to [`JIT_FUZZY_MIN_GATES`] and
//!   [`JIT_FUZZY_GATES`] gates, and only where Cranelift compiles for the
//!   host.
//! - [`ChainEngine`]: the conditions on the batched tape (`batched`:
//!   struct-of-arrays, one tight loop per run of one operation), then each
//!   instance's EISA chain as one fused loop carrying the running enable and
//!   blending as it goes. Programs past the JIT's bounds, or where it
//!   declines (a host Cranelift does not compile for, a netlist too large
//!   for its offsets).
//! - [`Evaluator`], the reference, for a hand-made netlist not in the shape
//!   `lower` produces (`shape`), which both fast engines rely on.
//!
//! CONTRACT-2 §6's tables run on both fast engines (`docs/netlist.md`,
//! "Tables"). A row chain and a selector are gates with lists of operands
//! (`reads`): a `Select` folds its chain's conditions again rather than
//! reading a pick the `Chain` left, so neither engine needs state between
//! two gates, and the set-up passes (closure, depth, cones, sharing) follow
//! `reads` where they followed `Node::operands`. Held bindings, gated
//! outputs and instances enabled by a run-time argument go through `carry`,
//! as §5's state does (the JIT reading the state in place, and ending
//! `or_while`/`min_time` registers in its code: `carry`). One path each,
//! so a netlist without tables takes
//! exactly the code it took before (the tape's extra operations are arms of
//! a match per run, never reached).

use crate::eval::{
    Blend, Engine, EvalOptions, Evaluator, Fault, Mode, TNorm, action_value, fault_capacity, settle,
};
use crate::state::State;
use trc_ir::*;

mod batched;
mod carry;
mod chain;
#[cfg(feature = "jit")]
mod jit;
#[cfg(not(feature = "jit"))]
#[path = "fast/no_jit.rs"]
mod jit;
mod shape;
mod table;
mod tape;

use batched::Batched;
use carry::{Carry, StateReads};
use chain::Chain;
use jit::Jit;
use shape::Shape;
use table::Table;

/// [`engine`] compiles fuzzy netlists to machine code up to this many gates
/// (≈ 3 300 rules; set-up ≈ 0.15 s) with the product and Łukasiewicz
/// norms. Fuzzy code runs every gate, and theirs are a dozen instructions
/// each (`a + b − ab`, and its exact 1 when either is 1), so past this size
/// the code outgrows the caches and the chain engine's tight loops are
/// faster (measured side by side with `--bench table`).
pub const JIT_FUZZY_GATES: usize = 20_000;

/// ... and up to this many with the min norm, whose gates are one `minsd`
/// or `maxsd` each, so the code stays ahead of the chain engine further.
pub const JIT_FUZZY_MIN_GATES: usize = 100_000;

/// The fastest engine that accepts `netlist` with `options`: the JIT within
/// its size bounds, else the chain engine, else the reference (see the
/// module's documentation).
pub fn engine<'n>(netlist: &'n Netlist, options: EvalOptions) -> Box<dyn Engine<'n> + 'n> {
    // Crisp code costs a compile time linear in the program, and its walk
    // stops at the first true rule, where the chain engine evaluates every
    // condition: at any size the set-up is repaid within a few thousand
    // ticks, so crisp netlists have no bound.
    let bound = match options.tnorm {
        _ if options.mode == Mode::Crisp => usize::MAX,
        TNorm::Min => JIT_FUZZY_MIN_GATES,
        _ => JIT_FUZZY_GATES,
    };
    if netlist.gate_count() <= bound
        && let Some(jit) = JitEngine::new(netlist, options)
    {
        return Box::new(jit);
    }
    match ChainEngine::new(netlist, options) {
        Some(chain) => Box::new(chain),
        None => Box::new(Evaluator::new(netlist, options)),
    }
}

/// A T-norm and its dual as a type, so the evaluation loop is monomorphised.
/// Each delegates to [`TNorm`] so the arithmetic is the reference's, bit for bit.
pub trait Norm {
    /// `and(a, b)` is `and(b, a)` to the bit on every input: true of the
    /// product and Łukasiewicz; `min` returns its second operand on −0
    /// against +0.
    const COMMUTATIVE: bool;
    fn and(a: f64, b: f64) -> f64;
    fn or(a: f64, b: f64) -> f64;
}

pub struct MinNorm;
pub struct ProductNorm;
pub struct LukasiewiczNorm;

impl Norm for MinNorm {
    const COMMUTATIVE: bool = false;
    #[inline(always)]
    fn and(a: f64, b: f64) -> f64 {
        TNorm::Min.and(a, b)
    }
    #[inline(always)]
    fn or(a: f64, b: f64) -> f64 {
        TNorm::Min.or(a, b)
    }
}

impl Norm for ProductNorm {
    const COMMUTATIVE: bool = true;
    #[inline(always)]
    fn and(a: f64, b: f64) -> f64 {
        TNorm::Product.and(a, b)
    }
    #[inline(always)]
    fn or(a: f64, b: f64) -> f64 {
        TNorm::Product.or(a, b)
    }
}

impl Norm for LukasiewiczNorm {
    const COMMUTATIVE: bool = true;
    #[inline(always)]
    fn and(a: f64, b: f64) -> f64 {
        TNorm::Lukasiewicz.and(a, b)
    }
    #[inline(always)]
    fn or(a: f64, b: f64) -> f64 {
        TNorm::Lukasiewicz.or(a, b)
    }
}

/// Calls `$body` with `$n` bound to the norm type and `$crisp` to the mode,
/// so that each of the six combinations is its own monomorphised code.
// Exported for the baselines crate, whose interpreter dispatches the same way.
#[doc(hidden)]
#[macro_export]
macro_rules! dispatch {
    ($opts:expr, |$n:ident, $crisp:ident| $body:expr) => {
        match ($opts.tnorm, $opts.mode == Mode::Crisp) {
            (TNorm::Min, true) => {
                type $n = MinNorm;
                const $crisp: bool = true;
                $body
            }
            (TNorm::Min, false) => {
                type $n = MinNorm;
                const $crisp: bool = false;
                $body
            }
            (TNorm::Product, true) => {
                type $n = ProductNorm;
                const $crisp: bool = true;
                $body
            }
            (TNorm::Product, false) => {
                type $n = ProductNorm;
                const $crisp: bool = false;
                $body
            }
            (TNorm::Lukasiewicz, true) => {
                type $n = LukasiewiczNorm;
                const $crisp: bool = true;
                $body
            }
            (TNorm::Lukasiewicz, false) => {
                type $n = LukasiewiczNorm;
                const $crisp: bool = false;
                $body
            }
        }
    };
}
pub use crate::dispatch;

/// Per-channel accumulation of `A·v` contributions, shared by every engine
/// so they blend identically, finished by the reference's [`settle`].
#[derive(Debug, Clone)]
pub struct Blender {
    blend: Blend,
    /// Each channel's range, for [`settle`] (which reads no key: the keys
    /// are left empty, which costs no allocation).
    channels: Vec<Channel>,
    commands: Vec<f64>,
    sum_a: Vec<f64>,
    best_a: Vec<f64>,
}

impl Blender {
    /// A blender for `channels` (a netlist's, in order).
    pub fn new(blend: Blend, channels: &[Channel]) -> Self {
        let n = channels.len();
        Blender {
            blend,
            channels: channels
                .iter()
                .map(|c| Channel {
                    key: String::new(),
                    ..*c
                })
                .collect(),
            commands: vec![0.0; n],
            sum_a: vec![0.0; n],
            best_a: vec![0.0; n],
        }
    }

    #[inline]
    pub fn start(&mut self) {
        // One pass over the channels: three `fill`s are three `memset`
        // calls, a noticeable share of a tick that drives three channels.
        let n = self.commands.len();
        let (sum_a, best_a) = (&mut self.sum_a[..n], &mut self.best_a[..n]);
        for ((c, s), b) in self.commands.iter_mut().zip(sum_a).zip(best_a) {
            *c = 0.0;
            *s = 0.0;
            // 0, not −1: as the reference, an inactive rule never wins the max.
            *b = 0.0;
        }
    }

    /// One contribution; contributions must come in rule order (for `max`).
    #[inline]
    pub fn add(&mut self, channel: usize, a: f64, value: f64) {
        if self.blend == Blend::Max {
            self.add_as::<true>(channel, a, value)
        } else {
            self.add_as::<false>(channel, a, value)
        }
    }

    /// [`Self::add`] with the blend's kind (`max` or a sum) known, for loops
    /// that choose it once.
    #[inline(always)]
    pub fn add_as<const MAX: bool>(&mut self, channel: usize, a: f64, value: f64) {
        if MAX {
            if a > self.best_a[channel] {
                self.best_a[channel] = a;
                self.commands[channel] = a * value;
            }
        } else {
            self.commands[channel] += a * value;
            self.sum_a[channel] += a;
        }
    }

    /// The commands from the actions of `blocks` (in block order), with
    /// their activations in `act`: the blend of walks that know which
    /// blocks they reached, every other block's contribution being 0.
    pub fn blend(&mut self, blocks: &[u32], act: &[f64], outputs: &BlockOutputs) {
        self.start();
        for &b in blocks {
            for &(channel, value) in outputs.of(b) {
                self.add(channel as usize, act[b as usize], value);
            }
        }
        self.finish();
    }

    pub fn is_max(&self) -> bool {
        self.blend == Blend::Max
    }

    /// Per channel Σ A·v and Σ A, for a sum or average blend computed
    /// elsewhere, every channel written (instead of [`Self::start`] and
    /// [`Self::add`]; then [`Self::finish`]).
    pub fn sums_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.commands, &mut self.sum_a)
    }

    /// Each channel's command from its accumulated contributions, by the
    /// reference's [`settle`]: clamped to its range, averaged, NaN made 0.
    #[inline(always)]
    pub fn finish(&mut self) {
        // One loop per blend, so that the blend is a constant in it.
        match self.blend {
            Blend::Sum => self.settle_as(Blend::Sum),
            Blend::Average => self.settle_as(Blend::Average),
            Blend::Max => self.settle_as(Blend::Max),
        }
    }

    #[inline(always)]
    fn settle_as(&mut self, blend: Blend) {
        let n = self.commands.len();
        let (sum_a, channels) = (&self.sum_a[..n], &self.channels[..n]);
        for ((c, &s), channel) in self.commands.iter_mut().zip(sum_a).zip(channels) {
            *c = settle(blend, channel, *c, s);
        }
    }

    pub fn commands(&self) -> &[f64] {
        &self.commands
    }
}

/// Each block's primitive outputs as `(channel, value)`, grouped by block
/// (compressed rows: block `b`'s are `outputs[starts[b]..starts[b + 1]]`).
/// A computed value (`ActionValue::Node`) is its gate's value of the tick,
/// set by [`Self::update`].
#[derive(Debug, Clone)]
pub struct BlockOutputs {
    starts: Vec<u32>,
    outputs: Vec<(u32, f64)>,
    /// The computed values in action-output order: where each is in
    /// `outputs`, its action output's index, its block and its gate.
    computed: Vec<Computed>,
}

#[derive(Debug, Clone, Copy)]
struct Computed {
    at: u32,
    action: u32,
    block: BlockId,
    gate: NodeId,
}

impl BlockOutputs {
    pub fn new(netlist: &Netlist) -> Self {
        let mut counts = vec![0u32; netlist.blocks.len() + 1];
        for a in &netlist.actions {
            counts[a.block as usize + 1] += 1;
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut outputs = vec![(0, 0.0); netlist.actions.len()];
        let mut computed = Vec::with_capacity(fault_capacity(netlist));
        // Stable within a block: actions are visited in netlist (rule) order.
        for (i, a) in netlist.actions.iter().enumerate() {
            let slot = &mut fill[a.block as usize];
            let value = match a.value {
                ActionValue::Const(v) => v,
                ActionValue::Node(gate) => {
                    computed.push(Computed {
                        at: *slot,
                        action: i as u32,
                        block: a.block,
                        gate,
                    });
                    0.0
                }
            };
            outputs[*slot as usize] = (a.channel, value);
            *slot += 1;
        }
        BlockOutputs {
            starts: counts,
            outputs,
            computed,
        }
    }

    /// Whether any value is computed (then [`Self::update`] each tick).
    pub fn has_computed(&self) -> bool {
        !self.computed.is_empty()
    }

    /// Sets each computed value from its gate's value this tick, `value`,
    /// as a rule contributes it: 0 when not finite ([`action_value`]).
    #[inline]
    pub fn update(&mut self, value: impl Fn(NodeId) -> f64) {
        for c in &self.computed {
            self.outputs[c.at as usize].1 = action_value(value(c.gate)).0;
        }
    }

    /// The tick's faults into `faults` (cleared first), as the reference
    /// records them: in action-output order, every computed value that is
    /// not finite in a block whose activation `act` is > 0. `faults` needs
    /// room for [`fault_capacity`] of them, so this never allocates.
    #[inline]
    pub fn faults(
        &self,
        value: impl Fn(NodeId) -> f64,
        act: impl Fn(BlockId) -> f64,
        faults: &mut Vec<Fault>,
    ) {
        faults.clear();
        for c in &self.computed {
            let raw = value(c.gate);
            if action_value(raw).1 && act(c.block) > 0.0 {
                faults.push(Fault {
                    output: c.action,
                    value: raw,
                });
            }
        }
    }

    #[inline]
    pub fn of(&self, block: u32) -> &[(u32, f64)] {
        let b = block as usize;
        &self.outputs[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}

/// The netlist compiled to machine code with Cranelift (the `jit` module).
#[derive(Debug, Clone)]
pub struct JitEngine<'n> {
    netlist: &'n Netlist,
    options: EvalOptions,
    code: Compiled,
    /// The action outputs, the crisp walk's blend and the faults.
    actions: Actions,
    /// CONTRACT-2 §5's state, for a stateful netlist (`carry`): the code is
    /// then compiled from its stateless copy.
    carry: Option<Box<Carry>>,
    /// Whether the code ends the tick's registers itself (`or_while` and
    /// `min_time` only, on the crisp table or fuzzy code): then a stateful
    /// tick is the code alone, and the carry is not called.
    in_code: bool,
}

/// What the JIT made of a netlist.
#[derive(Debug, Clone)]
enum Compiled {
    /// The walk (crisp) or the straight-line code (fuzzy).
    Code(Jit),
    /// A small crisp program's decision table, its index in code: the
    /// cheapest tick there is, kept because the crisp walk (with its blend
    /// in Rust) misses bar_grab.tr's target of 3× the hand-written fn
    /// (`docs/performance.md`).
    Table(Table),
}

impl<'n> JitEngine<'n> {
    /// Compiles `netlist`, whatever its size; `None` when it is not in the
    /// shape `lower` produces, too large for the code's offsets, or
    /// Cranelift cannot compile for this host. Numeric gates, computed
    /// action values and declared ranges (CONTRACT-2 §4) are compiled too.
    pub fn new(netlist: &'n Netlist, options: EvalOptions) -> Option<Self> {
        // A stateful netlist is compiled from its stateless copy, the state
        // read as extra inputs (`carry`).
        let (copy, carry) = match carry::split(netlist, &options)? {
            Some((copy, carry)) => (Some(copy), Some(Box::new(carry))),
            None => (None, None),
        };
        let compiled = copy.as_ref().unwrap_or(netlist);
        let shape = Shape::of(compiled)?;

        // The code reads the state leaves in place, not from a copied frame.
        let reads = carry.as_deref().map_or(StateReads::NONE, Carry::reads);
        let mut actions = Actions::new(compiled, options.blend);
        let table = if options.mode == Mode::Crisp {
            Table::new(compiled, &options, &mut actions, reads)
        } else {
            None
        };
        let code = match table {
            Some(table) => Compiled::Table(table),
            None => Compiled::Code(Jit::new(compiled, &shape, &options, reads)?),
        };
        let in_code = carry.is_some()
            && match &code {
                Compiled::Code(jit) => jit.updates(),
                Compiled::Table(table) => table.updates(),
            };
        Some(JitEngine {
            netlist,
            options,
            code,
            actions,
            carry,
            in_code,
        })
    }

    #[inline]
    fn run(&mut self, inputs: &[f64], time: f64) {
        // Norm and mode are compiled into the code (and into the table).
        match &mut self.code {
            Compiled::Code(jit) => jit.run(inputs, time, &mut self.actions),
            Compiled::Table(table) => {
                assert!(
                    inputs.len() >= self.netlist.inputs.len(),
                    "one value per netlist input"
                );
                table.run(inputs, time, &mut self.actions)
            }
        }
    }

    /// The state to code that reads it, before every run of such code
    /// (see `jit`).
    #[inline]
    fn hand(&mut self, state: &mut State) {
        match &mut self.code {
            Compiled::Code(jit) => jit.hand(state.slots_mut()),
            Compiled::Table(table) => table.hand(state.slots_mut()),
        }
    }

    /// A stateful tick: the code on the frame, reading the state's leaves
    /// in place, then steps 2 to 7.
    #[inline(never)]
    fn step_carried(&mut self, inputs: &[f64], time: f64, state: &mut State) {
        self.hand(state);
        if self.in_code {
            // The code reads the state and ends the registers itself.
            return self.run(inputs, time);
        }
        let mut carry = self.carry.take().expect("a stateful netlist's carry");
        if carry.needs_frame() {
            // Steps 2 to 7 compute gates of their own on it.
            carry.frame(inputs, time, state);
        }
        self.run(inputs, time);
        carry.finish(self.netlist, &self.options, time, state, |b| {
            self.activation(b)
        });
        self.carry = Some(carry);
    }
}

impl<'n> Engine<'n> for JitEngine<'n> {
    fn netlist(&self) -> &'n Netlist {
        self.netlist
    }

    fn options(&self) -> EvalOptions {
        self.options
    }

    fn name(&self) -> &'static str {
        "jit"
    }

    #[inline]
    fn step(&mut self, inputs: &[f64], time: f64, state: &mut State) {
        debug_assert!(state.fits(self.netlist), "a state made for this netlist");
        // A stateless netlist's tick is the code alone, after one test.
        if self.carry.is_some() {
            self.step_carried(inputs, time, state)
        } else {
            self.run(inputs, time)
        }
    }

    #[inline]
    fn activation(&self, block: BlockId) -> f64 {
        if let Some(a) = self.carry.as_ref().and_then(|c| c.activation(block)) {
            return a;
        }
        match &self.code {
            Compiled::Code(jit) => jit.act[block as usize],
            Compiled::Table(table) => table.activation(block),
        }
    }

    fn fired(&self) -> Option<&[u32]> {
        // A rechained copy's blocks are not the netlist's, and a committed
        // rule is active where the code fired nothing.
        if self.carry.as_ref().is_some_and(|c| !c.same_blocks()) {
            return None;
        }
        match &self.code {
            Compiled::Code(jit) if jit.is_crisp() => Some(jit.fired()),
            _ => None,
        }
    }

    #[inline]
    fn commands(&self) -> &[f64] {
        if let Some((commands, _)) = self.carry.as_ref().and_then(|c| c.blended()) {
            return commands;
        }
        // The crisp walk records the blocks it fired and blends in Rust;
        // fuzzy code blends as it goes; the table holds each entry's.
        match &self.code {
            Compiled::Code(jit) if jit.is_crisp() => self.actions.commands(),
            Compiled::Code(jit) => jit.commands(),
            Compiled::Table(table) => table.commands(),
        }
    }

    #[inline]
    fn goal(&self) -> f64 {
        match &self.code {
            Compiled::Code(jit) => jit.goal(),
            Compiled::Table(table) => table.goal(),
        }
    }

    fn faults(&self) -> &[Fault] {
        if let Some((_, faults)) = self.carry.as_ref().and_then(|c| c.blended()) {
            return faults;
        }
        // The walk's blend, the fuzzy code and a table whose code computes
        // action values all leave their faults in `actions`; a table of
        // literal action values, which never fault, leaves an empty list.
        self.actions.faults()
    }
}

/// The JIT's action outputs grouped by block, and what is computed from
/// them outside the generated code: the crisp walk's blend (over the blocks
/// it fired, each with activation exactly 1) with the reference's
/// per-channel [`settle`], and the faults of either
/// mode in action-output order.
#[derive(Debug, Clone)]
pub(crate) struct Actions {
    blend: Blend,
    /// Block `b`'s outputs are `outputs[starts[b]..starts[b + 1]]`, in
    /// netlist order.
    starts: Vec<u32>,
    outputs: Vec<Output>,
    /// Per computed value's slot, its output's index in [`Netlist::actions`].
    slot_output: Vec<u32>,
    channels: Vec<Channel>,
    commands: Vec<f64>,
    sum_a: Vec<f64>,
    best_a: Vec<f64>,
    /// Allocated once, with room for one fault per computed action value.
    faults: Vec<Fault>,
}

/// One action output: its channel, and its literal value or the slot its
/// computed value is written to.
#[derive(Debug, Clone, Copy)]
struct Output {
    channel: u32,
    /// `u32::MAX` for a literal; else the computed value's slot (see
    /// [`value_slots`]).
    slot: u32,
    value: f64,
}

/// Per action output, the slot of its computed value (computed values
/// numbered in action order), or `u32::MAX` for a literal one.
pub(crate) fn value_slots(netlist: &Netlist) -> Vec<u32> {
    let mut next = 0;
    netlist
        .actions
        .iter()
        .map(|a| match a.value {
            ActionValue::Const(_) => u32::MAX,
            ActionValue::Node(_) => {
                next += 1;
                next - 1
            }
        })
        .collect()
}

impl Actions {
    fn new(netlist: &Netlist, blend: Blend) -> Actions {
        let mut starts = vec![0u32; netlist.blocks.len() + 1];
        for a in &netlist.actions {
            starts[a.block as usize + 1] += 1;
        }
        for i in 1..starts.len() {
            starts[i] += starts[i - 1];
        }
        let mut fill = starts.clone();
        let slots = value_slots(netlist);
        let empty = Output {
            channel: 0,
            slot: u32::MAX,
            value: 0.0,
        };
        let mut outputs = vec![empty; netlist.actions.len()];
        let mut slot_output = Vec::new();
        // Stable within a block: actions are visited in netlist order.
        for (i, a) in netlist.actions.iter().enumerate() {
            let at = &mut fill[a.block as usize];
            outputs[*at as usize] = Output {
                channel: a.channel,
                slot: slots[i],
                value: a.value.constant().unwrap_or(0.0),
            };
            if slots[i] != u32::MAX {
                slot_output.push(i as u32);
            }
            *at += 1;
        }
        let channels = netlist.channels.len();
        Actions {
            blend,
            starts,
            outputs,
            faults: Vec::with_capacity(slot_output.len()),
            slot_output,
            channels: netlist.channels.clone(),
            commands: vec![0.0; channels],
            sum_a: vec![0.0; channels],
            best_a: vec![0.0; channels],
        }
    }

    /// The commands of a crisp tick in which exactly the blocks `fired` (in
    /// block order) have activation 1 and every other block 0, with
    /// `values[s]` the raw computed value of slot `s` for the fired blocks'
    /// outputs: the reference's blend, bit for bit. Blocks with activation
    /// +0 are skipped: each would add `0 · v` (±0, `v` being finite or
    /// replaced by 0) to a sum that starts at +0 and so is never −0, which
    /// leaves it unchanged, and never wins a max. A fired block's `1 · v`
    /// is `v`.
    #[inline]
    pub(crate) fn crisp(&mut self, fired: &[u32], values: &[f64]) {
        match (self.blend == Blend::Max, self.slot_output.is_empty()) {
            (false, true) => self.crisp_as::<false, false>(fired, values),
            (false, false) => self.crisp_as::<false, true>(fired, values),
            (true, true) => self.crisp_as::<true, false>(fired, values),
            (true, false) => self.crisp_as::<true, true>(fired, values),
        }
    }

    #[inline(always)]
    fn crisp_as<const MAX: bool, const COMPUTED: bool>(&mut self, fired: &[u32], values: &[f64]) {
        // One pass, not three `fill`s (three `memset` calls, a noticeable
        // share of a tick that drives three channels).
        let n = self.commands.len();
        let (sum_a, best_a) = (&mut self.sum_a[..n], &mut self.best_a[..n]);
        for ((c, s), b) in self.commands.iter_mut().zip(sum_a).zip(best_a) {
            *c = 0.0;
            *s = 0.0;
            // 0, not −1: as the reference, an inactive rule never wins the max.
            *b = 0.0;
        }
        if COMPUTED {
            self.faults.clear();
        }
        for &b in fired {
            let (s, e) = (self.starts[b as usize], self.starts[b as usize + 1]);
            for out in &self.outputs[s as usize..e as usize] {
                let v = if COMPUTED && out.slot != u32::MAX {
                    let raw = values[out.slot as usize];
                    let (v, fault) = crate::eval::action_value(raw);
                    // The activation is 1 > 0: a fault.
                    if fault && self.faults.len() < self.faults.capacity() {
                        self.faults.push(Fault {
                            output: self.slot_output[out.slot as usize],
                            value: raw,
                        });
                    }
                    v
                } else {
                    out.value
                };
                let c = out.channel as usize;
                if MAX {
                    if 1.0 > self.best_a[c] {
                        self.best_a[c] = 1.0;
                        self.commands[c] = v;
                    }
                } else {
                    self.commands[c] += v;
                    self.sum_a[c] += 1.0;
                }
            }
        }
        // The blend a constant in each loop, so that `settle` is inlined
        // and reduced to what that blend does.
        let settled = self
            .commands
            .iter_mut()
            .zip(&self.sum_a)
            .zip(&self.channels);
        use crate::eval::settle;
        match self.blend {
            Blend::Sum => settled.for_each(|((c, &s), ch)| *c = settle(Blend::Sum, ch, *c, s)),
            Blend::Average => {
                settled.for_each(|((c, &s), ch)| *c = settle(Blend::Average, ch, *c, s))
            }
            Blend::Max => settled.for_each(|((c, &s), ch)| *c = settle(Blend::Max, ch, *c, s)),
        }
    }

    /// Fuzzy code's faults, as it wrote them: their count, then each one's
    /// output index and value, as 64-bit words (see the `jit` module).
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    pub(crate) fn take_faults(&mut self, words: &[f64]) {
        self.faults.clear();
        let Some((n, pairs)) = words.split_first() else {
            return;
        };
        let n = (n.to_bits() as usize).min(self.faults.capacity());
        for pair in pairs.chunks_exact(2).take(n) {
            self.faults.push(Fault {
                output: pair[0].to_bits() as u32,
                value: pair[1],
            });
        }
    }

    pub(crate) fn commands(&self) -> &[f64] {
        &self.commands
    }

    fn faults(&self) -> &[Fault] {
        &self.faults
    }
}

/// The interpreted fast engine: the conditions on the batched tape, then
/// each instance's EISA chain as one fused loop.
#[derive(Debug, Clone)]
pub struct ChainEngine<'n> {
    netlist: &'n Netlist,
    options: EvalOptions,
    tape: Batched,
    chain: Chain,
    /// The tape's slots.
    values: Vec<f64>,
    /// Each block's activation, and a padding entry that stays 0.
    act: Vec<f64>,
    /// Each instance's running enable.
    enable: Vec<f64>,
    /// The slot of the goal gate.
    goal: u32,
    outputs: BlockOutputs,
    blender: Blender,
    /// The last tick's faults, with room for the most a tick can have.
    faults: Vec<Fault>,
    /// CONTRACT-2 §5's state, for a stateful netlist (`carry`): the tapes
    /// are then built from its stateless copy.
    carry: Option<Box<Carry>>,
}

impl<'n> ChainEngine<'n> {
    /// Builds the tapes; `None` for a netlist not in the shape `lower`
    /// produces.
    pub fn new(netlist: &'n Netlist, options: EvalOptions) -> Option<Self> {
        // A stateful netlist's tapes are built from its stateless copy, the
        // state read as extra inputs (`carry`).
        let (copy, carry) = match carry::split(netlist, &options)? {
            Some((copy, carry)) => (Some(copy), Some(Box::new(carry))),
            None => (None, None),
        };
        let original = netlist;
        let netlist = copy.as_ref().unwrap_or(netlist);
        let shape = Shape::of(netlist)?;
        let wants = Chain::wants(netlist, &shape)?;
        let mut roots = wants.roots.clone();
        roots.push(netlist.goal);
        // The computed action values are computed on the tape too.
        roots.extend(netlist.actions.iter().filter_map(|a| match a.value {
            ActionValue::Node(g) => Some(g),
            ActionValue::Const(_) => None,
        }));
        let tape = Batched::new(
            &netlist.nodes,
            &netlist.tables,
            netlist.inputs.len(),
            &closure(&netlist.nodes, &netlist.tables, &roots),
            &roots,
            &options,
        );
        let chain = Chain::new(netlist, &shape, &wants, |g| {
            tape.slot(g)
                .expect("the tape computes every gate the chain reads")
        });
        Some(ChainEngine {
            netlist: original,
            carry,
            options,
            values: tape.values(),
            goal: tape.slot(netlist.goal).expect("the tape computes the goal"),
            act: vec![0.0; netlist.blocks.len() + 1],
            enable: vec![0.0; netlist.instances.len()],
            tape,
            chain,
            outputs: BlockOutputs::new(netlist),
            blender: Blender::new(options.blend, &netlist.channels),
            faults: Vec::with_capacity(fault_capacity(netlist)),
        })
    }

    #[inline(always)]
    fn run<N: Norm, const CRISP: bool>(&mut self, inputs: &[f64], time: f64) {
        self.tape
            .exec::<N, CRISP>(inputs, time, &mut self.values, self.options.cut);
        let (tape, values) = (&self.tape, &self.values);
        // Every gate an action value reads is on the tape (a root).
        let value = |g: NodeId| values[tape.slot_of(g) as usize];
        // Only the `max` walk reads the values from `outputs`; the sums
        // read their own copy (the chain's rows).
        if self.outputs.has_computed() && self.blender.is_max() {
            self.outputs.update(value);
        }
        self.chain.run::<N>(
            values,
            &mut self.act,
            &mut self.enable,
            &self.outputs,
            &mut self.blender,
        );
        if self.outputs.has_computed() {
            let act = &self.act;
            self.outputs
                .faults(value, |b| act[b as usize], &mut self.faults);
        }
    }
}

impl ChainEngine<'_> {
    /// A stateful tick: the tapes on the frame with the state's leaves,
    /// then steps 2 to 7.
    #[inline(never)]
    fn step_carried(&mut self, inputs: &[f64], time: f64, state: &mut State) {
        let mut carry = self.carry.take().expect("a stateful netlist's carry");
        let opts = self.options;
        let frame = carry.frame(inputs, time, state);
        dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(frame, time));
        let act = &self.act;
        carry.finish(self.netlist, &opts, time, state, |b| act[b as usize]);
        self.carry = Some(carry);
    }
}

impl<'n> Engine<'n> for ChainEngine<'n> {
    fn netlist(&self) -> &'n Netlist {
        self.netlist
    }

    fn options(&self) -> EvalOptions {
        self.options
    }

    fn name(&self) -> &'static str {
        "chain"
    }

    fn step(&mut self, inputs: &[f64], time: f64, state: &mut State) {
        assert!(
            inputs.len() >= self.netlist.inputs.len(),
            "one value per netlist input"
        );
        debug_assert!(state.fits(self.netlist), "a state made for this netlist");
        let opts = self.options;
        // A stateless netlist's tick is the tapes alone, after one test.
        if self.carry.is_some() {
            self.step_carried(inputs, time, state)
        } else {
            dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(inputs, time))
        }
    }

    #[inline]
    fn activation(&self, block: BlockId) -> f64 {
        if let Some(a) = self.carry.as_ref().and_then(|c| c.activation(block)) {
            return a;
        }
        self.act[block as usize]
    }

    #[inline]
    fn commands(&self) -> &[f64] {
        if let Some((commands, _)) = self.carry.as_ref().and_then(|c| c.blended()) {
            return commands;
        }
        self.blender.commands()
    }

    #[inline]
    fn goal(&self) -> f64 {
        self.values[self.goal as usize]
    }

    fn faults(&self) -> &[Fault] {
        if let Some((_, faults)) = self.carry.as_ref().and_then(|c| c.blended()) {
            return faults;
        }
        &self.faults
    }
}

/// The gates gate `node` reads as the fast engines compute it: its
/// operands; for a row chain (CONTRACT-2 §6) its conditions; for a
/// selector its chain's conditions, then its values. A selector reads the
/// conditions rather than its chain's pick because the fast engines keep
/// no pick: each `Select` folds the conditions again (the reference's
/// fold, [`first_max`](crate::eval::first_max)) and takes the value at the
/// first maximum, a pure function of the gates before it that a tape can
/// schedule by depth and the JIT emit in any function (with no state
/// between two gates). Allocates nothing.
pub(super) fn reads<'a>(
    nodes: &'a [Node],
    tables: &'a Tables,
    node: u32,
) -> impl Iterator<Item = NodeId> + 'a {
    let node = &nodes[node as usize];
    let (conds, values): (&[NodeId], &[NodeId]) = match *node {
        Node::Chain(c) => (&tables.chains[c as usize].conds, &[]),
        Node::Select(s) => {
            let sel = &tables.selectors[s as usize];
            (&tables.chains[sel.chain as usize].conds, &sel.values)
        }
        _ => (&[], &[]),
    };
    node.operands()
        .chain(conds.iter().copied())
        .chain(values.iter().copied())
}

/// `roots` and every gate they read ([`reads`]), transitively, in index
/// order (the virtual constants `nodes.len()` and `+ 1` are left out).
fn closure(nodes: &[Node], tables: &Tables, roots: &[u32]) -> Vec<u32> {
    let mut seen = vec![false; nodes.len()];
    let mut todo: Vec<u32> = roots.to_vec();
    while let Some(g) = todo.pop() {
        if g as usize >= nodes.len() || seen[g as usize] {
            continue;
        }
        seen[g as usize] = true;
        todo.extend(reads(nodes, tables, g));
    }
    (0..nodes.len() as u32)
        .filter(|&g| seen[g as usize])
        .collect()
}
