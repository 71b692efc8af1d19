//! The JIT strategy: the netlist compiled to machine code with Cranelift, so
//! that a tick runs no interpreter at all.
//!
//! Why generated code: an interpreted tape pays a loop, a dispatch or a
//! table read per gate, per rule and per channel, which is most of a small
//! program's tick (bar_grab.tr's fuzzy tick was ≈ 550 instructions on the
//! chain plan against ≈ 40 for the same logic written in Rust) and most of
//! a crisp walk's cost per rule. Here every gate is one or two instructions
//! with its operands in registers, every input index and threshold an
//! immediate, and the crisp walk a chain of branches.
//!
//! - **Fuzzy**: straight-line code. Gates in index order as they are
//!   first needed (operands first), each EISA block's `A = T(E, K)` and
//!   `E' = T(E, !K)` carrying the enable in a register, each action's
//!   contribution added to its channel's running sum as soon as its block's
//!   activation is known (a block deep in its chain whose activation is
//!   exactly 0 jumps over its actions, which add nothing:
//!   [`Emit::skip_if_inactive`]), then each channel settled. Everything is written
//!   to `act` (every block) and `out` (commands, the goal, faults). Past
//!   [`FUZZY_CHUNK`] blocks the code is split into functions of that many
//!   blocks, which hand the open instances' enables and the channels' sums
//!   on through a state buffer. Min and max are `minsd`/`maxsd`; every
//!   other choice is an integer `cmov` on the floats' bits, never a branch
//!   (but the rare fault's, to a cold block).
//! - **Crisp**: every truth value is 0 or 1, so gates are `i8` bits (`&`,
//!   `|`, `^ 1`; `very` and `somewhat` are the identity on 0 and 1) and the
//!   walk is code: a rule's bits, then a branch to the next rule or to its
//!   firing, which records the block (`act[b] = 1`, `active[1 + n++] = b`),
//!   writes its computed action values to `out`, and calls the
//!   sub-sequences it enables. Rules after the first true one are never
//!   reached. Each instance's chain is split into functions of
//!   [`GROUP_RULES`] rules (a group returns whether the walk goes on past
//!   it), because register allocation is superlinear in a function's size;
//!   so compiling is linear in the program. Within a group a gate computed
//!   by an earlier rule (whose code dominates the later rules') is reused.
//!   The blend runs in Rust over the recorded blocks
//!   ([`Actions::crisp`](super::Actions)).
//!
//! Arithmetic (CONTRACT-2 §4): numeric gates are `f64` values in both
//! modes, computed where a cone first needs them, never cut. `Compare` is
//! an `fcmp` (false on NaN for every operator: `!=` is `one`), `MemberOf`
//! a membership of the computed number (0 for NaN, cut in crisp mode like
//! `Member`), `now` the tick's time, a parameter of every function. `sin`,
//! `cos`, `atan2` and `hypot` call the reference's own `libm` functions
//! ([`Libm`]). A numeric gate that several functions need is computed once
//! per tick and cached ([`Sharing`]). A computed action value contributes
//! `A · v`, `v` replaced by 0 when not finite, which is a fault when `A >
//! 0`: fuzzy code records it in `out` (a branch to a cold block), crisp
//! code leaves the raw value to the blend in Rust. Each channel's command
//! is settled as [`settle`](crate::eval::settle) settles it (its range,
//! declared or not).
//!
//! Tables (CONTRACT-2 §6): a row chain and a selector are gates whose
//! operands are lists ([`super::reads`]), computed where a cone needs them
//! like any gate. Fuzzy, both are the reference's fold (`c > best`, an
//! ordered `fcmp`, and integer selects: [`Emit::first_max`]); crisp, the
//! conditions are bits and the fold a tree of pairs ([`Emit::first_true`]).
//! A selector folds its chain's conditions itself, so no pick is carried
//! between gates or functions.
//!
//! Exactness: every operation is the reference's IEEE operation on the
//! same operands in the same order (`a + b − ab` as `(a + b) − (a·b)`, no
//! fused multiply-add, no reassociation), or a sequence proven to give the
//! same bits: `a < b ? a : b` is one `minsd`; memberships are clamps of the
//! reference's quotient ([`Emit::member`]); `minimum` and `maximum` are
//! `minsd`/`maxsd` pairs with the reference's NaN ([`Emit::minimum`]). So
//! the results equal the reference [`Evaluator`](crate::Evaluator) to the
//! bit; `engines_match` and `jit_arith` check it.
//!
//! Safety: the generated code reads `inputs[i]` for input indices `i`
//! checked against the netlist before compiling (`Netlist::validate`), writes `act[b]`
//! for the netlist's blocks, `active[0]` and `active[1 + j]` (each block is
//! recorded at most once per tick: the code has no loops), `out[j]` for `j <
//! Out::len` (a fault at most once per computed action value), and in
//! fuzzy mode `state[j]` for `j < instances + 3 · channels` (in place of
//! `active`). [`Jit::run`] hands it buffers of those lengths and
//! asserts the inputs'. Code of a stateful netlist (`carry`'s
//! [`StateReads`]) also reads the state's slots, and writes the four of
//! each `or_while`/`min_time` register it ends, through the address in
//! `out`'s last word, which the engine writes before every run of such
//! code ([`Jit::hand`], [`Index::hand`]) after asserting there are as many
//! slots as the code reads or writes. Crisp code calls itself as deep as sub-sequences
//! nest, at most [`MAX_DEPTH`] frames; code whose deepest path of frames,
//! as compiled (plus [`LIBM_STACK`] where it calls `libm`), exceeds
//! [`STACK_BUDGET`] is not used, and stack probes make
//! any overflow fault on the guard page (a 250-deep walk of 64-rule groups
//! runs on a 512 KiB stack: `engines_match`).

use std::sync::Arc;

use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::{
    AbiParam, BlockArg, FuncRef, InstBuilder, JumpTableData, MemFlagsData, Signature, Type, Value,
    types,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module, default_libcall_names};
use rustc_hash::FxHashMap;

use super::carry::StateReads;
use super::shape::Shape;
use super::{Actions, reads};
use crate::eval::{Blend, EvalOptions, Mode, TNorm};
use trc_ir::{ActionValue, BinaryOp, Compare, Membership, Netlist, Node, UnaryOp};

/// `(inputs, act, active, out, time)`; the tick returns 0, a crisp group
/// whether the walk goes on past it.
type TickFn = unsafe extern "C" fn(*const f64, *mut f64, *mut u32, *mut f64, f64) -> usize;

/// The generated code, kept alive (and freed) with the module that owns it.
struct Code {
    module: Option<JITModule>,
    tick: TickFn,
}

// SAFETY: after `finalize_definitions` the module is never used again but
// to free its memory in `drop`, which takes `&mut self`; the code itself is
// immutable and reentrant (it writes only through the pointers it is given),
// so sharing it between threads, or moving it, is sound.
unsafe impl Send for Code {}
unsafe impl Sync for Code {}

impl Drop for Code {
    fn drop(&mut self) {
        if let Some(module) = self.module.take() {
            // SAFETY: every `Jit` holding `tick` holds this `Code` through an
            // `Arc`, so no one can call it any more.
            unsafe { module.free_memory() };
        }
    }
}

impl std::fmt::Debug for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Code(..)")
    }
}

#[derive(Debug, Clone)]
pub(super) struct Jit {
    code: Arc<Code>,
    crisp: bool,
    inputs: usize,
    /// Activation per block (crisp: 1 for the recorded blocks, else 0).
    pub act: Vec<f64>,
    /// Crisp: how many blocks fired, then those blocks in block order.
    active: Vec<u32>,
    /// Fuzzy, between chunks: each instance's running enable, then each
    /// channel's Σ A·v, Σ A and best A.
    state: Vec<f64>,
    /// Fuzzy: the commands, then (both modes) the goal, then (crisp) each
    /// computed action value of the fired blocks, or (fuzzy) the faults:
    /// their count and each one's output index and value, then the shared
    /// gates' cache (see [`Out`]).
    out: Vec<f64>,
    out_at: Out,
    /// The number of the last tick (crisp, for the cache).
    ticks: u64,
    /// How many slots of the state the code reads (`carry`'s leaves, read
    /// in place: [`StateReads`]); 0 for code that reads none.
    need: usize,
    /// Whether the code ends the tick's registers itself (fuzzy code with
    /// [`StateReads::registers`]).
    updates: bool,
}

/// Writes the address of the state's `slots` where code reading the state
/// finds it (`out[at.state()]`), after checking there are as many as it
/// reads or writes.
#[inline(always)]
fn hand_state(out: &mut [f64], at: Out, need: usize, slots: &mut [f64]) {
    if at.state {
        assert!(slots.len() >= need, "a state made for this netlist");
        out[at.state()] = f64::from_bits(slots.as_mut_ptr() as usize as u64);
    }
}

/// Where the code writes in `out`: the commands (fuzzy) and the goal,
/// then (crisp) each computed action value of the fired blocks or (fuzzy)
/// the faults, then the cache of the numeric gates that several functions
/// need ([`Sharing`]): the tick's number, and per shared gate the number
/// of the tick it was last computed in (crisp) and its value.
#[derive(Debug, Clone, Copy)]
struct Out {
    channels: usize,
    /// Computed action values.
    values: usize,
    /// Shared numeric gates.
    shared: usize,
    /// Whether the code reads CONTRACT-2 §5's state (`carry`): then the
    /// last word is the address of the state's slots, set each tick.
    state: bool,
}

impl Out {
    fn goal(self) -> usize {
        self.channels
    }

    /// Crisp: computed action value `slot` of a fired block.
    fn value(self, slot: u32) -> usize {
        self.channels + 1 + slot as usize
    }

    /// Fuzzy: the number of faults, a 64-bit integer...
    fn fault_count(self) -> usize {
        self.channels + 1
    }

    /// ... then fault `k`'s output index (a 64-bit integer) and value, from
    /// here on, two words per fault.
    fn faults(self) -> usize {
        self.channels + 2
    }

    /// The tick's number (a 64-bit integer, from 1), which crisp code
    /// compares with a shared gate's stamp.
    fn tick(self) -> usize {
        self.faults() + 2 * self.values
    }

    /// Shared gate `slot`'s stamp (crisp: the tick its value is from).
    fn stamp(self, slot: u32) -> usize {
        self.tick() + 1 + 2 * slot as usize
    }

    /// ... and its value.
    fn cached(self, slot: u32) -> usize {
        self.stamp(slot) + 1
    }

    /// The address of the state's slots (a pointer-sized integer), when
    /// the code reads the state.
    fn state(self) -> usize {
        self.tick() + 1 + 2 * self.shared
    }

    fn len(self) -> usize {
        self.state() + usize::from(self.state)
    }
}

impl Jit {
    /// Compiles the netlist, or `None` when it is not in the shape the walk
    /// relies on, is too large for the code's offsets, or Cranelift fails
    /// (for instance on a host it does not support).
    pub fn new(
        netlist: &Netlist,
        shape: &Shape,
        options: &EvalOptions,
        reads: StateReads,
    ) -> Option<Jit> {
        let crisp = options.mode == Mode::Crisp;
        if netlist.validate().is_err() || !ordered(netlist, shape) || !fits(netlist) {
            return None;
        }
        let need = reads.need()?;
        let effort = if crisp { Effort::Quick } else { Effort::Full };
        let layout = Layout::new(netlist, shape, crisp)?;
        let out_at = Out {
            channels: netlist.channels.len(),
            values: crate::eval::fault_capacity(netlist),
            shared: layout.sharing.count,
            state: reads.any(),
        };
        let tick = compile(effort, |module| {
            define(module, netlist, shape, options, &layout, out_at, reads)
        })?;
        let blocks = netlist.blocks.len();
        Some(Jit {
            crisp,
            need,
            updates: !crisp && !reads.registers.is_empty(),
            inputs: netlist.inputs.len().min(reads.own),
            act: vec![0.0; blocks],
            active: vec![0; if crisp { blocks + 1 } else { 0 }],
            state: if crisp {
                Vec::new()
            } else {
                vec![0.0; netlist.instances.len() + 3 * netlist.channels.len()]
            },
            out: vec![0.0; out_at.len()],
            out_at,
            ticks: 0,
            code: Arc::new(tick),
        })
    }

    /// The state's `slots`, which code compiled with [`StateReads`] reads
    /// (and writes) in the next [`Self::run`]: to be called before every
    /// run of such code.
    #[inline]
    pub fn hand(&mut self, slots: &mut [f64]) {
        hand_state(&mut self.out, self.out_at, self.need, slots);
    }

    /// One tick at `time`: the code, then (crisp) the blend of the blocks
    /// it fired or (fuzzy) the faults it recorded, into `actions`; code
    /// that reads the state after [`Self::hand`].
    #[inline]
    pub fn run(&mut self, inputs: &[f64], time: f64, actions: &mut Actions) {
        assert!(inputs.len() >= self.inputs, "one value per netlist input");
        let third = if self.crisp {
            for &b in fired(&self.active) {
                self.act[b as usize] = 0.0;
            }
            if self.out_at.shared > 0 {
                self.next_tick();
            }
            self.active.as_mut_ptr()
        } else {
            self.state.as_mut_ptr().cast()
        };
        // SAFETY: the buffers have the lengths the code was compiled for
        // (see the module's documentation), `inputs` at least as many
        // values as the netlist has inputs, and the state's slots, whose
        // address `out` holds when the code reads them, as many as it reads:
        // such code is only in a `JitEngine` with a carry, which hands it
        // the tick's state before every run.
        unsafe {
            (self.code.tick)(
                inputs.as_ptr(),
                self.act.as_mut_ptr(),
                third,
                self.out.as_mut_ptr(),
                time,
            )
        };
        if self.crisp {
            let values = self.out.get(self.out_at.value(0)..).unwrap_or(&[]);
            actions.crisp(fired(&self.active), values);
        } else if self.out_at.values > 0 {
            self.faults(actions);
        }
    }

