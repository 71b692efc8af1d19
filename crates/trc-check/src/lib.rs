//! `trc check`: what Nilsson's properties say about a program, before it runs.
//!
//! Three kinds of finding, all as [`Diagnostic`] values with spans:
//! - logic, exact over the crisp circuit ([`logic`]): sequences that are not
//!   complete (with a counterexample frame under which no rule fires) and dead
//!   rules (with the higher rules that shadow them), a counterexample
//!   printed only once evaluating the circuit confirms it ([`confirm`]). A
//!   sub-sequence is judged in the context that calls it; CONTRACT-2 §5's
//!   state (which rule was chosen on the previous tick, how long, the
//!   memory) is part of the encoding, and of a counterexample where it
//!   matters;
//! - membership functions that crisp mode cuts to a point or to nothing
//!   ([`cut`], T0014);
//! - lints over the syntax tree ([`lints`]): a goal that is not first, `nil`
//!   below the first rule, sequences, predicates and parameters never used;
//!
//! [`policy`] says which of them each command runs. Whether a world provides
//! the percepts and actions a program uses (T0010–T0012) is decided where
//! the program is bound to the world, in `trc_runner::bind`, so that
//! `trc check --world` and `trc run` report it from one path.
//!
//! Codes are `T0001`.. and documented in `docs/checks.md`.

pub mod confirm;
pub mod cut;
pub mod lints;
pub mod logic;
pub mod policy;

use std::collections::{HashMap, HashSet};
use std::time::Instant;

use trc_diagnostics::{Diagnostic, Severity, Span};
use trc_ir::Netlist;
use trc_ir::NodeId;

pub use crate::logic::Budget;
use crate::logic::{Answer, Circuit, Witness};

/// Logic findings for every instance of the netlist, in rule order, crisp
/// mode with threshold `cut`, with `trc check`'s budget ([`Budget::CHECK`]).
pub fn analyse(netlist: &Netlist, cut: f64) -> Vec<Diagnostic> {
    analyse_within(netlist, cut, Budget::CHECK)
}

