//! The batched tape: gates in struct-of-arrays form, scheduled by (depth,
//! operation) and numbered in that order, so that each run of one operation
//! is a tight loop `values[j] = op(values[a[j]], values[b[j]])` over
//! consecutive slots: no per-gate dispatch, operands gathered, results
//! stored in sequence.
//!
//! Slots, not gate indices: slot 0 and 1 hold the constants 0 and 1, slot 2
//! the tick's time (every `Now` gate), then every other constant (truth
//! constants cut, numeric ones as they are), then the frame (percept gates
//! are these slots, cut in crisp mode), then the computed gates in schedule
//! order. A `Value` gate reads its input uncut, from the frame itself. Only the
//! gates asked for (and what they read) get a slot, so gates the chain
//! computes itself (see [`super::chain`]) cost nothing here.

use super::tape::{Op, TapeBuilder, cut, inner, leaf, member};
use super::{Norm, reads};
use crate::eval::{EvalOptions, first_max};
use trc_ir::{Node, Tables};

/// Marks a gate without a slot.
const NO_SLOT: u32 = u32::MAX;
/// The slot of the tick's time.
const NOW: usize = 2;

/// Slots `end` of the previous run (or [`Batched::base`]) up to `end` run `op`.
#[derive(Debug, Clone, Copy)]
struct Run {
    op: Op,
    end: u32,
}

#[derive(Debug, Clone)]
pub(super) struct Batched {
    runs: Vec<Run>,
    /// Per computed slot (from `base`): operand slots, or for a leaf its
    /// input and parameter index.
    a: Vec<u32>,
    b: Vec<u32>,
    params: Vec<[f64; 4]>,
    /// The operand slots of the row chains and selectors (CONTRACT-2 §6):
    /// a chain's conditions, a selector's conditions then values.
    lists: Vec<u32>,
    /// Slots `inputs..base` hold the frame, one per netlist input.
    inputs: u32,
    base: u32,
    /// The slot of each gate, [`NO_SLOT`] for gates not on the tape.
    slot: Vec<u32>,
    /// The values with the constants in place, copied into the evaluator.
    initial: Vec<f64>,
}