    /// A new tick: every cached gate is stale.
    fn next_tick(&mut self) {
        self.ticks += 1;
        self.out[self.out_at.tick()] = f64::from_bits(self.ticks);
    }

    /// Fuzzy: the faults the code recorded.
    #[inline(never)]
    fn faults(&self, actions: &mut Actions) {
        actions.take_faults(&self.out[self.out_at.fault_count()..]);
    }

    pub fn is_crisp(&self) -> bool {
        self.crisp
    }

    /// Whether the code ends the registers itself: then a tick is the code
    /// alone ([`StateReads::registers`]).
    pub fn updates(&self) -> bool {
        self.updates
    }

    /// Crisp: the blocks that fired in the last tick, in block order.
    pub fn fired(&self) -> &[u32] {
        fired(&self.active)
    }

    /// Fuzzy: the blended commands of the last tick.
    pub fn commands(&self) -> &[f64] {
        &self.out[..self.out_at.channels]
    }

    pub fn goal(&self) -> f64 {
        self.out[self.out_at.goal()]
    }
}

/// The blocks recorded in `active` (its count, then the blocks; empty in
/// fuzzy mode).
fn fired(active: &[u32]) -> &[u32] {
    match active.split_first() {
        Some((&n, rest)) => &rest[..(n as usize).min(rest.len())],
        None => &[],
    }
}

/// Blocks numbered depth-first (each instance's blocks ascending, a caller
/// ending its instance's run of blocks, its callees right after it) and
/// actions in block order: then the walk meets blocks, and each channel its
/// contributions, in the reference's order.
fn ordered(netlist: &Netlist, shape: &Shape) -> bool {
    shape.depth_first() && super::chain::Chain::wants(netlist, shape).is_some()
}

/// Every offset the code uses fits its 32-bit displacement (the indices
/// themselves are checked by [`Netlist::validate`], which the JIT requires:
/// generated code has no bounds checks).
fn fits(netlist: &Netlist) -> bool {
    let max = (i32::MAX / 8) as usize;
    netlist.inputs.len() < max
        && netlist.blocks.len() < max
        && netlist.instances.len() + 3 * netlist.channels.len() < max
        && netlist.channels.len() + 3 + 2 * (netlist.actions.len() + netlist.nodes.len()) < max
}

/// A crisp walk's code is split into functions of at most this many rules
/// of one instance: Cranelift's register allocator is superlinear in a
/// function's size (one function for 10 000 rules took seconds), and a
/// group this size compiles in well under a millisecond.
const GROUP_RULES: usize = 64;

/// Fuzzy code for more blocks than this is split into functions of this
/// many blocks, which pass the running enables and the channels' sums
/// through memory: one straight-line function for 10 000 rules compiled in
/// a second and, its registers spilled all over, ticked slower than the
/// interpreted tape.
const FUZZY_CHUNK: usize = 128;

/// Fuzzy code whose function adds more contributions than this stores
/// each channel's running sums as it goes (see `Emit::eager`).
const EAGER_SUMS: usize = 16;

/// A function of more gates than this (a group or chunk of rules with huge
/// conditions) is not compiled: a function's compile time grows faster
/// than its size (two rules of 49 000 gates each took 1.9 s), and the
/// interpreted plans run such programs at no cost to set up.
const MAX_FUNCTION_GATES: usize = 8_192;

/// Sub-sequences nested deeper than this are not compiled (each level is one
/// call frame of the generated code, on the ticking thread's stack).
const MAX_DEPTH: usize = 256;

/// Code that could use more of the ticking thread's stack than this, on its
/// deepest path of calls (the frames as compiled), is not used: an eighth of
/// the 2 MiB a Rust thread gets by default. Stack probes are on besides, so
/// that even a frame larger than the guard page faults on it rather than
/// writing past it.
const STACK_BUDGET: usize = 256 * 1024;

/// A crisp walk's group: rules `start..end` of instance `inst`'s chain.
#[derive(Debug, Clone, Copy)]
struct Group {
    inst: u32,
    start: u32,
    end: u32,
}

impl Group {
    fn rules(self, shape: &Shape) -> &[u32] {
        &shape.blocks_of(self.inst as usize)[self.start as usize..self.end as usize]
    }

    /// The instances its rules call, in rule order.
    fn callees(self, shape: &Shape) -> impl Iterator<Item = u32> + '_ {
        self.rules(shape)
            .iter()
            .flat_map(|&b| shape.callees(b).iter().copied())
    }
}

/// How hard Cranelift works on a module's code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Effort {
    /// The crisp walk's code is a rule's compares and a branch, with few
    /// values live at once: the optimiser and the backtracking register
    /// allocator gained nothing in ticks on the 10 000-rule bench programs
    /// (within noise) and took three times the compile time.
    Quick,
    /// Fuzzy code and a table's index: optimised, bar_grab.tr's fuzzy tick
    /// is about twice as fast, mostly by sharing constants and keeping
    /// values in registers.
    Full,
}

/// A module of code, with `define` declaring and defining its functions and
/// naming the one to call.
fn compile(effort: Effort, define: impl FnOnce(&mut JITModule) -> Option<FuncId>) -> Option<Code> {
    let mut flags = settings::builder();
    let (opt, allocator) = match effort {
        Effort::Quick => ("none", "single_pass"),
        Effort::Full => ("speed", "backtracking"),
    };
    flags.set("opt_level", opt).ok()?;
    flags.set("regalloc_algorithm", allocator).ok()?;
    let verify = if cfg!(debug_assertions) {
        "true"
    } else {
        "false"
    };
    flags.set("enable_verifier", verify).ok()?;
    flags.set("use_colocated_libcalls", "false").ok()?;
    flags.set("is_pic", "false").ok()?;
    let isa = cranelift_native::builder()
        .ok()?
        .finish(settings::Flags::new(flags))
        .ok()?;
    let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
    for f in Libm::ALL {
        builder.symbol(f.name(), f.address());
    }
    let mut module = JITModule::new(builder);
    let built = define(&mut module);
    let Some(tick) = built.filter(|_| module.finalize_definitions().is_ok()) else {
        // SAFETY: nothing of this module's code was handed out.
        unsafe { module.free_memory() };
        return None;
    };
    let raw = module.get_finalized_function(tick);
    // SAFETY: the function was built with this signature (four pointers and
    // a double in, one pointer-sized integer out) in the host's default
    // calling convention, which is `extern "C"`.
    let tick = unsafe { std::mem::transmute::<*const u8, TickFn>(raw) };
    Some(Code {
        module: Some(module),
        tick,
    })
}

/// Declares and defines every function; the tick's id.
/// How the code is split into functions, and the numeric gates they share.
struct Layout {
    /// Crisp: each instance's chain in groups, `groups[inst_groups[i]..]`.
    groups: Vec<Group>,
    inst_groups: Vec<(u32, u32)>,
    /// Fuzzy: the blocks in chunks, when there is more than one.
    chunks: Vec<(u32, u32)>,
    sharing: Sharing,
}

impl Layout {
    /// `None` when sub-sequences nest deeper than [`MAX_DEPTH`] (crisp).
    fn new(netlist: &Netlist, shape: &Shape, crisp: bool) -> Option<Layout> {
        let mut groups = Vec::new();
        let mut inst_groups = Vec::with_capacity(shape.inst_ranges.len());
        if crisp {
            if depth(shape) > MAX_DEPTH {
                return None;
            }
            for inst in 0..shape.inst_ranges.len() {
                let first = groups.len() as u32;
                let rules = shape.blocks_of(inst).len() as u32;
                for start in (0..rules).step_by(GROUP_RULES) {
                    groups.push(Group {
                        inst: inst as u32,
                        start,
                        end: (start + GROUP_RULES as u32).min(rules),
                    });
                }
                inst_groups.push((first, groups.len() as u32));
            }
        }
        let blocks = netlist.blocks.len() as u32;
        let chunks: Vec<(u32, u32)> = if crisp || blocks as usize <= FUZZY_CHUNK {
            Vec::new()
        } else {
            (0..blocks)
                .step_by(FUZZY_CHUNK)
                .map(|s| (s, (s + FUZZY_CHUNK as u32).min(blocks)))
                .collect()
        };
        // What each function needs, in `f` order: the tick the goal, each
        // group or chunk its rules' conditions and computed values.
        let nodes = &netlist.nodes;
        let needs_of = |blocks: &mut dyn Iterator<Item = u32>| -> Vec<u32> {
            let mut needs = Vec::new();
            for b in blocks {
                let (k, nk) = (shape.k[b as usize], shape.nk[b as usize]);
                needs.push(k);
                if !crisp || nodes.get(nk as usize) != Some(&Node::Not(k)) {
                    needs.push(nk);
                }
                let first = netlist.actions.partition_point(|o| o.block < b);
                needs.extend(
                    netlist.actions[first..]
                        .iter()
                        .take_while(|o| o.block == b)
                        .filter_map(|o| match o.value {
                            ActionValue::Node(g) => Some(g),
                            ActionValue::Const(_) => None,
                        }),
                );
            }
            needs
        };
        let mut functions = vec![vec![netlist.goal]];
        if crisp {
            for g in &groups {
                functions.push(needs_of(&mut g.rules(shape).iter().copied()));
            }
        } else {
            for &(s, e) in &chunks {
                functions.push(needs_of(&mut (s..e)));
            }
        }
        let sharing = Sharing::new(netlist, &functions, crisp);
        Some(Layout {
            groups,
            inst_groups,
            chunks,
            sharing,
        })
    }
}

/// The numeric gates that more than one function of the code needs, and
/// that cost more to compute than to look up: each is computed once per
/// tick and kept in `out` (see [`Out`]). Crisp groups run only as far as
/// the walk goes, so the first to need a gate in a tick computes it and
/// stamps it with the tick's number, and the others load it when the stamp
/// is the tick's. Fuzzy functions all run, in order, so the first one that
/// needs a gate computes and stores it, and the later ones load it.
/// Within a function, a gate is computed once on any path (`Memo`).
struct Sharing {
    /// Per gate, its slot, or `u32::MAX`.
    slot: Vec<u32>,
    /// Per gate, the first function (in `f` order) that needs it.
    first: Vec<u32>,
    count: usize,
}

/// A shared gate's cone costs at least this much (one per arithmetic
/// operation, [`LIBM_COST`] per `libm` call) in crisp code, where a look-up
/// is two loads, a compare and a branch...
const CRISP_SHARE_COST: u32 = 4;
/// ... and in fuzzy code, where it is one load.
const FUZZY_SHARE_COST: u32 = 2;
const LIBM_COST: u32 = 20;

impl Sharing {
    fn new(netlist: &Netlist, functions: &[Vec<u32>], crisp: bool) -> Sharing {
        let nodes = &netlist.nodes;
        let n = nodes.len();
        let none = Sharing {
            slot: Vec::new(),
            first: Vec::new(),
            count: 0,
        };
        if functions.len() < 2 {
            return none;
        }
        // Each function's cone, as the code computes it: `users` counts up
        // to 2 the functions that need a gate.
        let (mut seen, mut users, mut first) = (vec![0u32; n], vec![0u8; n], vec![u32::MAX; n]);
        let mut todo = Vec::new();
        let mut visits = 0usize;
        for (f, needs) in functions.iter().enumerate() {
            let mark = f as u32 + 1;
            todo.extend(needs.iter().copied());
            while let Some(x) = todo.pop() {
                let x = x as usize;
                if x >= n || seen[x] == mark {
                    continue;
                }
                seen[x] = mark;
                users[x] = users[x].saturating_add(1).min(2);
                if first[x] == u32::MAX {
                    first[x] = f as u32;
                }
                todo.extend(reads(nodes, &netlist.tables, x as u32));
                visits += 1;
                // The code's own budget would reject such a netlist anyway.
                if visits > 4 * n + 1024 {
                    return none;
                }
            }
        }
        let threshold = if crisp {
            CRISP_SHARE_COST
        } else {
            FUZZY_SHARE_COST
        };
        let mut cost = vec![0u32; n];
        let mut slot = vec![u32::MAX; n];
        let mut count = 0;
        for (i, node) in nodes.iter().enumerate() {
            let own = match node {
                Node::Unary(..) | Node::Binary(..) if Libm::of(node).is_some() => LIBM_COST,
                Node::Unary(..) | Node::Binary(..) => 1,
                _ => continue,
            };
            cost[i] = node
                .operands()
                .fold(own, |c, a| c.saturating_add(cost[a as usize]));
            if users[i] >= 2 && cost[i] >= threshold {
                slot[i] = count;
                count += 1;
            }
        }
        Sharing {
            slot,
            first,
            count: count as usize,
        }
    }
}

