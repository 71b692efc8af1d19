//! The per-instruction tape: one [`Instr`] per gate, on gate-indexed values,
//! and the per-gate arithmetic that [`super::batched`] folds into its loops.

use super::Norm;
use crate::eval::member_of;
use trc_ir::{BinaryOp, Compare, Membership, Node, UnaryOp};

/// Leaves first (they read an input and a parameter), then the membership
/// functions of computed numbers (a slot and a parameter), then inner gates
/// (two slots): [`Op::is_leaf`] and [`Op::reads_param`] rely on the order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub(super) enum Op {
    Percept,
    /// A percept's value as a number: uncut, unlike [`Op::Percept`].
    Value,
    Up,
    Down,
    Tri,
    Trap,
    Lt,
    Le,
    Gt,
    Ge,
    /// `MemberOf`: a membership function of a numeric gate, cut in crisp
    /// mode like a percept's.
    OfUp,
    OfDown,
    OfTri,
    OfTrap,
    Not,
    Very,
    Somewhat,
    And,
    Or,
    /// `T(a, 1 − b)`, `T(1 − a, 1 − b)` and the same for the S-norm: an `And`
    /// or `Or` with its `Not` operands folded in (batched tape only).
    AndN,
    AndNN,
    OrN,
    OrNN,
    /// `T(1 − a, b)` and `S(1 − a, b)`: the negated operand first, as the
    /// gate has it (`min` of −0 and +0 is its second operand, so the
    /// operands cannot be swapped).
    NAnd,
    NOr,
    /// The numeric gates, one operation each so that a run of them is a
    /// loop of that operation alone ([`UnaryOp`], [`BinaryOp`]).
    Neg,
    Abs,
    Sqrt,
    Sin,
    Cos,
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
    Atan2,
    Hypot,
    /// `Compare` of two numeric gates: 1 or 0, never cut.
    CmpLt,
    CmpLe,
    CmpGt,
    CmpGe,
    CmpEq,
    CmpNe,
    /// CONTRACT-2 §6 (batched tape only): a row chain's maximum over its
    /// conditions, and a selector's value at the chain's first maximum
    /// (which it finds again: the tape keeps no pick). `a` is where their
    /// slots start in the tape's operand lists, `b` how many conditions.
    Chain,
    Select,
}

/// One gate: `values[dst] = op(a, b)`. For leaves `a` is the input and `b`
/// the index of its breakpoints or threshold in the shared parameter table;
/// for `Of*` `a` is the operand gate and `b` the breakpoints' index.
#[derive(Debug, Clone, Copy)]
pub(super) struct Instr {
    pub op: Op,
    pub dst: u32,
    pub a: u32,
    pub b: u32,
}

#[inline(always)]
pub(super) fn cut<const CRISP: bool>(v: f64, threshold: f64) -> f64 {
    if CRISP {
        if v >= threshold { 1.0 } else { 0.0 }
    } else {
        v
    }
}

