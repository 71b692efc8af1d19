//! Recognises the EISA shape that `lower` produces, which the chain engine
//! and the JIT rely on: every instance's blocks chained (each block enabled
//! by the previous one's Quelch, the first by the caller's Activate or the
//! constant 1), each Activate and Quelch computing `T(Enable, x)` for some
//! gate `x`, and the instances a tree of callers under the entry.
//!
//! A hand-edited netlist of another shape is still evaluated correctly: the
//! strategies that need the shape decline it and the full tape runs.
//!
//! Row chains and selectors (CONTRACT-2 §6) are gates to the shape, whose
//! blocks' inputs they may be. What is not the chain walk's stays out of
//! it: held bindings (state) and gated outputs (an activation that is not
//! the block's) are `carry`'s, whose stateless copy has neither, so a
//! netlist that still holds them is declined here.

use trc_ir::{Netlist, Node};

#[derive(Debug, Clone)]
pub(super) struct Shape {
    /// Per block, `k[b]` with `Activate = T(Enable, k[b])` and `nk[b]` with
    /// `Quelch = T(Enable, nk[b])`: gate indices, or `nodes.len()` and
    /// `nodes.len() + 1` for the constants 0 and 1.
    pub k: Vec<u32>,
    pub nk: Vec<u32>,
    /// Per block, whether its Activate (`k_first`) or Quelch (`nk_first`)
    /// is `And(x, Enable)`, the partner first: `min` returns its second
    /// operand on a tie, so on `-0` against `+0` the operands' order shows.
    pub k_first: Vec<bool>,
    pub nk_first: Vec<bool>,
    /// Per block, the instance whose chain it is in.
    pub owner: Vec<u32>,
    /// Each instance's blocks, `inst_blocks[inst_ranges[i].0..inst_ranges[i].1]`.
    pub inst_blocks: Vec<u32>,
    pub inst_ranges: Vec<(u32, u32)>,
    /// Per block, the instances it calls, `children[kids[b].0..kids[b].1]`,
    /// ordered by their first block.
    pub kids: Vec<(u32, u32)>,
    pub children: Vec<u32>,
    pub entry: u32,
}

/// `Some((x, first))` when gate `node` of `nodes` computes exactly
/// `T(value(enable), value(x))`, as `And(x, enable)` when `first`; `x` is
/// `nodes.len()` or `+ 1` for the constants 0 and 1. What the chain walks
/// compute for a block's Activate or Quelch from its Enable.
pub(super) fn partner(nodes: &[Node], node: u32, enable: u32) -> Option<(u32, bool)> {
    let n = nodes.len() as u32;
    let (zero, one) = (n, n + 1);
    let is_const = |id: u32, v: f64| matches!(nodes[id as usize], Node::Const(c) if c.to_bits() == v.to_bits());
    if is_const(enable, 1.0) {
        Some((node, false))
    } else if node == enable {
        Some((one, false))
    } else if is_const(node, 0.0) {
        Some((zero, false))
    } else {
        match nodes[node as usize] {
            Node::And(a, b) if a == enable => Some((b, false)),
            Node::And(a, b) if b == enable => Some((a, true)),
            _ => None,
        }
    }
}

