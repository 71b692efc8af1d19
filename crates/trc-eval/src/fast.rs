//! The fast evaluator: the netlist compiled once into tapes that a tick
//! runs without allocation, hashing or strings.
//!
//! Why a module here and not a crate of its own: the tapes are a private
//! layout of [`Netlist`] with the same inputs and outputs as the reference
//! [`Evaluator`](crate::Evaluator), and the two are kept equal by property
//! tests in this crate. A separate crate would have to export the IR's
//! internals for no user.
//!
//! The T-norm and the crisp cut are type and const parameters of every
//! loop ([`Norm`], `CRISP`), so the six combinations are six monomorphised
//! evaluators and the dispatch happens once per tick, not per gate.
//!
//! Five plans, chosen by [`Strategy`] (`Auto`: table, else JIT within its
//! size bounds, else lazy in crisp mode and chain in fuzzy mode):
//! - [`Strategy::Table`] (`table`): for crisp programs with at most
//!   [`table::MAX_LEAVES`] leaves, the outputs of every combination of leaf
//!   bits tabulated at set-up; a tick computes the bits (in machine code
//!   where Cranelift compiles) and reads one entry.
//! - [`Strategy::Jit`] (`jit`): the netlist compiled to machine code with
//!   Cranelift: crisp walks as branches from rule to rule, fuzzy programs
//!   as straight-line code (in chunks of blocks). Up to
//!   [`AUTO_JIT_CRISP_GATES`], [`AUTO_JIT_FUZZY_MIN_GATES`] and
//!   [`AUTO_JIT_FUZZY_GATES`] gates.
//! - [`Strategy::Chain`] (`chain`): the conditions on the batched tape
//!   (`batched`: struct-of-arrays, one tight loop per run of one
//!   operation), then each instance's EISA chain as one fused loop carrying
//!   the running enable and blending as it goes. Fuzzy programs past the
//!   JIT's bound, and small crisp programs without it.
//! - [`Strategy::Lazy`] (`lazy`): per rule a cone tape, walked top-down
//!   until the running enable is 0 (in crisp mode: the first true rule);
//!   inactive sub-sequences are skipped. Crisp programs past the JIT's
//!   bound.
//! - [`Strategy::Full`]: every gate on the batched tape, then the actions
//!   blended from the Activate gates. What the others fall back to for a
//!   hand-made netlist not in the shape `lower` produces (`shape`).
//!
//! [`Strategy::NoJit`] is `Auto` without generated code (the JIT, and the
//! table's index compiled to a few compares): what a host Cranelift cannot
//! compile for gets, and the bench's comparison.

use crate::eval::{Blend, EvalOptions, Mode, TNorm};
use trc_ir::*;

mod batched;
mod chain;
#[cfg(feature = "jit")]
mod jit;
#[cfg(not(feature = "jit"))]
#[path = "fast/no_jit.rs"]
mod jit;
mod lazy;
mod shape;
pub mod table;
mod tape;

use batched::Batched;
use chain::Chain;
use jit::Jit;
use lazy::Lazy;
use shape::Shape;
use table::Table;

/// `Auto` goes lazy in crisp mode from this many gates on (without the JIT).
pub const AUTO_LAZY_GATES: usize = 64;

/// `Auto` compiles crisp netlists to machine code up to this many gates
/// (≈ 33 000 rules). Compiling costs 10–17 µs per rule here, linear in
/// the program; beyond this bound the set-up (0.3–0.5 s) is left to the
/// lazy walk, which needs almost none.
pub const AUTO_JIT_CRISP_GATES: usize = 200_000;

/// `Auto` compiles fuzzy netlists to machine code up to this many gates
/// (≈ 3 300 rules; set-up ≈ 0.15 s) with the product and Łukasiewicz
/// norms. Fuzzy code runs every gate, and theirs are a dozen instructions
/// each (`a + b − ab`, and its exact 1 when either is 1), so past this size
/// the code outgrows the caches and the chain plan's tight loops are faster
/// (0.6× at 60 000 gates; 1.3–1.6× at 18 000; measured side by side with
/// `Strategy::Jit` and `Strategy::NoJit`).
pub const AUTO_JIT_FUZZY_GATES: usize = 20_000;

/// ... and up to this many with the min norm, whose gates are one `minsd`
/// or `maxsd` each: 1.5–1.9× the chain plan at 60 000 gates (10 000
/// rules, set-up ≈ 0.3 s).
pub const AUTO_JIT_FUZZY_MIN_GATES: usize = 100_000;

