//! Graphviz DOT of a netlist's circuit, in EISA or naive form.
//!
//! Layout: top to bottom. Percepts are sources (`rank=source`, the top row),
//! channels are sinks (`rank=sink`, the bottom row); in between, the
//! condition gates, then each instance in its own cluster with its rules in
//! order, and the action outputs. Node ids are derived from netlist indices
//! and everything is written in index order, so the output is byte-identical
//! across runs.
//!
//! Node ids: `p{input}` percepts, `now` the time, `n{node}` numeric
//! expressions, `g{node}` condition gates and constants,
//! `b{block}` EISA blocks, `and{block}`/`not{block}` naive gates, `a{output}`
//! action outputs, `c{channel}` channels, `enable` the entry's Enable (1).

use std::fmt::Write;

use trc_ir::Netlist;
use trc_ir::{ActionValue, Compare, Instance, Membership, Node, NodeId};

use crate::{Form, condition_nodes};

/// The DOT text of `netlist`'s circuit in `form`.
pub fn dot(netlist: &Netlist, form: Form) -> String {
    let mut out = String::with_capacity(256 * (netlist.blocks.len() + netlist.nodes.len() + 8));
    let form_name = match form {
        Form::Eisa => "EISA form",
        Form::Naive => "naive form",
    };
    let title = format!(
        "{}: {form_name} ({} rules, {} instance{})",
        netlist.entry,
        netlist.blocks.len(),
        netlist.instances.len(),
        if netlist.instances.len() == 1 {
            ""
        } else {
            "s"
        }
    );
    let _ = writeln!(out, "digraph {} {{", quote(&netlist.entry));
    let _ = writeln!(
        out,
        "  graph [rankdir=TB, newrank=true, nodesep=0.25, ranksep=0.35, fontname=\"Helvetica\", \
         fontsize=12, labelloc=t, label={}];",
        quote(&title)
    );
    out.push_str("  node [fontname=\"Helvetica\", fontsize=10];\n");
    out.push_str("  edge [fontname=\"Helvetica\", fontsize=9, arrowsize=0.6];\n");

    // Every gate a condition reads, in topological order: the expressions,
    // the condition gates and the registers are each drawn from it.
    let gates = condition_nodes(netlist);
    percepts(&mut out, netlist);
    numbers(&mut out, netlist, &gates, form);
    conditions(&mut out, netlist, &gates, form);
    out.push_str("  enable [label=\"Enable 1\", shape=plaintext];\n");
    for (k, inst) in netlist.instances.iter().enumerate() {
        match form {
            Form::Eisa => eisa_instance(&mut out, netlist, k, inst),
            Form::Naive => naive_instance(&mut out, netlist, k, inst),
        }
    }
    actions(&mut out, netlist, form);
    registers(&mut out, netlist, &gates, form);
    channels(&mut out, netlist);
    out.push_str("}\n");
    out
}

fn percepts(out: &mut String, netlist: &Netlist) {
    out.push_str("  // Percepts\n  subgraph percepts {\n    rank=source;\n");
    for (i, input) in netlist.inputs.iter().enumerate() {
        let _ = writeln!(
            out,
            "    p{i} [label={}, shape=ellipse];",
            quote(&input.key)
        );
    }
    if reads_now(netlist) {
        out.push_str("    now [label=\"now\", shape=ellipse, style=dashed];\n");
    }
    out.push_str("  }\n");
}

/// The comparison with its sides swapped: `1 < x` is `x > 1`.
fn flipped(op: Compare) -> Compare {
    match op {
        Compare::Lt => Compare::Gt,
        Compare::Le => Compare::Ge,
        Compare::Gt => Compare::Lt,
        Compare::Ge => Compare::Le,
        other => other,
    }
}

/// Where a condition signal comes from: a percept's node or a gate's.
fn source(netlist: &Netlist, id: NodeId) -> String {
    match netlist.nodes[id as usize] {
        Node::Percept(i) => format!("p{i}"),
        _ => format!("g{id}"),
    }
}

/// Where a number comes from, as an edge's tail: a percept's node, `now`,
/// or the expression node of a computed number; `None` for a constant,
/// which is written into the label of the gate that reads it.
fn number_source(netlist: &Netlist, id: NodeId) -> Option<String> {
    match netlist.nodes[id as usize] {
        Node::Value(i) => Some(format!("p{i}")),
        Node::Now => Some("now".to_string()),
        Node::Num(_) => None,
        _ => Some(format!("n{id}")),
    }
}