impl Batched {
    /// A tape computing `wanted` (gate indices in increasing order, with
    /// everything they read) over `nodes`, which read `inputs` inputs; the
    /// `roots` are the gates whose slots will be asked for. The ids
    /// `nodes.len()` and `+ 1` stand for the constants 0 and 1.
    pub fn new(
        nodes: &[Node],
        tables: &Tables,
        inputs: usize,
        wanted: &[u32],
        roots: &[u32],
        options: &EvalOptions,
    ) -> Batched {
        let n = nodes.len();
        // A `Not` read only by `And`/`Or` gates is folded into them (`AndN`,
        // ...): one gate fewer, and the same arithmetic, so the same value.
        let mut folded = vec![false; n];
        for &g in wanted {
            folded[g as usize] = matches!(nodes[g as usize], Node::Not(_));
        }
        for &r in roots {
            if let Some(f) = folded.get_mut(r as usize) {
                *f = false;
            }
        }
        for &g in wanted {
            if !matches!(nodes[g as usize], Node::And(..) | Node::Or(..)) {
                for o in reads(nodes, tables, g) {
                    folded[o as usize] = false;
                }
            }
        }
        let mut slot = vec![NO_SLOT; n + 2];
        let mut initial = vec![0.0, 1.0, 0.0];
        slot[n] = 0;
        slot[n + 1] = 1;
        let mut gates = Vec::with_capacity(wanted.len());
        for &g in wanted {
            match nodes[g as usize] {
                Node::Const(c) => {
                    slot[g as usize] = initial.len() as u32;
                    initial.push(options.cut(c));
                }
                Node::Num(c) => {
                    slot[g as usize] = initial.len() as u32;
                    initial.push(c);
                }
                Node::Now => slot[g as usize] = NOW as u32,
                Node::Percept(_) => {}
                _ if folded[g as usize] => {}
                _ => gates.push(g),
            }
        }
        let input_base = initial.len() as u32;
        for &g in wanted {
            if let Node::Percept(i) = nodes[g as usize] {
                slot[g as usize] = input_base + i;
            }
        }
        initial.resize(initial.len() + inputs, 0.0);
        // Depth over the gates on the tape: leaves 0, a gate one deeper than
        // its deepest operand (a folded `Not` is as deep as its operand).
        // Gates of one depth never read each other.
        let mut depth = vec![0u32; n];
        for &g in wanted {
            let deepest = reads(nodes, tables, g).map(|o| depth[o as usize]).max();
            depth[g as usize] = match deepest {
                Some(d) if folded[g as usize] => d,
                Some(d) => d + 1,
                None => 0,
            };
        }
        let mut builder = TapeBuilder::new();
        let unfold = |g: u32| match nodes[g as usize] {
            Node::Not(x) if folded[g as usize] => (x, true),
            _ => (g, false),
        };
        let mut instrs: Vec<_> = gates
            .iter()
            .filter_map(|&g| builder.instr(g, &nodes[g as usize]))
            .map(|mut ins| {
                if let Op::And | Op::Or = ins.op {
                    let ((x, nx), (y, ny)) = (unfold(ins.a), unfold(ins.b));
                    // The operands in the gate's order: the norms are
                    // commutative but for `min` on −0 against +0.
                    ins.a = x;
                    ins.b = y;
                    ins.op = match (ins.op, nx, ny) {
                        (Op::And, false, false) => Op::And,
                        (Op::And, true, true) => Op::AndNN,
                        (Op::And, false, true) => Op::AndN,
                        (Op::And, true, false) => Op::NAnd,
                        (Op::Or, false, false) => Op::Or,
                        (Op::Or, true, true) => Op::OrNN,
                        (Op::Or, false, true) => Op::OrN,
                        _ => Op::NOr,
                    };
                }
                ins
            })
            .collect();
        instrs.sort_by_key(|ins| (depth[ins.dst as usize], ins.op, ins.dst));
        let base = initial.len() as u32;
        for (j, ins) in instrs.iter().enumerate() {
            slot[ins.dst as usize] = base + j as u32;
        }
        let mut runs: Vec<Run> = Vec::new();
        let mut run_depth = u32::MAX;
        let (mut a, mut b) = (
            Vec::with_capacity(instrs.len()),
            Vec::with_capacity(instrs.len()),
        );
        let mut lists = Vec::new();
        for (j, ins) in instrs.iter().enumerate() {
            let end = base + j as u32 + 1;
            // A run never spans two depths: its gates must not read each other.
            let d = depth[ins.dst as usize];
            match runs.last_mut() {
                Some(run) if run.op == ins.op && run_depth == d => run.end = end,
                _ => runs.push(Run { op: ins.op, end }),
            }
            run_depth = d;
            let at = |g: u32| {
                let s = slot[g as usize];
                debug_assert!(s < base + j as u32, "operand scheduled first");
                s
            };
            if let Op::Chain | Op::Select = ins.op {
                let (conds, values) = match ins.op {
                    Op::Chain => (&tables.chains[ins.a as usize].conds, &[][..]),
                    _ => {
                        let sel = &tables.selectors[ins.a as usize];
                        (&tables.chains[sel.chain as usize].conds, &sel.values[..])
                    }
                };
                a.push(lists.len() as u32);
                b.push(conds.len() as u32);
                lists.extend(conds.iter().chain(values).map(|&g| at(g)));
                continue;
            }
            a.push(if ins.op.is_leaf() { ins.a } else { at(ins.a) });
            b.push(if ins.op.reads_param() {
                ins.b
            } else {
                at(ins.b)
            });
        }
        initial.resize((base as usize) + instrs.len(), 0.0);
        Batched {
            runs,
            a,
            b,
            params: builder.params,
            lists,
            inputs: input_base,
            base,
            slot,
            initial,
        }
    }

    /// The slot holding gate (or virtual constant) `g`, if it is on the tape.
    pub fn slot(&self, g: u32) -> Option<u32> {
        Some(self.slot[g as usize]).filter(|&s| s != NO_SLOT)
    }