/// How [`FastEvaluator`] walks the netlist.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strategy {
    /// In crisp mode `Table` where it applies; else `Jit` up to
    /// [`AUTO_JIT_CRISP_GATES`], [`AUTO_JIT_FUZZY_MIN_GATES`] or
    /// [`AUTO_JIT_FUZZY_GATES`] gates (when
    /// Cranelift compiles for this host); else, in crisp mode, `Lazy` from
    /// [`AUTO_LAZY_GATES`] gates on; else `Chain`.
    #[default]
    Auto,
    /// Every gate on the tape, every tick.
    Full,
    /// Conditions on the tape, the EISA chains fused (falls back to `Full`
    /// for a netlist not in the shape `lower` produces).
    Chain,
    /// Only the rules an instance's running enable reaches, in crisp mode
    /// (falls back to `Full` likewise, and in fuzzy mode).
    Lazy,
    /// Crisp mode with at most [`table::MAX_LEAVES`] leaves: one table
    /// lookup per tick (falls back to `Full` otherwise).
    Table,
    /// The netlist compiled to machine code (falls back to `Full` when
    /// Cranelift cannot compile for this host, or for a netlist not in the
    /// shape `lower` produces).
    Jit,
    /// `Auto` without generated code (neither the JIT nor the table's
    /// compiled index): what `Auto` falls back to where Cranelift cannot
    /// compile.
    NoJit,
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
/// so they blend identically.
#[derive(Debug, Clone)]
pub struct Blender {
    blend: Blend,
    commands: Vec<f64>,
    sum_a: Vec<f64>,
    best_a: Vec<f64>,
}

