//! How the fast engines carry CONTRACT-2 §5's state: the gates that read
//! the state (`Held`, `Age`, `Mem`, `MemValue`) become extra inputs of a
//! stateless copy of the netlist, which the JIT and the chain engine
//! compile as they compile any program; each tick, the state's values are
//! appended to the frame before the compiled code runs, and the shared
//! steps 2 to 7 ([`Persist`]) run after it on the code's activations.
//!
//! Why extra inputs rather than new leaves in each engine: a state leaf is,
//! for the tick's gates, exactly an input (read once, before any gate, and
//! not written during the tick), so the engines need no new operation and
//! stay equal to the reference by the same tests that keep them equal on
//! percepts. `Held` and `Mem` are truth inputs (cut in crisp mode, as the
//! reference cuts them), `Age` and `MemValue` numbers (uncut; an age is NaN
//! outside a stretch, which every numeric gate handles).
//!
//! The chain engine reads them from [`Carry::frame`], the tick's frame with
//! the state's values appended. The JIT reads them in place
//! ([`StateReads`]): its code loads each from the state's slots (whose
//! address the engine hands it each tick) and computes an age as `now −
//! start` itself, so the frame is passed as it is. When the state is
//! `or_while` and `min_time` alone (no timed sequence, discrete output,
//! memory write, held binding, rechained block or gate for the tape:
//! `plain`), steps 2 to 7 are step 7 alone, each register from its block's
//! activation: the crisp table's index and fuzzy code, which compute every
//! block's activation, end the registers in the generated code
//! ([`StateReads::registers`]), so such a tick is the code alone; the crisp
//! walk ends them in [`Persist::update_plain`]. The shared `Persist`
//! otherwise (≈ 7 ns for two registers on bar_grab, measured under `perf`:
//! with the frame's copy, most of the fixed cost of a stateful tick that
//! the in-code path removed; `docs/performance.md`, "State").
//!
//! The few gates steps 2 to 7 read besides activations (step durations,
//! discrete outputs' and memory writes' values) run on a tape of their own
//! ([`Batched`]), empty (and skipped) when they are all literals. When an
//! output is timed or discrete, its activation is not its block's, so the
//! copy keeps no action outputs and the commands are blended here, as the
//! reference blends them, with the shared [`Blender`].
//!
//! `commit_while` (`docs/netlist.md`, "State") is carried too, though its
//! gates are not the chain the engines walk: an instance's first Enable is
//! `T(…T(Enable_1, ¬c_1)…, ¬c_m)`, not `Enable_1`, and a committed rule's
//! Activate is `S(T(E, K), T(Enable_1, c))`. The copy puts one block before
//! the instance's first per gate `T(·, ¬c_j)`, an Activate of 0 and that
//! gate as its Quelch, so the walk computes the gated Enable as it computes
//! any Quelch; a block whose Activate is still not `T(E, x)` gets an
//! Activate of 0 in the copy and its activation is its own gate, computed
//! on the tape here: the reference's bits by construction, whatever the
//! norm or the operands' order. The engines' activations are then this
//! carry's ([`Carry::activation`]), the copy's blocks being renumbered.
//! A committed rule's callees start from its activation, not the walk's:
//! each is called in the copy by a block at the front of the entry whose
//! Enable is the constant 1 and whose Activate is the rule's gate, which the
//! walk computes exactly (`T(1, x)` is `x`).

use super::batched::Batched;
use super::shape::partner;
use super::{Blender, LukasiewiczNorm, MinNorm, ProductNorm, closure};
use crate::dispatch;
use crate::eval::{EvalOptions, Fault, Mode, TNorm, contribution, fault_capacity};
use crate::state::{Leaf, P, Persist, REGISTER_SLOTS, START, State, held_at};
use trc_ir::*;