impl Shape {
    pub fn of(netlist: &Netlist) -> Option<Shape> {
        // Row chains and selectors (CONTRACT-2 §6) are gates like any other
        // for the fast engines (`super::reads`). Held bindings are state and
        // gated outputs an activation that is not the block's: both are
        // `carry`'s, whose copy has neither; a netlist still holding them
        // was not split, and is declined.
        if !netlist.tables.held.is_empty() || !netlist.tables.gated.is_empty() {
            return None;
        }
        let nodes = &netlist.nodes;
        let partner = |node: u32, enable: u32| partner(nodes, node, enable);
        let is_one =
            |id: u32| matches!(nodes[id as usize], Node::Const(c) if c.to_bits() == 1f64.to_bits());

        let instances = &netlist.instances;
        let entry = instances.iter().position(|i| i.caller.is_none())? as u32;
        if !is_one(instances[entry as usize].enable) {
            return None;
        }
        let blocks = netlist.blocks.len();
        let mut owner = vec![u32::MAX; blocks];
        let mut inst_blocks = Vec::with_capacity(blocks);
        let mut inst_ranges = Vec::with_capacity(instances.len());
        let (mut k, mut nk) = (vec![0; blocks], vec![0; blocks]);
        let (mut k_first, mut nk_first) = (vec![false; blocks], vec![false; blocks]);
        for (i, inst) in instances.iter().enumerate() {
            let start = inst_blocks.len() as u32;
            let mut enable = inst.enable;
            match inst.caller {
                None if i as u32 != entry => return None,
                Some(c) if netlist.blocks[c as usize].activate != inst.enable => return None,
                _ => {}
            }
            for &b in &inst.blocks {
                let block = &netlist.blocks[b as usize];
                if owner[b as usize] != u32::MAX || block.enable != enable {
                    return None;
                }
                owner[b as usize] = i as u32;
                (k[b as usize], k_first[b as usize]) = partner(block.activate, enable)?;
                (nk[b as usize], nk_first[b as usize]) = partner(block.quelch, enable)?;
                enable = block.quelch;
                inst_blocks.push(b);
            }
            inst_ranges.push((start, inst_blocks.len() as u32));
        }
        if owner.contains(&u32::MAX) {
            return None;
        }

        // Sub-sequence instances per calling block, ordered by their first block.
        let mut by_caller: Vec<(u32, u32, u32)> = instances
            .iter()
            .enumerate()
            .filter_map(|(i, inst)| Some((inst.caller?, inst.blocks[0], i as u32)))
            .collect();
        by_caller.sort_unstable();
        let mut children = Vec::with_capacity(by_caller.len());
        let mut kids = vec![(0, 0); blocks];
        let mut at = 0;
        for (b, range) in kids.iter_mut().enumerate() {
            let start = children.len() as u32;
            while at < by_caller.len() && by_caller[at].0 == b as u32 {
                children.push(by_caller[at].2);
                at += 1;
            }
            *range = (start, children.len() as u32);
        }
        // Every instance must be reachable from the entry (a tree of callers).
        let mut seen = 1usize;
        let mut todo = vec![entry];
        while let Some(i) = todo.pop() {
            for &b in &instances[i as usize].blocks {
                let (s, e) = kids[b as usize];
                seen += (e - s) as usize;
                todo.extend_from_slice(&children[s as usize..e as usize]);
            }
            if seen > instances.len() {
                return None;
            }
        }
        if seen != instances.len() {
            return None;
        }
        Some(Shape {
            k,
            nk,
            k_first,
            nk_first,
            owner,
            inst_blocks,
            inst_ranges,
            kids,
            children,
            entry,
        })
    }

    /// Whether walking the instances depth-first (each block, then the
    /// walks of the instances it calls, then the next block) meets the
    /// blocks in index order, as `lower` numbers them: the order in which
    /// the reference blends the actions, which the walks that record blocks
    /// as they go (the JIT) must keep.
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    pub fn depth_first(&self) -> bool {
        let mut expected = 0u32;
        let mut stack = vec![(self.entry, 0usize)];
        while let Some((inst, pos)) = stack.pop() {
            let Some(&b) = self.blocks_of(inst as usize).get(pos) else {
                continue;
            };
            if b != expected {
                return false;
            }
            expected += 1;
            stack.push((inst, pos + 1));
            let (s, e) = self.kids[b as usize];
            stack.extend(
                self.children[s as usize..e as usize]
                    .iter()
                    .rev()
                    .map(|&c| (c, 0)),
            );
        }
        expected as usize == self.k.len()
    }

    /// The instances block `b` calls, ordered by their first block.
    // Only the JIT walks the callees, so without it nothing calls this.
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    pub fn callees(&self, b: u32) -> &[u32] {
        let (s, e) = self.kids[b as usize];
        &self.children[s as usize..e as usize]
    }

    /// The instance's blocks in chain order.
    pub fn blocks_of(&self, inst: usize) -> &[u32] {
        let (s, e) = self.inst_ranges[inst];
        &self.inst_blocks[s as usize..e as usize]
    }
}