impl Blender {
    pub fn new(blend: Blend, channels: usize) -> Self {
        Blender {
            blend,
            commands: vec![0.0; channels],
            sum_a: vec![0.0; channels],
            best_a: vec![0.0; channels],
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

    #[inline(always)]
    pub fn finish(&mut self) {
        match self.blend {
            Blend::Sum => {
                for c in &mut self.commands {
                    *c = c.clamp(-1.0, 1.0);
                }
            }
            Blend::Average => {
                for (c, &s) in self.commands.iter_mut().zip(&self.sum_a) {
                    *c = if s > 0.0 { *c / s } else { 0.0 };
                }
            }
            Blend::Max => {}
        }
    }

    pub fn commands(&self) -> &[f64] {
        &self.commands
    }
}

/// Each block's primitive outputs as `(channel, value)`, grouped by block
/// (compressed rows: block `b`'s are `outputs[starts[b]..starts[b + 1]]`).
#[derive(Debug, Clone)]
pub struct BlockOutputs {
    starts: Vec<u32>,
    outputs: Vec<(u32, f64)>,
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
        // Stable within a block: actions are visited in netlist (rule) order.
        for a in &netlist.actions {
            let slot = &mut fill[a.block as usize];
            outputs[*slot as usize] = (a.channel, a.value);
            *slot += 1;
        }
        BlockOutputs {
            starts: counts,
            outputs,
        }
    }

    #[inline]
    pub fn of(&self, block: u32) -> &[(u32, f64)] {
        let b = block as usize;
        &self.outputs[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}

#[derive(Debug, Clone)]
enum Plan {
    Full {
        tape: Batched,
        /// The slot carrying each block's activation.
        activate: Vec<u32>,
    },
    Chain {
        tape: Batched,
        chain: Chain,
        act: Vec<f64>,
        enable: Vec<f64>,
    },
    Lazy(Lazy),
    Table(Table),
    Jit(Jit),
}

/// Evaluates one netlist tick after tick: a drop-in for
/// [`Evaluator`](crate::Evaluator) (`eval`, `activation`, `active`,
/// `commands`, `goal`) that allocates nothing after [`FastEvaluator::new`].
#[derive(Debug, Clone)]
pub struct FastEvaluator<'n> {
    netlist: &'n Netlist,
    options: EvalOptions,
    plan: Plan,
    /// The tape's slots (unused by the lazy plan, which has its own).
    values: Vec<f64>,
    goal: u32,
    outputs: BlockOutputs,
    blender: Blender,
}

impl<'n> FastEvaluator<'n> {
    /// The `Auto` strategy.
    pub fn new(netlist: &'n Netlist, options: EvalOptions) -> Self {
        Self::with_strategy(netlist, options, Strategy::Auto)
    }

    pub fn with_strategy(netlist: &'n Netlist, options: EvalOptions, strategy: Strategy) -> Self {
        let plan = Self::plan(netlist, &options, strategy).unwrap_or_else(|| {
            let all: Vec<u32> = (0..netlist.nodes.len() as u32).collect();
            let mut roots: Vec<u32> = netlist.blocks.iter().map(|b| b.activate).collect();
            roots.push(netlist.goal);
            let tape = Batched::new(&netlist.nodes, netlist.inputs.len(), &all, &roots, &options);
            let activate = netlist
                .blocks
                .iter()
                .map(|b| tape.slot(b.activate).expect("every gate has a slot"))
                .collect();
            Plan::Full { tape, activate }
        });
        let (values, goal) = match &plan {
            Plan::Full { tape, .. } | Plan::Chain { tape, .. } => (
                tape.values(),
                tape.slot(netlist.goal).expect("the tape computes the goal"),
            ),
            Plan::Lazy(_) | Plan::Table(_) | Plan::Jit(_) => (Vec::new(), netlist.goal),
        };
        FastEvaluator {
            netlist,
            options,
            plan,
            values,
            goal,
            outputs: BlockOutputs::new(netlist),
            blender: Blender::new(options.blend, netlist.channels.len()),
        }
    }

    /// The plan `strategy` asks for, trying in turn the table, the JIT and
    /// the interpreted walks; `None` for the full tape (asked for, or what
    /// every other plan falls back to).
    fn plan(netlist: &Netlist, options: &EvalOptions, strategy: Strategy) -> Option<Plan> {
        let crisp = options.mode == Mode::Crisp;
        if strategy == Strategy::Full {
            return None;
        }
        if crisp && matches!(strategy, Strategy::Auto | Strategy::Table | Strategy::NoJit) {
            let jit = strategy != Strategy::NoJit;
            if let Some(table) = Table::new(netlist, options, jit) {
                return Some(Plan::Table(table));
            }
        }
        let shape = Shape::of(netlist)?;
        let gates = netlist.gate_count();
        let jit_gates = match options.tnorm {
            _ if crisp => AUTO_JIT_CRISP_GATES,
            TNorm::Min => AUTO_JIT_FUZZY_MIN_GATES,
            _ => AUTO_JIT_FUZZY_GATES,
        };
        let try_jit = match strategy {
            Strategy::Auto => gates <= jit_gates,
            Strategy::Jit => true,
            _ => false,
        };
        if try_jit && let Some(jit) = Jit::new(netlist, &shape, options) {
            return Some(Plan::Jit(jit));
        }
        let lazy = match strategy {
            // Below a few dozen gates the walk's bookkeeping costs more than
            // the gates it skips (measured on bar_grab.tr).
            Strategy::Auto | Strategy::NoJit => crisp && gates >= AUTO_LAZY_GATES,
            // Crisp only: where a fuzzy walk stops (the enable exactly 0),
            // the circuit may compute −0 for a later rule, `T(−0, K)`.
            Strategy::Lazy if crisp => true,
            Strategy::Chain => false,
            _ => return None,
        };
        if lazy {
            return Lazy::new(netlist, shape, options).map(Plan::Lazy);
        }
        let wants = Chain::wants(netlist, &shape)?;
        let mut roots = wants.roots.clone();
        roots.push(netlist.goal);
        let tape = Batched::new(
            &netlist.nodes,
            netlist.inputs.len(),
            &closure(&netlist.nodes, &roots),
            &roots,
            options,
        );
        let chain = Chain::new(netlist, &shape, &wants, |g| {
            tape.slot(g)
                .expect("the tape computes every gate the chain reads")
        });
        Some(Plan::Chain {
            act: vec![0.0; netlist.blocks.len() + 1],
            enable: vec![0.0; netlist.instances.len()],
            tape,
            chain,
        })
    }

    pub fn netlist(&self) -> &'n Netlist {
        self.netlist
    }

    pub fn options(&self) -> EvalOptions {
        self.options
    }

    /// Whether the lazy strategy is in use.
    pub fn is_lazy(&self) -> bool {
        matches!(self.plan, Plan::Lazy(_))
    }

    /// Whether the table strategy is in use.
    pub fn is_table(&self) -> bool {
        matches!(self.plan, Plan::Table(_))
    }

    /// The plan in use: `table`, `jit`, `lazy`, `chain` or `full`.
    pub fn plan_name(&self) -> &'static str {
        match self.plan {
            Plan::Full { .. } => "full",
            Plan::Chain { .. } => "chain",
            Plan::Lazy(_) => "lazy",
            Plan::Table(_) => "table",
            Plan::Jit(_) => "jit",
        }
    }

    /// Whether the netlist runs as generated machine code.
    pub fn is_jit(&self) -> bool {
        matches!(self.plan, Plan::Jit(_))
    }

