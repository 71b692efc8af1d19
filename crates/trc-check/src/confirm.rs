//! Turning the solver's model into a concrete frame the circuit confirms.
//!
//! Comparisons and membership functions of *computed* numbers (`x > y`,
//! `up(x * k, 0, 1)`) are free atoms in the SAT encoding ([`crate::logic`]):
//! an over-approximation, so "no frame can" stays a proof, but a model may
//! set `x > y` and `y > x` both true, which no frame does. So a model is
//! only a lead: the percepts it fixes through plain atoms keep their values
//! (or values in the same regions), the percepts read inside expressions are
//! searched over likely values (0, ±1, the program's constants and
//! thresholds, a little either side of them, random samples), and a frame
//! counts only when the reference evaluator, crisp, under the same cut,
//! finds what the finding claims. The search is deterministic (a fixed seed)
//! and bounded by a number of evaluations, not a clock, so the same program
//! always gets the same answer.

use trc_eval::{Engine, EvalOptions, Evaluator, Mode, State};
use trc_ir::{FieldKind, InputId, InputKind, MemoryId, Netlist, Node, NodeId, RegisterId};

use crate::logic::{Circuit, Witness};

/// Gate evaluations one confirmation may spend: the evaluations it tries
/// are this divided by the netlist's size, within [`MIN_TRIES`, `MAX_TRIES`].
const WORK: usize = 2_000_000;
const MIN_TRIES: usize = 64;
const MAX_TRIES: usize = 4_096;
/// A concrete frame: a value per input the conditions read, and the time
/// when they read `now`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub inputs: Vec<(InputId, Witness)>,
    pub time: Option<f64>,
    /// The registers whose rule the frame needs chosen on the previous
    /// tick, each with its age (seconds chosen) where a `min_time` reads it.
    pub held: Vec<(RegisterId, Option<f64>)>,
    /// The memory the conditions read, with the values the frame needs.
    pub memory: Vec<(MemoryId, f64)>,
    /// CONTRACT-2 §6: each table the conditions read, with the rows the
    /// frame gives it (field values as the circuit reads them: numbers,
    /// enumerated values' indices, texts' codes). Its slots' inputs are
    /// not in `inputs`.
    pub tables: Vec<(u32, Vec<Vec<f64>>)>,
    /// How many frames were evaluated to find it.
    pub frames: usize,
}

/// What a failed confirmation tried, for the note that says "unknown".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tried {
    pub frames: usize,
    /// Whether the conditions compute with numbers (free atoms), rather than
    /// only floating-point breakpoints disagreeing.
    pub arithmetic: bool,
    /// Whether the conditions read tables, whose slots the search writes as
    /// rows (a frame the model's slots do not always make).
    pub tables: bool,
}

/// How many frames a confirmation over `netlist` may evaluate, with
/// `work_left` gate evaluations left of the analysis's
/// [`crate::Budget::search_work`]: at least one (the model's own frame).
pub fn tries(netlist: &Netlist, work_left: usize) -> usize {
    let nodes = netlist.nodes.len().max(1);
    (WORK / nodes)
        .clamp(MIN_TRIES, MAX_TRIES)
        .min(work_left / nodes)
        .max(1)
}

