//! The machine-code engine's form for small crisp programs: in crisp mode every leaf
//! (percept, membership, comparison, of a percept or of a computed number) is
//! cut to 0 or 1, and on 0 and 1 every gate and norm is exact, so which
//! blocks fire, and the goal, are a function of the leaves' bits alone. With
//! few leaves that function is tabulated once at set-up, by evaluating the
//! circuit on every combination of bits; a tick computes the bits and reads
//! one entry. It is the crisp circuit compiled to a decision table, as PLC
//! and BDD compilers do, and it equals the full evaluation by construction.
//! The bits are computed by generated code ([`Index`]); without Cranelift
//! the chain engine runs.
//!
//! When every action value is a literal the commands are tabulated too.
//! A computed action value makes them depend on more than bits: then the
//! index's code goes on to the entry's fired blocks and computes their
//! action values, and only theirs, with their blend and faults
//! ([`Classes`]), as the crisp walk does for the rules it fires.
//!
//! Kept (rather than the crisp walk for every size) for bar_grab.tr's
//! target of a tick within 3× of hand-written Rust, which the walk misses
//! (`docs/performance.md`), and for its arithmetic twin, arith_grab.tr,
//! which has computed action values (the same target; the walk's fixed cost
//! per tick, its blend in Rust among it, was 5× the hand-written fn).
//! With arithmetic leaves the index computes every leaf's number, `libm`
//! calls included, where the walk stops at the first true rule: a
//! bar_grab-sized program whose leaves compare `hypot`s and `atan2`s still
//! ticked in ≈ 55 ns on its table against ≈ 85 ns on the walk (the `arith`
//! bench's program, measured side by side).

use super::Actions;
use super::carry::StateReads;
use super::jit::{Classes, Index};
use super::tape::bool01;
use crate::eval::{EvalOptions, gate};
use std::collections::HashMap;

use trc_ir::{ActionValue, Netlist, Node, NodeKind};

/// At most this many leaves (a table of 2^12 entries)...
pub const MAX_LEAVES: usize = 12;
/// ... and at most this many bytes of table ...
const MAX_BYTES: usize = 1 << 20;
/// ... and at most this many gate evaluations to build it (a program of many
/// rules over few percepts would otherwise take seconds to set up).
const MAX_WORK: usize = 1 << 24;

#[derive(Debug, Clone)]
pub(super) struct Table {
    channels: usize,
    /// Per entry: its commands; empty when the index's code computes them
    /// (a computed action value, `computed`).
    commands: Vec<f64>,
    computed: bool,
    /// Per entry: its blocks' activations as bits, `words` per entry.
    active: Vec<u64>,
    words: usize,
    goal: Vec<bool>,
    /// The entry of the last tick.
    entry: usize,
    /// The entry's computation as machine code.
    index: Index,
}