    /// Whether the chain strategy is in use.
    pub fn is_chained(&self) -> bool {
        matches!(self.plan, Plan::Chain { .. })
    }

    /// Evaluates the circuit on `inputs` (one value per [`Netlist::inputs`],
    /// already validated: truth values in [0, 1], numbers finite).
    pub fn eval(&mut self, inputs: &[f64]) {
        assert!(
            inputs.len() >= self.netlist.inputs.len(),
            "one value per netlist input"
        );
        // The table knows no norm: no dispatch for the cheapest tick.
        match &mut self.plan {
            Plan::Table(table) => return table.run(inputs, self.options.cut),
            // Norm and mode are compiled into the code.
            Plan::Jit(jit) => return jit.run(inputs, &self.outputs, &mut self.blender),
            _ => {}
        }
        let opts = self.options;
        dispatch!(opts, |N, CRISP| self.run::<N, CRISP>(inputs));
    }

    #[inline(always)]
    fn run<N: Norm, const CRISP: bool>(&mut self, inputs: &[f64]) {
        let FastEvaluator {
            netlist,
            options,
            plan,
            values,
            outputs,
            blender,
            ..
        } = self;
        let threshold = options.cut;
        match plan {
            Plan::Full { tape, activate } => {
                tape.exec::<N, CRISP>(inputs, values, threshold);
                blender.start();
                for out in &netlist.actions {
                    let a = values[activate[out.block as usize] as usize];
                    blender.add(out.channel as usize, a, out.value);
                }
                blender.finish();
            }
            Plan::Chain {
                tape,
                chain,
                act,
                enable,
            } => {
                tape.exec::<N, CRISP>(inputs, values, threshold);
                chain.run::<N>(values, act, enable, outputs, blender);
            }
            Plan::Lazy(lazy) => lazy.run::<N, CRISP>(inputs, threshold, outputs, blender),
            Plan::Table(table) => table.run(inputs, threshold),
            Plan::Jit(jit) => jit.run(inputs, outputs, blender),
        }
    }

    /// Block `block`'s activation in the last evaluation.
    #[inline]
    pub fn activation(&self, block: BlockId) -> f64 {
        match &self.plan {
            Plan::Full { activate, .. } => self.values[activate[block as usize] as usize],
            Plan::Chain { act, .. } => act[block as usize],
            Plan::Lazy(lazy) => lazy.act[block as usize],
            Plan::Table(table) => table.activation(block),
            Plan::Jit(jit) => jit.act[block as usize],
        }
    }

    /// Every block with activation > 0, in rule order.
    pub fn active(&self) -> impl Iterator<Item = (&'n EisaBlock, f64)> + '_ {
        let blocks = &self.netlist.blocks;
        let (sparse, dense) = match &self.plan {
            Plan::Lazy(lazy) => (Some(lazy.active.iter()), None),
            Plan::Jit(jit) if jit.is_crisp() => (Some(jit.fired().iter()), None),
            _ => (None, Some(0..blocks.len())),
        };
        sparse
            .into_iter()
            .flatten()
            .map(|&b| b as usize)
            .chain(dense.into_iter().flatten())
            .map(move |b| (&blocks[b], self.activation(b as BlockId)))
            .filter(|(_, a)| *a > 0.0)
    }

    /// The blended command of each channel, in [`Netlist::channels`] order.
    #[inline]
    pub fn commands(&self) -> &[f64] {
        match &self.plan {
            Plan::Table(table) => table.commands(),
            Plan::Jit(jit) if !jit.is_crisp() => jit.commands(),
            _ => self.blender.commands(),
        }
    }

    /// The entry sequence's goal condition K1 (after the crisp cut).
    #[inline]
    pub fn goal(&self) -> f64 {
        match &self.plan {
            Plan::Lazy(lazy) => lazy.goal(self.goal),
            Plan::Table(table) => table.goal(),
            Plan::Jit(jit) => jit.goal(),
            _ => self.values[self.goal as usize],
        }
    }
}

/// `roots` and every gate they read, transitively, in index order (the
/// virtual constants `nodes.len()` and `+ 1` are left out).
fn closure(nodes: &[Node], roots: &[u32]) -> Vec<u32> {
    let mut seen = vec![false; nodes.len()];
    let mut todo: Vec<u32> = roots.to_vec();
    while let Some(g) = todo.pop() {
        if g as usize >= nodes.len() || seen[g as usize] {
            continue;
        }
        seen[g as usize] = true;
        todo.extend(nodes[g as usize].operands());
    }
    (0..nodes.len() as u32)
        .filter(|&g| seen[g as usize])
        .collect()
}