/// The state's side of a fast engine for a stateful netlist.
#[derive(Debug, Clone)]
pub(super) struct Carry {
    /// The frame the compiled code reads: the tick's inputs, then one value
    /// per state leaf.
    frame: Vec<f64>,
    inputs: usize,
    /// Per state leaf, its slot in the state and whether it is an age
    /// (`now −` the slot) rather than the slot's value.
    leaves: Vec<(u32, bool)>,
    /// The gates steps 2 to 7 read, and whether there is any to compute.
    tape: Batched,
    values: Vec<f64>,
    computes: bool,
    persist: Persist,
    /// Whether steps 2 to 7 are the registers' update alone, from the
    /// code's activations ([`Persist::update_plain`]): `or_while` and
    /// `min_time` only, no gate to compute, nothing blended here.
    plain: bool,
    /// Each register's block and first slot, for [`Self::reads`] when
    /// `plain`.
    registers: Vec<(BlockId, u32)>,
    /// The commands and faults, when the outputs are blended here.
    blend: Option<(Blender, Vec<Fault>)>,
    /// When the copy's blocks are not the netlist's (`commit_while`): per
    /// netlist block its block in the copy, and its activation this tick
    /// ([`Self::activation`]); empty otherwise.
    map: Vec<BlockId>,
    act: Vec<f64>,
    /// The blocks whose activation is their own gate's value, with its
    /// slot on the tape.
    own: Vec<(BlockId, u32)>,
    /// Per action output, the gate that selects its channel (CONTRACT-2
    /// §6's gated outputs; `NodeId::MAX` for none), empty without any.
    gate_of: Vec<NodeId>,
}

/// A stateful netlist's state leaves as the code reads them (`carry`): the
/// copy's inputs from `own` on are not in the frame but read from the
/// state's slots, whose address is `out`'s last word (`jit`'s `Out::state`) —
/// input `own + j` is slot `leaves[j].0`, or `now −` it when
/// `leaves[j].1` (an age), as `state::Leaf::read` reads it. So a stateful
/// tick hands the code the frame as it is, with no copy.
///
/// `registers`, when steps 2 to 7 are the registers' update alone
/// ([`Persist::update_plain`]; else empty): each register's block and first
/// slot, so that code which computes every block's activation (the crisp
/// table's index, fuzzy code) ends the tick itself, as
/// `state::end_register` does, and the carry is not called at all.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(not(feature = "jit"), allow(dead_code))]
pub(super) struct StateReads<'a> {
    pub own: usize,
    pub leaves: &'a [(u32, bool)],
    pub registers: &'a [(BlockId, u32)],
}

#[cfg_attr(not(feature = "jit"), allow(dead_code))]
impl StateReads<'_> {
    /// None: the code of a stateless netlist.
    pub const NONE: StateReads<'static> = StateReads {
        own: usize::MAX,
        leaves: &[],
        registers: &[],
    };

    /// How many slots the code reads (or writes); `None` past the code's
    /// offsets.
    pub fn need(self) -> Option<usize> {
        let leaves = self.leaves.iter().map(|&(s, _)| s as usize + 1);
        let registers = self
            .registers
            .iter()
            .map(|&(_, s)| s as usize + REGISTER_SLOTS);
        let need = leaves.chain(registers).max().unwrap_or(0);
        (need < (i32::MAX / 8) as usize).then_some(need)
    }

    /// Whether the code reads the state at all.
    pub fn any(self) -> bool {
        !self.leaves.is_empty() || !self.registers.is_empty()
    }

    /// Input `i`'s slot and whether it is an age, if a state leaf.
    pub fn of(self, i: u32) -> Option<(u32, bool)> {
        let j = (i as usize).checked_sub(self.own)?;
        self.leaves.get(j).copied()
    }
}

/// A gate the copy reads as an input: a state leaf, or a held binding
/// (CONTRACT-2 §6's `Bound`, a number, NaN until first written).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Read {
    Leaf(Leaf),
    Bound(u32),
}

impl Read {
    fn is_truth(self) -> bool {
        matches!(self, Read::Leaf(leaf) if leaf.is_truth())
    }
}