fn define(
    module: &mut JITModule,
    netlist: &Netlist,
    shape: &Shape,
    options: &EvalOptions,
    layout: &Layout,
    at: Out,
    reads: StateReads,
) -> Option<FuncId> {
    let ptr = module.target_config().pointer_type();
    let frontend = module.target_config();
    let sig = signature(module);
    let crisp = options.mode == Mode::Crisp;
    let Layout {
        groups,
        inst_groups,
        chunks,
        sharing,
    } = layout;
    let tick = module.declare_function("tick", Linkage::Local, &sig).ok()?;
    let ids: Vec<FuncId> = (0..groups.len() + chunks.len())
        .map(|_| module.declare_anonymous_function(&sig).ok())
        .collect::<Option<_>>()?;
    let libm = declare_libm(module, netlist)?;
    let slots = super::value_slots(netlist);
    let mut memo = Memo::new(netlist.nodes.len());
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    // Each function's stack frame, and what a call to `libm` may add below
    // it, in `f` order.
    let mut frames = Vec::with_capacity(ids.len() + 1);
    // The tick first, then each group or chunk.
    for f in 0..=ids.len() {
        ctx.func.signature = sig.clone();
        let group = f.checked_sub(1).and_then(|g| groups.get(g).copied());
        let chunk = f.checked_sub(1).and_then(|c| chunks.get(c).copied());
        // The groups this function calls: the callees of its rules (the
        // entry's, for the tick).
        let mut calls = FxHashMap::default();
        let callees: Vec<u32> = match group {
            None if crisp => vec![shape.entry],
            None => Vec::new(),
            Some(g) => g.callees(shape).collect(),
        };
        for inst in callees {
            let (s, e) = inst_groups[inst as usize];
            for g in s..e {
                calls.insert(
                    g,
                    module.declare_func_in_func(ids[g as usize], &mut ctx.func),
                );
            }
        }
        if f == 0 {
            // The fuzzy tick calls every chunk (ids past the groups, of
            // which fuzzy mode has none).
            for c in 0..chunks.len() as u32 {
                let id = ids[groups.len() + c as usize];
                calls.insert(c, module.declare_func_in_func(id, &mut ctx.func));
            }
        }
        let libm_refs = libm
            .iter()
            .map(|&(l, id)| (l, module.declare_func_in_func(id, &mut ctx.func)))
            .collect();
        let emitted = memo.emitted;
        let b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
        let mut emit = Emit::new(b, netlist, options, ptr, &mut memo, calls, inst_groups);
        emit.libm = libm_refs;
        emit.slots = &slots;
        emit.at = at;
        emit.shared = &sharing.slot;
        emit.first = &sharing.first;
        emit.reads = reads;
        emit.func = f as u32;
        let ok = match (group, chunk) {
            (Some(g), _) => emit.crisp_group(shape, g),
            (_, Some(range)) => emit.fuzzy_chunk(shape, range),
            _ if crisp => emit.crisp_tick(shape),
            _ => emit.fuzzy_tick(shape, chunks.len() as u32),
        };
        let extra = if emit.calls_libm { LIBM_STACK } else { 0 };
        let Emit { mut b, .. } = emit;
        memo.forget();
        if !ok || memo.emitted - emitted > MAX_FUNCTION_GATES {
            return None;
        }
        b.seal_all_blocks();
        b.finalize(frontend);
        let id = if f == 0 { tick } else { ids[f - 1] };
        module.define_function(id, &mut ctx).ok()?;
        frames.push((frame_bytes(&ctx)?, extra));
        module.clear_context(&mut ctx);
    }
    // The deepest the code can go into the ticking thread's stack.
    let stack = if crisp {
        // Per instance: the most any of its groups needs, its own frame and
        // the deepest callee of its rules. Callees before their callers.
        let mut order = vec![shape.entry];
        let mut i = 0;
        while i < order.len() {
            for &b in shape.blocks_of(order[i] as usize) {
                order.extend_from_slice(shape.callees(b));
            }
            i += 1;
        }
        let mut need = vec![0usize; shape.inst_ranges.len()];
        for &inst in order.iter().rev() {
            let (s, e) = inst_groups[inst as usize];
            need[inst as usize] = (s..e)
                .map(|g| {
                    let (frame, extra) = frames[1 + g as usize];
                    let callee = groups[g as usize]
                        .callees(shape)
                        .map(|c| need[c as usize])
                        .max()
                        .unwrap_or(0);
                    frame.saturating_add(callee.max(extra))
                })
                .max()
                .unwrap_or(0);
        }
        let (frame, extra) = frames[0];
        frame.saturating_add(need[shape.entry as usize].max(extra))
    } else {
        let (frame, extra) = frames[0];
        let chunk = frames[1..]
            .iter()
            .map(|&(f, e)| f.saturating_add(e))
            .max()
            .unwrap_or(0);
        frame.saturating_add(chunk.max(extra))
    };
    (stack <= STACK_BUDGET).then_some(tick)
}

/// A compiled function's stack frame: everything below the frame pointer,
/// the saved frame pointer and the return address.
fn frame_bytes(ctx: &cranelift_codegen::Context) -> Option<usize> {
    let layout = ctx.compiled_code()?.buffer.frame_layout()?;
    Some(layout.frame_to_fp_offset as usize + 16)
}

/// Every function's: four pointers and the tick's time in, one
/// pointer-sized integer out.
fn signature(module: &JITModule) -> Signature {
    let ptr = module.target_config().pointer_type();
    let mut sig = module.make_signature();
    for _ in 0..4 {
        sig.params.push(AbiParam::new(ptr));
    }
    sig.params.push(AbiParam::new(types::F64));
    sig.returns.push(AbiParam::new(ptr));
    sig
}

/// The numeric operations the code calls Rust for: the very `libm`
/// functions the reference calls (through [`UnaryOp::apply`] and
/// [`BinaryOp::apply`]), behind `extern "C"` wrappers whose addresses the
/// module links the calls to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Libm {
    Sin,
    Cos,
    Atan2,
    Hypot,
}

extern "C" fn trc_sin(x: f64) -> f64 {
    #[cfg(test)]
    tests::SIN_CALLS.with(|c| c.set(c.get() + 1));
    UnaryOp::Sin.apply(x)
}

extern "C" fn trc_cos(x: f64) -> f64 {
    UnaryOp::Cos.apply(x)
}

extern "C" fn trc_atan2(y: f64, x: f64) -> f64 {
    BinaryOp::Atan2.apply(y, x)
}

extern "C" fn trc_hypot(x: f64, y: f64) -> f64 {
    BinaryOp::Hypot.apply(x, y)
}

impl Libm {
    const ALL: [Libm; 4] = [Libm::Sin, Libm::Cos, Libm::Atan2, Libm::Hypot];

    fn name(self) -> &'static str {
        match self {
            Libm::Sin => "trc_sin",
            Libm::Cos => "trc_cos",
            Libm::Atan2 => "trc_atan2",
            Libm::Hypot => "trc_hypot",
        }
    }

    fn address(self) -> *const u8 {
        match self {
            Libm::Sin => trc_sin as extern "C" fn(f64) -> f64 as *const u8,
            Libm::Cos => trc_cos as extern "C" fn(f64) -> f64 as *const u8,
            Libm::Atan2 => trc_atan2 as extern "C" fn(f64, f64) -> f64 as *const u8,
            Libm::Hypot => trc_hypot as extern "C" fn(f64, f64) -> f64 as *const u8,
        }
    }

    fn arity(self) -> usize {
        match self {
            Libm::Sin | Libm::Cos => 1,
            Libm::Atan2 | Libm::Hypot => 2,
        }
    }

    /// The call a gate makes, if any.
    fn of(node: &Node) -> Option<Libm> {
        match *node {
            Node::Unary(UnaryOp::Sin, _) => Some(Libm::Sin),
            Node::Unary(UnaryOp::Cos, _) => Some(Libm::Cos),
            Node::Binary(BinaryOp::Atan2, ..) => Some(Libm::Atan2),
            Node::Binary(BinaryOp::Hypot, ..) => Some(Libm::Hypot),
            _ => None,
        }
    }
}

/// The functions a module's code calls (none when no gate calls one),
/// declared once per module.
fn declare_libm(module: &mut JITModule, netlist: &Netlist) -> Option<Vec<(Libm, FuncId)>> {
    let mut used: Vec<Libm> = Vec::new();
    for f in netlist.nodes.iter().filter_map(Libm::of) {
        if !used.contains(&f) {
            used.push(f);
        }
    }
    used.into_iter()
        .map(|f| {
            let mut sig = module.make_signature();
            for _ in 0..f.arity() {
                sig.params.push(AbiParam::new(types::F64));
            }
            sig.returns.push(AbiParam::new(types::F64));
            let id = module
                .declare_function(f.name(), Linkage::Import, &sig)
                .ok()?;
            Some((f, id))
        })
        .collect()
}

/// The stack a call of one of [`Libm`]'s functions may use below the
/// caller's frame, counted against [`STACK_BUDGET`] (generously: `sin` and
/// `cos` of a huge argument reduce it with a few arrays of 20 numbers, in an
/// unoptimised build too).
const LIBM_STACK: usize = 16 * 1024;

/// A crisp decision table's index as code: bit `j` is leaf `leaves[j]` cut
/// (see [`super::table`]): five compares and shifts for bar_grab.tr where
/// the loop over the leaves cost ≈ 70 instructions a tick.
///
/// With [`Classes`] (a netlist with computed action values) the code goes
/// on from the index to the entry's commands: a jump on the index to the
/// code of the entry's fired blocks, which computes their action values
/// (only theirs), blends and settles them into `out` and records their
/// faults there, as the crisp walk's blend in Rust would
/// ([`Actions::crisp`](super::Actions)). A channel whose blend reads no
/// computed value is that blend, worked out once here and stored as a
/// constant.
#[derive(Debug, Clone)]
pub(super) struct Index {
    code: Arc<Code>,
    inputs: usize,
    /// The state's slots the code reads ([`StateReads`]).
    need: usize,
    /// Whether the code ends the registers itself.
    updates: bool,
    /// With classes: the commands, then the goal's unused word, then the
    /// faults (their count and each one's output index and value), laid
    /// out as [`Out`] without shared gates.
    out: Vec<f64>,
    at: Out,
}

/// The entries of a decision table grouped by the blocks they fire: entry
/// `e` fires `fired[of_entry[e]]` (in block order), which is all its code
/// needs to know to compute its commands.
#[derive(Debug, Clone)]
pub(super) struct Classes {
    pub of_entry: Vec<u32>,
    pub fired: Vec<Vec<u32>>,
}

impl Index {
    pub fn new(
        netlist: &Netlist,
        leaves: &[u32],
        options: &EvalOptions,
        classes: Option<&Classes>,
        reads: StateReads,
    ) -> Option<Index> {
        if options.mode != Mode::Crisp
            || netlist.validate().is_err()
            || !fits(netlist)
            || leaves.len() >= usize::BITS as usize
            || classes.is_some_and(|c| c.of_entry.len() != 1 << leaves.len())
        {
            return None;
        }
        let need = reads.need()?;
        let at = Out {
            channels: netlist.channels.len(),
            values: crate::eval::fault_capacity(netlist),
            shared: 0,
            state: reads.any(),
        };
        let code = compile(Effort::Full, |module| {
            let ptr = module.target_config().pointer_type();
            let frontend = module.target_config();
            let mut ctx = module.make_context();
            ctx.func.signature = signature(module);
            let libm = declare_libm(module, netlist)?
                .into_iter()
                .map(|(l, id)| (l, module.declare_func_in_func(id, &mut ctx.func)))
                .collect();
            let mut fctx = FunctionBuilderContext::new();
            let mut memo = Memo::new(netlist.nodes.len());
            let b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
            let mut emit = Emit::new(
                b,
                netlist,
                options,
                ptr,
                &mut memo,
                FxHashMap::default(),
                &[],
            );
            emit.libm = libm;
            emit.at = at;
            emit.reads = reads;
            let mut index = emit.b.ins().iconst(ptr, 0);
            for (j, &leaf) in leaves.iter().enumerate() {
                let bit = emit.value(leaf)?;
                let wide = emit.b.ins().uextend(ptr, bit);
                let shifted = emit.b.ins().ishl_imm_u(wide, j as i64);
                index = emit.b.ins().bor(index, shifted);
            }
            // Every block's activation is a function of the bits: the
            // registers end the tick here, after every read of the state.
            for &(blk, base) in reads.registers {
                let bit = emit.value(netlist.blocks[blk as usize].activate)?;
                let a = emit.select01(bit);
                emit.end_register(base, a, bit);
            }
            match classes {
                Some(classes) => {
                    if !emit.table_commands(index, classes) {
                        return None;
                    }
                }
                None => {
                    emit.b.ins().return_(&[index]);
                }
            }
            let Emit { mut b, .. } = emit;
            b.seal_all_blocks();
            b.finalize(frontend);
            let id = module
                .declare_function("index", Linkage::Local, &ctx.func.signature)
                .ok()?;
            module.define_function(id, &mut ctx).ok()?;
            Some(id)
        })?;
        Some(Index {
            code: Arc::new(code),
            inputs: netlist.inputs.len().min(reads.own),
            need,
            updates: !reads.registers.is_empty(),
            out: vec![
                0.0;
                if classes.is_some() || at.state {
                    at.len()
                } else {
                    0
                }
            ],
            at,
        })
    }

    /// As [`Jit::hand`].
    #[inline]
    pub fn hand(&mut self, slots: &mut [f64]) {
        hand_state(&mut self.out, self.at, self.need, slots);
    }

