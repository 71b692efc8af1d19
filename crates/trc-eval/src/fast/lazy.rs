//! The lazy strategy for crisp mode: per rule a *cone tape* (the gates its
//! condition needs that no earlier rule of the same instance has computed).
//! An instance's chain is walked top-down carrying the running enable and
//! stops where it reaches 0 (in crisp mode: at the first true condition);
//! sub-sequence instances of rules with activation 0 are skipped. Every
//! output equals the full evaluation exactly, because every T-norm has
//! `T(0, x) = 0` exactly (see [`TNorm`](crate::TNorm)).
//!
//! In crisp mode a rule whose condition reads at most [`LUT_LEAVES`] leaves
//! needs no tape at all: its K and !K are tabulated at set-up over the
//! leaves' bits (on 0 and 1 every gate is exact, as for
//! [`super::table`]), so the walk computes a few bits and tests one bit of a
//! word, with no per-gate dispatch.

use super::shape::Shape;
use super::tape::{Instr, Op, TapeBuilder, bool01, exec, leaf};
use super::{Blender, BlockOutputs, Norm};
use crate::eval::{EvalOptions, Mode, gate};
use trc_ir::{Compare, Membership, Netlist, Node};

/// A crisp rule's condition becomes a table when it reads at most this many
/// leaves (a 64-bit word per table).
pub const LUT_LEAVES: usize = 6;

/// A rule's K and !K as 64-bit truth tables over its leaves
/// (`leaves[range]`, bit `j` of the index is leaf `j`).
#[derive(Debug, Clone, Copy)]
struct Lut {
    /// Its leaves, percepts first: `leaves.0..percepts` are percepts.
    leaves: (u32, u32),
    percepts: u32,
    k: u64,
    nk: u64,
    /// When it has 1 to 4 leaves, all percepts or comparisons: read without
    /// a loop or a branch.
    quad: Option<Quad>,
}

/// Up to four leaves, each read as `x ≥ t` on an input, maybe negated: a
/// percept is `x ≥ cut`; `x > t` is `x ≥ t⁺` (the next float above `t`),
/// `x < t` is `!(x ≥ t)` and `x ≤ t` is `!(x ≥ t⁺)` (inputs and thresholds
/// are finite, so these are exact). Slots past the rule's leaves repeat its
/// last one; `mask` keeps the rule's bits and `neg` flips the negated ones.
#[derive(Debug, Clone, Copy)]
struct Quad {
    input: [u32; 4],
    t: [f64; 4],
    neg: u32,
    mask: u32,
}

impl Quad {
    fn new(nodes: &[Node], leaves: &[u32], cut: f64) -> Option<Quad> {
        if !(1..=4).contains(&leaves.len()) {
            return None;
        }
        let mut q = Quad {
            input: [0; 4],
            t: [0.0; 4],
            neg: 0,
            mask: (1 << leaves.len()) - 1,
        };
        for j in 0..4 {
            let (input, t, neg) = threshold(&nodes[leaves[j.min(leaves.len() - 1)] as usize], cut)?;
            q.input[j] = input;
            q.t[j] = t;
            q.neg |= (neg as u32) << j;
        }
        q.neg &= q.mask;
        Some(q)
    }

    #[inline(always)]
    fn index(&self, inputs: &[f64]) -> u32 {
        let mut index = 0;
        for j in 0..4 {
            index |= ((inputs[self.input[j] as usize] >= self.t[j]) as u32) << j;
        }
        (index & self.mask) ^ self.neg
    }
}

/// A crisp leaf as one comparison, `(input, t, neg)`: its bit is
/// `(x ≥ t) != neg` for every finite input `x`. A percept is `x ≥ cut`;
/// `x > t` is `x ≥ t⁺` (the next float above `t`), `x < t` is `!(x ≥ t)`
/// and `x ≤ t` is `!(x ≥ t⁺)`; `up` rises and `down` falls monotonically,
/// in floating point too (rounding is monotone), so after the cut each is
/// one comparison with the first input at which it changes. `None` for the
/// other leaves (triangles, trapezoids, memberships that can be NaN).
pub(super) fn threshold(node: &Node, cut: f64) -> Option<(u32, f64, bool)> {
    Some(match *node {
        Node::Percept(i) => (i, cut, false),
        Node::Cmp(i, Compare::Ge, t) => (i, t, false),
        Node::Cmp(i, Compare::Gt, t) => (i, t.next_up(), false),
        Node::Cmp(i, Compare::Lt, t) => (i, t, true),
        Node::Cmp(i, Compare::Le, t) => (i, t.next_up(), true),
        Node::Member(i, m @ Membership::Up(..)) if monotone(m) => {
            (i, first_true(|x| m.eval(x) >= cut), false)
        }
        Node::Member(i, m @ Membership::Down(..)) if monotone(m) => {
            (i, first_true(|x| m.eval(x) < cut), true)
        }
        _ => return None,
    })
}