/// A number as a comparison's label shows it: a constant or a percept by
/// itself, a computed one as its expression.
fn number_text(netlist: &Netlist, id: NodeId) -> String {
    match netlist.nodes[id as usize] {
        Node::Num(v) => num(v),
        _ => crate::expr::text(netlist, id),
    }
}

/// The maximal numeric sub-expressions: the computed numbers (not a bare
/// percept, constant or `now`) that a comparison, a membership function or
/// an action value reads, in index order.
fn expressions(netlist: &Netlist, gates: &[NodeId]) -> Vec<NodeId> {
    let mut top = vec![false; netlist.nodes.len()];
    let computed = |g: NodeId| {
        matches!(
            netlist.nodes[g as usize],
            Node::Unary(..)
                | Node::Binary(..)
                | Node::Select(_)
                | Node::Bound(_)
                | Node::Age(_)
                | Node::MemValue(_)
        )
    };
    for &id in gates {
        if let Node::Compare(..) | Node::MemberOf(..) = netlist.nodes[id as usize] {
            for op in netlist.nodes[id as usize].operands() {
                top[op as usize] |= computed(op);
            }
        }
    }
    for a in &netlist.actions {
        if let ActionValue::Node(g) = a.value {
            top[g as usize] |= computed(g);
        }
    }
    (0..netlist.nodes.len() as NodeId)
        .filter(|&i| top[i as usize])
        .collect()
}

/// Each maximal numeric sub-expression as one hexagon labelled with what it
/// computes, with an edge from every percept (and `now`) it reads: the
/// arithmetic inside is one node, not a gate per operation, so that a
/// diagram stays readable at its default size.
fn numbers(out: &mut String, netlist: &Netlist, gates: &[NodeId], form: Form) {
    let exprs = expressions(netlist, gates);
    if exprs.is_empty() {
        return;
    }
    out.push_str("  // Numeric expressions\n");
    // Which expression last visited each gate: a walk per expression over
    // its own cone only, with no clearing between them.
    let mut seen: Vec<u32> = vec![u32::MAX; netlist.nodes.len()];
    let mut stack: Vec<NodeId> = Vec::new();
    for (k, &id) in exprs.iter().enumerate() {
        let _ = writeln!(
            out,
            "  n{id} [label={}, shape=hexagon, fontsize=8, height=0.3, margin=\"0.03,0.02\"];",
            quote(&crate::expr::text(netlist, id))
        );
        let mut sources: Vec<String> = Vec::new();
        stack.push(id);
        while let Some(g) = stack.pop() {
            if std::mem::replace(&mut seen[g as usize], k as u32) == k as u32 {
                continue;
            }
            match netlist.nodes[g as usize] {
                Node::Value(i) => sources.push(format!("p{i}")),
                Node::Now => sources.push("now".to_string()),
                // A bound variable: the value its row chain picks.
                Node::Select(sel) => {
                    // From the field of every slot it selects among.
                    stack.extend(&netlist.tables.selectors[sel as usize].values);
                    let chain = netlist.tables.selectors[sel as usize].chain;
                    if let Some(c) = netlist.chain_node(chain) {
                        let _ = writeln!(
                            out,
                            "  g{c} -> n{id} [style=dashed, label=\"picks\", fontsize=7];"
                        );
                    }
                }
                ref node => stack.extend(node.operands()),
            }
        }
        // Inputs in index order (`now` last), whatever the walk's order.
        sources.sort_by_key(|s| {
            s.strip_prefix('p')
                .and_then(|i| i.parse::<u32>().ok())
                .unwrap_or(u32::MAX)
        });
        sources.dedup();
        for from in sources {
            let _ = writeln!(out, "  {from} -> n{id};");
        }
        // A numeric memory (CONTRACT-2 §5), as a truth one's `MEM` box: a
        // dashed edge from each rule that writes it, read the next tick.
        if let Node::MemValue(m) = netlist.nodes[id as usize] {
            for w in netlist.writes.iter().filter(|w| w.memory == m) {
                let _ = writeln!(
                    out,
                    "  {} -> n{id} [style=dashed, color=darkcyan, constraint=false];",
                    activation(form, netlist.registers[w.register as usize].block)
                );
            }
        }
    }
}

/// Whether a computed number reads the time.
fn reads_now(netlist: &Netlist) -> bool {
    netlist.nodes.iter().any(|n| matches!(n, Node::Now))
}