    #[inline(always)]
    pub fn run(&mut self, inputs: &[f64], time: f64) -> usize {
        assert!(inputs.len() >= self.inputs, "one value per netlist input");
        let null = std::ptr::null_mut();
        // SAFETY: the code reads only `inputs[i]` for the netlist's inputs
        // (checked by `Netlist::validate`), of which `inputs` has at least
        // as many, and with [`StateReads`] the state's slots, of which the
        // last [`Self::hand`] (before every run of such code) checked there
        // are as many as it reads, at the address in `out`'s last word; with classes it writes `out[j]` for `j <
        // Out::len`, the length of `self.out` (a fault at most once per
        // computed action value), and without, nothing (then `out` holds
        // at most the state's address, else is empty and never read).
        unsafe {
            (self.code.tick)(
                inputs.as_ptr(),
                null,
                null.cast(),
                self.out.as_mut_ptr(),
                time,
            )
        }
    }

    /// Whether the code ends the registers itself.
    pub fn updates(&self) -> bool {
        self.updates
    }

    /// With classes: the commands of the last [`Self::run`].
    pub fn commands(&self) -> &[f64] {
        &self.out[..self.at.channels]
    }

    /// With classes: the faults of the last [`Self::run`], as
    /// [`Actions::take_faults`](super::Actions) reads them.
    pub fn fault_words(&self) -> &[f64] {
        &self.out[self.at.fault_count()..]
    }
}

/// The decision table's commands ([`Index`] with [`Classes`]), apart from
/// the walk's and the fuzzy code's emitters.
impl Emit<'_, '_> {
    /// After the index: no faults yet, a jump on `index` to its class's
    /// code, and per class its fired blocks' commands and faults into
    /// `out`, then `index` returned. `false` over budget.
    fn table_commands(&mut self, index: Value, classes: &Classes) -> bool {
        let none = self.b.ins().iconst(types::I64, 0);
        self.store_f64(none, 3, self.at.fault_count());
        let blocks: Vec<_> = classes
            .fired
            .iter()
            .map(|_| self.b.create_block())
            .collect();
        let dfg = &mut self.b.func.dfg;
        let calls: Vec<_> = classes
            .of_entry
            .iter()
            .map(|&c| dfg.block_call(blocks[c as usize], &[]))
            .collect();
        // Never taken: the index has only the leaves' bits, and there is an
        // entry for each of their combinations.
        let default = calls[0];
        let table = self
            .b
            .create_jump_table(JumpTableData::new(default, &calls));
        let narrow = if self.ptr == types::I32 {
            index
        } else {
            self.b.ins().ireduce(types::I32, index)
        };
        self.b.ins().br_table(narrow, table);
        for (fired, &block) in classes.fired.iter().zip(&blocks) {
            self.b.switch_to_block(block);
            // The class's code does not dominate the next class's.
            let mark = self.m.log.len();
            if !self.class_commands(fired) {
                return false;
            }
            self.m.forget_since(mark);
            self.b.ins().return_(&[index]);
        }
        true
    }

    /// The commands of a crisp tick in which exactly the blocks `fired` have
    /// activation 1, operation for operation as the crisp walk's blend
    /// ([`Actions::crisp`](super::Actions)) computes them: the computed values in action-output
    /// order, each replaced by 0 and recorded as a fault when not finite;
    /// per channel `0 + v₁ + v₂ …` and the count (sum, average) or the first
    /// `v` (max); then [`settle`](crate::eval::settle).
    fn class_commands(&mut self, fired: &[u32]) -> bool {
        let netlist = self.netlist;
        let blend = self.opts.blend;
        let channels = netlist.channels.len();
        // Per channel its contributions in order: a literal, or a computed
        // value made finite.
        let mut parts: Vec<Vec<Result<f64, Value>>> = vec![Vec::new(); channels];
        let one = self.f64(1.0);
        for &blk in fired {
            let first = netlist.actions.partition_point(|o| o.block < blk);
            for (i, out) in netlist.actions.iter().enumerate().skip(first) {
                if out.block != blk {
                    break;
                }
                let part = match out.value {
                    ActionValue::Const(v) => Ok(v),
                    ActionValue::Node(g) => {
                        let Some(raw) = self.value(g) else {
                            return false;
                        };
                        // The activation is 1 > 0: a value that is not
                        // finite is a fault.
                        Err(self.action_value(i as u32, one, raw))
                    }
                };
                parts[out.channel as usize].push(part);
            }
        }
        let nan = may_be_nan(netlist, blend);
        for (c, parts) in parts.iter().enumerate() {
            let channel = &netlist.channels[c];
            let read = match blend {
                Blend::Max => &parts[..parts.len().min(1)],
                Blend::Sum | Blend::Average => &parts[..],
            };
            let count = (0..parts.len()).fold(0.0, |s, _| s + 1.0);
            let sum_a = if blend == Blend::Max { 0.0 } else { count };
            let v = if read.iter().all(Result::is_ok) {
                // Literals only: the blend in Rust, as `Actions::crisp`.
                let cmd = read.iter().fold(0.0, |s, p| match blend {
                    Blend::Max => *p.as_ref().expect("a literal"),
                    _ => s + *p.as_ref().expect("a literal"),
                });
                self.f64(crate::eval::settle(blend, channel, cmd, sum_a))
            } else {
                let mut cmd = self.f64(0.0);
                for p in read {
                    let v = match *p {
                        Ok(v) => self.f64(v),
                        Err(v) => v,
                    };
                    cmd = match blend {
                        Blend::Max => v,
                        _ => self.b.ins().fadd(cmd, v),
                    };
                }
                let sum_a = self.f64(sum_a);
                self.settle(c as u32, cmd, sum_a, nan[c])
            };
            self.store_f64(v, 3, c);
        }
        true
    }
}

/// Fuzzy code's skip of an inactive block's actions, apart from the rest of
/// the fuzzy emitters.
///
/// A block whose activation is exactly ±0 contributes nothing: each of its
/// actions would add `±0 · v = ±0` (`v` finite or replaced by 0) to a sum
/// that starts at +0 and so is never −0, which leaves the sum's bits as
/// they were; its `A` never wins a `max` (which starts at +0); and a fault
/// needs `A > 0`. So the code may jump over a block's actions, the
/// computed values with them, when `A == 0`, as the interpreter computes a
/// rule's action values only when its activation is above 0. NaN is not
/// equal to 0: its actions run.
impl Emit<'_, '_> {
    /// Opens the skip of block `b`'s actions when it is worth a branch:
    /// a computed action value, the block at least [`SKIP_FROM`] deep in
    /// its instance, and no shared gate ([`Sharing`]) in the values' cones
    /// (a shared gate is computed by the first function that needs it, for
    /// the later ones: not on a path that may be skipped). `accs` then
    /// holds every channel the actions touch, as it is before them.
    fn skip_if_inactive(
        &mut self,
        pos: u32,
        b: u32,
        a: Value,
        accs: &mut FxHashMap<u32, [Value; 3]>,
        whole: bool,
    ) -> Option<Skip> {
        let netlist = self.netlist;
        if (pos as usize) < SKIP_FROM {
            return None;
        }
        let first = netlist.actions.partition_point(|o| o.block < b);
        let outs = netlist.actions[first..].iter().take_while(|o| o.block == b);
        let mut computed = false;
        let mut touched = Vec::new();
        for out in outs {
            if let ActionValue::Node(g) = out.value {
                if !self.cone_is_local(g) {
                    return None;
                }
                computed = true;
            }
            if !touched.contains(&out.channel) {
                touched.push(out.channel);
            }
        }
        if !computed {
            return None;
        }
        let mut before = Vec::with_capacity(3 * touched.len());
        for &c in &touched {
            let acc = match accs.get(&c) {
                Some(&acc) => acc,
                None if whole => [self.f64(0.0); 3],
                None => self.load_acc(c),
            };
            accs.insert(c, acc);
            before.extend(acc.map(BlockArg::Value));
        }
        let join = self.b.create_block();
        for _ in 0..before.len() {
            self.b.append_block_param(join, types::F64);
        }
        let work = self.b.create_block();
        let zero = self.f64(0.0);
        let inactive = self.b.ins().fcmp(FloatCC::Equal, a, zero);
        self.b.ins().brif(inactive, join, &before, work, &[]);
        self.b.switch_to_block(work);
        Some(Skip {
            join,
            touched,
            mark: self.m.log.len(),
        })
    }

    /// Closes the skip: the sums after the actions and before them meet,
    /// and the gates computed for the actions are forgotten (their code
    /// does not dominate what follows).
    fn join_inactive(&mut self, skip: Skip, accs: &mut FxHashMap<u32, [Value; 3]>) {
        let after: Vec<BlockArg> = skip
            .touched
            .iter()
            .flat_map(|c| accs[c].map(BlockArg::Value))
            .collect();
        self.b.ins().jump(skip.join, &after);
        self.b.switch_to_block(skip.join);
        self.m.forget_since(skip.mark);
        let params = self.b.block_params(skip.join).to_vec();
        for (&c, acc) in skip.touched.iter().zip(params.chunks_exact(3)) {
            accs.insert(c, [acc[0], acc[1], acc[2]]);
        }
    }

    /// Whether gate `g`'s cone, as far as it is not computed yet, has no
    /// shared gate; `false` too for a cone too large to look through (a
    /// hand-made netlist's), which is then computed unconditionally.
    fn cone_is_local(&self, g: u32) -> bool {
        if self.shared.is_empty() {
            return true;
        }
        let n = self.nodes.len() as u32;
        let mut todo = vec![g];
        let mut seen = 0;
        while let Some(x) = todo.pop() {
            if x >= n || self.m.memo[x as usize].is_some() {
                continue;
            }
            seen += 1;
            if seen > 256 || self.shared.get(x as usize).is_some_and(|&s| s != u32::MAX) {
                return false;
            }
            todo.extend(reads(self.nodes, &self.netlist.tables, x));
        }
        true
    }
}

/// An open skip of a block's actions ([`Emit::skip_if_inactive`]).
struct Skip {
    join: cranelift_codegen::ir::Block,
    /// The channels the actions touch, three block parameters each.
    touched: Vec<u32>,
    /// The memo's log before the actions.
    mark: usize,
}

/// Blocks this deep in their instance, or deeper, skip their actions when
/// inactive. Deep in a chain the running enable is 0 on most ticks (a rule
/// whose condition is 1 quelches all after it) and stays 0, so the branch
/// is predicted; near a chain's top activations change from tick to tick,
/// and a mispredicted branch costs more than the few instructions of a
/// small program's action values.
const SKIP_FROM: usize = 8;

/// The depth of the instance tree (the entry alone: 1).
fn depth(shape: &Shape) -> usize {
    let mut deepest = 0;
    let mut todo = vec![(shape.entry, 1usize)];
    while let Some((inst, d)) = todo.pop() {
        deepest = deepest.max(d);
        if deepest > MAX_DEPTH {
            break;
        }
        for &b in shape.blocks_of(inst as usize) {
            todo.extend(shape.callees(b).iter().map(|&c| (c, d + 1)));
        }
    }
    deepest
}

/// The gates computed in code that dominates the current position, kept
/// across functions so that its tables are allocated once.
struct Memo {
    memo: Vec<Option<Value>>,
    /// Gates in the cone being collected.
    collecting: Vec<bool>,
    /// Gates memoised, so that they can be forgotten when a function ends.
    log: Vec<u32>,
    todo: Vec<u32>,
    cone: Vec<u32>,
    /// The shared gates of a cone (see `Emit::cone`).
    subs: Vec<u32>,
    /// Gates emitted so far, against `budget` (sharing lost between
    /// functions could otherwise make code quadratic in a hand-made
    /// netlist).
    emitted: usize,
    budget: usize,
}

impl Memo {
    fn new(n: usize) -> Memo {
        Memo {
            memo: vec![None; n + 2],
            collecting: vec![false; n],
            log: Vec::new(),
            todo: Vec::new(),
            cone: Vec::new(),
            subs: Vec::new(),
            emitted: 0,
            budget: 4 * n + 1024,
        }
    }

    /// Forgets every gate memoised: the next function cannot use them.
    fn forget(&mut self) {
        self.forget_since(0);
    }

    /// Forgets the gates memoised since the log was `mark` long: code
    /// emitted after a branch that rejoins (a rule's firing) does not
    /// dominate what follows the join.
    fn forget_since(&mut self, mark: usize) {
        for x in self.log.drain(mark..) {
            self.memo[x as usize] = None;
        }
    }
}

struct Emit<'a, 'f> {
    b: FunctionBuilder<'f>,
    nodes: &'a [Node],
    netlist: &'a Netlist,
    opts: EvalOptions,
    ptr: Type,
    /// The function's parameters: inputs, act, active, out, time.
    params: [Value; 5],
    m: &'a mut Memo,
    /// Crisp: the group functions this one calls, by group index.
    calls: FxHashMap<u32, FuncRef>,
    inst_groups: &'a [(u32, u32)],
    /// The `libm` functions this one may call.
    libm: Vec<(Libm, FuncRef)>,
    /// Whether it calls one.
    calls_libm: bool,
    /// Per action output, its computed value's slot (`value_slots`).
    slots: &'a [u32],
    /// Where things are in `out`.
    at: Out,
    /// Per gate, its slot if several functions share it, and the first of
    /// them ([`Sharing`]); empty when none does.
    shared: &'a [u32],
    first: &'a [u32],
    /// This function, in `f` order.
    func: u32,
    /// The inputs read from the state's slots, not the frame.
    reads: StateReads<'a>,
}