/// Whether `up`/`down` `m` is monotone and never NaN, so that its cut is one
/// threshold: `(x − a) / (b − a)` is only computed for `a < x < b`, where it
/// is finite exactly when `b − a` is (if `b − a` overflows, `x − a` can
/// too, and ∞/∞ is NaN).
fn monotone(m: Membership) -> bool {
    match m {
        Membership::Up(a, b) | Membership::Down(a, b) => (b - a).is_finite(),
        _ => false,
    }
}

/// The least finite `x` at which `holds`, a predicate that is false then true
/// as `x` increases, is true (`+∞` if never): a binary search over the
/// floats in order, so that `x ≥ first_true(holds)` is `holds(x)` for every
/// finite `x`, to the last bit.
fn first_true(holds: impl Fn(f64) -> bool) -> f64 {
    // Floats in order as integers: negatives reversed below the positives.
    let key = |x: f64| {
        let b = x.to_bits();
        if b >> 63 == 1 { !b } else { b | 1 << 63 }
    };
    let float = |k: u64| f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k });
    let (mut lo, mut hi) = (key(f64::MIN), key(f64::MAX));
    if holds(f64::MIN) {
        return f64::NEG_INFINITY;
    }
    if !holds(f64::MAX) {
        return f64::INFINITY;
    }
    // Invariant: !holds(float(lo)), holds(float(hi)).
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if holds(float(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    float(hi)
}

/// What the lazy strategy knows about one rule, stored in walk order (each
/// instance's rules together) so that walking an instance reads memory in
/// sequence.
#[derive(Debug, Clone, Copy)]
struct LazyBlock {
    /// The netlist's block.
    id: u32,
    /// Its truth table, when it has one (crisp mode, few leaves).
    lut: Option<Lut>,
    /// Otherwise its cone tape, `cone[tape.0..tape.1]`, and the gates with
    /// `Activate = T(Enable, values[k])`, `Quelch = T(Enable, values[nk])`.
    tape: (u32, u32),
    k: u32,
    nk: u32,
    /// The instances it calls, `walk` ranges in `Lazy::calls[kids.0..kids.1]`.
    kids: (u32, u32),
}

/// One instance on the walk's stack: its rules `walk[next..end]`.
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
    walk: Vec<LazyBlock>,
    /// Per call, the callee's rules as a `walk` range.
    calls: Vec<(u32, u32)>,
    /// The entry's rules as a `walk` range.
    entry: (u32, u32),
    /// Leaves of the tables: operation, input, parameter index.
    lut_leaves: Vec<(Op, u32, u32)>,
    /// One per gate, then the constants 0 and 1.
    pub values: Vec<f64>,
    /// The entry's first block, when the goal is its K (see [`Lazy::goal`]).
    goal_block: Option<u32>,
    /// Activation per block, and the blocks > 0 in block order.
    pub act: Vec<f64>,
    pub active: Vec<u32>,
    stack: Vec<Walk>,
}

impl Lazy {
    /// The plan, or `None` when the cone tapes would be much longer than the
    /// full tape.
    pub fn new(netlist: &Netlist, shape: Shape, options: &EvalOptions) -> Option<Lazy> {
        // The walk records active blocks as it meets them.
        if !shape.depth_first() {
            return None;
        }
        let nodes = &netlist.nodes;
        let n = nodes.len() as u32;
        let mut values = vec![0.0; nodes.len() + 2];
        values[nodes.len() + 1] = 1.0;
        for (i, node) in nodes.iter().enumerate() {
            if let Node::Const(c) = *node {
                values[i] = options.cut(c);
            }
        }
        let mut builder = TapeBuilder::new();
        let mut tables = Tables {
            leaves: Vec::new(),
            scratch: values.clone(),
            cone: Vec::new(),
            seen: vec![false; nodes.len()],
        };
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
        // The goal is normally the entry's first K, which every tick's walk
        // computes first anyway (its enable is 1): then it needs no tape.
        let entry_first = shape.blocks_of(shape.entry as usize)[0];
        let goal_is_first_k = shape.k[entry_first as usize] == netlist.goal;
        if !goal_is_first_k {
            collect(&[netlist.goal], GOAL, &mut mark, &mut cone_nodes);
        } else {
            cone_nodes.clear();
        }
        let goal_tape: Vec<Instr> = cone_nodes
            .iter()
            .filter_map(|&g| builder.instr(g, &nodes[g as usize]))
            .collect();
        let budget = 4 * nodes.len() + 1024;
        let mut cone = Vec::new();
        let mut walk = Vec::with_capacity(netlist.blocks.len());
        for i in 0..shape.inst_ranges.len() {
            for &b in shape.blocks_of(i) {
                let (k, nk) = (shape.k[b as usize], shape.nk[b as usize]);
                let kids = shape.kids[b as usize];
                if options.mode == Mode::Crisp
                    && let Some(lut) = tables.lut(nodes, k, nk, options, &mut builder)
                {
                    // Computes no gate, so later cones must not count on it.
                    walk.push(LazyBlock {
                        id: b,
                        lut: Some(lut),
                        tape: (0, 0),
                        k,
                        nk,
                        kids,
                    });
                    continue;
                }
                collect(&[k, nk], i as u32, &mut mark, &mut cone_nodes);
                let start = cone.len() as u32;
                cone.extend(
                    cone_nodes
                        .iter()
                        .filter_map(|&g| builder.instr(g, &nodes[g as usize])),
                );
                walk.push(LazyBlock {
                    id: b,
                    lut: None,
                    tape: (start, cone.len() as u32),
                    k,
                    nk,
                    kids,
                });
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
            walk,
            calls: shape
                .children
                .iter()
                .map(|&c| shape.inst_ranges[c as usize])
                .collect(),
            entry: shape.inst_ranges[shape.entry as usize],
            lut_leaves: tables.leaves,
            goal_block: goal_is_first_k.then_some(entry_first),
            stack: Vec::with_capacity(shape.inst_ranges.len() + 1),
            values,
            act: vec![0.0; count],
            active: Vec::with_capacity(count),
        })
    }

