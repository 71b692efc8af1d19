//! Circuit diagrams and circuit-size figures of a compiled T-R program.
//!
//! A [`Netlist`] is drawn in one of two [`Form`]s, after Katz's paper:
//!
//! - [`Form::Eisa`] (figure 4): every rule is one EISA block with inputs
//!   Enable and Input (K_i) and outputs Quelch = T(E, !K) and
//!   Activate = T(E, K); each block's Quelch enables the next block.
//! - [`Form::Naive`] (figure 2b): every rule is one n-ary conjunction of its
//!   instance's Enable, the negations of all higher conditions and its own
//!   condition.
//!
//! Both forms share the condition sub-circuits (the gates computing each K_i
//! from the percepts, as the netlist hash-conses them) and the action
//! outputs; they differ only in how rules are combined. [`stats`] counts gates
//! and wires of both forms by the definitions in `docs/circuits.md`, which
//! are those of the drawn circuits with EISA blocks unfolded into their three
//! gates: the netlist itself folds constants and shares gates, so its own
//! gate count ([`Netlist::gate_count`]) is reported separately.
//!
//! Nothing here does I/O; output is deterministic (no hash-map iteration).

mod dot;
pub mod expr;
mod stats;

pub use dot::dot;
pub use stats::{FormStats, Stats, stats};

use trc_ir::Netlist;
use trc_ir::{ActionValue, Node, NodeId, NodeKind};

/// Which circuit to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// One EISA block per rule, chained Quelch -> Enable (Katz, figure 4).
    Eisa,
    /// One n-ary conjunction per rule (Katz, figure 2b).
    Naive,
}

/// The nodes of the condition sub-circuits: every netlist node that some
/// rule's condition K_i reads, directly or through other gates, in
/// ascending (topological) order. Includes the leaves (constants, percepts).
pub(crate) fn condition_nodes(netlist: &Netlist) -> Vec<NodeId> {
    let mut used = vec![false; netlist.nodes.len()];
    // The rules' conditions, and the gates that select a channel by an
    // enumerated variable (CONTRACT-2 §6).
    let roots = netlist.blocks.iter().map(|b| b.input);
    let gates = netlist
        .instances
        .iter()
        .filter_map(|i| gated_enable(netlist, i));
    for g in roots
        .chain(netlist.tables.gated.iter().map(|g| g.when))
        .chain(gates)
    {
        if let Some(u) = used.get_mut(g as usize) {
            *u = true;
        }
    }
    // Operands come before their gate, so one backward pass marks them all.
    for i in (0..netlist.nodes.len()).rev() {
        if used[i] {
            for op in netlist.reads(&netlist.nodes[i]) {
                used[op as usize] = true;
            }
        }
    }
    (0..netlist.nodes.len() as NodeId)
        .filter(|&i| used[i as usize])
        .collect()
}

/// An instance's first Enable when it is not the instance's own Enable:
/// `commit_while` (CONTRACT-2 §5) gates it, so that a committed rule below
/// holds the rules above it off (`¬(C ∧ p)` of the committed rule).
pub(crate) fn gated_enable(netlist: &Netlist, inst: &trc_ir::Instance) -> Option<NodeId> {
    let first = netlist.blocks.get(*inst.blocks.first()? as usize)?;
    (first.enable != inst.enable).then_some(first.enable)
}

/// The numeric gates (`Unary`, `Binary`) and numeric sources (`Num`,
/// `Value`, `Now`) that some condition or computed action value reads, in
/// ascending (topological) order.
pub(crate) fn numeric_nodes(netlist: &Netlist) -> Vec<NodeId> {
    let mut used = vec![false; netlist.nodes.len()];
    for id in condition_nodes(netlist) {
        used[id as usize] = true;
    }
    for a in &netlist.actions {
        if let ActionValue::Node(g) = a.value {
            used[g as usize] = true;
        }
    }
    for i in (0..netlist.nodes.len()).rev() {
        if used[i] {
            for op in netlist.reads(&netlist.nodes[i]) {
                used[op as usize] = true;
            }
        }
    }
    (0..netlist.nodes.len() as NodeId)
        .filter(|&i| used[i as usize] && netlist.nodes[i as usize].kind() == NodeKind::Number)
        .collect()
}

/// Whether a node computes something (a gate) rather than passing on an
/// input or a constant (a source). Numeric sources (`Num`, `Value`, `Now`)
/// are sources too.
pub(crate) fn is_gate(node: &Node) -> bool {
    !matches!(
        node,
        Node::Const(_) | Node::Percept(_) | Node::Num(_) | Node::Value(_) | Node::Now
    )
}

/// The wires into one condition gate: one per operand, plus one from the
/// numeric percept a membership function or comparison reads; a row chain
/// has one per slot combination, a selector one per combination and one
/// from its chain (CONTRACT-2 §6).
pub(crate) fn gate_fan_in(netlist: &Netlist, node: &Node) -> usize {
    match node {
        Node::Member(..) | Node::Cmp(..) => 1,
        Node::Chain(_) | Node::Select(_) => netlist.reads(node).len(),
        other => other.operands().count(),
    }
}

/// A generated single-sequence program of `rules` rules (at least 1), as used
/// for the growth figures in `docs/circuits.md`: rule i reads its own percept
/// `k{i}`; the first rule (the goal) does `nil`, every other rule `move`.
pub fn chain_program(rules: usize) -> String {
    let mut text = String::from("main seq chain {\n");
    for i in 1..=rules.max(1) {
        let action = if i == 1 { "nil" } else { "move" };
        text.push_str(&format!("    k{i} -> {action};\n"));
    }
    text.push_str("}\n");
    text
}