/// Like [`analyse`], within `budget`. Each sub-sequence instance is judged
/// with its calling rule chosen (CONTRACT-2 §7), and one whose caller is
/// never chosen not at all. An incomplete sequence called from several places
/// is reported once, for the first instance that shows it; a rule of one is
/// reported dead only when it is dead in every instance that runs. A
/// query the budget cannot decide gives note T0013 instead of a finding; when
/// the time runs out, the remaining rules are left unchecked and one T0013
/// note says so.
pub fn analyse_within(netlist: &Netlist, cut: f64, budget: Budget) -> Vec<Diagnostic> {
    let deadline = budget.time.map(|t| Instant::now() + t);
    let mut circuit = Circuit::new(netlist, cut, budget, deadline);
    let mut out = Vec::new();
    // Findings seen, by kind and span. A one-rule sequence spans what its
    // rule spans, so an undecided rule and an undecided sequence have keys
    // of their own.
    let mut seen: HashSet<(&'static str, usize, usize)> = HashSet::new();
    let mut explained = 0;
    let mut checked = 0;
    // What the searches for concrete counterexamples may still spend.
    let mut search_left = budget.search_work;
    // Explaining a dead rule asks "K_i and none of the higher conditions"
    // with assumptions, in a second solver that holds no chain clauses.
    let mut shadow_circuit: Option<Circuit> = None;
    // Sub-sequence instances first, the entry last: each instance's "no rule
    // above fired" clauses are guarded by a selector literal that is retired
    // afterwards, except the entry's, which become permanent unit clauses —
    // propagated once, not on every query, which keeps long entry sequences
    // linear in solver work.
    let order = (1..netlist.instances.len()).chain(std::iter::once(0));
    // A rule of a sequence called from several places is dead only when it
    // is dead in every instance: how many instances hold each rule, and in
    // how many it was found dead so far.
    let mut copies: HashMap<(usize, usize), usize> = HashMap::new();
    for block in &netlist.blocks {
        *copies.entry(block.span).or_default() += 1;
    }
    // An instance whose caller is never chosen never runs: the caller's
    // own finding says so, and its rules are neither reported one by one
    // nor counted among the instances of theirs.
    let runs: Vec<bool> = (0..netlist.instances.len())
        .map(|index| {
            let instance = &netlist.instances[index];
            let runs =
                index == 0 || circuit.solve(&[circuit.lit(instance.enable)]) != Answer::Unsat;
            if !runs {
                for &b in &instance.blocks {
                    if let Some(n) = copies.get_mut(&netlist.blocks[b as usize].span) {
                        *n -= 1;
                    }
                }
            }
            runs
        })
        .collect();
    let mut dead_in: HashMap<(usize, usize), usize> = HashMap::new();
    'instances: for index in order {
        let instance = &netlist.instances[index];
        let selector = if index == 0 {
            circuit.top()
        } else {
            circuit.fresh()
        };
        // CONTRACT-2 §7: a sub-sequence is judged in the context that calls
        // it. It runs only while its caller is chosen, so every query about
        // it assumes the caller's activation (its condition, the rules
        // above it false, or its hold).
        if index != 0 {
            let context = circuit.lit(instance.enable);
            circuit.add_clause(&[!selector, context]);
            if !runs[index] {
                circuit.add_clause(&[!selector]);
                continue;
            }
        }
        let mut conditions: Vec<NodeId> = Vec::new();
        for &b in &instance.blocks {
            let block = &netlist.blocks[b as usize];
            // A rule is first chosen by its own condition with every rule
            // above it false (CONTRACT-2 §5: a hold only keeps a rule that
            // was chosen, and a commitment only the committed rule), so
            // whether it can ever fire is a question about the own
            // conditions `K`, not the held `K'`.
            let own = logic::own_condition(netlist, block);
            let k = circuit.lit(own);
            // A sub-sequence's goal (its first rule, `nil`) is usually what
            // a rule above the call tests, as Nilsson's hierarchies do
            // (`fetch`'s `ready(a) -> grab` above `approach`'s
            // `ready(b) -> nil`), so in its calling context it never fires.
            // That is the design, not a defect: the goal is judged alone.
            let goal_of_sub = index != 0 && conditions.is_empty() && block.action == "nil";
            let answer = match circuit.solve(&[selector, k]) {
                Answer::Unsat if goal_of_sub => circuit.solve(&[k]),
                answer => answer,
            };
            match answer {
                Answer::Sat => {}
                Answer::Unsat => {
                    let dead = dead_in.entry(block.span).or_default();
                    *dead += 1;
                    let copies = copies[&block.span];
                    if *dead == copies && seen.insert(("T0002", block.span.0, block.span.1)) {
                        let explain = explained < EXPLAIN_AT_MOST;
                        explained += 1;
                        let shadow = shadow_circuit
                            .get_or_insert_with(|| Circuit::new(netlist, cut, budget, deadline));
                        out.push(dead_rule(
                            netlist,
                            shadow,
                            index,
                            b,
                            &conditions,
                            explain,
                            copies,
                        ));
                    }
                }
                Answer::Unknown if circuit.timed_out() => {
                    out.push(out_of_time(netlist, checked, budget));
                    break 'instances;
                }
                Answer::Unknown => {
                    if seen.insert(("T0013 rule", block.span.0, block.span.1)) {
                        out.push(undecided_rule(netlist, index, b, budget));
                    }
                }
            }
            checked += 1;
            conditions.push(own);
            circuit.add_clause(&[!selector, !k]);
        }
        let first = &netlist.blocks[instance.blocks[0] as usize];
        let last = &netlist.blocks[*instance.blocks.last().expect("a rule") as usize];
        // No rule fires when no block activates: that covers the held
        // conditions `K'` and a committed rule, which the own conditions
        // asserted false above do not.
        let activations: Vec<NodeId> = instance
            .blocks
            .iter()
            .map(|&b| netlist.blocks[b as usize].activate)
            .collect();
        let mut assumptions = vec![selector];
        assumptions.extend(activations.iter().map(|&a| !circuit.lit(a)));
        match circuit.solve(&assumptions) {
            Answer::Unsat => {}
            Answer::Sat => {
                if seen.insert(("T0001", first.span.0, last.span.1)) {
                    // The model is printed only once the circuit confirms
                    // it: with arithmetic it is only a lead (`confirm`).
                    let tries = confirm::tries(netlist, search_left);
                    let found = confirm::no_condition_holds(
                        netlist,
                        &circuit,
                        cut,
                        &[instance.enable],
                        &activations,
                        tries,
                    );
                    let spent = match &found {
                        Ok(f) => f.frames,
                        Err(t) => t.frames,
                    };
                    search_left = search_left.saturating_sub(spent * netlist.nodes.len());
                    out.push(match found {
                        Ok(frame) => incomplete(netlist, index, &frame),
                        Err(tried) => {
                            undecided_completeness(netlist, index, Undecided::Unconfirmed(tried))
                        }
                    });
                }
            }
            Answer::Unknown if circuit.timed_out() => {
                out.push(out_of_time(netlist, checked, budget));
                break 'instances;
            }
            Answer::Unknown => {
                if seen.insert(("T0013 sequence", first.span.0, last.span.1)) {
                    out.push(undecided_completeness(
                        netlist,
                        index,
                        Undecided::Budget(budget),
                    ));
                }
            }
        }
        if index != 0 {
            circuit.add_clause(&[!selector]);
        }
    }
    out
}

fn note(message: String) -> Diagnostic {
    let mut d = Diagnostic::warning(message).with_code("T0013");
    d.severity = Severity::Note;
    d
}

fn budget_words(budget: Budget) -> String {
    match budget.time_per_query {
        Some(t) => format!(
            "the solver gives up on a query after {} conflicts or {} s",
            budget.conflicts_per_query,
            t.as_secs_f64()
        ),
        None => format!(
            "the solver gives up on a query after {} conflicts",
            budget.conflicts_per_query
        ),
    }
}

