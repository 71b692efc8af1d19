//! The fast evaluator: the netlist compiled once into a straight-line
//! instruction tape, evaluated without allocation, hashing or strings.
//!
//! Why a module here and not a crate of its own: the tape is a private
//! layout of [`Netlist`] with the same inputs and outputs as the reference
//! [`Evaluator`](crate::Evaluator), and the two are kept equal by property
//! tests in this crate. A separate crate would have to export the IR's
//! internals for no user.
//!
//! Layout, chosen for a pass that streams memory once:
//! - one [`Instr`] of 16 bytes per gate that computes something (operands
//!   are dense `u32` gate indices; membership breakpoints and comparison
//!   thresholds live in a side table so the instruction stays small);
//!   constants are cut once at set-up and never re-evaluated;
//! - the T-norm and the crisp cut are type and const parameters of the
//!   evaluation loop ([`Norm`], `CRISP`), so the six combinations are six
//!   monomorphised loops and the dispatch happens once per tick, not per gate.
//!
//! Two strategies, chosen by [`Strategy`]:
//! - [`Strategy::Full`]: the whole tape, every tick. Used for fuzzy mode.
//! - [`Strategy::Lazy`]: per rule a *cone tape* (the gates its condition
//!   needs that no earlier rule of the same instance has computed). An
//!   instance's chain is walked top-down carrying the running enable and
//!   stops where it reaches 0 (in crisp mode: at the first true condition);
//!   sub-sequence instances of rules with activation 0 are skipped. Every
//!   output equals the full evaluation exactly, because every T-norm has
//!   `T(0, x) = 0` exactly (see [`TNorm`]). It relies on the netlist having
//!   the EISA shape `lower` produces (checked at set-up, gate by gate; a
//!   hand-made netlist of another shape falls back to `Full`).
//!
//! `Auto` picks `Lazy` in crisp mode (for netlists of at least
//! [`AUTO_LAZY_GATES`] gates) and `Full` otherwise.

use crate::eval::{Blend, EvalOptions, Mode, TNorm};
use crate::ir::*;

/// `Auto` goes lazy in crisp mode from this many gates on.
pub const AUTO_LAZY_GATES: usize = 64;

/// How [`FastEvaluator`] walks the netlist.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strategy {
    /// `Lazy` in crisp mode from [`AUTO_LAZY_GATES`] gates on, else `Full`.
    #[default]
    Auto,
    /// Every gate, every tick.
    Full,
    /// Only the rules an instance's running enable reaches (falls back to
    /// `Full` for a netlist not in the shape `lower` produces).
    Lazy,
}

/// A T-norm and its dual as a type, so the evaluation loop is monomorphised.
/// Each delegates to [`TNorm`] so the arithmetic is the reference's, bit for bit.
pub(crate) trait Norm {
    fn and(a: f64, b: f64) -> f64;
    fn or(a: f64, b: f64) -> f64;
}

pub(crate) struct MinNorm;
pub(crate) struct ProductNorm;
pub(crate) struct LukasiewiczNorm;