/// Where a block's activation leaves it, as an edge's tail: the EISA
/// record's A port, or the naive rule's conjunction.
fn activation(form: Form, b: trc_ir::BlockId) -> String {
    match form {
        Form::Eisa => format!("b{b}:a"),
        Form::Naive => format!("and{b}"),
    }
}

fn conditions(out: &mut String, netlist: &Netlist, gates: &[NodeId], form: Form) {
    out.push_str("  // Condition gates\n");
    for &id in gates {
        let node = &netlist.nodes[id as usize];
        let label = match *node {
            Node::Percept(_) => continue,
            // Numbers are drawn as expressions (`numbers`), not gate by gate.
            Node::Num(_)
            | Node::Value(_)
            | Node::Now
            | Node::Unary(..)
            | Node::Binary(..)
            | Node::Age(_)
            | Node::MemValue(_)
            | Node::Select(_)
            | Node::Bound(_) => {
                continue;
            }
            // A register (CONTRACT-2 §5) a condition reads, among them;
            // its feedback is not ranked, so that the diagram keeps flowing
            // down while the edge runs back up.
            Node::Held(r) => {
                register_box(out, netlist, form, &format!("g{id}"), r as usize, false);
                continue;
            }
            Node::Mem(m) => {
                let mem = &netlist.memory[m as usize];
                let _ = writeln!(
                    out,
                    "  g{id} [label={}, shape=box3d, style=filled, fillcolor=lightcyan, \
                     fontsize=8];",
                    quote(&format!("MEM\n{}", mem.name))
                );
                for w in netlist.writes.iter().filter(|w| w.memory == m) {
                    let _ = writeln!(
                        out,
                        "  {} -> g{id} [style=dashed, color=darkcyan, constraint=false];",
                        activation(form, netlist.registers[w.register as usize].block)
                    );
                }
                continue;
            }
            Node::Const(v) => {
                let _ = writeln!(out, "  g{id} [label={}, shape=plaintext];", quote(&num(v)));
                continue;
            }
            Node::Not(_) => "NOT".to_string(),
            Node::Very(_) => "VERY".to_string(),
            Node::Somewhat(_) => "SOMEWHAT".to_string(),
            Node::And(..) => "AND".to_string(),
            Node::Or(..) => "OR".to_string(),
            Node::Member(_, m) => format!("MF\n{}", membership(m)),
            Node::Cmp(_, op, t) => format!("CMP\n{} {}", op.symbol(), num(t)),
            // As `CMP` of a percept: the threshold in the label, the number
            // compared on the edge; with no constant side, both sides.
            Node::Compare(a, op, b) => {
                match (&netlist.nodes[a as usize], &netlist.nodes[b as usize]) {
                    (_, Node::Num(t)) => format!("CMP\n{} {}", op.symbol(), num(*t)),
                    (Node::Num(t), _) => format!("CMP\n{} {}", flipped(op).symbol(), num(*t)),
                    _ => format!(
                        "CMP\n{} {} {}",
                        number_text(netlist, a),
                        op.symbol(),
                        number_text(netlist, b)
                    ),
                }
            }
            Node::MemberOf(_, m) => format!("MF\n{}", membership(m)),
            Node::Chain(c) => chain_label(netlist, c),
        };
        let _ = writeln!(
            out,
            "  g{id} [label={}, shape=box, fontsize=8, height=0.25, margin=\"0.05,0.02\"];",
            quote(&label)
        );
        match *node {
            Node::Member(i, _) | Node::Cmp(i, _, _) => {
                let _ = writeln!(out, "  p{i} -> g{id};");
            }
            // The chain over the rows: one edge per slot combination, in
            // chain order, labelled with the slots it takes.
            Node::Chain(c) => {
                let chain = &netlist.tables.chains[c as usize];
                for (k, &cond) in chain.conds.iter().enumerate() {
                    let _ = writeln!(
                        out,
                        "  {} -> g{id} [label={}, fontsize=7];",
                        source(netlist, cond),
                        quote(&combination(netlist, &chain.atoms, k))
                    );
                }
            }
            Node::Compare(..) | Node::MemberOf(..) => {
                let mut from: Vec<String> = node
                    .operands()
                    .filter_map(|op| number_source(netlist, op))
                    .collect();
                // `x > x` has one source, drawn once.
                from.dedup();
                for f in from {
                    let _ = writeln!(out, "  {f} -> g{id};");
                }
            }
            _ => {
                for op in node.operands() {
                    let _ = writeln!(out, "  {} -> g{id};", source(netlist, op));
                }
            }
        }
    }
}