/// After [`crate::logic::Answer::Sat`] of "`required` and none of
/// `conditions`": a frame, and a state where the model needs one, on which
/// the crisp evaluator finds every one of `required` true and every one of
/// `conditions` false, found within `budget` evaluations, or what was tried.
pub fn no_condition_holds(
    netlist: &Netlist,
    circuit: &Circuit,
    cut: f64,
    required: &[NodeId],
    conditions: &[NodeId],
    budget: usize,
) -> Result<Frame, Tried> {
    let roots: Vec<NodeId> = required.iter().chain(conditions).copied().collect();
    let cone = cone(netlist, &roots);
    let mut atoms = Vec::new();
    let mut values = Vec::new();
    let mut reads_now = false;
    let mut constants = Vec::new();
    // The state the conditions read: registers held (and whose age they
    // read), truth memories (the model's values) and numeric ones (searched).
    let mut held = Vec::new();
    let mut aged = Vec::new();
    let mut truths = Vec::new();
    let mut numbers = Vec::new();
    for (i, node) in netlist.nodes.iter().enumerate() {
        if !cone[i] {
            continue;
        }
        match *node {
            Node::Percept(p) | Node::Member(p, _) | Node::Cmp(p, _, _) => atoms.push(p),
            Node::Value(p) => values.push(p),
            Node::Now => reads_now = true,
            Node::Num(v) => constants.push(v),
            Node::Held(r) => held.push(r),
            Node::Age(r) => aged.push(r),
            Node::Mem(m) => truths.push(m),
            Node::MemValue(m) => numbers.push(m),
            _ => {}
        }
        match *node {
            Node::Cmp(_, _, t) => constants.push(t),
            Node::Member(_, m) | Node::MemberOf(_, m) => {
                let (p, n) = m.breakpoints();
                constants.extend_from_slice(&p[..n]);
            }
            _ => {}
        }
    }
    atoms.sort_unstable();
    atoms.dedup();
    values.sort_unstable();
    values.dedup();
    for list in [&mut held, &mut aged, &mut truths, &mut numbers] {
        list.sort_unstable();
        list.dedup();
    }
    // A register the model does not hold stays as a fresh state has it.
    held.retain(|&r| circuit.held(r));
    aged.retain(|r| held.contains(r));
    let arithmetic = !values.is_empty() || reads_now || !aged.is_empty() || !numbers.is_empty();

    // The model's values: a representative of each plain atom's region.
    let mut all: Vec<InputId> = atoms.iter().chain(&values).copied().collect();
    all.sort_unstable();
    all.dedup();
    let witness = circuit.witness(&all);
    let mut frame = vec![0.0; netlist.inputs.len()];
    for (i, w) in &witness {
        frame[*i as usize] = match *w {
            Witness::Truth(b) => f64::from(u8::from(b)),
            Witness::Number(v) => v,
        };
    }

    // What each searched variable (an input read inside an expression, and
    // the time) may take: values the model admits, the model's own first.
    let likely = likely_values(&constants, cut);
    let mut vars: Vec<(Var, Vec<f64>)> = Vec::new();
    for &i in &values {
        let truth = netlist.inputs[i as usize].kind == InputKind::Truth;
        let ok = |v: f64| v.is_finite() && (!truth || (0.0..=1.0).contains(&v));
        let mut candidates = vec![frame[i as usize]];
        candidates.extend(
            likely
                .iter()
                .copied()
                .filter(|&v| ok(v) && circuit.admits(i, v)),
        );
        dedup_bits(&mut candidates);
        vars.push((Var::Input(i, truth), candidates));
    }
    if reads_now {
        let mut candidates = vec![0.0];
        candidates.extend(likely.iter().copied().filter(|&v| v >= 0.0));
        dedup_bits(&mut candidates);
        vars.push((Var::Time, candidates));
    }
    // A held rule's age (how long it has been chosen, compared with its
    // `min_time`) is positive, a numeric memory any finite number. Where
    // the encoding reasons over one as a number (compared with constants),
    // the model's region is kept, as a plain atom's is, a representative of
    // it first.
    let state_candidates = |id: InputId, first: f64, positive: bool| {
        let model = match circuit.witness(&[id]).first() {
            Some((_, Witness::Number(v))) if circuit.admits(id, *v) => *v,
            _ => first,
        };
        let mut candidates = vec![model, first];
        candidates.extend(likely.iter().copied());
        candidates.retain(|&v| v.is_finite() && (!positive || v > 0.0) && circuit.admits(id, v));
        if candidates.is_empty() {
            candidates.push(model);
        }
        dedup_bits(&mut candidates);
        candidates
    };
    let mut ages = vec![0.0; netlist.registers.len()];
    for &r in &aged {
        // A stretch began on an earlier tick, so an age is positive: one
        // default tick, else the model's.
        let candidates = state_candidates(crate::logic::age_number(netlist, r), 0.1, true);
        vars.push((Var::Age(r), candidates));
    }
    let mut base = State::new(netlist);
    for &m in &numbers {
        let init = netlist.memory[m as usize].init;
        let candidates = state_candidates(crate::logic::memory_number(netlist, m), init, false);
        vars.push((Var::Memory(m), candidates));
    }
    for &m in &truths {
        let v = circuit.memory(m).unwrap_or(false);
        base.set_memory(m, f64::from(u8::from(v)));
    }

    let options = EvalOptions {
        mode: Mode::Crisp,
        cut,
        ..EvalOptions::default()
    };
    // The tables whose slots the conditions read.
    let mut slot_input = vec![false; netlist.inputs.len()];
    let mut tables = Vec::new();
    for (t, table) in netlist.tables.tables.iter().enumerate() {
        let slots = || table.present.iter().chain(&table.values);
        for &i in slots() {
            slot_input[i as usize] = true;
        }
        // `all` is sorted: the inputs the conditions read.
        if slots().any(|i| all.binary_search(i).is_ok()) {
            tables.push(t as u32);
        }
    }
    let mut rows_frame = frame.clone();
    let mut evaluator = Evaluator::new(netlist, options);
    let mut state = base.clone();
    let mut time = 0.0;
    let mut rng = SplitMix(0x7472_635f_6368_6563);
    // Every combination when there are few; random picks otherwise.
    let combinations = vars
        .iter()
        .try_fold(1usize, |n, (_, c)| n.checked_mul(c.len()))
        .filter(|&n| n <= budget);
    let mut tried = 0;
    while tried < budget {
        match combinations {
            Some(n) if tried >= n => break,
            Some(_) => {
                let mut k = tried;
                for (var, candidates) in &vars {
                    set(
                        var,
                        candidates[k % candidates.len()],
                        &mut frame,
                        &mut time,
                        &mut ages,
                        &mut state,
                    );
                    k /= candidates.len();
                }
            }
            None => {
                for (var, candidates) in &vars {
                    let v = if tried == 0 {
                        candidates[0]
                    } else if rng.next().is_multiple_of(4) {
                        random_value(var, &mut rng)
                            .filter(|&v| match *var {
                                Var::Input(i, _) => circuit.admits(i, v),
                                Var::Time => true,
                                Var::Memory(m) => {
                                    circuit.admits(crate::logic::memory_number(netlist, m), v)
                                }
                                Var::Age(r) => {
                                    v > 0.0
                                        && circuit.admits(crate::logic::age_number(netlist, r), v)
                                }
                            })
                            .unwrap_or(candidates[0])
                    } else {
                        candidates[(rng.next() % candidates.len() as u64) as usize]
                    };
                    set(var, v, &mut frame, &mut time, &mut ages, &mut state);
                }
            }
        }
        tried += 1;
        // The held rules' stretches began `age` before this tick.
        for &r in &held {
            state.set_register(r, 1.0, time - ages[r as usize]);
        }
        // The solver fills a table's slots in any order and its fields with
        // any number; the frame evaluated is the one a user could send.
        let probe: &[f64] = if tables.is_empty() {
            &frame
        } else {
            rows_frame.copy_from_slice(&frame);
            as_rows(netlist, &tables, cut, &mut rows_frame);
            &rows_frame
        };
        // A step writes its tick's state: each evaluation starts from a copy.
        let mut confirms = |state: &State| {
            let mut scratch = state.clone();
            evaluator.step(probe, time, &mut scratch);
            required.iter().all(|&c| evaluator.value(c) != 0.0)
                && conditions.iter().all(|&c| evaluator.value(c) == 0.0)
        };
        if confirms(&state) {
            // Only the held rules the case needs are part of it: a register
            // the model set that changes nothing is released (a fresh
            // state's), so a frame never names a rule it does not need.
            let mut k = 0;
            while k < held.len() {
                let mut without = state.clone();
                without.set_register(held[k], 0.0, f64::NAN);
                if confirms(&without) {
                    state = without;
                    held.remove(k);
                } else {
                    k += 1;
                }
            }
            let inputs = all
                .iter()
                .filter(|&&i| !slot_input[i as usize])
                .map(|&i| {
                    let v = probe[i as usize];
                    let w = match witness.iter().find(|(j, _)| *j == i) {
                        Some((_, Witness::Truth(_))) if !values.contains(&i) => {
                            Witness::Truth(v >= cut)
                        }
                        _ => Witness::Number(v),
                    };
                    (i, w)
                })
                .collect();
            return Ok(Frame {
                inputs,
                time: reads_now.then_some(time),
                held: held
                    .iter()
                    .map(|&r| (r, aged.contains(&r).then_some(ages[r as usize])))
                    .collect(),
                memory: truths
                    .iter()
                    .chain(&numbers)
                    .map(|&m| (m, state.memory()[m as usize]))
                    .collect(),
                tables: tables
                    .iter()
                    .map(|&t| (t, rows_of(netlist, t, probe)))
                    .collect(),
                frames: tried,
            });
        }
        if vars.is_empty() {
            break;
        }
    }
    Err(Tried {
        frames: tried,
        arithmetic,
        tables: !tables.is_empty(),
    })
}

