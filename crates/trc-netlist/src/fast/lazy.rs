//! The lazy strategy for crisp mode: per rule a *cone tape* (the gates its
//! condition needs that no earlier rule of the same instance has computed).
//! An instance's chain is walked top-down carrying the running enable and
//! stops where it reaches 0 (in crisp mode: at the first true condition);
//! sub-sequence instances of rules with activation 0 are skipped. Every
//! output equals the full evaluation exactly, because every T-norm has
//! `T(0, x) = 0` exactly (see [`TNorm`](crate::TNorm)).

use super::shape::Shape;
use super::tape::{Instr, TapeBuilder, exec};
use super::{Blender, BlockOutputs, Norm};
use crate::ir::{Netlist, Node};

/// What the lazy strategy knows about one rule.
#[derive(Debug, Clone, Copy)]
struct LazyBlock {
    /// Its cone tape, `cone[tape.0..tape.1]`.
    tape: (u32, u32),
    /// Gates with `Activate = T(Enable, values[k])`, `Quelch = T(Enable, values[nk])`.
    k: u32,
    nk: u32,
}

/// One instance on the walk's stack.
#[derive(Debug, Clone, Copy)]
struct Walk {
    next: u32,
    end: u32,
    enable: f64,
}

#[derive(Debug, Clone)]
pub(super) struct Lazy {
    goal_tape: Vec<Instr>,
    cone: Vec<Instr>,
    params: Vec<[f64; 4]>,
    blocks: Vec<LazyBlock>,
    shape: Shape,
    /// One per gate, then the constants 0 and 1.
    pub values: Vec<f64>,
    /// Activation per block, and the blocks > 0 in block order.
    pub act: Vec<f64>,
    pub active: Vec<u32>,
    stack: Vec<Walk>,
}

impl Lazy {
    /// The plan, or `None` when the cone tapes would be much longer than the
    /// full tape.
    pub fn new(netlist: &Netlist, shape: Shape, cut: impl Fn(f64) -> f64) -> Option<Lazy> {
        let nodes = &netlist.nodes;
        let n = nodes.len() as u32;
        let mut values = vec![0.0; nodes.len() + 2];
        values[nodes.len() + 1] = 1.0;
        for (i, node) in nodes.iter().enumerate() {
            if let Node::Const(c) = *node {
                values[i] = cut(c);
            }
        }
        let mut builder = TapeBuilder::new();
        // `mark[g]` is the instance whose walk has computed gate g
        // (GOAL: the goal's cone, computed first every tick).
        const GOAL: u32 = u32::MAX;
        let mut mark = vec![u32::MAX - 1; nodes.len()];
        let mut cone_nodes = Vec::new();
        let mut dfs = Vec::new();
        let mut collect = |roots: &[u32], stamp: u32, mark: &mut [u32], out: &mut Vec<u32>| {
            out.clear();
            dfs.extend_from_slice(roots);
            while let Some(g) = dfs.pop() {
                if g >= n {
                    continue;
                }
                let m = mark[g as usize];
                if m == stamp || m == GOAL || matches!(nodes[g as usize], Node::Const(_)) {
                    continue;
                }
                mark[g as usize] = stamp;
                out.push(g);
                dfs.extend(nodes[g as usize].operands());
            }
            out.sort_unstable();
        };
        collect(&[netlist.goal], GOAL, &mut mark, &mut cone_nodes);
        let goal_tape: Vec<Instr> = cone_nodes
            .iter()
            .filter_map(|&g| builder.instr(g, &nodes[g as usize]))
            .collect();
        let budget = 4 * nodes.len() + 1024;
        let mut cone = Vec::new();
        let mut blocks = vec![
            LazyBlock {
                tape: (0, 0),
                k: 0,
                nk: 0,
            };
            netlist.blocks.len()
        ];
        for i in 0..shape.inst_ranges.len() {
            for &b in shape.blocks_of(i) {
                let (k, nk) = (shape.k[b as usize], shape.nk[b as usize]);
                collect(&[k, nk], i as u32, &mut mark, &mut cone_nodes);
                let start = cone.len() as u32;
                cone.extend(
                    cone_nodes
                        .iter()
                        .filter_map(|&g| builder.instr(g, &nodes[g as usize])),
                );
                blocks[b as usize] = LazyBlock {
                    tape: (start, cone.len() as u32),
                    k,
                    nk,
                };
                if cone.len() > budget {
                    return None;
                }
            }
        }
        let count = netlist.blocks.len();
        Some(Lazy {
            goal_tape,
            cone,
            params: builder.params,
            blocks,
            stack: Vec::with_capacity(shape.inst_ranges.len() + 1),
            shape,
            values,
            act: vec![0.0; count],
            active: Vec::with_capacity(count),
        })
    }

    pub fn run<N: Norm, const CRISP: bool>(
        &mut self,
        inputs: &[f64],
        threshold: f64,
        outputs: &BlockOutputs,
        blender: &mut Blender,
    ) {
        let Lazy {
            goal_tape,
            cone,
            params,
            blocks,
            shape,
            values,
            act,
            active,
            stack,
        } = self;
        for &b in active.iter() {
            act[b as usize] = 0.0;
        }
        active.clear();
        exec::<N, CRISP>(goal_tape, params, inputs, values, threshold);
        let (start, end) = shape.inst_ranges[shape.entry as usize];
        stack.clear();
        stack.push(Walk {
            next: start,
            end,
            enable: 1.0,
        });
        while let Some(top) = stack.last_mut() {
            if top.next == top.end {
                stack.pop();
                continue;
            }
            let b = shape.inst_blocks[top.next as usize];
            top.next += 1;
            let blk = blocks[b as usize];
            let tape = &cone[blk.tape.0 as usize..blk.tape.1 as usize];
            exec::<N, CRISP>(tape, params, inputs, values, threshold);
            let e = top.enable;
            let a = N::and(e, values[blk.k as usize]);
            let q = N::and(e, values[blk.nk as usize]);
            top.enable = q;
            if q == 0.0 {
                // Every later rule's activation is T(0, K) = 0.
                top.end = top.next;
            }
            if a > 0.0 {
                act[b as usize] = a;
                active.push(b);
                // Children in reverse, so the first is walked first and
                // active blocks stay in block order.
                let (s, e) = shape.kids[b as usize];
                for &child in shape.children[s as usize..e as usize].iter().rev() {
                    let (start, end) = shape.inst_ranges[child as usize];
                    stack.push(Walk {
                        next: start,
                        end,
                        enable: a,
                    });
                }
            }
        }
        blender.start();
        for &b in active.iter() {
            let a = act[b as usize];
            for &(channel, value) in outputs.of(b) {
                blender.add(channel as usize, a, value);
            }
        }
        blender.finish();
    }
}