/// The registers no condition reads (CONTRACT-2 §5): a timed sequence's,
/// a discrete action's or a memory write's, drawn below their rule (the
/// feedback ranked: Graphviz cannot route an unranked edge between a record
/// and its neighbour). A held rule's register is drawn with the conditions.
fn registers(out: &mut String, netlist: &Netlist, gates: &[NodeId], form: Form) {
    let mut read = vec![false; netlist.registers.len()];
    for &id in gates {
        if let Node::Held(r) = netlist.nodes[id as usize] {
            read[r as usize] = true;
        }
    }
    for r in (0..netlist.registers.len()).filter(|&r| !read[r]) {
        register_box(out, netlist, form, &format!("r{r}"), r, true);
    }
}

/// Register `r` as node `name`: a 3-D box (`REG p`, `REG p, step` for a
/// timed sequence) with its rule's id; the `next tick` feedback from the
/// rule's activation (`ranked` or not); the `resets` edge from its fresh
/// gate (a changed run-time argument makes a new instance,
/// [`Register::fresh`](trc_ir::Register::fresh)); and an edge to each
/// output it gates: a step's (`step K`) or a discrete one's (`once`).
fn register_box(
    out: &mut String,
    netlist: &Netlist,
    form: Form,
    name: &str,
    r: usize,
    ranked: bool,
) {
    let reg = &netlist.registers[r];
    let block = &netlist.blocks[reg.block as usize];
    let what = if reg.steps.is_empty() {
        "REG p"
    } else {
        "REG p, step"
    };
    let _ = writeln!(
        out,
        "  {name} [label={}, shape=box3d, style=filled, fillcolor=lightyellow, fontsize=8];",
        quote(&format!("{what}\n{}", netlist.block_id(block)))
    );
    let constraint = if ranked { "" } else { " constraint=false," };
    let _ = writeln!(
        out,
        "  {} -> {name} [style=dashed, color=darkorange,{constraint} label=\"next tick\", \
         fontsize=7];",
        activation(form, reg.block)
    );
    if let Some(fresh) = reg.fresh {
        let _ = writeln!(
            out,
            "  g{fresh} -> {name} [style=dashed, color=darkorange,{constraint} \
             label=\"resets\", fontsize=7];"
        );
    }
    for (j, a) in netlist.actions.iter().enumerate() {
        if a.block != reg.block {
            continue;
        }
        let label = match (a.step, a.discrete) {
            (Some(k), _) => format!("step {}", k + 1),
            (None, Some(_)) => "once".to_string(),
            (None, None) => continue,
        };
        let _ = writeln!(
            out,
            "  {name} -> a{j} [style=dashed, color=darkorange, label={}, fontsize=7];",
            quote(&label)
        );
    }
}

/// The slots of combination `k` of a chain over `atoms`, the first atom
/// outermost: `see[1] holding[0]`.
fn combination(netlist: &Netlist, atoms: &[u32], k: usize) -> String {
    if atoms.is_empty() {
        return ["1. held binding", "2. fresh binding"][k.min(1)].to_string();
    }
    let mut rest = k;
    let mut parts = Vec::with_capacity(atoms.len());
    for &t in atoms.iter().rev() {
        let table = &netlist.tables.tables[t as usize];
        let m = table.max as usize;
        parts.push(format!("{}[{}]", table.name, rest % m));
        rest /= m;
    }
    parts.reverse();
    format!("{}. {}", k + 1, parts.join(" "))
}

/// A row chain (CONTRACT-2 §6): what it ranges over, and how many
/// combinations, the first maximal of which it picks.
fn chain_label(netlist: &Netlist, c: trc_ir::ChainId) -> String {
    let chain = &netlist.tables.chains[c as usize];
    let over: Vec<String> = chain
        .atoms
        .iter()
        .map(|&t| {
            let t = &netlist.tables.tables[t as usize];
            format!("{}[0..{}]", t.name, t.max)
        })
        .collect();
    if chain.atoms.is_empty() {
        return "BINDING CHOICE\nheld, else fresh".to_string();
    }
    format!(
        "ROW CHAIN\n{}\n{} combinations: max, first picked",
        over.join(" × "),
        chain.conds.len()
    )
}