impl<'a, 'f> Emit<'a, 'f> {
    fn new(
        mut b: FunctionBuilder<'f>,
        netlist: &'a Netlist,
        opts: &EvalOptions,
        ptr: Type,
        m: &'a mut Memo,
        calls: FxHashMap<u32, FuncRef>,
        inst_groups: &'a [(u32, u32)],
    ) -> Self {
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let p = b.block_params(entry);
        let params = [p[0], p[1], p[2], p[3], p[4]];
        Emit {
            b,
            nodes: &netlist.nodes,
            netlist,
            opts: *opts,
            ptr,
            params,
            m,
            calls,
            inst_groups,
            libm: Vec::new(),
            calls_libm: false,
            slots: &[],
            at: Out {
                channels: netlist.channels.len(),
                values: 0,
                shared: 0,
                state: false,
            },
            shared: &[],
            first: &[],
            func: 0,
            reads: StateReads::NONE,
        }
    }

    fn crisp_mode(&self) -> bool {
        self.opts.mode == Mode::Crisp
    }

    fn f64(&mut self, x: f64) -> Value {
        self.b.ins().f64const(x)
    }

    fn bit(&mut self, on: bool) -> Value {
        self.b.ins().iconst(types::I8, on as i64)
    }

    /// Gate `g`'s value (an `i8` bit in crisp mode, an `f64` in fuzzy), its
    /// cone emitted first where not already computed; `None` over budget.
    fn value(&mut self, g: u32) -> Option<Value> {
        let n = self.nodes.len() as u32;
        if g >= n {
            // The virtual constants 0 and 1.
            let one = g == n + 1;
            return Some(if self.crisp_mode() {
                self.bit(one)
            } else {
                self.f64(one as u8 as f64)
            });
        }
        if let Some(v) = self.m.memo[g as usize] {
            return Some(v);
        }
        match self.shared.get(g as usize) {
            Some(&slot) if slot != u32::MAX => self.shared_value(g, slot),
            _ => self.cone(g),
        }
    }

    /// Emits `g` and the gates of its cone not yet computed, operands
    /// before users (nodes are in topological order, so index order); the
    /// shared gates of the cone through [`Self::value`], first.
    fn cone(&mut self, g: u32) -> Option<Value> {
        let n = self.nodes.len() as u32;
        // Taken, as `value` may come back here for a shared gate.
        let mut cone = std::mem::take(&mut self.m.cone);
        let mut subs = std::mem::take(&mut self.m.subs);
        cone.clear();
        subs.clear();
        self.m.todo.push(g);
        while let Some(x) = self.m.todo.pop() {
            if x >= n || self.m.memo[x as usize].is_some() {
                continue;
            }
            if std::mem::replace(&mut self.m.collecting[x as usize], true) {
                continue;
            }
            if x != g && self.shared.get(x as usize).is_some_and(|&s| s != u32::MAX) {
                subs.push(x);
                continue;
            }
            cone.push(x);
            self.m
                .todo
                .extend(reads(self.nodes, &self.netlist.tables, x));
        }
        cone.sort_unstable();
        subs.sort_unstable();
        for &x in cone.iter().chain(&subs) {
            self.m.collecting[x as usize] = false;
        }
        let mut ok = true;
        for &h in &subs {
            ok = ok && self.value(h).is_some();
        }
        self.m.emitted += cone.len();
        ok = ok && self.m.emitted <= self.m.budget;
        if ok {
            for &x in &cone {
                let v = self.gate(x);
                self.m.memo[x as usize] = Some(v);
                self.m.log.push(x);
            }
        }
        self.m.cone = cone;
        self.m.subs = subs;
        if ok { self.m.memo[g as usize] } else { None }
    }

    /// A gate several functions need, computed once per tick (see
    /// [`Sharing`]).
    fn shared_value(&mut self, g: u32, slot: u32) -> Option<Value> {
        let (out, flags) = (self.params[3], MemFlagsData::trusted());
        let cached = (self.at.cached(slot) * 8) as i32;
        if !self.crisp_mode() {
            // Fuzzy: computed by the first function that needs it, in the
            // code that runs before every later one.
            if self.first[g as usize] == self.func {
                let v = self.cone(g)?;
                self.b.ins().store(flags, v, out, cached);
                return Some(v);
            }
            let v = self.b.ins().load(types::F64, flags, out, cached);
            self.m.memo[g as usize] = Some(v);
            self.m.log.push(g);
            return Some(v);
        }
        // Crisp: the stamp says whether this tick computed it already.
        let stamp = (self.at.stamp(slot) * 8) as i32;
        let tick = self
            .b
            .ins()
            .load(types::I64, flags, out, (self.at.tick() * 8) as i32);
        let last = self.b.ins().load(types::I64, flags, out, stamp);
        let fresh = self.b.ins().icmp(IntCC::Equal, last, tick);
        let (hit, miss, join) = (
            self.b.create_block(),
            self.b.create_block(),
            self.b.create_block(),
        );
        let v = self.b.append_block_param(join, types::F64);
        self.b.ins().brif(fresh, hit, &[], miss, &[]);
        self.b.switch_to_block(hit);
        let known = self.b.ins().load(types::F64, flags, out, cached);
        self.b.ins().jump(join, &[known.into()]);
        self.b.switch_to_block(miss);
        // What is computed here does not dominate the join.
        let mark = self.m.log.len();
        let computed = self.cone(g)?;
        self.b.ins().store(flags, computed, out, cached);
        self.b.ins().store(flags, tick, out, stamp);
        self.m.forget_since(mark);
        self.b.ins().jump(join, &[computed.into()]);
        self.b.switch_to_block(join);
        self.m.memo[g as usize] = Some(v);
        self.m.log.push(g);
        Some(v)
    }

    fn operand(&mut self, g: u32) -> Value {
        let n = self.nodes.len() as u32;
        if g >= n {
            return self.value(g).expect("a constant");
        }
        self.m.memo[g as usize].expect("operands come first")
    }

    fn input(&mut self, i: u32) -> Value {
        let flags = MemFlagsData::trusted();
        if let Some((slot, age)) = self.reads.of(i) {
            // A state leaf, read in place: the slots' address from `out`,
            // then the slot (`now −` it for an age, `Leaf::read`'s `fsub`).
            let out = self.params[3];
            let slots = self
                .b
                .ins()
                .load(self.ptr, flags, out, (self.at.state() * 8) as i32);
            let x = self
                .b
                .ins()
                .load(types::F64, flags, slots, (slot * 8) as i32);
            return if age {
                self.b.ins().fsub(self.params[4], x)
            } else {
                x
            };
        }
        let inputs = self.params[0];
        self.b.ins().load(types::F64, flags, inputs, (i * 8) as i32)
    }