/// The copy's blocks and instances when `commit_while` makes them differ
/// from the netlist's: see the module's documentation.
struct Rechained {
    blocks: Vec<EisaBlock>,
    instances: Vec<Instance>,
    map: Vec<BlockId>,
    /// The blocks whose Activate gate is computed on the carry's tape.
    own: Vec<(BlockId, NodeId)>,
}

/// The copy's blocks as [`rechain`] lays them out: depth-first, as `lower`
/// numbers a netlist's, which the walks rely on.
struct Copy<'a> {
    netlist: &'a Netlist,
    blocks: Vec<EisaBlock>,
    /// Per netlist block, its block in the copy.
    map: Vec<BlockId>,
    /// Per instance, its blocks and its caller in the copy.
    inst_blocks: Vec<Vec<BlockId>>,
    callers: Vec<Option<BlockId>>,
    /// Per instance, its first Enable's gates ([`gating`]).
    gates: Vec<Vec<NodeId>>,
    /// Per netlist block, the instances it calls, and whether they are fed
    /// from the front of the entry instead.
    callees: Vec<Vec<usize>>,
    fed: Vec<bool>,
    /// The blocks whose Activate is 0 in the copy.
    own: Vec<BlockId>,
    zero: NodeId,
}

impl Copy<'_> {
    fn push(&mut self, block: EisaBlock) -> BlockId {
        self.blocks.push(block);
        (self.blocks.len() - 1) as BlockId
    }

    /// Instance `root` and the instances it calls, depth-first: each
    /// instance's gating blocks first, each block followed by its callees
    /// (but a fed block's). A stack, not recursion: calls nest deep.
    fn walk(&mut self, root: usize) {
        let mut stack = vec![(root, 0usize)];
        while let Some((i, pos)) = stack.pop() {
            if pos == 0 {
                let mut enable = called_from(self.netlist, &self.netlist.instances[i]);
                for j in 0..self.gates[i].len() {
                    let quelch = self.gates[i][j];
                    let b = self.push(EisaBlock {
                        id: format!("#gate{i}.{j}"),
                        instance: i as u32,
                        enable,
                        input: self.zero,
                        quelch,
                        activate: self.zero,
                        condition: String::new(),
                        action: String::new(),
                        span: (0, 0),
                        register: None,
                    });
                    self.inst_blocks[i].push(b);
                    enable = quelch;
                }
            }
            let Some(&b) = self.netlist.instances[i].blocks.get(pos) else {
                continue;
            };
            let block = &self.netlist.blocks[b as usize];
            let activate = if self.own.contains(&b) {
                self.zero
            } else {
                block.activate
            };
            let at = self.push(EisaBlock {
                register: None,
                activate,
                ..block.clone()
            });
            self.map[b as usize] = at;
            self.inst_blocks[i].push(at);
            stack.push((i, pos + 1));
            if !self.fed[b as usize] {
                for &c in self.callees[b as usize].iter().rev() {
                    self.callers[c] = Some(at);
                    stack.push((c, 0));
                }
            }
        }
    }
}

/// The gates `[E_1, …, E_m = to]`, `E_j` being `T(E_{j−1}, x_j)` with
/// `E_0 = from`, as `lower` gates an instance's first Enable with
/// `commit_while`'s `¬c`; `None` when `to` is not built so. From the
/// constant 1, any gate is one step (`T(1, x)` is `x`).
fn gating(nodes: &[Node], from: NodeId, to: NodeId) -> Option<Vec<NodeId>> {
    if matches!(nodes[from as usize], Node::Const(c) if c.to_bits() == 1f64.to_bits()) {
        return Some(vec![to]);
    }
    let mut path = vec![to];
    let mut at = to;
    // Each step is `And(E, Not(c))`: `E` is `from` or, being gated, an
    // `And` itself, where `Not(c)` is not.
    while let Node::And(a, b) = nodes[at as usize] {
        at = if a == from || b == from {
            path.reverse();
            return Some(path);
        } else if matches!(nodes[a as usize], Node::And(..)) {
            a
        } else {
            b
        };
        path.push(at);
    }
    None
}