#[inline(always)]
pub(super) fn bool01(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// A leaf's value: `op` of input `x` with parameters `p`.
#[inline(always)]
pub(super) fn leaf<const CRISP: bool>(op: Op, x: f64, p: [f64; 4], threshold: f64) -> f64 {
    match op {
        Op::Percept => cut::<CRISP>(x, threshold),
        Op::Value => x,
        Op::Up => cut::<CRISP>(Membership::Up(p[0], p[1]).eval(x), threshold),
        Op::Down => cut::<CRISP>(Membership::Down(p[0], p[1]).eval(x), threshold),
        Op::Tri => cut::<CRISP>(Membership::Tri(p[0], p[1], p[2]).eval(x), threshold),
        Op::Trap => cut::<CRISP>(Membership::Trap(p[0], p[1], p[2], p[3]).eval(x), threshold),
        Op::Lt => bool01(x < p[0]),
        Op::Le => bool01(x <= p[0]),
        Op::Gt => bool01(x > p[0]),
        Op::Ge => bool01(x >= p[0]),
        _ => unreachable!("not a leaf operation"),
    }
}

/// A `MemberOf` gate's value: `op`'s membership function with breakpoints
/// `p` of the computed number `x`, as the reference's [`member_of`] (0 for
/// NaN), then cut.
#[inline(always)]
pub(super) fn member<const CRISP: bool>(op: Op, x: f64, p: [f64; 4], threshold: f64) -> f64 {
    let mf = match op {
        Op::OfUp => Membership::Up(p[0], p[1]),
        Op::OfDown => Membership::Down(p[0], p[1]),
        Op::OfTri => Membership::Tri(p[0], p[1], p[2]),
        Op::OfTrap => Membership::Trap(p[0], p[1], p[2], p[3]),
        _ => unreachable!("not a membership of a number"),
    };
    cut::<CRISP>(member_of(mf, x), threshold)
}

/// An inner gate's value from its operands' values. The numeric ones call
/// the IR's [`UnaryOp::apply`], [`BinaryOp::apply`] and [`Compare::holds`],
/// as the reference does: the same bits.
#[inline(always)]
pub(super) fn inner<N: Norm>(op: Op, x: f64, y: f64) -> f64 {
    match op {
        Op::Not => 1.0 - x,
        Op::Very => x * x,
        Op::Somewhat => x.sqrt(),
        Op::And => N::and(x, y),
        Op::Or => N::or(x, y),
        Op::AndN => N::and(x, 1.0 - y),
        Op::AndNN => N::and(1.0 - x, 1.0 - y),
        Op::OrN => N::or(x, 1.0 - y),
        Op::OrNN => N::or(1.0 - x, 1.0 - y),
        Op::NAnd => N::and(1.0 - x, y),
        Op::NOr => N::or(1.0 - x, y),
        Op::Neg => UnaryOp::Neg.apply(x),
        Op::Abs => UnaryOp::Abs.apply(x),
        Op::Sqrt => UnaryOp::Sqrt.apply(x),
        Op::Sin => UnaryOp::Sin.apply(x),
        Op::Cos => UnaryOp::Cos.apply(x),
        Op::Add => BinaryOp::Add.apply(x, y),
        Op::Sub => BinaryOp::Sub.apply(x, y),
        Op::Mul => BinaryOp::Mul.apply(x, y),
        Op::Div => BinaryOp::Div.apply(x, y),
        Op::Min => BinaryOp::Min.apply(x, y),
        Op::Max => BinaryOp::Max.apply(x, y),
        Op::Atan2 => BinaryOp::Atan2.apply(x, y),
        Op::Hypot => BinaryOp::Hypot.apply(x, y),
        Op::CmpLt => bool01(Compare::Lt.holds(x, y)),
        Op::CmpLe => bool01(Compare::Le.holds(x, y)),
        Op::CmpGt => bool01(Compare::Gt.holds(x, y)),
        Op::CmpGe => bool01(Compare::Ge.holds(x, y)),
        Op::CmpEq => bool01(Compare::Eq.holds(x, y)),
        Op::CmpNe => bool01(Compare::Ne.holds(x, y)),
        _ => unreachable!("not an inner operation"),
    }
}

impl Op {
    /// Reads an input (not a slot) as its first operand.
    pub(super) fn is_leaf(self) -> bool {
        self < Op::OfUp
    }

    /// Reads a parameter (not a slot) as its second operand.
    pub(super) fn reads_param(self) -> bool {
        self < Op::Not
    }
}

/// Translates gates to instructions, sharing one parameter table.
#[derive(Debug)]
pub(super) struct TapeBuilder {
    pub params: Vec<[f64; 4]>,
}

impl TapeBuilder {
    /// Entry 0 is a dummy, so that a percept's parameter index is in range.
    pub fn new() -> Self {
        TapeBuilder {
            params: vec![[0.0; 4]],
        }
    }

    /// The instruction for gate `i` (operands still gate indices), or `None`
    /// for a constant (truth or numeric) or the time.
    pub fn instr(&mut self, i: u32, node: &Node) -> Option<Instr> {
        let mut param = |p: [f64; 4]| {
            self.params.push(p);
            (self.params.len() - 1) as u32
        };
        let (op, a, b) = match *node {
            Node::Const(_) => return None,
            // A percept's parameter slot is never read; 0 keeps it in range.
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
                    Compare::Eq | Compare::Ne => unreachable!("validation: `Cmp` orders only"),
                };
                (op, p, param([t, 0.0, 0.0, 0.0]))
            }
            Node::Not(x) => (Op::Not, x, x),
            Node::Very(x) => (Op::Very, x, x),
            Node::Somewhat(x) => (Op::Somewhat, x, x),
            Node::And(x, y) => (Op::And, x, y),
            Node::Or(x, y) => (Op::Or, x, y),
            // Numeric constants and the time are slots the tape fills, not
            // instructions, as truth constants are.
            Node::Num(_) | Node::Now => return None,
            Node::Held(_) | Node::Age(_) | Node::Mem(_) | Node::MemValue(_) => {
                unreachable!("the fast engines read the state as inputs (`carry`)")
            }
            Node::Value(p) => (Op::Value, p, 0),
            Node::Unary(op, x) => {
                let op = match op {
                    UnaryOp::Neg => Op::Neg,
                    UnaryOp::Abs => Op::Abs,
                    UnaryOp::Sqrt => Op::Sqrt,
                    UnaryOp::Sin => Op::Sin,
                    UnaryOp::Cos => Op::Cos,
                };
                (op, x, x)
            }
            Node::Binary(op, x, y) => {
                let op = match op {
                    BinaryOp::Add => Op::Add,
                    BinaryOp::Sub => Op::Sub,
                    BinaryOp::Mul => Op::Mul,
                    BinaryOp::Div => Op::Div,
                    BinaryOp::Min => Op::Min,
                    BinaryOp::Max => Op::Max,
                    BinaryOp::Atan2 => Op::Atan2,
                    BinaryOp::Hypot => Op::Hypot,
                };
                (op, x, y)
            }
            Node::Compare(x, c, y) => {
                let op = match c {
                    Compare::Lt => Op::CmpLt,
                    Compare::Le => Op::CmpLe,
                    Compare::Gt => Op::CmpGt,
                    Compare::Ge => Op::CmpGe,
                    Compare::Eq => Op::CmpEq,
                    Compare::Ne => Op::CmpNe,
                };
                (op, x, y)
            }
            Node::MemberOf(x, m) => match m {
                Membership::Up(p, q) => (Op::OfUp, x, param([p, q, 0.0, 0.0])),
                Membership::Down(p, q) => (Op::OfDown, x, param([p, q, 0.0, 0.0])),
                Membership::Tri(p, q, r) => (Op::OfTri, x, param([p, q, r, 0.0])),
                Membership::Trap(p, q, r, w) => (Op::OfTrap, x, param([p, q, r, w])),
            },
            // The chain's or selector's index: the batched tape lays out
            // its operand lists.
            Node::Chain(c) => (Op::Chain, c, 0),
            Node::Select(s) => (Op::Select, s, 0),
            Node::Bound(_) => {
                unreachable!("the fast engines read held bindings as inputs (`carry`)")
            }
        };
        Some(Instr { op, dst: i, a, b })
    }
}