    /// One gate, its operands computed.
    fn gate(&mut self, g: u32) -> Value {
        let crisp = self.crisp_mode();
        let node = &self.nodes[g as usize];
        if crisp && let Some((i, t, neg)) = threshold(node, self.opts.cut) {
            let (x, t) = (self.input(i), self.f64(t));
            let cc = if neg {
                FloatCC::LessThan
            } else {
                FloatCC::GreaterThanOrEqual
            };
            return self.b.ins().fcmp(cc, x, t);
        }
        match *node {
            Node::Held(_) | Node::Age(_) | Node::Mem(_) | Node::MemValue(_) => {
                unreachable!("JitEngine::new declines stateful netlists")
            }
            Node::Const(c) => {
                let c = self.opts.cut(c);
                if crisp {
                    self.bit(c == 1.0)
                } else {
                    self.f64(c)
                }
            }
            Node::Percept(i) => self.input(i),
            Node::Member(i, m) => {
                let x = self.input(i);
                let v = self.member(m, x);
                if crisp {
                    let t = self.f64(self.opts.cut);
                    self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, v, t)
                } else {
                    v
                }
            }
            Node::Cmp(i, op, th) => {
                let x = self.input(i);
                let t = self.f64(th);
                let bit = self.b.ins().fcmp(float_cc(op), x, t);
                self.select01(bit)
            }
            Node::Not(a) => {
                let a = self.operand(a);
                if crisp {
                    self.b.ins().bxor_imm_u(a, 1)
                } else {
                    let one = self.f64(1.0);
                    self.b.ins().fsub(one, a)
                }
            }
            Node::Very(a) => {
                let a = self.operand(a);
                if crisp { a } else { self.b.ins().fmul(a, a) }
            }
            Node::Somewhat(a) => {
                let a = self.operand(a);
                if crisp { a } else { self.b.ins().sqrt(a) }
            }
            Node::And(a, b) => {
                let (a, b) = (self.operand(a), self.operand(b));
                if crisp {
                    self.b.ins().band(a, b)
                } else {
                    self.and(a, b)
                }
            }
            Node::Or(a, b) => {
                let (a, b) = (self.operand(a), self.operand(b));
                if crisp {
                    self.b.ins().bor(a, b)
                } else {
                    self.or(a, b)
                }
            }
            // The numeric gates: numbers in both modes, never cut.
            Node::Num(c) => self.f64(c),
            Node::Value(i) => self.input(i),
            Node::Now => self.params[4],
            Node::Unary(op, a) => {
                let x = self.operand(a);
                match op {
                    // Rust's `-x` and `x.abs()` flip and clear the sign bit,
                    // as `fneg` and `fabs` do; `sqrt` is `sqrtsd`.
                    UnaryOp::Neg => self.b.ins().fneg(x),
                    UnaryOp::Abs => self.b.ins().fabs(x),
                    UnaryOp::Sqrt => self.b.ins().sqrt(x),
                    UnaryOp::Sin => self.libcall(Libm::Sin, &[x]),
                    UnaryOp::Cos => self.libcall(Libm::Cos, &[x]),
                }
            }
            Node::Binary(op, a, b) => {
                let (x, y) = (self.operand(a), self.operand(b));
                match op {
                    BinaryOp::Add => self.b.ins().fadd(x, y),
                    BinaryOp::Sub => self.b.ins().fsub(x, y),
                    BinaryOp::Mul => self.b.ins().fmul(x, y),
                    BinaryOp::Div => self.b.ins().fdiv(x, y),
                    BinaryOp::Min => self.minimum(x, y),
                    BinaryOp::Max => self.maximum(x, y),
                    BinaryOp::Atan2 => self.libcall(Libm::Atan2, &[x, y]),
                    BinaryOp::Hypot => self.libcall(Libm::Hypot, &[x, y]),
                }
            }
            // Every comparison is false on NaN (`!=` is ordered), so it is
            // 0 or 1 whatever its operands.
            Node::Compare(a, op, b) => {
                let (x, y) = (self.operand(a), self.operand(b));
                let bit = self.b.ins().fcmp(float_cc(op), x, y);
                if crisp { bit } else { self.select01(bit) }
            }
            Node::MemberOf(a, m) => {
                let x = self.operand(a);
                if crisp {
                    self.cut_member(m, x)
                } else {
                    self.member_of(m, x)
                }
            }
            Node::Chain(c) => {
                let conds = &self.netlist.tables.chains[c as usize].conds;
                if crisp {
                    self.first_true(conds, &[]).0
                } else {
                    self.first_max(conds, &[]).0
                }
            }
            Node::Select(s) => {
                let sel = &self.netlist.tables.selectors[s as usize];
                let conds = &self.netlist.tables.chains[sel.chain as usize].conds;
                if crisp {
                    self.first_true(conds, &sel.values)
                        .1
                        .expect("one value per condition")
                } else {
                    self.first_max(conds, &sel.values).1
                }
            }
            Node::Bound(_) => {
                unreachable!("the fast engines read held bindings as inputs (`carry`)")
            }
        }
    }

    /// Crisp: whether any of the bits `conds` is set (the maximum of 0s
    /// and 1s), and the value of `values` at the first set one (the first
    /// value when none is), the reference's pick on bits (`values` empty
    /// for a chain alone). A tree of pairs, `(a | b, a ? x : y)`, which is
    /// associative on bits, so the dependency chain is log₂ n deep rather
    /// than n (the fuzzy fold cannot be reassociated: a NaN condition would
    /// pick differently).
    fn first_true(&mut self, conds: &[u32], values: &[u32]) -> (Value, Option<Value>) {
        let mut level: Vec<(Value, Option<Value>)> = conds
            .iter()
            .enumerate()
            .map(|(k, &g)| {
                let bit = self.operand(g);
                (bit, values.get(k).map(|&v| self.operand(v)))
            })
            .collect();
        while level.len() > 1 {
            let mut next = Vec::with_capacity(level.len().div_ceil(2));
            for pair in level.chunks(2) {
                next.push(match *pair {
                    [(a, x), (b, y)] => {
                        let bit = self.b.ins().bor(a, b);
                        let v = match (x, y) {
                            (Some(x), Some(y)) => Some(self.select_f64(a, x, y)),
                            _ => None,
                        };
                        (bit, v)
                    }
                    [one] => one,
                    _ => unreachable!("chunks of two"),
                });
            }
            level = next;
        }
        let (any, v) = level[0];
        // With no bit set the tree's value is the last one; the
        // reference's pick is then the first.
        let v = v.map(|v| {
            let first = self.operand(values[0]);
            self.select_f64(any, v, first)
        });
        (any, v)
    }

    /// Fuzzy: the reference's fold ([`first_max`](crate::eval::first_max))
    /// over the values of `conds`, with the value of `values` at the pick
    /// (`values` empty for a chain alone): `c > best` is an ordered `fcmp`,
    /// false on NaN as `>` is, and +0 does not displace −0, so each step is
    /// the reference's. The choices are integer selects ([`Self::select_f64`]).
    fn first_max(&mut self, conds: &[u32], values: &[u32]) -> (Value, Value) {
        let mut best = self.operand(conds[0]);
        let mut picked = match values.first() {
            Some(&v) => self.operand(v),
            None => best,
        };
        for (k, &g) in conds.iter().enumerate().skip(1) {
            let c = self.operand(g);
            let gt = self.b.ins().fcmp(FloatCC::GreaterThan, c, best);
            best = self.select_f64(gt, c, best);
            if let Some(&v) = values.get(k) {
                let v = self.operand(v);
                picked = self.select_f64(gt, v, picked);
            }
        }
        (best, picked)
    }

    /// A membership function of a computed number, cut: `member_of(m, x) ≥
    /// cut`. NaN, whose degree is 0, fails the one comparison with `x` of
    /// an `up` or `down` (see [`threshold`]); the others test it.
    fn cut_member(&mut self, m: Membership, x: Value) -> Value {
        let cut = self.opts.cut;
        let (t, cc) = match m {
            Membership::Up(..) if monotone(m) => (
                first_true(|x| m.eval(x) >= cut),
                FloatCC::GreaterThanOrEqual,
            ),
            Membership::Down(..) if monotone(m) => {
                (first_true(|x| m.eval(x) < cut), FloatCC::LessThan)
            }
            _ => {
                let v = self.member(m, x);
                let t = self.f64(cut);
                let holds = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, v, t);
                let number = self.b.ins().fcmp(FloatCC::Ordered, x, x);
                return self.b.ins().band(holds, number);
            }
        };
        let t = self.f64(t);
        self.b.ins().fcmp(cc, x, t)
    }

    /// A call of `f`, which the function's `libm` declares.
    fn libcall(&mut self, f: Libm, args: &[Value]) -> Value {
        let callee = self
            .libm
            .iter()
            .find(|&&(l, _)| l == f)
            .map(|&(_, r)| r)
            .expect("declare_libm declares every function a gate calls");
        self.calls_libm = true;
        let call = self.b.ins().call(callee, args);
        self.b.inst_results(call)[0]
    }

    /// IEEE 754-2019 `minimum`, as [`trc_ir::minimum`] computes it, NaN's
    /// bits included. Cranelift's `fmin` is `minimum` on numbers, but on
    /// x86-64 its NaN is `x + y` (an operand's NaN, such as the −NaN of
    /// 0/0), not the reference's `f64::NAN`, and it branches. Here: the OR
    /// of the bits of `x < y ? x : y` and `y < x ? y : x` (two `minsd`),
    /// which is the smaller when they differ and, when they are equal, the
    /// OR of the two (−0 when either is −0, else either one); then
    /// `f64::NAN` when they are unordered.
    fn minimum(&mut self, x: Value, y: Value) -> Value {
        let a = self.select_cmp(FloatCC::LessThan, x, y, x, y);
        let b = self.select_cmp(FloatCC::LessThan, y, x, y, x);
        let r = self.b.ins().bor(a, b);
        self.nan_if_unordered(x, y, r)
    }

    /// IEEE 754-2019 `maximum`, as [`trc_ir::maximum`]: the AND of the bits
    /// of `x > y ? x : y` and `y > x ? y : x` (two `maxsd`), the larger, or
    /// for equal operands the AND of the two (+0 unless both are −0); then
    /// `f64::NAN` when they are unordered.
    fn maximum(&mut self, x: Value, y: Value) -> Value {
        let a = self.select_cmp(FloatCC::LessThan, y, x, x, y);
        let b = self.select_cmp(FloatCC::LessThan, x, y, y, x);
        let r = self.b.ins().band(a, b);
        self.nan_if_unordered(x, y, r)
    }

    fn nan_if_unordered(&mut self, x: Value, y: Value, r: Value) -> Value {
        let unordered = self.b.ins().fcmp(FloatCC::Unordered, x, y);
        let nan = self.f64(f64::NAN);
        self.select_f64(unordered, nan, r)
    }

    /// A bit as 0.0 or 1.0 (exact), without a branch.
    fn select01(&mut self, bit: Value) -> Value {
        let wide = self.b.ins().uextend(types::I32, bit);
        self.b.ins().fcvt_from_uint(types::F64, wide)
    }

    /// `bit ? then : other` on floats without a branch. Cranelift lowers a
    /// float `select` to a compare and a jump, which mispredicts on values
    /// that flip from tick to tick (a quarter of the bench's truth inputs
    /// are exactly 0 or 1): fuzzy code with such selects ran slower than
    /// the interpreted tape. An integer `select` is a `cmov`.
    fn select_f64(&mut self, bit: Value, then: Value, other: Value) -> Value {
        let flags = MemFlagsData::new();
        let t = self.b.ins().bitcast(types::I64, flags, then);
        let o = self.b.ins().bitcast(types::I64, flags, other);
        let r = self.b.ins().select(bit, t, o);
        self.b.ins().bitcast(types::F64, flags, r)
    }

    /// `x cc y ? then : other`. `x < y ? x : y` and `x < y ? y : x` stay
    /// float selects, which Cranelift lowers to one `minsd` or `maxsd`
    /// (whose results are exactly those of the comparison); the rest go
    /// through [`Self::select_f64`].
    fn select_cmp(&mut self, cc: FloatCC, x: Value, y: Value, then: Value, other: Value) -> Value {
        let c = self.b.ins().fcmp(cc, x, y);
        let min_max =
            cc == FloatCC::LessThan && ((then, other) == (x, y) || (then, other) == (y, x));
        if min_max {
            self.b.ins().select(c, then, other)
        } else {
            self.select_f64(c, then, other)
        }
    }

    /// [`TNorm::and`], operation for operation.
    fn and(&mut self, a: Value, b: Value) -> Value {
        match self.opts.tnorm {
            // One `minsd`.
            TNorm::Min => self.select_cmp(FloatCC::LessThan, a, b, a, b),
            TNorm::Product => self.b.ins().fmul(a, b),
            TNorm::Lukasiewicz => {
                let (one, zero) = (self.f64(1.0), self.f64(0.0));
                let sum = self.b.ins().fadd(a, b);
                let s = self.b.ins().fsub(sum, one);
                // `s > 0 ? s : 0` as `0 < s ? s : 0`: one `maxsd`.
                let r = self.select_cmp(FloatCC::LessThan, zero, s, s, zero);
                let r = self.select_cmp(FloatCC::Equal, b, one, a, r);
                self.select_cmp(FloatCC::Equal, a, one, b, r)
            }
        }
    }

    /// [`TNorm::or`], operation for operation.
    fn or(&mut self, a: Value, b: Value) -> Value {
        match self.opts.tnorm {
            // `a > b ? a : b` written as `b < a ? a : b`, the same on every
            // input, which Cranelift lowers to one `maxsd` instead of a
            // compare and a branch.
            TNorm::Min => self.select_cmp(FloatCC::LessThan, b, a, a, b),
            TNorm::Product => {
                let one = self.f64(1.0);
                let sum = self.b.ins().fadd(a, b);
                let prod = self.b.ins().fmul(a, b);
                let r = self.b.ins().fsub(sum, prod);
                let a1 = self.b.ins().fcmp(FloatCC::Equal, a, one);
                let b1 = self.b.ins().fcmp(FloatCC::Equal, b, one);
                let either = self.b.ins().bor(a1, b1);
                self.select_f64(either, one, r)
            }
            TNorm::Lukasiewicz => {
                let one = self.f64(1.0);
                let s = self.b.ins().fadd(a, b);
                self.select_cmp(FloatCC::LessThan, s, one, s, one)
            }
        }
    }

    /// [`Membership::eval`] of a number `x` that is not NaN, to the bit
    /// (for NaN it is not the reference's NaN: [`Self::member_of`] tests
    /// for it, and percepts are never NaN). With `rise` exact (see
    /// [`Self::rise`]) and in [+0, 1], never −0:
    /// - `tri(a, b, c)` is `min(left, right)` with `left = rise(x, a, b)`
    ///   and `right = 1 − rise(x, b, c)`: below `b`, `right` is 1 and the
    ///   reference's `left` is the smaller; above `b`, `left` is 1; at `b`
    ///   both are 1. When `a = b`, `rise(b, a, b)` is 0 (`x ≤ a` comes
    ///   first), so `left` is then the step `x ≥ b`, which is `rise` below
    ///   `b` and 1 from `b` on.
    /// - `trap(a, b, c, d)` likewise, `right = 1 − rise(x, c, d)`: below
    ///   `b`, `right` is 1; above `c`, `left` is 1; in between both are 1.
    ///
    /// `minsd` returns the second operand on a tie, the same number here.
    /// Min and max are one instruction each, where the reference's branches
    /// as selects are two compares and two `cmov`s through integer
    /// registers.
    fn member(&mut self, m: Membership, x: Value) -> Value {
        let one = self.f64(1.0);
        match m {
            Membership::Up(a, b) => self.rise(x, a, b),
            Membership::Down(a, b) => {
                let r = self.rise(x, a, b);
                self.b.ins().fsub(one, r)
            }
            Membership::Tri(a, b, c) => {
                let left = self.left(x, a, b);
                let r = self.rise(x, b, c);
                let right = self.b.ins().fsub(one, r);
                self.select_cmp(FloatCC::LessThan, left, right, left, right)
            }
            Membership::Trap(a, b, c, d) => {
                let left = self.left(x, a, b);
                let r = self.rise(x, c, d);
                let right = self.b.ins().fsub(one, r);
                self.select_cmp(FloatCC::LessThan, left, right, left, right)
            }
        }
    }

    /// A triangle's or trapezoid's rising side (see [`Self::member`]).
    fn left(&mut self, x: Value, a: f64, b: f64) -> Value {
        if a < b {
            self.rise(x, a, b)
        } else {
            let bv = self.f64(b);
            let bit = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, x, bv);
            self.select01(bit)
        }
    }

    /// The reference's `x ≤ a ? 0 : x ≥ b ? 1 : (x − a) / (b − a)`, as
    /// `min(max(q, 0), 1)` of `q = (x − a) / (b − a)`: equal to it for every
    /// `x` but NaN. Strictly between `a` and `b`, `q` is the reference's
    /// and in (0, 1] (rounding is monotone, and `x − a > 0` there); from
    /// `b` on, `q ≥ 1`; up to `a`, `q ≤ 0`, or NaN for `x = a = b` (0/0),
    /// both of which `max(q, 0)` (`q > 0 ? q : 0`, one `maxsd`) makes +0.
    /// The breakpoints are not too far apart, so `b − a` is finite; `x − a`
    /// may overflow to ±∞, which the clamp takes to 1 or 0 as it should.
    ///
    /// When `a = b` (as in `up(x, 0, -0)`; a valid netlist's points are
    /// finite and in order) the reference is the step `x > a`: the
    /// quotient would divide by −0 and turn it over.
    fn rise(&mut self, x: Value, a: f64, b: f64) -> Value {
        if a >= b {
            let av = self.f64(a);
            let bit = self.b.ins().fcmp(FloatCC::GreaterThan, x, av);
            return self.select01(bit);
        }
        let (av, width) = (self.f64(a), self.f64(b - a));
        let (zero, one) = (self.f64(0.0), self.f64(1.0));
        let d = self.b.ins().fsub(x, av);
        let q = self.b.ins().fdiv(d, width);
        let v = self.select_cmp(FloatCC::LessThan, zero, q, q, zero);
        self.select_cmp(FloatCC::LessThan, v, one, v, one)
    }

    /// [`member_of`](crate::eval::member_of): the degree of `x`, 0 for NaN.
    fn member_of(&mut self, m: Membership, x: Value) -> Value {
        let v = self.member(m, x);
        let zero = self.f64(0.0);
        let nan = self.b.ins().fcmp(FloatCC::Unordered, x, x);
        self.select_f64(nan, zero, v)
    }

    /// Stores `v` (a double, or a 64-bit integer) to word `index` of
    /// parameter `base`.
    fn store_f64(&mut self, v: Value, base: usize, index: usize) {
        let p = self.params[base];
        self.b
            .ins()
            .store(MemFlagsData::trusted(), v, p, (index * 8) as i32);
    }

    /// `state::end_register` for the register whose slots start at `base`,
    /// its block's activation `a` (a float) and whether `a ≥ 0.5`,
    /// `chosen` (a bit): with `chosen` the stretch (and its step 0) starts
    /// now if `p < 0.5`, else both are reset (NaN starts, step 0); then `p
    /// = a`. Branches, not selects: each value stored is then a constant,
    /// the tick's time or (fuzzy) the activation, so that the next tick's
    /// reads of the state wait on no chain of this tick's gates but
    /// through a predicted branch (with selects the register made one
    /// dependency chain across ticks, and a tick took twice as long).
    /// Crisp, `a` is 1 when `chosen` and +0 otherwise, stored as literals.
    fn end_register(&mut self, base: u32, a: Value, chosen: Value) {
        use crate::state::{P, START, STEP, STEP_START};
        let flags = MemFlagsData::trusted();
        let out = self.params[3];
        let slots = self
            .b
            .ins()
            .load(self.ptr, flags, out, (self.at.state() * 8) as i32);
        let at = |k: usize| ((base as usize + k) * 8) as i32;
        let (on, starts, off, join) = (
            self.b.create_block(),
            self.b.create_block(),
            self.b.create_block(),
            self.b.create_block(),
        );
        let (time, nan, zero) = (self.params[4], self.f64(f64::NAN), self.f64(0.0));
        let crisp = self.crisp_mode();
        self.b.ins().brif(chosen, on, &[], off, &[]);
        // Chosen: a stretch that begins now starts now.
        self.b.switch_to_block(on);
        let p = self.b.ins().load(types::F64, flags, slots, at(P));
        let half = self.f64(0.5);
        let began = self.b.ins().fcmp(FloatCC::LessThan, p, half);
        let a_on = if crisp { self.f64(1.0) } else { a };
        self.b.ins().store(flags, a_on, slots, at(P));
        self.b.ins().brif(began, starts, &[], join, &[]);
        self.b.switch_to_block(starts);
        self.b.ins().store(flags, time, slots, at(START));
        self.b.ins().store(flags, zero, slots, at(STEP));
        self.b.ins().store(flags, time, slots, at(STEP_START));
        self.b.ins().jump(join, &[]);
        // Not chosen: no stretch.
        self.b.switch_to_block(off);
        self.b.ins().store(flags, nan, slots, at(START));
        self.b.ins().store(flags, zero, slots, at(STEP));
        self.b.ins().store(flags, nan, slots, at(STEP_START));
        let a_off = if crisp { zero } else { a };
        self.b.ins().store(flags, a_off, slots, at(P));
        self.b.ins().jump(join, &[]);
        self.b.switch_to_block(join);
    }

    /// Fuzzy, the tick: the goal, then every block (inline, or by calling
    /// `chunks` chunk functions in turn), then the blend's finish.
    fn fuzzy_tick(&mut self, shape: &Shape, chunks: u32) -> bool {
        let netlist = self.netlist;
        let Some(goal) = self.value(netlist.goal) else {
            return false;
        };
        let channels = netlist.channels.len();
        self.store_f64(goal, 3, channels);
        let zero = self.f64(0.0);
        if !self.slots.is_empty() && self.slots.iter().any(|&s| s != u32::MAX) {
            // No faults yet this tick.
            let none = self.b.ins().iconst(types::I64, 0);
            self.store_f64(none, 3, self.at.fault_count());
        }
        let nan = may_be_nan(netlist, self.opts.blend);
        let mut accs = FxHashMap::default();
        if chunks == 0 {
            let all = (0, netlist.blocks.len() as u32);
            if !self.fuzzy_blocks(shape, all, &mut accs, true) {
                return false;
            }
        } else {
            let base = netlist.instances.len();
            for i in 0..3 * channels {
                self.store_f64(zero, 2, base + i);
            }
            for c in 0..chunks {
                let f = self.calls[&c];
                self.b.ins().call(f, &self.params);
            }
        }
        // The registers end the tick once every block's activation is in
        // `act`, after every read of the state.
        for &(blk, base) in self.reads.registers {
            let a = self.load_f64(1, blk as usize);
            let half = self.f64(0.5);
            let chosen = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, a, half);
            self.end_register(base, a, chosen);
        }
        for c in 0..channels as u32 {
            let [cmd, sum_a, _] = match accs.get(&c) {
                Some(&acc) => acc,
                None if chunks == 0 => [zero; 3],
                None => self.load_acc(c),
            };
            let v = self.settle(c, cmd, sum_a, nan[c as usize]);
            self.store_f64(v, 3, c as usize);
        }
        let none = self.b.ins().iconst(self.ptr, 0);
        self.b.ins().return_(&[none]);
        true
    }

    /// [`settle`](crate::eval::settle) of channel `c`, operation for
    /// operation: `sum` clamps to the channel's range, `average` divides,
    /// a declared channel is clamped under every blend, NaN is 0 and ±∞ is
    /// ±`f64::MAX`. `nan`: whether the command can be NaN or infinite
    /// ([`may_be_nan`]).
    fn settle(&mut self, c: u32, cmd: Value, sum_a: Value, nan: bool) -> Value {
        let channel = &self.netlist.channels[c as usize];
        let (lo, hi, declared) = (channel.lo, channel.hi, channel.declared);
        let blend = self.opts.blend;
        let v = match blend {
            Blend::Sum => self.clamp(cmd, lo, hi),
            Blend::Average => {
                let zero = self.f64(0.0);
                let q = self.b.ins().fdiv(cmd, sum_a);
                let v = self.select_cmp(FloatCC::GreaterThan, sum_a, zero, q, zero);
                if declared { self.clamp(v, lo, hi) } else { v }
            }
            Blend::Max if declared => self.clamp(cmd, lo, hi),
            Blend::Max => cmd,
        };
        if nan {
            let zero = self.f64(0.0);
            let nan = self.b.ins().fcmp(FloatCC::Unordered, v, v);
            let v = self.select_f64(nan, zero, v);
            // An overflowing sum (±∞, under `average`) is ±f64::MAX.
            self.clamp(v, -f64::MAX, f64::MAX)
        } else {
            v
        }
    }

    /// `f64::clamp`: `x < lo ? lo : x`, then `x > hi ? hi : x`, written
    /// `hi < x ? hi : x`: one `maxsd` and one `minsd`, whose results are
    /// exactly those of the comparisons (−0 and NaN included).
    fn clamp(&mut self, x: Value, lo: f64, hi: f64) -> Value {
        let (lo, hi) = (self.f64(lo), self.f64(hi));
        let v = self.select_cmp(FloatCC::LessThan, x, lo, lo, x);
        self.select_cmp(FloatCC::LessThan, hi, v, hi, v)
    }

    /// Fuzzy, one chunk of blocks: its enables and channel sums come from
    /// and go back to the state buffer.
    fn fuzzy_chunk(&mut self, shape: &Shape, range: (u32, u32)) -> bool {
        let mut accs = FxHashMap::default();
        if !self.fuzzy_blocks(shape, range, &mut accs, false) {
            return false;
        }
        if self.eager(range) {
            // Stored as they were summed.
            let none = self.b.ins().iconst(self.ptr, 0);
            self.b.ins().return_(&[none]);
            return true;
        }
        let base = self.netlist.instances.len();
        let mut touched: Vec<(u32, [Value; 3])> = accs.into_iter().collect();
        touched.sort_unstable_by_key(|&(c, _)| c);
        for (c, acc) in touched {
            for (j, v) in acc.into_iter().enumerate() {
                self.store_f64(v, 2, base + 3 * c as usize + j);
            }
        }
        let none = self.b.ins().iconst(self.ptr, 0);
        self.b.ins().return_(&[none]);
        true
    }

    /// Whether the channels' sums of blocks `range` are stored to the state
    /// buffer at every contribution, not just where the function ends. The
    /// optimiser computes a pure value where it is first used, so a sum
    /// used only at the end would be computed there, all of it, with every
    /// activation and value it adds kept live until then (spilled, past a
    /// few dozen); a store is a use where it stands. Small functions keep
    /// their sums in registers.
    fn eager(&self, range: (u32, u32)) -> bool {
        let actions = &self.netlist.actions;
        let first = actions.partition_point(|o| o.block < range.0);
        let end = actions.partition_point(|o| o.block < range.1);
        end - first > EAGER_SUMS
    }

    /// Channel `c`'s Σ A·v, Σ A and best A from the state buffer.
    fn load_acc(&mut self, c: u32) -> [Value; 3] {
        let base = self.netlist.instances.len() + 3 * c as usize;
        std::array::from_fn(|j| self.load_f64(2, base + j))
    }

    /// Blocks `range.0..range.1` in block order, straight-line: each
    /// block's `A = T(E, K)` and `E' = T(E, !K)` with the enable carried in
    /// a register, stored to `act`, and its actions added to `accs` (each
    /// channel's sums, from the state buffer or, for `whole`, from 0). Not
    /// `whole`: the enables of the instances still open at the end are
    /// stored to the state buffer for the next chunk.
    fn fuzzy_blocks(
        &mut self,
        shape: &Shape,
        range: (u32, u32),
        accs: &mut FxHashMap<u32, [Value; 3]>,
        whole: bool,
    ) -> bool {
        let netlist = self.netlist;
        // Per instance its running enable; `None` is exactly 1.
        let mut enable: FxHashMap<u32, Option<Value>> = FxHashMap::default();
        let mut act: FxHashMap<u32, Value> = FxHashMap::default();
        let first = netlist.actions.partition_point(|o| o.block < range.0);
        let mut actions = netlist.actions.iter().enumerate().skip(first).peekable();
        let blend = self.opts.blend;
        let eager = self.eager(range);
        let state_base = netlist.instances.len();
        for b in range.0..range.1 {
            let inst = shape.owner[b as usize];
            let e = if shape.blocks_of(inst as usize)[0] == b {
                netlist.instances[inst as usize]
                    .caller
                    .map(|c| match act.get(&c) {
                        Some(&a) => a,
                        // The caller is in an earlier chunk, which stored it.
                        None => self.load_f64(1, c as usize),
                    })
            } else {
                match enable.get(&inst) {
                    Some(&e) => e,
                    None => Some(self.load_f64(2, inst as usize)),
                }
            };
            let (Some(k), Some(nk)) = (
                self.value(shape.k[b as usize]),
                self.value(shape.nk[b as usize]),
            ) else {
                return false;
            };
            let zero = self.nodes.len() as u32;
            let a = self.chain_and(e, k, shape.k[b as usize] == zero, shape.k_first[b as usize]);
            let e = self.chain_and(
                e,
                nk,
                shape.nk[b as usize] == zero,
                shape.nk_first[b as usize],
            );
            enable.insert(inst, Some(e));
            act.insert(b, a);
            self.store_f64(a, 1, b as usize);
            // The block's position in its instance's chain.
            let pos = shape.blocks_of(inst as usize).partition_point(|&x| x < b) as u32;
            let skip = self.skip_if_inactive(pos, b, a, accs, whole);
            while let Some((index, out)) = actions.next_if(|(_, o)| o.block == b) {
                let c = out.channel;
                let av = match out.value {
                    // a · 1 = a exactly.
                    ActionValue::Const(1.0) => a,
                    ActionValue::Const(value) => {
                        let v = self.f64(value);
                        self.b.ins().fmul(a, v)
                    }
                    ActionValue::Node(g) => {
                        let Some(raw) = self.value(g) else {
                            return false;
                        };
                        let v = self.action_value(index as u32, a, raw);
                        self.b.ins().fmul(a, v)
                    }
                };
                let [mut cmd, mut sum_a, mut best] = match accs.get(&c) {
                    Some(&acc) => acc,
                    None if whole => {
                        let zero = self.f64(0.0);
                        [zero; 3]
                    }
                    None => self.load_acc(c),
                };
                match blend {
                    Blend::Sum | Blend::Average => {
                        cmd = self.b.ins().fadd(cmd, av);
                        if blend == Blend::Average {
                            sum_a = self.b.ins().fadd(sum_a, a);
                        }
                    }
                    Blend::Max => {
                        let wins = self.b.ins().fcmp(FloatCC::GreaterThan, a, best);
                        best = self.select_f64(wins, a, best);
                        cmd = self.select_f64(wins, av, cmd);
                    }
                }
                if eager {
                    let at = state_base + 3 * c as usize;
                    self.store_f64(cmd, 2, at);
                    match blend {
                        Blend::Sum => {}
                        Blend::Average => self.store_f64(sum_a, 2, at + 1),
                        Blend::Max => self.store_f64(best, 2, at + 2),
                    }
                }
                accs.insert(c, [cmd, sum_a, best]);
            }
            if let Some(skip) = skip {
                self.join_inactive(skip, accs);
            }
        }
        if !whole {
            let mut open: Vec<(u32, Option<Value>)> = enable.into_iter().collect();
            open.sort_unstable_by_key(|&(i, _)| i);
            for (inst, e) in open {
                let e = e.unwrap_or_else(|| self.f64(1.0));
                self.store_f64(e, 2, inst as usize);
            }
        }
        true
    }

    /// Fuzzy: the value a computed action contributes, `raw` when finite,
    /// else 0 ([`action_value`](crate::eval::action_value)); and when it is
    /// not finite and the activation `a` is above 0, the fault recorded in
    /// `out`. Values are finite but for faults, so the test is a branch
    /// (predicted) to a cold block, which leaves the common path an `andpd`,
    /// a `ucomisd` and a jump. The cold block writes the fault to the next
    /// free place and counts it only when `a > 0`.
    fn action_value(&mut self, index: u32, a: Value, raw: Value) -> Value {
        let inf = self.f64(f64::INFINITY);
        // `is_finite`: |x| < ∞, false for NaN.
        let magnitude = self.b.ins().fabs(raw);
        let finite = self.b.ins().fcmp(FloatCC::LessThan, magnitude, inf);
        let not_finite = self.b.create_block();
        let done = self.b.create_block();
        let v = self.b.append_block_param(done, types::F64);
        self.b.set_cold_block(not_finite);
        self.b
            .ins()
            .brif(finite, done, &[raw.into()], not_finite, &[]);
        self.b.switch_to_block(not_finite);
        // out[faults + 2n] = index; out[faults + 2n + 1] = raw; n += a > 0.
        // There is room: at most one fault per computed value is counted.
        let at = self.at;
        let (out, flags) = (self.params[3], MemFlagsData::trusted());
        let count = (at.fault_count() * 8) as i32;
        let n = self.b.ins().load(types::I64, flags, out, count);
        let offset = self.b.ins().ishl_imm_u(n, 4);
        let offset = if self.ptr == types::I64 {
            offset
        } else {
            self.b.ins().ireduce(self.ptr, offset)
        };
        let slot = self.b.ins().iadd(out, offset);
        let id = self.b.ins().iconst(types::I64, index as i64);
        let base = (at.faults() * 8) as i32;
        self.b.ins().store(flags, id, slot, base);
        self.b.ins().store(flags, raw, slot, base + 8);
        let zero = self.f64(0.0);
        let active = self.b.ins().fcmp(FloatCC::GreaterThan, a, zero);
        let active = self.b.ins().uextend(types::I64, active);
        let n1 = self.b.ins().iadd(n, active);
        self.b.ins().store(flags, n1, out, count);
        self.b.ins().jump(done, &[zero.into()]);
        self.b.switch_to_block(done);
        v
    }

    /// An Activate or Quelch, `T(e, x)` as the netlist's gate computes it:
    /// `x` itself when the enable is the constant 1, the constant +0 when
    /// the gate is (not `T(e, 0)`, which is −0 for `e = −0` with the
    /// product), and the operands in the gate's order otherwise (`min` of
    /// −0 and +0 is its second operand).
    fn chain_and(&mut self, e: Option<Value>, x: Value, zero: bool, x_first: bool) -> Value {
        match e {
            None => x,
            Some(_) if zero => self.f64(0.0),
            Some(e) if x_first => self.and(x, e),
            Some(e) => self.and(e, x),
        }
    }

    fn load_f64(&mut self, base: usize, index: usize) -> Value {
        let p = self.params[base];
        self.b
            .ins()
            .load(types::F64, MemFlagsData::trusted(), p, (index * 8) as i32)
    }

    /// Crisp, the tick: the goal, then the entry's walk.
    fn crisp_tick(&mut self, shape: &Shape) -> bool {
        let netlist = self.netlist;
        let Some(goal) = self.value(netlist.goal) else {
            return false;
        };
        let goal = self.select01(goal);
        self.store_f64(goal, 3, netlist.channels.len());
        let zero = self.b.ins().iconst(types::I32, 0);
        let active = self.params[2];
        self.b.ins().store(MemFlagsData::trusted(), zero, active, 0);
        self.call_instance(shape.entry);
        let none = self.b.ins().iconst(self.ptr, 0);
        self.b.ins().return_(&[none]);
        true
    }

    /// Crisp, one group of an instance's rules, entered with the enable on:
    /// returns 1 when the walk goes on past its last rule, else 0.
    fn crisp_group(&mut self, shape: &Shape, group: Group) -> bool {
        let nodes = self.nodes;
        let stop = self.b.create_block();
        for &blk in group.rules(shape) {
            let (k, nk) = (shape.k[blk as usize], shape.nk[blk as usize]);
            let Some(kv) = self.value(k) else {
                return false;
            };
            let fire = self.b.create_block();
            let rest = self.b.create_block();
            // Usually !K is Not(K): fired means stop, else go on.
            let after_fire = if nodes.get(nk as usize) == Some(&Node::Not(k)) {
                self.b.ins().brif(kv, fire, &[], rest, &[]);
                stop
            } else {
                let Some(nkv) = self.value(nk) else {
                    return false;
                };
                let cont = self.b.create_block();
                self.b.ins().brif(kv, fire, &[], cont, &[]);
                self.b.switch_to_block(cont);
                self.b.ins().brif(nkv, rest, &[], stop, &[]);
                cont
            };
            self.b.switch_to_block(fire);
            self.record(blk);
            if !self.fired_values(blk) {
                return false;
            }
            for &kid in shape.callees(blk) {
                self.call_instance(kid);
            }
            self.b.ins().jump(after_fire, &[]);
            self.b.switch_to_block(rest);
        }
        let on = self.b.ins().iconst(self.ptr, 1);
        self.b.ins().return_(&[on]);
        self.b.switch_to_block(stop);
        let off = self.b.ins().iconst(self.ptr, 0);
        self.b.ins().return_(&[off]);
        true
    }

    /// Crisp, in a rule's firing: its computed action values, raw, to their
    /// slots in `out`, for the blend in Rust (which replaces a value that
    /// is not finite by 0 and records the fault). Gates already computed
    /// are reused; those computed here are forgotten after, since the
    /// firing does not dominate the code after it. `false` over budget.
    fn fired_values(&mut self, blk: u32) -> bool {
        let actions = &self.netlist.actions;
        let first = actions.partition_point(|o| o.block < blk);
        let mark = self.m.log.len();
        let at = self.at;
        for (i, out) in actions.iter().enumerate().skip(first) {
            if out.block != blk {
                break;
            }
            if let ActionValue::Node(g) = out.value {
                let Some(v) = self.value(g) else {
                    return false;
                };
                self.store_f64(v, 3, at.value(self.slots[i]));
            }
        }
        self.m.forget_since(mark);
        true
    }

    /// Calls instance `inst`'s groups in turn while each says to go on; the
    /// code continues after them in a new block.
    fn call_instance(&mut self, inst: u32) {
        let (start, end) = self.inst_groups[inst as usize];
        let after = self.b.create_block();
        for g in start..end {
            let f = self.calls[&g];
            let call = self.b.ins().call(f, &self.params);
            let on = self.b.inst_results(call)[0];
            if g + 1 < end {
                let next = self.b.create_block();
                self.b.ins().brif(on, next, &[], after, &[]);
                self.b.switch_to_block(next);
            } else {
                self.b.ins().jump(after, &[]);
            }
        }
        if start == end {
            self.b.ins().jump(after, &[]);
        }
        self.b.switch_to_block(after);
    }

    /// `act[b] = 1`, `active[1 + active[0]++] = b`.
    fn record(&mut self, blk: u32) {
        let one = self.f64(1.0);
        self.store_f64(one, 1, blk as usize);
        let active = self.params[2];
        let flags = MemFlagsData::trusted();
        let n = self.b.ins().load(types::I32, flags, active, 0);
        let wide = self.b.ins().uextend(self.ptr, n);
        let offset = self.b.ins().ishl_imm_u(wide, 2);
        let at = self.b.ins().iadd(active, offset);
        let id = self.b.ins().iconst(types::I32, blk as i64);
        self.b.ins().store(flags, id, at, 4);
        let n1 = self.b.ins().iadd_imm_u(n, 1);
        self.b.ins().store(flags, n1, active, 0);
    }
}