fn cluster_label(netlist: &Netlist, inst: &Instance) -> String {
    // The caller's full id and `/`, as the rules' ids are prefixed.
    let mut label = String::new();
    if let Some(c) = inst.caller {
        let _ = write!(label, "{}/", netlist.block_id(&netlist.blocks[c as usize]));
    }
    label.push_str(&inst.seq);
    if !inst.args.is_empty() {
        let args: Vec<String> = inst.args.iter().map(ToString::to_string).collect();
        let _ = write!(label, "({})", args.join(", "));
    }
    label
}

fn open_cluster(out: &mut String, netlist: &Netlist, k: usize, inst: &Instance) {
    let _ = writeln!(
        out,
        "  subgraph cluster_i{k} {{\n    label={};\n    style=rounded;\n    color=gray50;",
        quote(&cluster_label(netlist, inst))
    );
}

fn eisa_instance(out: &mut String, netlist: &Netlist, k: usize, inst: &Instance) {
    let _ = writeln!(out, "  // Instance {k}");
    open_cluster(out, netlist, k, inst);
    for &b in &inst.blocks {
        let block = &netlist.blocks[b as usize];
        let text = [
            netlist.block_id(block).to_string().as_str(),
            block.condition.as_str(),
            &format!("-> {}", block.action),
        ]
        .map(record_escape)
        .join("\\n");
        let label = format!("{{{{<e>E|<i>I}}|{text}|{{<q>Q|<a>A}}}}");
        let _ = writeln!(out, "    b{b} [shape=record, label=\"{label}\"];");
    }
    out.push_str("  }\n");
    let enable = match inst.caller {
        None => "enable".to_string(),
        Some(c) => format!("b{c}:a:s"),
    };
    // `commit_while` gates the first Enable: the instance's Enable reaches
    // the first block through that gate, which a committed rule's hold
    // turns off.
    let mut prev = match crate::gated_enable(netlist, inst) {
        Some(g) => {
            // The gate reads the instance's Enable itself (folded away
            // when it is the constant 1), so no edge from it is drawn.
            let _ = writeln!(
                out,
                "  g{g} -> b{}:e:n [style=dashed, color=darkorange, label=\"commit\", \
                 fontsize=7];",
                inst.blocks[0]
            );
            String::new()
        }
        None => enable,
    };
    for &b in &inst.blocks {
        let style = if prev.starts_with('b') && prev.ends_with(":q:s") {
            " [penwidth=1.5]"
        } else {
            " [style=dashed]"
        };
        if !prev.is_empty() {
            let _ = writeln!(out, "  {prev} -> b{b}:e:n{style};");
        }
        prev = format!("b{b}:q:s");
    }
    for &b in &inst.blocks {
        let input = netlist.blocks[b as usize].input;
        let _ = writeln!(out, "  {} -> b{b}:i:n;", source(netlist, input));
    }
}

fn naive_instance(out: &mut String, netlist: &Netlist, k: usize, inst: &Instance) {
    let _ = writeln!(out, "  // Instance {k}");
    open_cluster(out, netlist, k, inst);
    let last = inst.blocks.len().saturating_sub(1);
    for (i, &b) in inst.blocks.iter().enumerate() {
        let block = &netlist.blocks[b as usize];
        if i < last {
            let _ = writeln!(
                out,
                "    not{b} [label={}, shape=box, fontsize=8, height=0.25];",
                quote(&format!("NOT\n{}", netlist.block_id(block)))
            );
        }
        let label = format!(
            "AND ({} inputs)\n{}\n{}\n-> {}",
            i + 2,
            netlist.block_id(block),
            block.condition,
            block.action
        );
        let _ = writeln!(out, "    and{b} [label={}, shape=box];", quote(&label));
        // One layer per rule, as in figure 2b: the rule's conjunction and
        // its condition's negation side by side, the layers in rule order.
        if i < last {
            let _ = writeln!(out, "    {{ rank=same; and{b}; not{b}; }}");
        }
    }
    for pair in inst.blocks.windows(2) {
        let _ = writeln!(out, "    and{} -> and{} [style=invis];", pair[0], pair[1]);
    }
    out.push_str("  }\n");
    let enable = match inst.caller {
        None => "enable".to_string(),
        Some(c) => format!("and{c}"),
    };
    // `commit_while`'s gate takes the Enable's place for every rule (each
    // conjunction reads the instance's Enable, which the gate holds off).
    let enable = match crate::gated_enable(netlist, inst) {
        Some(g) => format!("g{g}"),
        None => enable,
    };
    for (i, &b) in inst.blocks.iter().enumerate() {
        let k_src = source(netlist, netlist.blocks[b as usize].input);
        let _ = writeln!(out, "  {enable} -> and{b} [style=dashed];");
        for &higher in &inst.blocks[..i] {
            let _ = writeln!(out, "  not{higher} -> and{b};");
        }
        let _ = writeln!(out, "  {k_src} -> and{b} [penwidth=1.5];");
        if i < last {
            let _ = writeln!(out, "  {k_src} -> not{b};");
        }
    }
}