/// What instance `inst`'s chain starts from: its caller's Activate, or
/// the entry's Enable. A call with an enumerated run-time argument
/// (CONTRACT-2 §6) enables one instance per value, `T(Activate, value
/// holds)`, which the copy gates as it gates `commit_while`'s first Enable.
fn called_from(netlist: &Netlist, inst: &Instance) -> NodeId {
    match inst.caller {
        Some(c) => netlist.blocks[c as usize].activate,
        None => inst.enable,
    }
}

/// `Ok(None)` when every block is already in the chain shape, `Err` when
/// the copy cannot be put in it (declined).
fn rechain(netlist: &Netlist, nodes: &mut Vec<Node>) -> Result<Option<Rechained>, ()> {
    let gates: Vec<Vec<NodeId>> = netlist
        .instances
        .iter()
        .map(|inst| {
            // An instance without blocks is no netlist `lower` makes.
            let first = netlist.blocks[*inst.blocks.first().ok_or(())? as usize].enable;
            let from = called_from(netlist, inst);
            if first == from {
                Ok(Vec::new())
            } else {
                gating(nodes, from, first).ok_or(())
            }
        })
        .collect::<Result<_, _>>()?;
    let own: Vec<(BlockId, NodeId)> = (0..netlist.blocks.len() as BlockId)
        .filter_map(|b| {
            let block = &netlist.blocks[b as usize];
            partner(nodes, block.activate, block.enable)
                .is_none()
                .then_some((b, block.activate))
        })
        .collect();
    if own.is_empty() && gates.iter().all(Vec::is_empty) {
        return Ok(None);
    }
    let instances = &netlist.instances;
    let entry = instances
        .iter()
        .position(|i| i.caller.is_none())
        .ok_or(())?;
    // Per block, the instances it calls, in block order.
    let mut callees: Vec<Vec<usize>> = vec![Vec::new(); netlist.blocks.len()];
    let mut by_first: Vec<usize> = (0..instances.len()).collect();
    by_first.sort_by_key(|&i| instances[i].blocks[0]);
    for i in by_first {
        if let Some(c) = instances[i].caller {
            callees[c as usize].push(i);
        }
    }
    // The copy's Activate of an `own` block is 0, but its gate stays in
    // the copy: every gate reading it (the goal, the entry's first
    // Activate, among them) is computed from it as from any gate. Only the
    // walks read a block's activation instead of its gate, to start its
    // callees' chains: those are fed below.
    let zero = nodes.len() as NodeId;
    nodes.push(Node::Const(0.0));
    let mut copy = Copy {
        netlist,
        blocks: Vec::with_capacity(
            netlist.blocks.len() + gates.iter().map(Vec::len).sum::<usize>(),
        ),
        map: vec![BlockId::MAX; netlist.blocks.len()],
        inst_blocks: vec![Vec::new(); instances.len()],
        callers: instances.iter().map(|i| i.caller).collect(),
        gates,
        callees,
        fed: vec![false; netlist.blocks.len()],
        own: own.iter().map(|&(b, _)| b).collect(),
        zero,
    };
    // A committed rule's callees start from its activation, which is not
    // the chain's: each is fed by a block at the front of the entry, with
    // the entry's Enable (the constant 1, so `T(1, x)` is `x`) as its
    // Enable and Quelch and the rule's Activate gate as its own, and walked
    // after it. Their activations are gates, so walking them before the
    // rule changes no value.
    let one = instances[entry].enable;
    for &(b, g) in &own {
        if copy.callees[b as usize].is_empty() {
            continue;
        }
        copy.fed[b as usize] = true;
        let feeder = copy.push(EisaBlock {
            id: format!("#feed{b}"),
            instance: entry as u32,
            enable: one,
            input: g,
            quelch: one,
            activate: g,
            condition: String::new(),
            action: String::new(),
            span: (0, 0),
            register: None,
        });
        copy.inst_blocks[entry].push(feeder);
        for c in copy.callees[b as usize].clone() {
            copy.callers[c] = Some(feeder);
            copy.walk(c);
        }
    }
    copy.walk(entry);
    // Every block is reached from the entry in a netlist `lower` made.
    if copy.map.contains(&BlockId::MAX) {
        return Err(());
    }
    let Copy {
        blocks,
        map,
        inst_blocks,
        callers,
        ..
    } = copy;
    let instances = instances
        .iter()
        .zip(inst_blocks)
        .zip(callers)
        .map(|((inst, blocks), caller)| Instance {
            caller,
            blocks,
            // Its gates are blocks of the copy now.
            enable: called_from(netlist, inst),
            ..inst.clone()
        })
        .collect();
    Ok(Some(Rechained {
        blocks,
        instances,
        map,
        own,
    }))
}

