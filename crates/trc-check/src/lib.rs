//! `trc check`: what Nilsson's properties say about a program, before it runs.
//!
//! Three kinds of finding, all as [`Diagnostic`] values with spans:
//! - logic, exact over the crisp circuit ([`logic`]): sequences that are not
//!   complete (with a counterexample frame under which no rule fires) and dead
//!   rules (with the higher rules that shadow them);
//! - lints over the syntax tree ([`lints`]): a goal that is not first, `nil`
//!   below the first rule, sequences, predicates and parameters never used;
//! - with a world ([`world`]): percepts and actions it does not provide, and
//!   percepts of the wrong kind.
//!
//! Codes are `T0001`.. and documented in `docs/checks.md`.

pub mod lints;
pub mod logic;
pub mod world;

use std::collections::HashSet;

use trc_diagnostics::{Diagnostic, Span};
use trc_netlist::Netlist;
use trc_netlist::ir::{InputId, NodeId};

use crate::logic::{Circuit, Witness, inputs_of};

/// Logic findings for every instance of the netlist, in rule order, crisp
/// mode with threshold `cut`. A finding in a sequence called from several
/// places is reported once, for the first instance that shows it.
pub fn analyse(netlist: &Netlist, cut: f64) -> Vec<Diagnostic> {
    let mut circuit = Circuit::new(netlist, cut);
    let mut out = Vec::new();
    let mut seen: HashSet<(&'static str, usize, usize)> = HashSet::new();
    let mut explained = 0;
    // Explaining a dead rule asks "K_i and none of the higher conditions"
    // with assumptions, in a second solver that holds no chain clauses.
    let mut shadow_circuit: Option<Circuit<'_>> = None;
    // Sub-sequence instances first, the entry last: each instance's "no rule
    // above fired" clauses are guarded by a selector literal that is retired
    // afterwards, except the entry's, which become permanent unit clauses —
    // propagated once, not on every query, which keeps long entry sequences
    // linear in solver work.
    let order = (1..netlist.instances.len()).chain(std::iter::once(0));
    for index in order {
        let instance = &netlist.instances[index];
        let selector = if index == 0 {
            circuit.top()
        } else {
            circuit.fresh()
        };
        let mut conditions: Vec<NodeId> = Vec::new();
        for &b in &instance.blocks {
            let block = &netlist.blocks[b as usize];
            let k = circuit.lit(block.input);
            if !circuit.satisfiable(&[selector, k])
                && seen.insert(("T0002", block.span.0, block.span.1))
            {
                let explain = explained < EXPLAIN_AT_MOST;
                explained += 1;
                let shadow = shadow_circuit.get_or_insert_with(|| Circuit::new(netlist, cut));
                out.push(dead_rule(netlist, shadow, index, b, &conditions, explain));
            }
            conditions.push(block.input);
            circuit.add_clause(&[!selector, !k]);
        }
        if circuit.satisfiable(&[selector]) {
            let first = &netlist.blocks[instance.blocks[0] as usize];
            let last = &netlist.blocks[*instance.blocks.last().expect("a rule") as usize];
            if seen.insert(("T0001", first.span.0, last.span.1)) {
                let inputs = inputs_of(netlist, &conditions);
                let witness = circuit.witness(&inputs);
                out.push(incomplete(netlist, index, &witness));
            }
        }
        if index != 0 {
            circuit.add_clause(&[!selector]);
        }
    }
    out
}

/// Dead rules whose shadowing rules are named; past this many, each dead
/// rule is still reported, without the (costlier) explanation.
const EXPLAIN_AT_MOST: usize = 200;

fn instance_note(netlist: &Netlist, index: usize) -> Option<String> {
    let inst = &netlist.instances[index];
    inst.caller.map(|c| {
        let args: Vec<String> = inst.args.iter().map(ToString::to_string).collect();
        format!(
            "in the instance of `{}({})` called by rule `{}`",
            inst.seq,
            args.join(", "),
            netlist.block_id(&netlist.blocks[c as usize])
        )
    })
}

fn span_of(block: &trc_netlist::ir::EisaBlock) -> Span {
    block.span.0..block.span.1
}

fn incomplete(netlist: &Netlist, index: usize, witness: &[(InputId, Witness)]) -> Diagnostic {
    let inst = &netlist.instances[index];
    let first = &netlist.blocks[inst.blocks[0] as usize];
    let last = &netlist.blocks[*inst.blocks.last().expect("a rule") as usize];
    let frame: Vec<String> = witness
        .iter()
        .map(|(i, w)| {
            let key = &netlist.inputs[*i as usize].key;
            match w {
                Witness::Truth(b) => format!("{key} = {b}"),
                Witness::Number(v) => format!("{key} = {v}"),
            }
        })
        .collect();
    let mut d = Diagnostic::warning(format!(
        "sequence `{}` is not complete: no rule fires when {}",
        inst.seq,
        if frame.is_empty() {
            "its conditions are all false".to_string()
        } else {
            frame.join(", ")
        }
    ))
    .with_code("T0001")
    .with_primary(span_of(last), "no rule of the sequence covers that case")
    .with_secondary(span_of(first), "the sequence's rules start here")
    .with_note(
        "Nilsson's completeness: the disjunction of a sequence's conditions should be a \
         tautology, so that some rule always applies",
    )
    .with_help("end the sequence with a default rule such as `true -> ...;`");
    if let Some(n) = instance_note(netlist, index) {
        d = d.with_note(n);
    }
    d
}

/// Cores up to this size are shrunk to a minimal set of shadowing rules.
const MINIMISE_UP_TO: usize = 8;

fn dead_rule(
    netlist: &Netlist,
    circuit: &mut Circuit<'_>,
    index: usize,
    block: u32,
    above: &[NodeId],
    explain: bool,
) -> Diagnostic {
    let b = &netlist.blocks[block as usize];
    let inst = &netlist.instances[index];
    if !explain {
        return Diagnostic::warning(format!(
            "rule `{}` never fires in crisp mode: the rules above it cover its condition",
            netlist.block_id(b)
        ))
        .with_code("T0002")
        .with_primary(span_of(b), "dead rule")
        .with_note(format!(
            "only the first {EXPLAIN_AT_MOST} dead rules are explained rule by rule"
        ))
        .with_help("move the rule above the rules that shadow it, or narrow their conditions");
    }
    let k = circuit.lit(b.input);
    // Which higher rules shadow it: an unsatisfiable core of "K_i and none of
    // the higher conditions", shrunk by deletion to a minimal set.
    let mut shadow: Vec<usize> = (0..above.len()).collect();
    let assumptions = |circuit: &Circuit<'_>, set: &[usize]| -> Vec<varisat::Lit> {
        std::iter::once(k)
            .chain(set.iter().map(|&j| !circuit.lit(above[j])))
            .collect()
    };
    let all = assumptions(circuit, &shadow);
    if !circuit.satisfiable(&all) {
        let core = circuit.core();
        shadow.retain(|&j| core.contains(&!circuit.lit(above[j])));
    }
    // Deletion-based minimisation costs one solve per member; beyond a small
    // core the solver's own core is reported as it is (still a set of rules
    // that together shadow this one, if not always the smallest).
    let mut i = if shadow.len() <= MINIMISE_UP_TO {
        0
    } else {
        shadow.len()
    };
    while i < shadow.len() {
        let mut without = shadow.clone();
        without.remove(i);
        let query = assumptions(circuit, &without);
        if circuit.satisfiable(&query) {
            i += 1;
        } else {
            shadow = without;
        }
    }
    let shadowing: Vec<&trc_netlist::ir::EisaBlock> = shadow
        .iter()
        .map(|&j| &netlist.blocks[inst.blocks[j] as usize])
        .collect();
    let mut d = if shadowing.is_empty() {
        Diagnostic::warning(format!(
            "rule `{}` never fires in crisp mode: its condition is never true",
            netlist.block_id(b)
        ))
        .with_primary(span_of(b), "dead rule")
        .with_help("remove the rule, or fix its condition")
    } else {
        let ids: Vec<String> = shadowing
            .iter()
            .map(|s| format!("`{}`", netlist.block_id(s)))
            .collect();
        let mut d = Diagnostic::warning(format!(
            "rule `{}` never fires in crisp mode: whenever its condition holds, {} {} first",
            netlist.block_id(b),
            ids.join(" or "),
            if ids.len() == 1 { "fires" } else { "fire" }
        ))
        .with_primary(span_of(b), "dead rule");
        for s in &shadowing {
            d = d.with_secondary(span_of(s), format!("shadowed by `{}`", netlist.block_id(s)));
        }
        d.with_help("move the rule above the rules that shadow it, or narrow their conditions")
    }
    .with_code("T0002")
    .with_note("in fuzzy mode the rule can still be partly active");
    if let Some(n) = instance_note(netlist, index) {
        d = d.with_note(n);
    }
    d
}
