//! T0014: crisp mode cuts a membership function to a single point, or to
//! nothing.
//!
//! In crisp mode a membership function is true where its degree is ≥ the
//! cut. With the default cut 1, `tri(x, a, b, c)` is true only at x = b: a
//! program written for fuzzy mode, whose `aligned = tri(bearing, -0.3, 0,
//! 0.3)` blends rules smoothly, never sees `aligned` in crisp mode unless the
//! bearing is exactly 0. The check reads the netlist (every membership
//! function a rule's condition reads, after parameters are substituted), so
//! it sees a predicate's breakpoints as each call gives them.

use trc_diagnostics::Diagnostic;
use trc_ir::{Membership, Netlist, Node, NodeId};

use crate::logic::{Interval, member_interval};

/// A cut below 1 that a hint can suggest: the middle of every edge.
const SUGGESTED_CUT: f64 = 0.5;

/// One T0014 warning per membership function (gate) that crisp mode under
/// `cut` makes true at one point or nowhere, at the first rule whose
/// condition reads it, in gate order.
pub fn crisp_cuts(netlist: &Netlist, cut: f64) -> Vec<Diagnostic> {
    // The first block whose condition reads each gate: conditions are
    // marked block by block, so a shared gate goes to its first reader.
    let mut first_reader: Vec<Option<u32>> = vec![None; netlist.nodes.len()];
    let mut stack: Vec<NodeId> = Vec::new();
    for (b, block) in netlist.blocks.iter().enumerate() {
        stack.push(block.input);
        // An explicit stack, not recursion: a condition can be deep.
        while let Some(g) = stack.pop() {
            let slot = &mut first_reader[g as usize];
            if slot.is_some() {
                continue;
            }
            *slot = Some(b as u32);
            stack.extend(netlist.nodes[g as usize].operands());
        }
    }
    let mut out = Vec::new();
    for (g, node) in netlist.nodes.iter().enumerate() {
        let mf = match *node {
            Node::Member(_, mf) | Node::MemberOf(_, mf) => mf,
            _ => continue,
        };
        let Some(b) = first_reader[g] else { continue };
        let Some(span) = narrow(member_interval(mf, cut)) else {
            continue;
        };
        let block = &netlist.blocks[b as usize];
        let call = call_text(netlist, g as NodeId, mf);
        let subject = subject_text(netlist, node);
        let (message, label) = match span {
            Narrow::Point(p) => (
                format!(
                    "in crisp mode `{call}` is true only at {subject} = {p}: the cut {cut} \
                     leaves a single point of it"
                ),
                format!("`{call}` is a point in crisp mode"),
            ),
            Narrow::Empty => (
                format!(
                    "in crisp mode `{call}` is never true: no degree of it reaches the cut {cut}"
                ),
                format!("`{call}` is never true in crisp mode"),
            ),
        };
        let mut d = Diagnostic::warning(message)
            .with_code("T0014")
            .with_primary(block.span.0..block.span.1, label)
            .with_note(format!(
                "crisp mode makes a membership function true where its degree is at least the \
                 cut ({cut}); in rule `{}`",
                netlist.block_id(block)
            ));
        d = d.with_help(hint(mf, cut, &subject));
        out.push(d);
    }
    out
}

/// What crisp mode leaves of a membership function, when that is too little.
enum Narrow {
    Point(f64),
    Empty,
}

/// A single point or nothing; `None` for a set with room in it.
fn narrow(iv: Interval) -> Option<Narrow> {
    let (Some(lo), Some(hi)) = (iv.lo, iv.hi) else {
        return None;
    };
    if lo.value > hi.value || (lo.value == hi.value && !(lo.closed && hi.closed)) {
        Some(Narrow::Empty)
    } else if lo.value == hi.value {
        Some(Narrow::Point(lo.value))
    } else {
        None
    }
}

/// How to give the function room: a plateau, fuzzy mode, or (where an edge
/// slopes) a lower cut, with the interval that cut gives.
fn hint(mf: Membership, cut: f64, subject: &str) -> String {
    // Breakpoints that all coincide make a point in fuzzy mode too, and
    // give a plateau of no width: only spreading them helps.
    if let Membership::Tri(a, _, c) | Membership::Trap(a, _, _, c) = mf
        && a == c
    {
        return format!(
            "its breakpoints coincide, so it is true at {subject} = {a} alone in either mode: \
             spread them (`trap({subject}, {}, {}, {}, {})`, say, with the widths {subject} \
             needs)",
            a - 1.0,
            a - 0.5,
            a + 0.5,
            a + 1.0
        );
    }
    let plateau = match mf {
        Membership::Tri(a, b, c) => format!(
            "use `trap` with a plateau (`trap({subject}, {a}, {}, {}, {c})`, say)",
            b - (b - a) / 4.0,
            b + (c - b) / 4.0
        ),
        _ => "use a plateau (`trap` with its middle breakpoints apart)".to_string(),
    };
    let lower = (cut > SUGGESTED_CUT)
        .then(|| member_interval(mf, SUGGESTED_CUT))
        .filter(|iv| narrow(*iv).is_none())
        .and_then(|iv| Some((iv.lo?.value, iv.hi?.value)));
    match lower {
        Some((lo, hi)) => format!(
            "{plateau}, or run with `--mode fuzzy`, or with `--cut {SUGGESTED_CUT}` (true for \
             {subject} in [{lo}, {hi}])"
        ),
        None => format!("{plateau}, or run with `--mode fuzzy`"),
    }
}