/// Makes the slots of each of `tables` in `frame` a table a frame could
/// give (CONTRACT-2 §6): the present slots' rows moved, in slot order, to
/// the first slots and the rest left empty, each enumerated field an index
/// of one of its values and each text's code a whole number. The circuit
/// reads a condition's truth as a maximum over the slots, which moving the
/// rows leaves as it is; the binding may change, which is why the frame is
/// evaluated after this, not before.
fn as_rows(netlist: &Netlist, tables: &[u32], cut: f64, frame: &mut [f64]) {
    for &t in tables {
        let table = &netlist.tables.tables[t as usize];
        let width = table.fields.len();
        let mut rows = 0;
        for slot in 0..table.present.len() {
            if frame[table.present[slot] as usize] < cut {
                continue;
            }
            for (f, field) in table.fields.iter().enumerate() {
                let v = frame[table.values[slot * width + f] as usize];
                frame[table.values[rows * width + f] as usize] = match &field.kind {
                    FieldKind::Number => v,
                    FieldKind::Enum(values) => whole(v).min((values.len() - 1) as f64),
                    FieldKind::Name => whole(v),
                };
            }
            rows += 1;
        }
        for slot in 0..table.present.len() {
            frame[table.present[slot] as usize] = if slot < rows { 1.0 } else { 0.0 };
            if slot >= rows {
                for f in 0..width {
                    frame[table.values[slot * width + f] as usize] = 0.0;
                }
            }
        }
    }
}