/// A stateless copy of `netlist` for the compiled code, and the carry of
/// its state; `Some(None)` for a stateless netlist, `None` for one the
/// fast engines decline.
pub(super) fn split(netlist: &Netlist, options: &EvalOptions) -> Option<Option<(Netlist, Carry)>> {
    let tables = &netlist.tables;
    // CONTRACT-2 §6 needs the carry without §5's state too: gated outputs
    // act with an activation that is not their block's, and a call with
    // an enumerated run-time argument gates its instances' Enable.
    let gated_calls = netlist
        .instances
        .iter()
        .any(|i| i.enable != called_from(netlist, i));
    if !netlist.is_stateful() && tables.held.is_empty() && tables.gated.is_empty() && !gated_calls {
        return Some(None);
    }
    let n = netlist.inputs.len();
    let mut leaves: Vec<Read> = Vec::new();
    let mut nodes = Vec::with_capacity(netlist.nodes.len());
    for node in &netlist.nodes {
        let read = match *node {
            Node::Bound(b) => Some(Read::Bound(b)),
            _ => Leaf::of(node).map(Read::Leaf),
        };
        nodes.push(match read {
            Some(leaf) => {
                let j = match leaves.iter().position(|&l| l == leaf) {
                    Some(j) => j,
                    None => {
                        leaves.push(leaf);
                        leaves.len() - 1
                    }
                };
                let input = (n + j) as InputId;
                if leaf.is_truth() {
                    Node::Percept(input)
                } else {
                    Node::Value(input)
                }
            }
            None => node.clone(),
        });
    }
    let mut inputs = netlist.inputs.clone();
    inputs.extend(leaves.iter().enumerate().map(|(j, leaf)| Input {
        // Not a percept name (`#` is no identifier's): no frame can set it.
        key: format!("#state{j}"),
        name: format!("#state{j}"),
        args: Vec::new(),
        kind: if leaf.is_truth() {
            InputKind::Truth
        } else {
            InputKind::Number
        },
    }));
    let rechained = rechain(netlist, &mut nodes).ok()?;
    // A rechained copy's activations are not the netlist's: blended here.
    let blend_here = rechained.is_some()
        || !tables.gated.is_empty()
        || netlist
            .actions
            .iter()
            .any(|a| a.step.is_some() || a.discrete.is_some());
    let (blocks, instances, map, own) = match rechained {
        Some(r) => (r.blocks, r.instances, r.map, r.own),
        None => (
            netlist
                .blocks
                .iter()
                .map(|b| EisaBlock {
                    register: None,
                    ..b.clone()
                })
                .collect(),
            netlist.instances.clone(),
            Vec::new(),
            Vec::new(),
        ),
    };
    let copy = Netlist {
        inputs,
        nodes,
        blocks,
        instances,
        actions: if blend_here {
            Vec::new()
        } else {
            netlist.actions.clone()
        },
        registers: Vec::new(),
        memory: Vec::new(),
        writes: Vec::new(),
        // The row chains and selectors stay, gates of the copy; the held
        // bindings and the gated outputs are the carry's.
        tables: Tables {
            held: Vec::new(),
            gated: Vec::new(),
            ..tables.clone()
        },
        ..netlist.clone()
    };
    let node_of = |v: ActionValue| match v {
        ActionValue::Node(g) => Some(g),
        ActionValue::Const(_) => None,
    };
    let mut roots: Vec<u32> = netlist
        .registers
        .iter()
        .flat_map(|r| r.steps.iter().flatten().copied().chain(r.fresh))
        .chain(netlist.writes.iter().filter_map(|w| node_of(w.value)))
        .chain(
            netlist
                .actions
                .iter()
                .filter(|a| blend_here || a.discrete.is_some())
                .filter_map(|a| node_of(a.value)),
        )
        .chain(own.iter().map(|&(_, g)| g))
        .chain(tables.held.iter().map(|h| h.value))
        .chain(tables.gated.iter().map(|g| g.when))
        .collect();
    roots.sort_unstable();
    roots.dedup();
    let tape = Batched::new(
        &copy.nodes,
        &copy.tables,
        copy.inputs.len(),
        &closure(&copy.nodes, &copy.tables, &roots),
        &roots,
        options,
    );
    let own = own.iter().map(|&(b, g)| (b, tape.slot_of(g))).collect();
    let carry = Carry {
        frame: vec![0.0; copy.inputs.len()],
        inputs: n,
        leaves: leaves
            .iter()
            .map(|&leaf| {
                let memory = REGISTER_SLOTS * netlist.registers.len();
                let slot = match leaf {
                    Read::Leaf(Leaf::Held(r)) => REGISTER_SLOTS * r as usize + P,
                    Read::Leaf(Leaf::Age(r)) => REGISTER_SLOTS * r as usize + START,
                    Read::Leaf(Leaf::Mem(m) | Leaf::MemValue(m)) => memory + m as usize,
                    Read::Bound(b) => held_at(netlist) + b as usize,
                };
                (slot as u32, matches!(leaf, Read::Leaf(Leaf::Age(_))))
            })
            .collect(),
        values: tape.values(),
        tape,
        computes: !roots.is_empty(),
        persist: Persist::new(netlist),
        plain: false,
        registers: netlist
            .registers
            .iter()
            .enumerate()
            .map(|(r, reg)| (reg.block, (REGISTER_SLOTS * r) as u32))
            .collect(),
        blend: blend_here.then(|| {
            (
                Blender::new(options.blend, &netlist.channels),
                Vec::with_capacity(fault_capacity(netlist)),
            )
        }),
        act: vec![0.0; map.len()],
        map,
        own,
        gate_of: if tables.gated.is_empty() {
            Vec::new()
        } else {
            let mut g = vec![NodeId::MAX; netlist.actions.len()];
            for out in &tables.gated {
                g[out.output as usize] = out.when;
            }
            g
        },
    };
    let mut carry = carry;
    carry.plain = !carry.computes
        && carry.blend.is_none()
        && carry.map.is_empty()
        && carry.gate_of.is_empty()
        && carry.persist.is_plain(netlist);
    Some(Some((copy, carry)))
}