impl Table {
    /// The table, or `None` when the netlist has too many leaves for one,
    /// or Cranelift cannot compile its index. `actions` blends each entry's
    /// commands (as the crisp walk blends) when every action value is a
    /// literal.
    pub fn new(
        netlist: &Netlist,
        options: &EvalOptions,
        actions: &mut Actions,
        reads: StateReads,
    ) -> Option<Table> {
        // Row chains and selectors (CONTRACT-2 §6) are not tabulated: a
        // selector's value is a number, not a function of bits, and a rule
        // over a table has a leaf per slot and field, past the table's
        // bound but for the smallest tables. The crisp walk runs them.
        if !netlist.tables.chains.is_empty() || !netlist.tables.selectors.is_empty() {
            return None;
        }
        let computed = netlist
            .actions
            .iter()
            .any(|a| matches!(a.value, ActionValue::Node(_)));
        let nodes = &netlist.nodes;
        let mut bit = vec![u32::MAX; nodes.len()];
        // Bit `i` is percept `percepts[i]` cut, then bit `percepts.len() + j`
        // is leaf `leaves[j]`.
        let (mut percepts, mut leaves) = (Vec::new(), Vec::new());
        for (i, node) in nodes.iter().enumerate() {
            if let Node::Percept(p) = *node {
                bit[i] = percepts.len() as u32;
                percepts.push(p);
            }
        }
        for (i, node) in nodes.iter().enumerate() {
            if let Node::Member(..) | Node::Cmp(..) | Node::Compare(..) | Node::MemberOf(..) = node
            {
                bit[i] = (percepts.len() + leaves.len()) as u32;
                leaves.push(i);
            }
        }
        if percepts.len() + leaves.len() > MAX_LEAVES {
            return None;
        }
        let entries = 1usize << (percepts.len() + leaves.len());
        let channels = netlist.channels.len();
        let words = netlist.blocks.len().div_ceil(64);
        if entries * (8 * channels + 8 * words + 1) > MAX_BYTES
            || entries * (nodes.len() + netlist.actions.len()) > MAX_WORK
        {
            return None;
        }
        let bits = percepts.len() + leaves.len();
        // The leaves' gates in bit order.
        let mut order = vec![0; bits];
        for (g, &b) in bit.iter().enumerate() {
            if b != u32::MAX {
                order[b as usize] = g as u32;
            }
        }
        let mut commands = Vec::with_capacity(if computed { 0 } else { entries * channels });
        let mut active = Vec::with_capacity(entries * words);
        let mut goal = Vec::with_capacity(entries);
        // With computed action values: each entry's fired blocks, for the
        // index's code, entries firing the same blocks sharing it.
        let mut classes = Classes {
            of_entry: Vec::with_capacity(if computed { entries } else { 0 }),
            fired: Vec::new(),
        };
        let mut class_of: HashMap<Vec<u32>, u32> = HashMap::new();
        let mut values = vec![0.0; nodes.len()];
        let mut fired = Vec::with_capacity(netlist.blocks.len());
        for entry in 0..entries {
            for (i, node) in nodes.iter().enumerate() {
                let value = |g: u32| values[g as usize];
                values[i] = match *node {
                    Node::Const(c) => options.cut(c),
                    _ if bit[i] != u32::MAX => bool01(entry >> bit[i] & 1 == 1),
                    // Numbers are read only by the leaves, which are bits here.
                    _ if node.kind() == NodeKind::Number => 0.0,
                    _ => gate(node, options.tnorm, value).expect("an inner gate"),
                };
            }
            fired.clear();
            fired.extend(
                (0..netlist.blocks.len() as u32)
                    .filter(|&b| values[netlist.blocks[b as usize].activate as usize] > 0.0),
            );
            if computed {
                let next = class_of.len() as u32;
                let class = *class_of.entry(fired.clone()).or_insert_with(|| {
                    classes.fired.push(fired.clone());
                    next
                });
                classes.of_entry.push(class);
            } else {
                actions.crisp(&fired, &[]);
                commands.extend_from_slice(actions.commands());
            }
            let start = active.len();
            active.resize(start + words, 0);
            for (b, block) in netlist.blocks.iter().enumerate() {
                if values[block.activate as usize] > 0.0 {
                    active[start + b / 64] |= 1 << (b % 64);
                }
            }
            goal.push(values[netlist.goal as usize] > 0.0);
        }
        let index = Index::new(
            netlist,
            &order,
            options,
            computed.then_some(&classes),
            reads,
        )?;
        Some(Table {
            channels,
            commands,
            computed,
            active,
            words,
            goal,
            entry: 0,
            index,
        })
    }

    /// The state's `slots`, which an index compiled with [`StateReads`]
    /// reads in place in the next [`Self::run`].
    #[inline]
    pub fn hand(&mut self, slots: &mut [f64]) {
        self.index.hand(slots);
    }

    /// Finds the entry of `inputs` at `time` (and, with computed action
    /// values, its commands, and its faults into `actions`).
    #[inline(always)]
    pub fn run(&mut self, inputs: &[f64], time: f64, actions: &mut Actions) {
        // At most the leaves' bits: always an entry.
        self.entry = self.index.run(inputs, time) & (self.goal.len() - 1);
        if self.computed {
            actions.take_faults(self.index.fault_words());
        }
    }

    /// Whether the index's code ends the registers itself
    /// ([`StateReads::registers`]): then a stateful tick is the index alone.
    pub fn updates(&self) -> bool {
        self.index.updates()
    }

    pub fn activation(&self, block: u32) -> f64 {
        let b = block as usize;
        bool01(self.active[self.entry * self.words + b / 64] >> (b % 64) & 1 == 1)
    }

    pub fn commands(&self) -> &[f64] {
        if self.computed {
            return self.index.commands();
        }
        &self.commands[self.entry * self.channels..][..self.channels]
    }

    pub fn goal(&self) -> f64 {
        bool01(self.goal[self.entry])
    }
}