fn out_of_time(netlist: &Netlist, checked: usize, budget: Budget) -> Diagnostic {
    let seconds = budget.time.map_or(0.0, |t| t.as_secs_f64());
    note(format!(
        "completeness and dead rules checked for {checked} of {} rules only: the checks' \
         time budget ({seconds} s) ran out",
        netlist.blocks.len()
    ))
    .with_help("run `trc check`, whose budget is larger (docs/checks.md)")
}

fn undecided_rule(netlist: &Netlist, index: usize, block: u32, budget: Budget) -> Diagnostic {
    let b = &netlist.blocks[block as usize];
    let mut d = note(format!(
        "could not decide whether rule `{}` can fire: the solver's budget ran out",
        b.id
    ))
    .with_primary(span_of(b), "undecided")
    .with_note(budget_words(budget))
    .with_help(
        "simplify the condition (`trc check` gives the solver a larger budget than `compile` \
         and `run`)",
    );
    if let Some(n) = instance_note(netlist, index) {
        d = d.with_note(n);
    }
    d
}

/// Why a sequence's completeness is unknown.
enum Undecided {
    /// The solver ran out of budget.
    Budget(Budget),
    /// The solver found a frame that evaluating the circuit does not
    /// confirm, nor any frame the search tried.
    Unconfirmed(confirm::Tried),
}