/// The nearest whole number at least 0 (0 for NaN).
fn whole(v: f64) -> f64 {
    if v.is_nan() { 0.0 } else { v.round().max(0.0) }
}

/// Table `t`'s rows in a frame [`as_rows`] made: its leading present slots.
fn rows_of(netlist: &Netlist, t: u32, frame: &[f64]) -> Vec<Vec<f64>> {
    let table = &netlist.tables.tables[t as usize];
    let width = table.fields.len();
    (0..table.present.len())
        .take_while(|&slot| frame[table.present[slot] as usize] == 1.0)
        .map(|slot| {
            (0..width)
                .map(|f| frame[table.values[slot * width + f] as usize])
                .collect()
        })
        .collect()
}

/// A searched variable.
enum Var {
    /// An input, and whether it is a truth input (a value in [0, 1]).
    Input(InputId, bool),
    /// The tick's time (`now`), at least 0.
    Time,
    /// How long a held register's rule has been chosen, more than 0.
    Age(RegisterId),
    /// A numeric memory register.
    Memory(MemoryId),
}

fn set(var: &Var, v: f64, frame: &mut [f64], time: &mut f64, ages: &mut [f64], state: &mut State) {
    match *var {
        Var::Input(i, _) => frame[i as usize] = v,
        Var::Time => *time = v,
        Var::Age(r) => ages[r as usize] = v,
        Var::Memory(m) => state.set_memory(m, v),
    }
}

/// A random value of the right kind: in [0, 1] for a truth input, else a
/// random sign and magnitude between 1e-3 and 1e6 (or exactly 0).
fn random_value(var: &Var, rng: &mut SplitMix) -> Option<f64> {
    let unit = rng.unit();
    let v = match *var {
        Var::Input(_, true) => unit,
        Var::Input(_, false) | Var::Time | Var::Age(_) | Var::Memory(_) => {
            if rng.next().is_multiple_of(16) {
                0.0
            } else {
                let magnitude = 10f64.powf(-3.0 + 9.0 * unit);
                let negative =
                    matches!(var, Var::Input(..) | Var::Memory(_)) && rng.next().is_multiple_of(2);
                if negative { -magnitude } else { magnitude }
            }
        }
    };
    v.is_finite().then_some(v)
}

/// The values a search tries first: small round numbers, and each of the
/// program's constants and thresholds, its negation, and a little and one
/// either side of it (where comparisons and membership edges change).
fn likely_values(constants: &[f64], cut: f64) -> Vec<f64> {
    let mut out = vec![
        0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 10.0, -10.0, 1e3, -1e3, 1e6, -1e6, 1e-6, -1e-6, cut,
    ];
    let mut sorted: Vec<f64> = constants
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    dedup_bits(&mut sorted);
    for t in sorted {
        let small = 1e-3 * t.abs().max(1.0);
        out.extend([t, -t, t - small, t + small, t - 1.0, t + 1.0]);
    }
    out.retain(|v| v.is_finite());
    dedup_bits(&mut out);
    out
}

/// Removes repeated values (by bits: −0 and +0 are both tried), keeping
/// the first of each in place.
fn dedup_bits(values: &mut Vec<f64>) {
    let mut seen = std::collections::HashSet::new();
    values.retain(|v| seen.insert(v.to_bits()));
}

/// The gates `roots` read, directly or not, marked by index.
fn cone(netlist: &Netlist, roots: &[NodeId]) -> Vec<bool> {
    let mut needed = vec![false; netlist.nodes.len()];
    for &r in roots {
        needed[r as usize] = true;
    }
    // Operands come before their gate: one backward pass.
    for i in (0..netlist.nodes.len()).rev() {
        if needed[i] {
            // `reads`, not `operands`: a row chain reads its conditions.
            for op in netlist.reads(&netlist.nodes[i]) {
                needed[op as usize] = true;
            }
        }
    }
    needed
}

/// SplitMix64: a small, fixed-seed generator, so that the search is the
/// same on every run and machine.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}