/// Per channel, whether its blended command might be NaN or ±∞ before
/// settling, which [`settle`](crate::eval::settle) makes 0 or ±`f64::MAX`. Every contribution `A·v`
/// is finite (`v` finite or replaced by 0, `A` in [0, 1]), so a sum that
/// overflows stays ±∞ and is never ∞ − ∞, nor is its average or a max:
/// with inputs in their ranges the command is never NaN. The check is
/// emitted anyway where a sum could overflow at all (a computed value, up
/// to ±`f64::MAX`, or literals whose magnitudes add up past 10³⁰⁰), so
/// that even activations outside [0, 1] (truth inputs out of range) settle
/// as the reference does; it costs two instructions per such channel.
fn may_be_nan(netlist: &Netlist, blend: Blend) -> Vec<bool> {
    let mut total = vec![0.0f64; netlist.channels.len()];
    if blend != Blend::Max {
        for a in &netlist.actions {
            total[a.channel as usize] += match a.value {
                ActionValue::Const(v) => v.abs(),
                ActionValue::Node(_) => f64::INFINITY,
            };
        }
    }
    total.into_iter().map(|t| t > 1e300).collect()
}

/// The comparison of `op`, false whenever an operand is NaN (`!=` too).
fn float_cc(op: Compare) -> FloatCC {
    match op {
        Compare::Lt => FloatCC::LessThan,
        Compare::Le => FloatCC::LessThanOrEqual,
        Compare::Gt => FloatCC::GreaterThan,
        Compare::Ge => FloatCC::GreaterThanOrEqual,
        Compare::Eq => FloatCC::Equal,
        Compare::Ne => FloatCC::OrderedNotEqual,
    }
}

