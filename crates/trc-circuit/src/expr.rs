//! Numeric gates written back as the expressions they compute, for labels.

use std::fmt::Write;
use trc_ir::{BinaryOp, Netlist, Node, NodeId, UnaryOp};

/// Labels longer than this are cut with `…`: a label is read at the
/// diagram's default size, and a gate deep in a long expression would
/// otherwise repeat all of it.
const MAX_LABEL: usize = 60;

/// Gate `id` as an expression: `abs(angle_err)`, `hover_err > 0.05`.
pub fn text(netlist: &Netlist, id: NodeId) -> String {
    let mut out = String::new();
    write(netlist, id, &mut out, 0);
    if out.chars().count() > MAX_LABEL {
        let cut: String = out.chars().take(MAX_LABEL - 1).collect();
        return format!("{cut}…");
    }
    out
}

/// Writes gate `id`; `depth` bounds the walk (an expression's depth is
/// bounded by the source's parenthesis depth, but a label needs no more
/// than its first characters).
fn write(netlist: &Netlist, id: NodeId, out: &mut String, depth: usize) {
    if depth > 16 || out.len() > MAX_LABEL {
        out.push('…');
        return;
    }
    // An operand in parentheses only where the source needs them to mean
    // the same tree: a looser operator below a tighter one, or an equal one
    // on the right (`a - (b - c)`; also `a + (b + c)`, which rounds
    // differently from `a + b + c`).
    let sub = |g: NodeId, parent: u8, right: bool, out: &mut String| {
        let child = precedence(&netlist.nodes[g as usize]);
        let parens = child < parent || (right && child == parent);
        if parens {
            out.push('(');
        }
        write(netlist, g, out, depth + 1);
        if parens {
            out.push(')');
        }
    };
    // `clamp(x, lo, hi)` is lowered to `min(max(x, lo), hi)`; written back
    // as the call the program made.
    if let Node::Binary(BinaryOp::Min, inner, hi) = netlist.nodes[id as usize]
        && let Node::Binary(BinaryOp::Max, x, lo) = netlist.nodes[inner as usize]
        && let (Node::Num(lo), Node::Num(hi)) =
            (&netlist.nodes[lo as usize], &netlist.nodes[hi as usize])
    {
        out.push_str("clamp(");
        write(netlist, x, out, depth + 1);
        let _ = write!(out, ", {lo}, {hi})");
        return;
    }
    match netlist.nodes[id as usize] {
        Node::Num(v) => {
            let _ = write!(out, "{v}");
        }
        Node::Value(i) | Node::Percept(i) => out.push_str(&netlist.inputs[i as usize].key),
        Node::Now => out.push_str("now"),
        Node::Unary(op, a) => {
            out.push_str(op.name());
            if op == trc_ir::UnaryOp::Neg {
                sub(a, NEG, true, out);
            } else {
                out.push('(');
                write(netlist, a, out, depth + 1);
                out.push(')');
            }
        }
        Node::Binary(op, a, b) if op.infix() => {
            let p = precedence(&netlist.nodes[id as usize]);
            sub(a, p, false, out);
            let _ = write!(out, " {} ", op.name());
            sub(b, p, true, out);
        }
        Node::Binary(op, a, b) => {
            out.push_str(op.name());
            out.push('(');
            write(netlist, a, out, depth + 1);
            out.push_str(", ");
            write(netlist, b, out, depth + 1);
            out.push(')');
        }
        Node::Compare(a, op, b) => {
            write(netlist, a, out, depth + 1);
            let _ = write!(out, " {} ", op.symbol());
            write(netlist, b, out, depth + 1);
        }
        Node::MemberOf(a, m) => {
            let (p, n) = m.breakpoints();
            let name = match m {
                trc_ir::Membership::Up(..) => "up",
                trc_ir::Membership::Down(..) => "down",
                trc_ir::Membership::Tri(..) => "tri",
                trc_ir::Membership::Trap(..) => "trap",
            };
            let _ = write!(out, "{name}(");
            write(netlist, a, out, depth + 1);
            for v in &p[..n] {
                let _ = write!(out, ", {v}");
            }
            out.push(')');
        }
        Node::Bound(b) => {
            let _ = write!(out, "held{b}");
        }
        // State (CONTRACT-2 §5): how long the register's rule has been
        // chosen, and a numeric memory by its name.
        Node::Age(r) => match netlist.registers.get(r as usize) {
            Some(reg) => {
                let block = &netlist.blocks[reg.block as usize];
                let _ = write!(out, "age({})", netlist.block_id(block));
            }
            None => {
                let _ = write!(out, "Age({r})");
            }
        },
        Node::MemValue(m) => match netlist.memory.get(m as usize) {
            Some(mem) => out.push_str(&mem.name),
            None => {
                let _ = write!(out, "MemValue({m})");
            }
        },
        // A variable bound by a row chain (CONTRACT-2 §6): its name.
        Node::Select(sel) => match netlist.tables.selectors.get(sel as usize) {
            Some(sel) => out.push_str(&sel.name),
            None => {
                let _ = write!(out, "Select({sel})");
            }
        },
        ref other => {
            let _ = write!(out, "{other:?}");
        }
    }
}