    /// The goal's value in the last tick; `gate` is the netlist's goal. When
    /// it is the entry's first K, it is that rule's activation, `T(1, K) = K`.
    pub fn goal(&self, gate: u32) -> f64 {
        match self.goal_block {
            Some(b) => self.act[b as usize],
            None => self.values[gate as usize],
        }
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
            walk,
            calls,
            entry,
            lut_leaves,
            values,
            act,
            active,
            stack,
            ..
        } = self;
        for &b in active.iter() {
            act[b as usize] = 0.0;
        }
        active.clear();
        exec::<N, CRISP>(goal_tape, params, inputs, values, threshold);
        stack.clear();
        stack.push(Walk {
            next: entry.0,
            end: entry.1,
            enable: 1.0,
        });
        while let Some(Walk {
            mut next,
            end,
            enable,
        }) = stack.pop()
        {
            // One instance, its position and enable in registers.
            let mut e = enable;
            while next < end {
                let blk = walk[next as usize];
                next += 1;
                let a;
                (a, e) = match blk.lut {
                    Some(lut) => {
                        let (k, nk) = lut.bits(lut_leaves, params, inputs, threshold);
                        // T(e, 1) = e and T(e, 0) = 0 exactly, for every norm.
                        (if k { e } else { 0.0 }, if nk { e } else { 0.0 })
                    }
                    None => {
                        let tape = &cone[blk.tape.0 as usize..blk.tape.1 as usize];
                        exec::<N, CRISP>(tape, params, inputs, values, threshold);
                        let (k, nk) = (values[blk.k as usize], values[blk.nk as usize]);
                        (N::and(e, k), N::and(e, nk))
                    }
                };
                if a > 0.0 {
                    act[blk.id as usize] = a;
                    active.push(blk.id);
                    if blk.kids.0 < blk.kids.1 {
                        // The callees next, then the rest of this instance
                        // (unless every later rule is T(0, K) = 0); pushed
                        // in reverse so active blocks stay in block order.
                        if e != 0.0 && next < end {
                            stack.push(Walk {
                                next,
                                end,
                                enable: e,
                            });
                        }
                        for &(start, end) in
                            calls[blk.kids.0 as usize..blk.kids.1 as usize].iter().rev()
                        {
                            stack.push(Walk {
                                next: start,
                                end,
                                enable: a,
                            });
                        }
                        break;
                    }
                }
                if e == 0.0 {
                    // Every later rule's activation is T(0, K) = 0.
                    break;
                }
            }
        }
        blender.blend(active, act, outputs);
    }
}

impl Lut {
    /// K and !K for this tick's inputs.
    #[inline(always)]
    fn bits(
        &self,
        leaves: &[(Op, u32, u32)],
        params: &[[f64; 4]],
        inputs: &[f64],
        threshold: f64,
    ) -> (bool, bool) {
        if let Some(quad) = &self.quad {
            let index = quad.index(inputs);
            return (self.k >> index & 1 == 1, self.nk >> index & 1 == 1);
        }
        let mut index = 0;
        let (start, mid, end) = (self.leaves.0, self.percepts, self.leaves.1);
        for (j, &(_, input, _)) in leaves[start as usize..mid as usize].iter().enumerate() {
            index |= ((inputs[input as usize] >= threshold) as u32) << j;
        }
        for (j, &(op, input, p)) in leaves[mid as usize..end as usize].iter().enumerate() {
            let bit =
                leaf::<true>(op, inputs[input as usize], params[p as usize], threshold) == 1.0;
            index |= (bit as u32) << (mid - start + j as u32);
        }
        (self.k >> index & 1 == 1, self.nk >> index & 1 == 1)
    }
}