fn actions(out: &mut String, netlist: &Netlist, form: Form) {
    out.push_str("  // Action outputs\n");
    for (j, a) in netlist.actions.iter().enumerate() {
        let channel = &netlist.channels[a.channel as usize].key;
        let label = match a.value {
            ActionValue::Const(1.0) => channel.clone(),
            ActionValue::Const(v) => format!("{channel} × {}", num(v)),
            ActionValue::Node(g) => format!("{channel} × {}", crate::expr::text(netlist, g)),
        };
        let _ = writeln!(
            out,
            "  a{j} [label={}, shape=box, style=rounded];",
            quote(&label)
        );
        // A computed value's number flows into the output, which
        // multiplies the rule's activation by it.
        if let ActionValue::Node(g) = a.value
            && let Some(from) = number_source(netlist, g)
        {
            let _ = writeln!(out, "  {from} -> a{j} [style=dotted];");
        }
        let from = match form {
            Form::Eisa => format!("b{}:a:s", a.block),
            Form::Naive => format!("and{}", a.block),
        };
        let _ = writeln!(out, "  {from} -> a{j};\n  a{j} -> c{};", a.channel);
    }
    // CONTRACT-2 §6: an output whose channel an enumerated variable selects
    // acts only while the selecting comparison holds.
    for g in &netlist.tables.gated {
        let _ = writeln!(
            out,
            "  g{} -> a{} [style=dashed, label=\"selects\", fontsize=7];",
            g.when, g.output
        );
    }
}

fn channels(out: &mut String, netlist: &Netlist) {
    out.push_str("  // Channels\n  subgraph channels {\n    rank=sink;\n");
    for (c, channel) in netlist.channels.iter().enumerate() {
        let _ = writeln!(
            out,
            "    c{c} [label={}, shape=doubleoctagon];",
            quote(&channel.key)
        );
    }
    out.push_str("  }\n");
}

fn num(v: f64) -> String {
    format!("{v}")
}

fn membership(m: Membership) -> String {
    let (name, points): (&str, Vec<f64>) = match m {
        Membership::Up(a, b) => ("up", vec![a, b]),
        Membership::Down(a, b) => ("down", vec![a, b]),
        Membership::Tri(a, b, c) => ("tri", vec![a, b, c]),
        Membership::Trap(a, b, c, d) => ("trap", vec![a, b, c, d]),
    };
    let points: Vec<String> = points.into_iter().map(num).collect();
    format!("{name}({})", points.join(", "))
}

/// Text for inside a DOT double-quoted string. A backslash is doubled (it
/// starts Graphviz escapes such as `\n` and `\N`), a quote escaped, and `&`
/// written as `&amp;` because Graphviz decodes HTML entities in labels
/// (`a &lt; b` would otherwise show `a < b`). Newlines become `\n`.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '&' => out.push_str("&amp;"),
            '\n' => out.push_str("\\n"),
            '\r' => {}
            c => out.push(c),
        }
    }
    out
}

/// A DOT double-quoted string.
fn quote(text: &str) -> String {
    format!("\"{}\"", escape(text))
}

/// Text for one field of a record label: as [`escape`], and the characters
/// that structure a record (`{ } | < >`) escaped with a backslash.
fn record_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '{' | '}' | '|' | '<' | '>' => {
                out.push('\\');
                out.push(c);
            }
            c => out.push_str(&escape(c.encode_utf8(&mut [0; 4]))),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_fields_escape_structure_and_entities() {
        assert_eq!(
            record_escape(r#"a | b & c < 1 {x} "q" \"#),
            r#"a \| b &amp; c \< 1 \{x\} \"q\" \\"#
        );
        assert_eq!(escape("a\nb"), "a\\nb");
    }
}