impl Carry {
    /// How the JIT reads the state leaves in place, from the state's slots:
    /// the copy's inputs from the netlist's own on.
    pub fn reads(&self) -> StateReads<'_> {
        StateReads {
            own: self.inputs,
            leaves: &self.leaves,
            registers: if self.plain { &self.registers } else { &[] },
        }
    }

    /// Whether [`Self::finish`] reads [`Self::frame`] (its tape has gates to
    /// compute), so that code reading the state in place must still fill it.
    pub fn needs_frame(&self) -> bool {
        self.computes
    }

    /// Step 1's frame: `inputs`, then the state's leaves as the tick reads
    /// them.
    #[inline]
    pub fn frame(&mut self, inputs: &[f64], time: f64, state: &State) -> &[f64] {
        assert!(inputs.len() >= self.inputs, "one value per netlist input");
        let (given, leaves) = self.frame.split_at_mut(self.inputs);
        given.copy_from_slice(&inputs[..self.inputs]);
        let slots = state.slots();
        // What `Leaf::read` reads, its slot resolved at set-up.
        for (v, &(slot, age)) in leaves.iter_mut().zip(&self.leaves) {
            let x = slots[slot as usize];
            *v = if age { time - x } else { x };
        }
        &self.frame
    }

    /// Steps 2 to 7, after the compiled code ran on [`Self::frame`] and
    /// gave the copy's blocks' activations `code`.
    #[inline]
    pub fn finish(
        &mut self,
        net: &Netlist,
        options: &EvalOptions,
        time: f64,
        state: &mut State,
        code: impl Fn(BlockId) -> f64,
    ) {
        if self.plain {
            self.persist.update_plain(time, state, code);
        } else {
            self.finish_all(net, options, time, state, code);
        }
    }

    /// [`Self::finish`] in general: the tape, the rechained activations,
    /// steps 2 to 7 and the blend.
    #[inline(never)]
    fn finish_all(
        &mut self,
        net: &Netlist,
        options: &EvalOptions,
        time: f64,
        state: &mut State,
        code: impl Fn(BlockId) -> f64,
    ) {
        if self.computes {
            let (tape, frame, values) = (&self.tape, &self.frame, &mut self.values);
            dispatch!(options, |N, CRISP| tape.exec::<N, CRISP>(
                frame,
                time,
                values,
                options.cut
            ));
        }
        let (tape, values) = (&self.tape, &self.values);
        // Every gate read here is a root of the tape.
        let value = |g: NodeId| values[tape.slot_of(g) as usize];
        // A rechained copy: each block's activation from its block in the
        // copy, or its own gate.
        for (a, &b) in self.act.iter_mut().zip(&self.map) {
            *a = code(b);
        }
        for &(b, slot) in &self.own {
            self.act[b as usize] = values[slot as usize];
        }
        let own = &self.act;
        let act = |b: BlockId| {
            if own.is_empty() {
                code(b)
            } else {
                own[b as usize]
            }
        };
        self.persist.select(net, time, state, value, act);
        if let Some((blender, faults)) = &mut self.blend {
            blender.start();
            faults.clear();
            for (i, out) in net.actions.iter().enumerate() {
                let mut a = self.persist.acting(net, i, out, act(out.block));
                // An output whose channel an enumerated variable selects
                // acts only while the variable has that channel's value.
                if let Some(&g) = self.gate_of.get(i)
                    && g != NodeId::MAX
                    && value(g) < 0.5
                {
                    a = 0.0;
                }
                let v = contribution(i, out, a, value, faults);
                blender.add(out.channel as usize, a, v);
            }
            blender.finish();
        }
        self.persist.update(net, time, state, value, act);
    }

    /// Block `block`'s activation in the last tick when the copy's blocks
    /// are not the netlist's (`commit_while`), else `None` (the compiled
    /// code's are the netlist's).
    #[inline]
    pub fn activation(&self, block: BlockId) -> Option<f64> {
        self.act.get(block as usize).copied()
    }

    /// Whether the copy's blocks are the netlist's: else the compiled
    /// code's list of fired blocks is of the copy's.
    pub fn same_blocks(&self) -> bool {
        self.map.is_empty()
    }

    /// The commands and faults of the last tick, when blended here (else
    /// the compiled code's are the netlist's).
    pub fn blended(&self) -> Option<(&[f64], &[Fault])> {
        self.blend
            .as_ref()
            .map(|(blender, faults)| (blender.commands(), faults.as_slice()))
    }
}