/// The sequence may not be complete, and no counterexample can be given.
fn undecided_completeness(netlist: &Netlist, index: usize, why: Undecided) -> Diagnostic {
    let inst = &netlist.instances[index];
    let first = &netlist.blocks[inst.blocks[0] as usize];
    let last = &netlist.blocks[*inst.blocks.last().expect("a rule") as usize];
    let mut d = note(format!(
        "could not decide whether sequence `{}` is complete: {}",
        inst.seq,
        match why {
            Undecided::Budget(_) => "the solver's budget ran out".to_string(),
            Undecided::Unconfirmed(t) if t.arithmetic || t.tables => format!(
                "the solver found a case no rule covers, but none of the {} frame{} tried \
                 confirms it",
                t.frames,
                if t.frames == 1 { "" } else { "s" }
            ),
            Undecided::Unconfirmed(_) =>
                "the frame the solver found is not confirmed by evaluating the circuit".to_string(),
        }
    ))
    .with_primary(span_of(last), "undecided")
    .with_secondary(span_of(first), "the sequence's rules start here");
    d = match why {
        Undecided::Budget(b) => d.with_note(budget_words(b)),
        Undecided::Unconfirmed(t) if t.tables => d.with_note(
            "a table's slots are inputs of the circuit to the solver, which may fill them out \
             of order and with values a field cannot hold; a counterexample is printed only \
             when the circuit confirms it on the frame with the slots written as rows",
        ),
        Undecided::Unconfirmed(t) if t.arithmetic => d.with_note(
            "the analysis treats each comparison or membership function of computed numbers \
             as a free truth value (so that `never` stays a proof), and the case it found may \
             be impossible, as `x > y & y > x` is; a counterexample is printed only when \
             evaluating the circuit on a concrete frame confirms it",
        ),
        Undecided::Unconfirmed(_) => d.with_note(
            "the analysis computes interval bounds in floating point, which can differ from \
             the evaluator for breakpoints near the largest numbers",
        ),
    };
    d = d.with_help("end the sequence with a default rule such as `true -> ...;`");
    if let Some(n) = instance_note(netlist, index) {
        d = d.with_note(n);
    }
    d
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

fn span_of(block: &trc_ir::EisaBlock) -> Span {
    block.span.0..block.span.1
}

/// A table's rows as a frame gives them (CONTRACT-2 §6): `see = [["a",
/// 0.5]]`, enumerated values by name and texts quoted. A text the program
/// never names is written as one it does not (`"other1"`, …): the circuit
/// only compares texts for equality, so any distinct texts do.
fn table_rows(netlist: &Netlist, t: u32, rows: &[Vec<f64>]) -> String {
    let table = &netlist.tables.tables[t as usize];
    let names = &netlist.tables.names;
    let text = |code: f64| -> String {
        let code = code as usize;
        match names.get(code) {
            Some(name) => name.clone(),
            None => {
                let mut made = format!("other{}", code - names.len() + 1);
                while names.contains(&made) {
                    made.push('_');
                }
                made
            }
        }
    };
    let rows: Vec<String> = rows
        .iter()
        .map(|row| {
            let cells: Vec<String> = row
                .iter()
                .zip(&table.fields)
                .map(|(&v, field)| match &field.kind {
                    trc_ir::FieldKind::Number => format!("{v}"),
                    trc_ir::FieldKind::Enum(values) => format!("{:?}", values[v as usize]),
                    trc_ir::FieldKind::Name => format!("{:?}", text(v)),
                })
                .collect();
            format!("[{}]", cells.join(", "))
        })
        .collect();
    format!("{} = [{}]", table.name, rows.join(", "))
}

fn incomplete(netlist: &Netlist, index: usize, confirmed: &confirm::Frame) -> Diagnostic {
    let inst = &netlist.instances[index];
    let first = &netlist.blocks[inst.blocks[0] as usize];
    let last = &netlist.blocks[*inst.blocks.last().expect("a rule") as usize];
    // The inputs the instance's own conditions read are all given; of
    // those only its callers read, a truth input that is false is left out
    // (and a note says so), so that a sub-sequence deep under a long entry
    // sequence gets a frame a reader can use. The frame is the same.
    let roots: Vec<NodeId> = inst
        .blocks
        .iter()
        .map(|&b| netlist.blocks[b as usize].input)
        .collect();
    let own = inputs_read(netlist, &roots);
    let mut omitted = false;
    let mut frame: Vec<String> = confirmed
        .inputs
        .iter()
        .filter(|(i, w)| {
            let quiet = !own.contains(i) && *w == Witness::Truth(false);
            omitted |= quiet;
            !quiet
        })
        .map(|(i, w)| {
            let key = &netlist.inputs[*i as usize].key;
            match w {
                Witness::Truth(b) => format!("{key} = {b}"),
                Witness::Number(v) => format!("{key} = {v}"),
            }
        })
        .collect();
    for (t, rows) in &confirmed.tables {
        frame.push(table_rows(netlist, *t, rows));
    }
    for &(m, v) in &confirmed.memory {
        let memory = &netlist.memory[m as usize];
        frame.push(match memory.kind {
            trc_ir::InputKind::Truth => format!("memory {} = {}", memory.name, v >= 0.5),
            trc_ir::InputKind::Number => format!("memory {} = {v}", memory.name),
        });
    }
    if let Some(t) = confirmed.time {
        frame.push(format!("time = {t}"));
    }
    // The registers the case needs: which rules were chosen before it.
    let held: Vec<String> = confirmed
        .held
        .iter()
        .map(|&(r, age)| {
            let block = &netlist.blocks[netlist.registers[r as usize].block as usize];
            let rule = netlist.block_id(block);
            match age {
                Some(age) => format!("`{rule}` has been chosen for {age} s"),
                None => format!("`{rule}` was chosen on the previous tick"),
            }
        })
        .collect();
    let mut d = Diagnostic::warning(format!(
        "sequence `{}` is not complete: no rule fires when {}",
        inst.seq,
        match (frame.is_empty(), held.is_empty()) {
            (true, true) => "its conditions are all false".to_string(),
            (false, true) => frame.join(", "),
            (true, false) => held.join(" and "),
            (false, false) => format!("{} and {}", frame.join(", "), held.join(" and ")),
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
    if omitted {
        d = d.with_note("every other input its calling rules read is false");
    }
    if let Some(n) = instance_note(netlist, index) {
        d = d.with_note(n);
    }
    d
}

/// The inputs gates `roots` read, directly or not (in a comparison, a
/// membership function or an expression), by id.
fn inputs_read(netlist: &Netlist, roots: &[NodeId]) -> HashSet<trc_ir::InputId> {
    let Some(&max) = roots.iter().max() else {
        return HashSet::new();
    };
    let mut needed = vec![false; max as usize + 1];
    for &r in roots {
        needed[r as usize] = true;
    }
    let mut out = HashSet::new();
    // Operands come before their gate: one backward pass.
    for i in (0..=max as usize).rev() {
        if !needed[i] {
            continue;
        }
        for op in netlist.nodes[i].operands() {
            needed[op as usize] = true;
        }
        if let trc_ir::Node::Percept(p)
        | trc_ir::Node::Member(p, _)
        | trc_ir::Node::Cmp(p, _, _)
        | trc_ir::Node::Value(p) = netlist.nodes[i]
        {
            out.insert(p);
        }
    }
    out
}

/// The truth memories gate `root` reads that keep one value for the whole
/// run, with that value.
fn constant_memories(netlist: &Netlist, root: NodeId, cut: f64) -> Vec<(trc_ir::MemoryId, bool)> {
    let mut needed = vec![false; root as usize + 1];
    needed[root as usize] = true;
    let mut out = Vec::new();
    // Operands come before their gate: one backward pass.
    for i in (0..=root as usize).rev() {
        if !needed[i] {
            continue;
        }
        for op in netlist.nodes[i].operands() {
            needed[op as usize] = true;
        }
        if let trc_ir::Node::Mem(m) = netlist.nodes[i]
            && let Some(v) = crate::logic::constant_memory(netlist, m, cut)
        {
            out.push((m, v));
        }
    }
    out.sort_unstable();
    out
}

/// Cores up to this size are shrunk to a minimal set of shadowing rules.
const MINIMISE_UP_TO: usize = 8;

fn dead_rule(
    netlist: &Netlist,
    circuit: &mut Circuit,
    index: usize,
    block: u32,
    above: &[NodeId],
    explain: bool,
    copies: usize,
) -> Diagnostic {
    let b = &netlist.blocks[block as usize];
    let inst = &netlist.instances[index];
    // Where the sequence is called: the dead rule is judged with it chosen.
    let note = instance_note(netlist, index).map(|n| {
        if copies > 1 {
            format!(
                "dead in each of the {copies} instances of `{}`; explained {n}",
                inst.seq
            )
        } else {
            n
        }
    });
    if !explain {
        let mut d = Diagnostic::warning(format!(
            "rule `{}` never fires in crisp mode: the rules above it cover its condition",
            netlist.block_id(b)
        ))
        .with_code("T0002")
        .with_primary(span_of(b), "dead rule")
        .with_note(format!(
            "only the first {EXPLAIN_AT_MOST} dead rules are explained rule by rule"
        ))
        .with_help("move the rule above the rules that shadow it, or narrow their conditions");
        if let Some(n) = note {
            d = d.with_note(n);
        }
        return d;
    }
    let own = crate::logic::own_condition(netlist, b);
    let k = circuit.lit(own);
    let context = inst.caller.map(|_| circuit.lit(inst.enable));
    // Which higher rules shadow it: an unsatisfiable core of "K_i and none of
    // the higher conditions", shrunk by deletion to a minimal set.
    let mut shadow: Vec<usize> = (0..above.len()).collect();
    let assumptions = |circuit: &Circuit, set: &[usize]| -> Vec<batsat::Lit> {
        std::iter::once(k)
            .chain(context)
            .chain(set.iter().map(|&j| !circuit.lit(above[j])))
            .collect()
    };
    let all = assumptions(circuit, &shadow);
    // Past the budget (or the deadline) the set stays as it is: all the
    // rules above, which together do shadow this one. With no rule above,
    // the answer is known (the condition is never true): a hard condition is
    // not solved twice.
    if !shadow.is_empty() && circuit.solve(&all) == Answer::Unsat {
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
        if circuit.solve(&query) == Answer::Unsat {
            shadow = without;
        } else {
            i += 1;
        }
    }
    // Whether the caller's condition is part of the reason: the rule would
    // fire if the sequence could be entered in any situation.
    let caller = inst
        .caller
        .map(|c| &netlist.blocks[c as usize])
        .filter(|_| {
            let alone: Vec<batsat::Lit> = std::iter::once(k)
                .chain(shadow.iter().map(|&j| !circuit.lit(above[j])))
                .collect();
            context.is_some() && circuit.solve(&alone) == Answer::Sat
        });
    let while_called = caller.map_or(String::new(), |c| {
        format!(" while `{}` is chosen", netlist.block_id(c))
    });
    let shadowing: Vec<&trc_ir::EisaBlock> = shadow
        .iter()
        .map(|&j| &netlist.blocks[inst.blocks[j] as usize])
        .collect();
    let mut d = if shadowing.is_empty() {
        Diagnostic::warning(format!(
            "rule `{}` never fires in crisp mode: its condition is never true{while_called}",
            netlist.block_id(b)
        ))
        .with_primary(span_of(b), "dead rule")
        .with_help(if caller.is_some() {
            "remove the rule, or call the sequence where its condition can hold"
        } else {
            "remove the rule, or fix its condition"
        })
    } else {
        let ids: Vec<String> = shadowing
            .iter()
            .map(|s| format!("`{}`", netlist.block_id(s)))
            .collect();
        let mut d = Diagnostic::warning(format!(
            "rule `{}` never fires in crisp mode: whenever its condition holds{while_called}, \
             {} {} first",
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
    if let Some(c) = caller {
        d = d.with_secondary(
            span_of(c),
            format!("`{}` runs only while this rule is chosen", inst.seq),
        );
    }
    // A memory that no rule changes is a constant, which may be the reason.
    for (m, value) in constant_memories(netlist, own, circuit.cut()) {
        let name = &netlist.memory[m as usize].name;
        d = d.with_note(if value {
            format!("memory `{name}` stays true: it starts true and no rule forgets it")
        } else {
            format!("memory `{name}` stays false: no rule remembers it")
        });
    }
    if let Some(n) = note {
        d = d.with_note(n);
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use trc_eval::{Engine, EvalOptions, Evaluator, State};

    fn findings(source: &str, budget: Budget) -> Vec<Diagnostic> {
        let netlist = trc_lower::compile(source, None).expect("compiles");
        analyse_within(&netlist, 1.0, budget)
    }

    /// A pigeonhole condition: 5 pigeons in 4 holes, unsatisfiable.
    const PIGEONHOLE: &str = "main seq s { \
        (a1 | a2 | a3 | a4) & (b1 | b2 | b3 | b4) & (c1 | c2 | c3 | c4) \
        & (d1 | d2 | d3 | d4) & (e1 | e2 | e3 | e4) \
        & !(a1 & b1) & !(a1 & c1) & !(a1 & d1) & !(a1 & e1) & !(b1 & c1) \
        & !(b1 & d1) & !(b1 & e1) & !(c1 & d1) & !(c1 & e1) & !(d1 & e1) \
        & !(a2 & b2) & !(a2 & c2) & !(a2 & d2) & !(a2 & e2) & !(b2 & c2) \
        & !(b2 & d2) & !(b2 & e2) & !(c2 & d2) & !(c2 & e2) & !(d2 & e2) \
        & !(a3 & b3) & !(a3 & c3) & !(a3 & d3) & !(a3 & e3) & !(b3 & c3) \
        & !(b3 & d3) & !(b3 & e3) & !(c3 & d3) & !(c3 & e3) & !(d3 & e3) \
        & !(a4 & b4) & !(a4 & c4) & !(a4 & d4) & !(a4 & e4) & !(b4 & c4) \
        & !(b4 & d4) & !(b4 & e4) & !(c4 & d4) & !(c4 & e4) & !(d4 & e4) -> move; \
        true -> rotate; }";

    #[test]
    fn past_the_conflict_budget_a_rule_is_undecided_not_dead() {
        let tight = Budget {
            conflicts_per_query: 1,
            time_per_query: None,
            time: None,
            search_work: Budget::CHECK.search_work,
        };
        let found = findings(PIGEONHOLE, tight);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0013"));
        assert_eq!(found[0].severity, Severity::Note);
        assert!(found[0].message.contains("rule `s.1`"), "{found:?}");
        // With the default budget the rule is found dead.
        let found = findings(PIGEONHOLE, Budget::CHECK);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0002"));
    }

    /// A query past its own time is undecided; the analysis goes on.
    #[test]
    fn past_the_time_per_query_a_rule_is_undecided() {
        let instant = Budget {
            conflicts_per_query: u64::MAX,
            time_per_query: Some(std::time::Duration::ZERO),
            time: None,
            search_work: Budget::CHECK.search_work,
        };
        // With no time at all, every query is undecided, each on its own.
        let found = findings(PIGEONHOLE, instant);
        assert_eq!(found.len(), 2, "{found:?}");
        for (d, rule) in found.iter().zip(["s.1", "s.2"]) {
            assert_eq!(d.code, Some("T0013"));
            let whether = format!("could not decide whether rule `{rule}` can fire");
            assert!(d.message.contains(&whether), "{found:?}");
        }
    }

    #[test]
    fn past_the_deadline_the_checks_stop_and_say_so() {
        let none = Budget {
            conflicts_per_query: u64::MAX,
            time_per_query: None,
            time: Some(std::time::Duration::ZERO),
            search_work: Budget::CHECK.search_work,
        };
        let found = findings("main seq s { a -> move; a -> rotate; }", none);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0013"));
        assert!(
            found[0].message.contains("checked for 0 of 2 rules"),
            "{found:?}"
        );
    }

    /// A hand-written netlist whose `Percept` reads a number input is read as
    /// the evaluator reads it, `x ≥ cut`, not a panic.
    #[test]
    fn a_percept_of_a_number_input_is_its_cut() {
        let mut netlist = trc_lower::compile("main seq s { x < 3 -> move; }", None).unwrap();
        for node in &mut netlist.nodes {
            if let trc_ir::Node::Cmp(i, ..) = *node {
                *node = trc_ir::Node::Percept(i);
            }
        }
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(found[0].message.ends_with("x = 0"), "{found:?}");
    }

    /// A netlist of one sequence whose rules' conditions are the gates
    /// `conditions` of `nodes` (over the number inputs `inputs`), each rule
    /// driving its own channel: what lowering will make of arithmetic
    /// conditions, built by hand.
    fn arithmetic(inputs: &[&str], mut nodes: Vec<Node>, conditions: &[NodeId]) -> Netlist {
        use trc_ir::{ActionOutput, ActionValue, Channel, EisaBlock, Input, InputKind, Instance};
        let inputs = inputs
            .iter()
            .map(|&k| Input {
                key: k.into(),
                name: k.into(),
                args: vec![],
                kind: InputKind::Number,
            })
            .collect();
        nodes.push(Node::Const(1.0));
        let mut enable = nodes.len() as NodeId - 1;
        let mut blocks = Vec::new();
        for (n, &k) in conditions.iter().enumerate() {
            nodes.push(Node::Not(k));
            let not = nodes.len() as NodeId - 1;
            nodes.push(Node::And(enable, not));
            nodes.push(Node::And(enable, k));
            let (quelch, activate) = (not + 1, not + 2);
            blocks.push(EisaBlock {
                id: format!("s.{}", n + 1),
                instance: 0,
                enable,
                input: k,
                quelch,
                activate,
                condition: format!("c{n}"),
                action: format!("a{n}"),
                span: (10 * n, 10 * n + 9),
                register: None,
            });
            enable = quelch;
        }
        let netlist = Netlist {
            format: trc_ir::FORMAT.into(),
            version: trc_ir::VERSION,
            entry: "s".into(),
            inputs,
            nodes,
            instances: vec![Instance {
                seq: "s".into(),
                args: vec![],
                caller: None,
                enable: blocks[0].enable,
                blocks: (0..blocks.len() as u32).collect(),
            }],
            channels: (0..blocks.len())
                .map(|n| Channel::undeclared(format!("a{n}")))
                .collect(),
            actions: (0..blocks.len() as u32)
                .map(|n| ActionOutput {
                    block: n,
                    channel: n,
                    value: ActionValue::Const(1.0),
                    step: None,
                    discrete: None,
                })
                .collect(),
            goal: blocks[0].input,
            blocks,
            registers: Vec::new(),
            memory: Vec::new(),
            writes: Vec::new(),
            tables: Default::default(),
        };
        netlist.validate().expect("a valid netlist");
        netlist
    }

    /// Parses "no rule fires when x = 1, y = -2" back into a frame.
    fn printed_frame(netlist: &Netlist, message: &str) -> (Vec<f64>, f64) {
        let when = message
            .split("no rule fires when ")
            .nth(1)
            .expect("a frame");
        let mut frame = vec![f64::NAN; netlist.inputs.len()];
        let mut time = 0.0;
        for pair in when.split(", ") {
            let (key, value) = pair.split_once(" = ").expect("key = value");
            let value: f64 = value.parse().expect("a number");
            match netlist.inputs.iter().position(|i| i.key == key) {
                Some(i) => frame[i] = value,
                None if key == "time" => time = value,
                None => panic!("unknown key {key}"),
            }
        }
        (frame, time)
    }

    /// The crisp evaluator's verdict on a printed counterexample: every
    /// rule's condition false.
    fn no_rule_fires_on(netlist: &Netlist, frame: &[f64], time: f64) -> bool {
        let mut evaluator = Evaluator::new(netlist, EvalOptions::default());
        evaluator.step(frame, time, &mut State::new(netlist));
        netlist
            .blocks
            .iter()
            .all(|b| evaluator.value(b.input) == 0.0)
    }

    use trc_ir::{BinaryOp, Compare, Node};

    /// `!(x > y & y > x)` is always true, but over free atoms its negation
    /// is satisfiable: no counterexample may be printed, only "unknown".
    #[test]
    fn an_impossible_abstract_counterexample_is_unknown() {
        let nodes = vec![
            Node::Value(0),
            Node::Value(1),
            Node::Compare(0, Compare::Gt, 1),
            Node::Compare(1, Compare::Gt, 0),
            Node::And(2, 3),
            Node::Not(4),
        ];
        let netlist = arithmetic(&["x", "y"], nodes, &[5]);
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0013"), "{found:?}");
        assert_eq!(found[0].severity, Severity::Note);
        assert!(
            found[0].message.contains("frames tried confirms it"),
            "{found:?}"
        );
    }

    /// `x * x >= 0` holds for every finite x (an overflow is +∞ ≥ 0).
    #[test]
    fn a_square_is_never_negative_so_no_counterexample() {
        let nodes = vec![
            Node::Value(0),
            Node::Binary(BinaryOp::Mul, 0, 0),
            Node::Num(0.0),
            Node::Compare(1, Compare::Ge, 2),
        ];
        let netlist = arithmetic(&["x"], nodes, &[3]);
        let found = analyse(&netlist, 1.0);
        assert!(
            found.iter().all(|d| d.code == Some("T0013")),
            "no finding, only unknown: {found:?}"
        );
        assert_eq!(found.len(), 1, "{found:?}");
    }

    /// `x + y > 1 -> a0; x > 0.5 -> a1;` misses x = 0, y = 0 (among
    /// others): a real counterexample, printed, and it confirms.
    #[test]
    fn a_real_arithmetic_counterexample_is_printed_and_confirms() {
        let nodes = vec![
            Node::Value(0),
            Node::Value(1),
            Node::Binary(BinaryOp::Add, 0, 1),
            Node::Num(1.0),
            Node::Compare(2, Compare::Gt, 3),
            Node::Cmp(0, Compare::Gt, 0.5),
        ];
        let netlist = arithmetic(&["x", "y"], nodes, &[4, 5]);
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0001"), "{found:?}");
        let (frame, time) = printed_frame(&netlist, &found[0].message);
        assert!(frame.iter().all(|v| v.is_finite()), "{found:?}");
        assert!(no_rule_fires_on(&netlist, &frame, time), "{found:?}");
        assert!(frame[0] <= 0.5, "x keeps the model's region: {found:?}");
    }

    /// `x * x < 4` misses |x| ≥ 2, which 0 and ±1 do not show: the search
    /// finds it among the program's constants.
    #[test]
    fn the_search_finds_a_counterexample_away_from_zero() {
        let nodes = vec![
            Node::Value(0),
            Node::Binary(BinaryOp::Mul, 0, 0),
            Node::Num(4.0),
            Node::Compare(1, Compare::Lt, 2),
        ];
        let netlist = arithmetic(&["x"], nodes, &[3]);
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0001"), "{found:?}");
        let (frame, time) = printed_frame(&netlist, &found[0].message);
        assert!(frame[0].abs() >= 2.0, "{found:?}");
        assert!(no_rule_fires_on(&netlist, &frame, time), "{found:?}");
    }

    /// A condition on `now` is searched over times too, and the time is
    /// part of the printed frame.
    #[test]
    fn a_counterexample_over_time_names_the_time() {
        let nodes = vec![Node::Now, Node::Num(5.0), Node::Compare(0, Compare::Lt, 1)];
        let netlist = arithmetic(&[], nodes, &[2]);
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0001"), "{found:?}");
        assert!(found[0].message.contains("time = "), "{found:?}");
        let (frame, time) = printed_frame(&netlist, &found[0].message);
        assert!(time >= 5.0, "{found:?}");
        assert!(no_rule_fires_on(&netlist, &frame, time), "{found:?}");
    }

    /// Arithmetic keeps "never" a proof: `x * x >= 0 -> a0; true -> a1;` is
    /// complete, and a rule below an always-true plain rule is dead.
    #[test]
    fn unsat_over_free_atoms_is_still_a_proof() {
        let nodes = vec![
            Node::Value(0),
            Node::Num(3.0),
            Node::Compare(0, Compare::Gt, 1),
            Node::Cmp(0, Compare::Lt, 1.0),
            Node::Cmp(0, Compare::Ge, 1.0),
            Node::Or(3, 4),
        ];
        // `x < 1 | x >= 1` covers the line, so `x > 3` below it is dead.
        let netlist = arithmetic(&["x"], nodes, &[5, 2]);
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Some("T0002"), "{found:?}");
    }

    /// A sub-sequence entered through its caller's commitment misses a
    /// case only in that state: the printed counterexample names the held
    /// rule, and the circuit, evaluated on the frame in that state, has the
    /// sub-sequence enabled and none of its rules active.
    #[test]
    fn a_counterexample_that_needs_a_held_rule_confirms_in_that_state() {
        let source = "main seq fetch { holding -> nil; \
            seen commit_while near -> approach; true -> rotate; } \
            seq approach { seen & close -> grab; seen -> move; }";
        let netlist = trc_lower::compile(source, None).expect("compiles");
        let found = analyse(&netlist, 1.0);
        assert_eq!(found.len(), 1, "{found:?}");
        let message = &found[0].message;
        let (frame, held) = message
            .split("no rule fires when ")
            .nth(1)
            .and_then(|m| m.split_once(" and "))
            .expect("a frame and a held rule");
        assert_eq!(
            held, "`fetch.2` was chosen on the previous tick",
            "{message}"
        );
        // The inputs not given are false, as the note says.
        let note = "every other input its calling rules read is false";
        assert!(found[0].notes.iter().any(|n| n == note), "{found:?}");
        let mut inputs = vec![0.0; netlist.inputs.len()];
        for pair in frame.split(", ") {
            let (key, value) = pair.split_once(" = ").expect("key = value");
            let i = netlist.inputs.iter().position(|i| i.key == key).unwrap();
            inputs[i] = f64::from(u8::from(value == "true"));
        }
        let caller = &netlist.blocks[1];
        let mut state = State::new(&netlist);
        state.set_register(caller.register.expect("a register"), 1.0, -0.1);
        let mut evaluator = Evaluator::new(&netlist, EvalOptions::default());
        evaluator.step(&inputs, 0.0, &mut state);
        let sub = &netlist.instances[1];
        assert_eq!(evaluator.value(sub.enable), 1.0, "approach runs");
        for &b in &sub.blocks {
            assert_eq!(evaluator.value(netlist.blocks[b as usize].activate), 0.0);
        }
        // In a fresh state (nothing held) the same frame does not enable
        // `approach`: the held rule is what makes the case.
        let mut fresh = State::new(&netlist);
        evaluator.step(&inputs, 0.0, &mut fresh);
        assert_eq!(evaluator.value(sub.enable), 0.0);
    }

    /// The own condition under folding: `false or_while c` leaves only the
    /// hold, `a or_while true` the register itself.
    #[test]
    fn the_own_condition_is_found_under_the_hold() {
        for (rule, own) in [
            ("a or_while c", "a"),
            ("false or_while c", "false"),
            ("a or_while true", "a"),
            ("a min_time 2", "a"),
            ("a commit_while c", "a"),
        ] {
            let source = format!("main seq s {{ {rule} -> go; true -> stop; }}");
            let netlist = trc_lower::compile(&source, None).expect("compiles");
            let block = &netlist.blocks[0];
            let k = crate::logic::own_condition(&netlist, block);
            let got = match netlist.nodes[k as usize] {
                Node::Const(0.0) => "false",
                Node::Percept(i) => &netlist.inputs[i as usize].key,
                ref other => panic!("{rule}: {other:?}"),
            };
            assert_eq!(got, own, "{rule}");
        }
    }

    /// No frame value lies above `f64::MAX`, and the one below it is printed
    /// as what it is.
    #[test]
    fn counterexamples_are_finite_and_inside_their_region() {
        let max = format!("{:.0}", f64::MAX);
        let found = findings(
            &format!("main seq s {{ x <= {max} -> move; }}"),
            Budget::CHECK,
        );
        assert!(found.is_empty(), "{found:?}");
        let found = findings(
            &format!("main seq s {{ x >= {max} -> move; }}"),
            Budget::CHECK,
        );
        assert_eq!(found.len(), 1, "{found:?}");
        let below = format!("x = {}", f64::MAX.next_down());
        assert!(found[0].message.ends_with(&below), "{found:?}");
    }
}