    /// The slot of gate `g`, which must be on the tape (a root, or read by
    /// one): one load per tick where [`Self::slot`] would test too.
    #[inline(always)]
    pub fn slot_of(&self, g: u32) -> u32 {
        self.slot[g as usize]
    }

    /// Fresh values: the constants, and room for every computed slot.
    pub fn values(&self) -> Vec<f64> {
        self.initial.clone()
    }

    /// Runs the tape on `inputs` at `time` into `values` (from
    /// [`Self::values`]).
    #[inline(always)]
    pub fn exec<N: Norm, const CRISP: bool>(
        &self,
        inputs: &[f64],
        time: f64,
        values: &mut [f64],
        threshold: f64,
    ) {
        values[NOW] = time;
        // Percepts are read in place: the frame is copied (cut, in crisp
        // mode) into its region in one sequential pass, which streams from
        // memory far better than one gather per percept gate would.
        let region = &mut values[self.inputs as usize..self.base as usize];
        for (v, &x) in region.iter_mut().zip(inputs) {
            *v = cut::<CRISP>(x, threshold);
        }
        let base = self.base as usize;
        let (params, lists) = (&self.params, &self.lists);
        let mut start = base;
        for run in &self.runs {
            let end = run.end as usize;
            let (src, dst) = values.split_at_mut(start);
            let dst = &mut dst[..end - start];
            let a = &self.a[start - base..end - base];
            let b = &self.b[start - base..end - base];
            // Each arm is its own loop over the run, so the operation is a
            // constant in it (the point of batching).
            // One loop per operation, each naming its operation as a constant,
            // so that `leaf` and `inner` (the per-gate arithmetic of
            // `tape`) fold to that operation's code: no dispatch inside.
            macro_rules! runs {
                (leaves: $($l:ident),*; members: $($m:ident),*; gates: $($g:ident),*) => {
                    match run.op {
                        Op::Percept => unreachable!("percepts are read in place"),
                        // The reference's fold, on the conditions' slots.
                        Op::Chain => {
                            for ((d, &at), &n) in dst.iter_mut().zip(a).zip(b) {
                                let conds = &lists[at as usize..(at + n) as usize];
                                *d = first_max(conds.len(), |k| src[conds[k] as usize]).0;
                            }
                        }
                        Op::Select => {
                            for ((d, &at), &n) in dst.iter_mut().zip(a).zip(b) {
                                let list = &lists[at as usize..(at + 2 * n) as usize];
                                let (conds, values) = list.split_at(n as usize);
                                let pick = first_max(conds.len(), |k| src[conds[k] as usize]).1;
                                *d = src[values[pick] as usize];
                            }
                        }
                        $(Op::$l => {
                            for ((d, &i), &j) in dst.iter_mut().zip(a).zip(b) {
                                let (x, p) = (inputs[i as usize], params[j as usize]);
                                *d = leaf::<CRISP>(Op::$l, x, p, threshold);
                            }
                        })*
                        $(Op::$m => {
                            for ((d, &i), &j) in dst.iter_mut().zip(a).zip(b) {
                                let (x, p) = (src[i as usize], params[j as usize]);
                                *d = member::<CRISP>(Op::$m, x, p, threshold);
                            }
                        })*
                        $(Op::$g => {
                            for ((d, &i), &j) in dst.iter_mut().zip(a).zip(b) {
                                *d = inner::<N>(Op::$g, src[i as usize], src[j as usize]);
                            }
                        })*
                    }
                };
            }
            runs!(
                leaves: Value, Up, Down, Tri, Trap, Lt, Le, Gt, Ge;
                members: OfUp, OfDown, OfTri, OfTrap;
                gates: Not, Very, Somewhat, And, Or, AndN, AndNN, OrN, OrNN, NAnd, NOr,
                    Neg, Abs, Sqrt, Sin, Cos, Add, Sub, Mul, Div, Min, Max, Atan2, Hypot,
                    CmpLt, CmpLe, CmpGt, CmpGe, CmpEq, CmpNe
            );
            start = end;
        }
    }
}