impl Norm for MinNorm {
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
pub(crate) use dispatch;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Op {
    Percept,
    Up,
    Down,
    Tri,
    Trap,
    Lt,
    Le,
    Gt,
    Ge,
    Not,
    Very,
    Somewhat,
    And,
    Or,
}

/// One gate: `values[dst] = op(a, b)`. For leaves `a` is the input and `b`
/// the index of its breakpoints or threshold in [`Tape::params`].
#[derive(Debug, Clone, Copy)]
struct Instr {
    op: Op,
    dst: u32,
    a: u32,
    b: u32,
}

#[inline(always)]
fn cut<const CRISP: bool>(v: f64, threshold: f64) -> f64 {
    if CRISP {
        if v >= threshold { 1.0 } else { 0.0 }
    } else {
        v
    }
}

#[inline(always)]
fn bool01(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Runs `tape` into `values`. Every operand was checked at set-up to be a
/// gate index below `values.len()` and every input below the input count.
#[inline(always)]
fn exec<N: Norm, const CRISP: bool>(
    tape: &[Instr],
    params: &[[f64; 4]],
    inputs: &[f64],
    values: &mut [f64],
    threshold: f64,
) {
    for ins in tape {
        let (a, b) = (ins.a as usize, ins.b as usize);
        let v = match ins.op {
            Op::Percept => cut::<CRISP>(inputs[a], threshold),
            Op::Up => {
                let p = params[b];
                cut::<CRISP>(Membership::Up(p[0], p[1]).eval(inputs[a]), threshold)
            }
            Op::Down => {
                let p = params[b];
                cut::<CRISP>(Membership::Down(p[0], p[1]).eval(inputs[a]), threshold)
            }
            Op::Tri => {
                let p = params[b];
                cut::<CRISP>(Membership::Tri(p[0], p[1], p[2]).eval(inputs[a]), threshold)
            }
            Op::Trap => {
                let p = params[b];
                cut::<CRISP>(
                    Membership::Trap(p[0], p[1], p[2], p[3]).eval(inputs[a]),
                    threshold,
                )
            }
            Op::Lt => bool01(inputs[a] < params[b][0]),
            Op::Le => bool01(inputs[a] <= params[b][0]),
            Op::Gt => bool01(inputs[a] > params[b][0]),
            Op::Ge => bool01(inputs[a] >= params[b][0]),
            Op::Not => 1.0 - values[a],
            Op::Very => {
                let x = values[a];
                x * x
            }
            Op::Somewhat => values[a].sqrt(),
            Op::And => N::and(values[a], values[b]),
            Op::Or => N::or(values[a], values[b]),
        };
        values[ins.dst as usize] = v;
    }
}

/// Translates gates to instructions, sharing one breakpoint table.
struct TapeBuilder {
    params: Vec<[f64; 4]>,
}

impl TapeBuilder {
    /// The instruction for gate `i`, or `None` for a constant.
    fn instr(&mut self, i: u32, node: &Node) -> Option<Instr> {
        let mut param = |p: [f64; 4]| {
            self.params.push(p);
            (self.params.len() - 1) as u32
        };
        let (op, a, b) = match *node {
            Node::Const(_) => return None,
            Node::Percept(p) => (Op::Percept, p, 0),
            Node::Member(p, m) => match m {
                Membership::Up(x, y) => (Op::Up, p, param([x, y, 0.0, 0.0])),
                Membership::Down(x, y) => (Op::Down, p, param([x, y, 0.0, 0.0])),
                Membership::Tri(x, y, z) => (Op::Tri, p, param([x, y, z, 0.0])),
                Membership::Trap(x, y, z, w) => (Op::Trap, p, param([x, y, z, w])),
            },
            Node::Cmp(p, c, t) => {
                let op = match c {
                    Compare::Lt => Op::Lt,
                    Compare::Le => Op::Le,
                    Compare::Gt => Op::Gt,
                    Compare::Ge => Op::Ge,
                };
                (op, p, param([t, 0.0, 0.0, 0.0]))
            }
            Node::Not(x) => (Op::Not, x, 0),
            Node::Very(x) => (Op::Very, x, 0),
            Node::Somewhat(x) => (Op::Somewhat, x, 0),
            Node::And(x, y) => (Op::And, x, y),
            Node::Or(x, y) => (Op::Or, x, y),
        };
        Some(Instr { op, dst: i, a, b })
    }
}

/// Per-channel accumulation of `A·v` contributions, shared by every engine
/// so they blend identically.
#[derive(Debug, Clone)]
pub(crate) struct Blender {
    blend: Blend,
    commands: Vec<f64>,
    sum_a: Vec<f64>,
    best_a: Vec<f64>,
}

impl Blender {
    pub(crate) fn new(blend: Blend, channels: usize) -> Self {
        Blender {
            blend,
            commands: vec![0.0; channels],
            sum_a: vec![0.0; channels],
            best_a: vec![-1.0; channels],
        }
    }

    #[inline]
    pub(crate) fn start(&mut self) {
        self.commands.fill(0.0);
        self.sum_a.fill(0.0);
        self.best_a.fill(-1.0);
    }

    /// One contribution; contributions must come in rule order (for `max`).
    #[inline]
    pub(crate) fn add(&mut self, channel: usize, a: f64, value: f64) {
        match self.blend {
            Blend::Sum | Blend::Average => {
                self.commands[channel] += a * value;
                self.sum_a[channel] += a;
            }
            Blend::Max => {
                if a > self.best_a[channel] {
                    self.best_a[channel] = a;
                    self.commands[channel] = a * value;
                }
            }
        }
    }

    #[inline]
    pub(crate) fn finish(&mut self) {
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

    pub(crate) fn commands(&self) -> &[f64] {
        &self.commands
    }
}

/// Each block's primitive outputs as `(channel, value)`, grouped by block
/// (compressed rows: block `b`'s are `outputs[starts[b]..starts[b + 1]]`).
#[derive(Debug, Clone)]
pub(crate) struct BlockOutputs {
    starts: Vec<u32>,
    outputs: Vec<(u32, f64)>,
}

impl BlockOutputs {
    pub(crate) fn new(netlist: &Netlist) -> Self {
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
    pub(crate) fn of(&self, block: u32) -> &[(u32, f64)] {
        let b = block as usize;
        &self.outputs[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}

/// What the lazy strategy knows about one rule.
#[derive(Debug, Clone, Copy)]
struct LazyBlock {
    /// Its cone tape, `cone[tape.0..tape.1]`.
    tape: (u32, u32),
    /// Gates with `Activate = T(Enable, values[k])`, `Quelch = T(Enable, values[nk])`.
    k: u32,
    nk: u32,
    /// The sub-sequence instances it enables, `children[..]`, in block order.
    children: (u32, u32),
}

#[derive(Debug, Clone)]
struct LazyPlan {
    goal_tape: Vec<Instr>,
    cone: Vec<Instr>,
    blocks: Vec<LazyBlock>,
    /// Each instance's blocks, `inst_blocks[inst_ranges[i].0..inst_ranges[i].1]`.
    inst_blocks: Vec<u32>,
    inst_ranges: Vec<(u32, u32)>,
    children: Vec<u32>,
    entry: u32,
}

/// One instance on the lazy walk's stack.
#[derive(Debug, Clone, Copy)]
struct Walk {
    next: u32,
    end: u32,
    enable: f64,
}

/// Evaluates one netlist tick after tick: a drop-in for
/// [`Evaluator`](crate::Evaluator) (`eval`, `activation`, `active`,
/// `commands`, `goal`) that allocates nothing after [`FastEvaluator::new`].
#[derive(Debug, Clone)]
pub struct FastEvaluator<'n> {
    netlist: &'n Netlist,
    options: EvalOptions,
    params: Vec<[f64; 4]>,
    /// One per gate, then the constants 0 and 1 ([`Self::zero`], [`Self::one`]).
    values: Vec<f64>,
    full: Vec<Instr>,
    lazy: Option<LazyPlan>,
    /// Lazy strategy: activation per block, and the blocks > 0 in block order.
    act: Vec<f64>,
    active: Vec<u32>,
    stack: Vec<Walk>,
    /// Full strategy: the gate carrying each block's activation.
    activate: Vec<u32>,
    outputs: BlockOutputs,
    blender: Blender,
}

impl<'n> FastEvaluator<'n> {
    /// The `Auto` strategy: lazy in crisp mode, full in fuzzy mode.
    pub fn new(netlist: &'n Netlist, options: EvalOptions) -> Self {
        Self::with_strategy(netlist, options, Strategy::Auto)
    }

    pub fn with_strategy(netlist: &'n Netlist, options: EvalOptions, strategy: Strategy) -> Self {
        let n = netlist.nodes.len();
        let mut values = vec![0.0; n + 2];
        values[n + 1] = 1.0;
        let mut builder = TapeBuilder { params: Vec::new() };
        let mut full = Vec::with_capacity(n);
        for (i, node) in netlist.nodes.iter().enumerate() {
            match builder.instr(i as u32, node) {
                Some(ins) => full.push(ins),
                None => {
                    if let Node::Const(c) = *node {
                        values[i] = options.cut(c);
                    }
                }
            }
        }
        schedule(&mut full, &netlist.nodes);
        let lazy_wanted = match strategy {
            // Below a few dozen gates the walk's bookkeeping costs more than
            // the gates it skips (measured on bar_grab.tr).
            Strategy::Auto => {
                options.mode == Mode::Crisp && netlist.gate_count() >= AUTO_LAZY_GATES
            }
            Strategy::Full => false,
            Strategy::Lazy => true,
        };
        let lazy = if lazy_wanted {
            plan(netlist, &mut builder)
        } else {
            None
        };
        let blocks = netlist.blocks.len();
        FastEvaluator {
            netlist,
            options,
            params: builder.params,
            values,
            full,
            act: vec![0.0; if lazy.is_some() { blocks } else { 0 }],
            active: Vec::with_capacity(if lazy.is_some() { blocks } else { 0 }),
            stack: Vec::with_capacity(netlist.instances.len() + 1),
            lazy,
            activate: netlist.blocks.iter().map(|b| b.activate).collect(),
            outputs: BlockOutputs::new(netlist),
            blender: Blender::new(options.blend, netlist.channels.len()),
        }
    }

    pub fn netlist(&self) -> &'n Netlist {
        self.netlist
    }

    pub fn options(&self) -> EvalOptions {
        self.options
    }

    /// Whether the lazy strategy is in use (else every gate is evaluated).
    pub fn is_lazy(&self) -> bool {
        self.lazy.is_some()
    }

    /// Evaluates the circuit on `inputs` (one value per [`Netlist::inputs`],
    /// already validated: truth values in [0, 1], numbers finite).
    pub fn eval(&mut self, inputs: &[f64]) {
        assert!(
            inputs.len() >= self.netlist.inputs.len(),
            "one value per netlist input"
        );
        let opts = self.options;
        if self.lazy.is_some() {
            dispatch!(opts, |N, CRISP| self.eval_lazy::<N, CRISP>(inputs));
        } else {
            dispatch!(opts, |N, CRISP| exec::<N, CRISP>(
                &self.full,
                &self.params,
                inputs,
                &mut self.values,
                opts.cut
            ));
            self.blender.start();
            for out in &self.netlist.actions {
                let a = self.values[self.activate[out.block as usize] as usize];
                self.blender.add(out.channel as usize, a, out.value);
            }
            self.blender.finish();
        }
    }

    fn eval_lazy<N: Norm, const CRISP: bool>(&mut self, inputs: &[f64]) {
        let FastEvaluator {
            options,
            params,
            values,
            lazy,
            act,
            active,
            stack,
            outputs,
            blender,
            ..
        } = self;
        let Some(plan) = lazy else { return };
        let threshold = options.cut;
        for &b in active.iter() {
            act[b as usize] = 0.0;
        }
        active.clear();
        exec::<N, CRISP>(&plan.goal_tape, params, inputs, values, threshold);
        let (start, end) = plan.inst_ranges[plan.entry as usize];
        stack.clear();
        stack.push(Walk {
            next: start,
            end,
            enable: 1.0,
        });
        while let Some(top) = stack.last_mut() {
            if top.next == top.end {
                stack.pop();
                continue;
            }
            let b = plan.inst_blocks[top.next as usize];
            top.next += 1;
            let blk = plan.blocks[b as usize];
            let tape = &plan.cone[blk.tape.0 as usize..blk.tape.1 as usize];
            exec::<N, CRISP>(tape, params, inputs, values, threshold);
            let e = top.enable;
            let a = N::and(e, values[blk.k as usize]);
            let q = N::and(e, values[blk.nk as usize]);
            top.enable = q;
            if q == 0.0 {
                // Every later rule's activation is T(0, K) = 0.
                top.end = top.next;
            }
            if a > 0.0 {
                act[b as usize] = a;
                active.push(b);
                // Children in reverse, so the first is walked first and
                // active blocks stay in block order.
                let kids = &plan.children[blk.children.0 as usize..blk.children.1 as usize];
                for &child in kids.iter().rev() {
                    let (start, end) = plan.inst_ranges[child as usize];
                    stack.push(Walk {
                        next: start,
                        end,
                        enable: a,
                    });
                }
            }
        }
        blender.start();
        for &b in active.iter() {
            let a = act[b as usize];
            for &(channel, value) in outputs.of(b) {
                blender.add(channel as usize, a, value);
            }
        }
        blender.finish();
    }

    /// Block `block`'s activation in the last evaluation.
    pub fn activation(&self, block: BlockId) -> f64 {
        if self.lazy.is_some() {
            self.act[block as usize]
        } else {
            self.values[self.activate[block as usize] as usize]
        }
    }

    /// Every block with activation > 0, in rule order.
    pub fn active(&self) -> impl Iterator<Item = (&'n EisaBlock, f64)> + '_ {
        let blocks = &self.netlist.blocks;
        let (sparse, dense) = if self.lazy.is_some() {
            (Some(self.active.iter().map(|&b| b as usize)), None)
        } else {
            (None, Some(0..blocks.len()))
        };
        sparse
            .into_iter()
            .flatten()
            .chain(dense.into_iter().flatten())
            .map(move |b| (&blocks[b], self.activation(b as BlockId)))
            .filter(|(_, a)| *a > 0.0)
    }

    /// The blended command of each channel, in [`Netlist::channels`] order.
    pub fn commands(&self) -> &[f64] {
        self.blender.commands()
    }

    /// The entry sequence's goal condition K1 (after the crisp cut).
    pub fn goal(&self) -> f64 {
        self.values[self.netlist.goal as usize]
    }
}

/// Orders the tape by (depth, operation): gates of one depth never read
/// each other, so within a depth they may run in any order, and running all
/// gates of one kind together lets the branch predictor follow the dispatch
/// (a tape in creation order switches operation almost every gate). Depth
/// 0 is the leaves; a gate is one deeper than its deepest operand.
fn schedule(tape: &mut [Instr], nodes: &[Node]) {
    let mut depth = vec![0u32; nodes.len()];
    for (i, node) in nodes.iter().enumerate() {
        depth[i] = node
            .operands()
            .map(|op| depth[op as usize] + 1)
            .max()
            .unwrap_or(0);
    }
    tape.sort_by_key(|ins| (depth[ins.dst as usize], ins.op as u8));
}

/// Builds the lazy plan, or `None` when the netlist is not in the EISA shape
/// the plan relies on (then the full tape is used) or its cone tapes would be
/// much longer than the full tape.
fn plan(netlist: &Netlist, builder: &mut TapeBuilder) -> Option<LazyPlan> {
    let nodes = &netlist.nodes;
    let n = nodes.len() as u32;
    let (zero, one) = (n, n + 1);
    let is_const = |id: u32, v: f64| matches!(nodes[id as usize], Node::Const(c) if c == v);
    // `Some(x)` when `node` computes exactly T(value(enable), value(x)).
    let partner = |node: u32, enable: u32| -> Option<u32> {
        if is_const(enable, 1.0) {
            Some(node)
        } else if node == enable {
            Some(one)
        } else if is_const(node, 0.0) {
            Some(zero)
        } else {
            match nodes[node as usize] {
                Node::And(a, b) if a == enable => Some(b),
                Node::And(a, b) if b == enable => Some(a),
                _ => None,
            }
        }
    };

    let instances = &netlist.instances;
    let entry = instances.iter().position(|i| i.caller.is_none())? as u32;
    if !is_const(instances[entry as usize].enable, 1.0) {
        return None;
    }
    let mut owner = vec![u32::MAX; netlist.blocks.len()];
    let mut inst_blocks = Vec::with_capacity(netlist.blocks.len());
    let mut inst_ranges = Vec::with_capacity(instances.len());
    let mut blocks = vec![
        LazyBlock {
            tape: (0, 0),
            k: 0,
            nk: 0,
            children: (0, 0),
        };
        netlist.blocks.len()
    ];
    for (i, inst) in instances.iter().enumerate() {
        let start = inst_blocks.len() as u32;
        let mut enable = inst.enable;
        match inst.caller {
            None if i as u32 != entry => return None,
            Some(c) if netlist.blocks[c as usize].activate != inst.enable => return None,
            _ => {}
        }
        for &b in &inst.blocks {
            let block = &netlist.blocks[b as usize];
            if owner[b as usize] != u32::MAX || block.enable != enable {
                return None;
            }
            owner[b as usize] = i as u32;
            blocks[b as usize].k = partner(block.activate, enable)?;
            blocks[b as usize].nk = partner(block.quelch, enable)?;
            enable = block.quelch;
            inst_blocks.push(b);
        }
        inst_ranges.push((start, inst_blocks.len() as u32));
    }
    if owner.contains(&u32::MAX) {
        return None;
    }

    // Sub-sequence instances per calling block, ordered by their first block.
    let mut by_caller: Vec<(u32, u32, u32)> = instances
        .iter()
        .enumerate()
        .filter_map(|(i, inst)| Some((inst.caller?, inst.blocks[0], i as u32)))
        .collect();
    by_caller.sort_unstable();
    let mut children = Vec::with_capacity(by_caller.len());
    let mut at = 0;
    for (b, blk) in blocks.iter_mut().enumerate() {
        let start = children.len() as u32;
        while at < by_caller.len() && by_caller[at].0 == b as u32 {
            children.push(by_caller[at].2);
            at += 1;
        }
        blk.children = (start, children.len() as u32);
    }
    // Every instance must be reachable from the entry (a tree of callers).
    let mut seen = 1usize;
    let mut todo = vec![entry];
    while let Some(i) = todo.pop() {
        for &b in &instances[i as usize].blocks {
            let (s, e) = blocks[b as usize].children;
            seen += (e - s) as usize;
            todo.extend_from_slice(&children[s as usize..e as usize]);
        }
        if seen > instances.len() {
            return None;
        }
    }
    if seen != instances.len() {
        return None;
    }

    // Cone tapes. `mark[g]` is the instance whose walk has computed gate g
    // (u32::MAX: the goal's cone, computed first every tick).
    const GOAL: u32 = u32::MAX;
    let mut mark = vec![u32::MAX - 1; nodes.len()];
    let mut cone_nodes = Vec::new();
    let mut dfs = Vec::new();
    let mut collect = |roots: &[u32], stamp: u32, mark: &mut [u32], out: &mut Vec<u32>| {
        out.clear();
        for &r in roots {
            dfs.push(r);
        }
        while let Some(g) = dfs.pop() {
            if g >= n {
                continue;
            }
            let m = mark[g as usize];
            if m == stamp || m == GOAL || matches!(nodes[g as usize], Node::Const(_)) {
                continue;
            }
            mark[g as usize] = stamp;
            out.push(g);
            dfs.extend(nodes[g as usize].operands());
        }
        out.sort_unstable();
    };
    collect(&[netlist.goal], GOAL, &mut mark, &mut cone_nodes);
    let goal_tape: Vec<Instr> = cone_nodes
        .iter()
        .filter_map(|&g| builder.instr(g, &nodes[g as usize]))
        .collect();
    let budget = 4 * nodes.len() + 1024;
    let mut cone = Vec::new();
    for (i, &(s, e)) in inst_ranges.iter().enumerate() {
        for &b in &inst_blocks[s as usize..e as usize] {
            let blk = &mut blocks[b as usize];
            collect(&[blk.k, blk.nk], i as u32, &mut mark, &mut cone_nodes);
            let start = cone.len() as u32;
            cone.extend(
                cone_nodes
                    .iter()
                    .filter_map(|&g| builder.instr(g, &nodes[g as usize])),
            );
            blk.tape = (start, cone.len() as u32);
            if cone.len() > budget {
                return None;
            }
        }
    }
    Some(LazyPlan {
        goal_tape,
        cone,
        blocks,
        inst_blocks,
        inst_ranges,
        children,
        entry,
    })
}