/// Builds the crisp rules' truth tables.
struct Tables {
    leaves: Vec<(Op, u32, u32)>,
    /// Gate values while tabulating (constants in place).
    scratch: Vec<f64>,
    cone: Vec<u32>,
    seen: Vec<bool>,
}

impl Tables {
    /// The table of the rule with these K and !K gates, or `None` when its
    /// condition reads more than [`LUT_LEAVES`] leaves.
    fn lut(
        &mut self,
        nodes: &[Node],
        k: u32,
        nk: u32,
        options: &EvalOptions,
        builder: &mut TapeBuilder,
    ) -> Option<Lut> {
        // The cone, in index order (operands first).
        self.cone.clear();
        let mut todo = vec![k, nk];
        while let Some(g) = todo.pop() {
            if g as usize >= nodes.len() || self.seen[g as usize] {
                continue;
            }
            self.seen[g as usize] = true;
            self.cone.push(g);
            todo.extend(nodes[g as usize].operands());
        }
        for &g in &self.cone {
            self.seen[g as usize] = false;
        }
        self.cone.sort_unstable();
        let mut leaves: Vec<u32> = self
            .cone
            .iter()
            .copied()
            .filter(|&g| {
                matches!(
                    nodes[g as usize],
                    Node::Percept(_) | Node::Member(..) | Node::Cmp(..)
                )
            })
            .collect();
        // Percepts first: the walk reads them in a loop of their own.
        leaves.sort_by_key(|&g| !matches!(nodes[g as usize], Node::Percept(_)));
        let percepts = leaves
            .iter()
            .filter(|&&g| matches!(nodes[g as usize], Node::Percept(_)))
            .count() as u32;
        if leaves.len() > LUT_LEAVES {
            return None;
        }
        let (mut kt, mut nkt) = (0u64, 0u64);
        for index in 0..1u64 << leaves.len() {
            for (j, &g) in leaves.iter().enumerate() {
                self.scratch[g as usize] = bool01(index >> j & 1 == 1);
            }
            for &g in &self.cone {
                // Leaves hold this index's bits, constants their cut value.
                let scratch = &self.scratch;
                if let Some(v) = gate(&nodes[g as usize], options.tnorm, |x| scratch[x as usize]) {
                    self.scratch[g as usize] = v;
                }
            }
            kt |= ((self.scratch[k as usize] == 1.0) as u64) << index;
            nkt |= ((self.scratch[nk as usize] == 1.0) as u64) << index;
        }
        let start = self.leaves.len() as u32;
        for &g in &leaves {
            let ins = builder.instr(g, &nodes[g as usize])?;
            self.leaves.push((ins.op, ins.a, ins.b));
        }
        let quad = Quad::new(nodes, &leaves, options.cut);
        Some(Lut {
            leaves: (start, self.leaves.len() as u32),
            percepts: start + percepts,
            k: kt,
            nk: nkt,
            quad,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::first_true;
    use trc_ir::Membership;

    /// `x ≥ first_true(p)` is `p(x)` for monotone `p`, at and around the
    /// threshold, for the membership functions and cuts the walk tabulates.
    #[test]
    fn first_true_is_the_exact_threshold() {
        let mut seed = 0x5EEDu64;
        let mut unit = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let a = unit() * 4.0 - 2.0;
            let b = a + unit() * unit() * 3.0;
            let cut = [1.0, 0.5, unit()][(unit() * 3.0) as usize % 3].max(1e-9);
            for m in [Membership::Up(a, b), Membership::Down(a, b)] {
                let holds = |x: f64| match m {
                    Membership::Up(..) => m.eval(x) >= cut,
                    _ => m.eval(x) < cut,
                };
                let t = first_true(holds);
                let mut probes = vec![a, b, t, -0.0, 0.0, a - 1.0, b + 1.0];
                let mut x = t;
                for _ in 0..4 {
                    x = x.next_down();
                    probes.push(x);
                }
                let mut x = t;
                for _ in 0..4 {
                    x = x.next_up();
                    probes.push(x);
                }
                probes.extend((0..50).map(|_| a - 1.0 + unit() * (b - a + 2.0)));
                for x in probes.into_iter().filter(|x| x.is_finite()) {
                    assert_eq!(x >= t, holds(x), "{m:?} cut {cut} at {x} (threshold {t})");
                }
            }
        }
    }
}