/// A crisp leaf as one comparison, `(input, t, neg)`: its bit is
/// `(x ≥ t) != neg` for every finite input `x`. A percept is `x ≥ cut`;
/// `x > t` is `x ≥ t⁺` (the next float above `t`), `x < t` is `!(x ≥ t)`
/// and `x ≤ t` is `!(x ≥ t⁺)`; `up` rises and `down` falls monotonically,
/// in floating point too (rounding is monotone), so after the cut each is
/// one comparison with the first input at which it changes. `None` for the
/// other leaves (triangles, trapezoids, memberships that can be NaN).
fn threshold(node: &Node, cut: f64) -> Option<(u32, f64, bool)> {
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

#[cfg(test)]
mod tests {
    use super::first_true;
    use crate::{Engine, EvalOptions, Evaluator, JitEngine, Mode, State};
    use std::cell::Cell;
    use trc_ir::*;

    thread_local! {
        /// Calls of `sin` from generated code on this thread.
        pub(super) static SIN_CALLS: Cell<usize> = const { Cell::new(0) };
    }

    /// One sequence of `rules` rules `sin(x) > 2 + r/1000 -> move(sin(x))`
    /// (never true), then `true -> move`, its goal the first condition: a
    /// walk that visits every group, fuzzy code in several chunks, all
    /// needing the one `sin(x)`.
    fn shared_sine(rules: usize) -> Netlist {
        let mut nodes = vec![
            Node::Const(0.0),
            Node::Const(1.0),
            Node::Value(0),
            Node::Unary(UnaryOp::Sin, 2),
        ];
        let push = |nodes: &mut Vec<Node>, n: Node| {
            nodes.push(n);
            (nodes.len() - 1) as u32
        };
        let (mut blocks, mut actions) = (Vec::new(), Vec::new());
        let mut enable = 1;
        let mut goal = 0;
        for r in 0..=rules {
            let (k, activate, quelch) = if r == rules {
                (1, enable, 0)
            } else {
                let t = push(&mut nodes, Node::Num(2.0 + r as f64 / 1000.0));
                let k = push(&mut nodes, Node::Compare(3, Compare::Gt, t));
                let nk = push(&mut nodes, Node::Not(k));
                if r == 0 {
                    goal = k;
                    (k, k, nk)
                } else {
                    let a = push(&mut nodes, Node::And(enable, k));
                    let q = push(&mut nodes, Node::And(enable, nk));
                    (k, a, q)
                }
            };
            blocks.push(EisaBlock {
                id: format!("s.{}", r + 1),
                instance: 0,
                enable,
                input: k,
                quelch,
                activate,
                condition: String::new(),
                action: String::new(),
                span: (0, 0),
                register: None,
            });
            actions.push(ActionOutput {
                block: r as u32,
                channel: 0,
                value: if r == rules {
                    ActionValue::Const(1.0)
                } else {
                    ActionValue::Node(3)
                },
                step: None,
                discrete: None,
            });
            enable = quelch;
        }
        let netlist = Netlist {
            format: FORMAT.into(),
            version: VERSION,
            entry: "s".into(),
            inputs: vec![Input {
                key: "x".into(),
                name: "x".into(),
                args: Vec::new(),
                kind: InputKind::Number,
            }],
            nodes,
            instances: vec![Instance {
                seq: "s".into(),
                args: Vec::new(),
                caller: None,
                enable: 1,
                blocks: (0..=rules as u32).collect(),
            }],
            blocks,
            channels: vec![Channel::undeclared("move".into())],
            actions,
            registers: Vec::new(),
            memory: Vec::new(),
            writes: Vec::new(),
            tables: Default::default(),
            goal,
        };
        netlist.validate().expect("valid");
        netlist
    }

    /// A numeric gate that every group of a crisp walk, or every chunk of
    /// fuzzy code, needs is computed once per tick, and the results are
    /// the reference's.
    #[test]
    fn a_shared_gate_is_computed_once_per_tick() {
        let netlist = shared_sine(300);
        for mode in [Mode::Crisp, Mode::Fuzzy] {
            let options = EvalOptions {
                mode,
                ..EvalOptions::default()
            };
            let mut jit = JitEngine::new(&netlist, options).expect("compiles");
            let mut reference = Evaluator::new(&netlist, options);
            let (mut s1, mut s2) = (jit.state(), State::new(&netlist));
            for (t, x) in [0.5, -1.0, 0.5, 3.0].into_iter().enumerate() {
                let before = SIN_CALLS.with(Cell::get);
                jit.step(&[x], t as f64, &mut s1);
                assert_eq!(SIN_CALLS.with(Cell::get) - before, 1, "{mode:?}, tick {t}");
                reference.step(&[x], t as f64, &mut s2);
                assert_eq!(jit.commands(), reference.commands(), "{mode:?}");
                let last = netlist.blocks.len() as u32 - 1;
                assert_eq!(jit.activation(last), reference.activation(last));
                assert_eq!(jit.activation(last), 1.0);
            }
        }
    }

    /// `x ≥ first_true(p)` is `p(x)` for monotone `p`, at and around the
    /// threshold, for the membership functions and cuts the crisp walk compiles to one compare.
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