/// `x` or the expression a `MemberOf` reads.
fn subject_text(netlist: &Netlist, node: &Node) -> String {
    match *node {
        Node::Member(i, _) => netlist.inputs[i as usize].key.clone(),
        Node::MemberOf(a, _) => trc_circuit::expr::text(netlist, a),
        _ => unreachable!("a membership gate"),
    }
}

/// `tri(x, 0, 1, 2)` as the program wrote it (parameters substituted).
fn call_text(netlist: &Netlist, g: NodeId, mf: Membership) -> String {
    match netlist.nodes[g as usize] {
        Node::MemberOf(..) => trc_circuit::expr::text(netlist, g),
        ref node => {
            let (p, n) = mf.breakpoints();
            let name = match mf {
                Membership::Up(..) => "up",
                Membership::Down(..) => "down",
                Membership::Tri(..) => "tri",
                Membership::Trap(..) => "trap",
            };
            let args: Vec<String> = p[..n].iter().map(|v| v.to_string()).collect();
            format!(
                "{name}({}, {})",
                subject_text(netlist, node),
                args.join(", ")
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cuts(source: &str, cut: f64) -> Vec<Diagnostic> {
        let netlist = trc_lower::compile(source, None).expect("compiles");
        crisp_cuts(&netlist, cut)
    }

    #[test]
    fn a_triangle_is_a_point_at_the_default_cut() {
        let found = cuts("main seq s { tri(x, 0, 1, 2) -> move; true -> nil; }", 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0014"));
        assert!(
            found[0]
                .message
                .contains("`tri(x, 0, 1, 2)` is true only at x = 1"),
            "{found:?}"
        );
        let help = found[0].help.as_deref().unwrap_or("");
        assert!(
            help.contains("--cut 0.5") && help.contains("[0.5, 1.5]"),
            "{help}"
        );
        assert!(help.contains("trap(x, 0, 0.75, 1.25, 2)"), "{help}");
    }

    #[test]
    fn a_lower_cut_gives_a_triangle_room() {
        assert!(cuts("main seq s { tri(x, 0, 1, 2) -> move; }", 0.5).is_empty());
    }

    #[test]
    fn edges_and_plateaus_are_fine_and_a_bare_plateau_is_a_point() {
        let source = "main seq s { up(x, 0, 1) -> move; down(x, 0, 1) -> move; \
                      trap(x, 0, 1, 2, 3) -> move; }";
        assert!(cuts(source, 1.0).is_empty());
        let found = cuts("main seq s { trap(x, 0, 1, 1, 3) -> move; }", 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(found[0].message.contains("only at x = 1"), "{found:?}");
    }

    /// A triangle with no slope is a point whatever the cut, so no cut is
    /// suggested.
    #[test]
    fn a_vertical_triangle_gets_no_cut_hint() {
        let found = cuts("main seq s { tri(x, 1, 1, 1) -> move; }", 0.5);
        assert_eq!(found.len(), 1, "{found:?}");
        let help = found[0].help.as_deref().unwrap_or("");
        assert!(!help.contains("--cut"), "{help}");
        // Nor a plateau of no width, nor fuzzy mode, where it is a point
        // too: the breakpoints must be spread.
        assert!(
            !help.contains("trap(x, 1, 1, 1, 1)") && !help.contains("--mode fuzzy"),
            "{help}"
        );
        assert!(
            help.contains("spread them (`trap(x, 0, 0.5, 1.5, 2)`"),
            "{help}"
        );
    }

    /// A predicate's triangle is reported once, at the first rule that
    /// reads it.
    #[test]
    fn a_shared_triangle_is_reported_once() {
        let found = cuts(
            "pred aligned = tri(b, -0.3, 0, 0.3); \
             main seq s { aligned & p -> move; aligned -> rotate; }",
            1.0,
        );
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(
            found[0].notes.iter().any(|n| n.contains("rule `s.1`")),
            "{found:?}"
        );
    }
}