/// Binding strength of a negation's operand.
const NEG: u8 = 3;

/// How tightly a gate's text binds: `+ -` 1, `* /` 2, a negation 3, an
/// atom or a call 4.
fn precedence(node: &Node) -> u8 {
    match *node {
        Node::Binary(BinaryOp::Add | BinaryOp::Sub, ..) => 1,
        Node::Binary(BinaryOp::Mul | BinaryOp::Div, ..) => 2,
        Node::Unary(UnaryOp::Neg, _) => NEG,
        // A negative constant reads as a negation: `x * -1` is fine, but
        // `-(-1)` needs its parentheses.
        Node::Num(v) if v.is_sign_negative() => NEG,
        _ => 4,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trc_ir::{Input, InputKind};

    /// A netlist holding just `nodes` over inputs `x`, `y`, `z`.
    fn netlist(nodes: Vec<Node>) -> Netlist {
        let mut n = trc_lower::compile("main seq s { p -> move; }", None).expect("compiles");
        n.inputs = ["x", "y", "z"]
            .map(|k| Input {
                key: k.into(),
                name: k.into(),
                args: vec![],
                kind: InputKind::Number,
            })
            .into();
        n.nodes = nodes;
        n
    }

    #[test]
    fn parentheses_only_where_the_tree_needs_them() {
        use BinaryOp::*;
        let n = netlist(vec![
            Node::Value(0),
            Node::Value(1),
            Node::Value(2),
            Node::Binary(Mul, 0, 1),      // 3: x * y
            Node::Binary(Sub, 3, 2),      // 4: x * y - z
            Node::Binary(Sub, 0, 4),      // 5: x - (x * y - z)
            Node::Binary(Add, 0, 1),      // 6: x + y
            Node::Binary(Mul, 6, 2),      // 7: (x + y) * z
            Node::Unary(UnaryOp::Neg, 6), // 8: -(x + y)
            Node::Num(-1.0),              // 9
            Node::Binary(Mul, 0, 9),      // 10: x * -1
            Node::Unary(UnaryOp::Neg, 9), // 11: -(-1)
        ]);
        assert_eq!(text(&n, 4), "x * y - z");
        assert_eq!(text(&n, 5), "x - (x * y - z)");
        assert_eq!(text(&n, 7), "(x + y) * z");
        assert_eq!(text(&n, 8), "-(x + y)");
        assert_eq!(text(&n, 10), "x * -1");
        assert_eq!(text(&n, 11), "-(-1)");
    }

    #[test]
    fn clamp_is_written_as_the_call() {
        let n = netlist(vec![
            Node::Value(0),
            Node::Num(2.0),
            Node::Binary(BinaryOp::Mul, 0, 1),
            Node::Num(-1.0),
            Node::Binary(BinaryOp::Max, 2, 3),
            Node::Num(1.0),
            Node::Binary(BinaryOp::Min, 4, 5),
            Node::Binary(BinaryOp::Min, 0, 5),
        ]);
        assert_eq!(text(&n, 6), "clamp(x * 2, -1, 1)");
        assert_eq!(text(&n, 7), "min(x, 1)");
    }
}
