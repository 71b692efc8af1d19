//! The fast evaluator allocates nothing per tick after set-up.
//!
//! A counting global allocator records every allocation; evaluating many
//! ticks (every strategy, mode and T-norm, on nested programs, and on a
//! netlist with arithmetic, computed action values that fault and declared
//! ranges, and on a program with CONTRACT-2 §5's state) must not move the count. This file is its own test binary, so its allocator sees
//! only this test, and it is one `#[test]` so no other test thread allocates
//! meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use trc_baselines::frames;
use trc_baselines::interp::{Interpreter, Tree};
use trc_eval::{
    Blend, ChainEngine, Engine, EvalOptions, Evaluator, JitEngine, Mode, TNorm, engine,
};
use trc_lower::resolve;

use crate::arith_netlists::{Build, frame};
use crate::common::Rng;

struct Counting;

thread_local! {
    // Per thread: the test harness's own threads allocate while a test runs.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the allocator is also called while thread locals are torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const PROGRAM: &str = "
pred near(b) = at(b) | up(dist(b), 0, 1) & !blocked;
main seq top {
    done -> nil;
    near(a) & facing -> sub(a, 0.5), move;
    somewhat p -> sub(b, 1), sub(c, 0.25);
    very q | r -> rotate(-1);
    true -> rotate;
}
seq sub(x, v) {
    at(x) -> grab(x);
    near(x) -> inner(x), move(v);
    true -> rotate(v);
}
seq inner(y) {
    facing & at(y) -> grab(y);
    dist(y) < 0.5 -> move(-0.5);
    true -> nil;
}
";

/// Every mode, T-norm and blend, at the default cut.
fn every_option() -> Vec<EvalOptions> {
    let mut all = Vec::new();
    for mode in [Mode::Crisp, Mode::Fuzzy] {
        for tnorm in [TNorm::Min, TNorm::Product, TNorm::Lukasiewicz] {
            for blend in [Blend::Sum, Blend::Average, Blend::Max] {
                all.push(EvalOptions {
                    mode,
                    tnorm,
                    blend,
                    cut: 1.0,
                });
            }
        }
    }
    all
}

/// What [`engine`] picks, the reference, the chain engine and, where it is
/// built, the JIT (which must then compile `netlist`).
fn every_engine<'n>(
    netlist: &'n trc_ir::Netlist,
    options: EvalOptions,
) -> Vec<Box<dyn Engine<'n> + 'n>> {
    let jit = JitEngine::new(netlist, options);
    assert_eq!(jit.is_some(), cfg!(feature = "jit"), "compiles to code");
    let mut engines: Vec<Box<dyn Engine<'n> + 'n>> = vec![
        engine(netlist, options),
        Box::new(Evaluator::new(netlist, options)),
        Box::new(ChainEngine::new(netlist, options).expect("lower's shape")),
    ];
    engines.extend(jit.map(|j| Box::new(j) as Box<dyn Engine<'n> + 'n>));
    engines
}

#[test]
fn no_allocation_per_tick() {
    let start = allocations();
    let file = trc_syntax::parse(PROGRAM).expect("parses");
    let program = resolve::resolve(&file, None).expect("resolves");
    let netlist = trc_lower::lower::lower(&program, PROGRAM).expect("lowers");
    let tree = Tree::new(&program, &netlist).expect("tree");
    let ring = frames::frames(&netlist, 64, frames::SEED);
    let width = netlist.inputs.len();
    assert!(allocations() > start, "the counting allocator sees set-up");
    for options in every_option() {
        for mut fast in every_engine(&netlist, options) {
            let mut state = fast.state();
            let mut interp = Interpreter::new(&tree, options);
            let before = allocations();
            let mut sink = 0.0;
            for tick in 0..10_000 {
                let frame = &ring[(tick % 64) * width..][..width];
                fast.step(frame, tick as f64 * 0.1, &mut state);
                sink += fast.commands()[0] + fast.goal() + fast.activation(1);
                sink += fast.active().map(|(_, a)| a).sum::<f64>();
                interp.eval(frame);
                sink += interp.commands()[0];
            }
            let after = allocations();
            assert_eq!(
                after - before,
                0,
                "{options:?} {} allocated during ticks",
                fast.name()
            );
            assert!(sink.is_finite());
        }
    }
    arithmetic();
    stateful();
    tables();
}

/// CONTRACT-2 §5: persistence, timers, a timed sequence with a computed
/// step duration and discrete steps, a discrete action whose argument
/// changes, memory writes, `commit_while` in the entry and in a
/// sub-sequence keeping state of its own, and a computed value that
/// faults. Every engine carries the state without
/// allocating.
const STATEFUL: &str = "
action shoot discrete;
action kick(v) discrete;
mem seen;
mem n = 0;
main seq s {
    done -> nil;
    a & !b or_while c min_time 0.4 -> go(x / (n - 2)), kick(x);
    b min_time 0.2 -> [turn: 0.3, (shoot, set(n, n + 1)): 0.1 * x, go: 0.2];
    b & c commit_while !a -> kick(n);
    seen & c -> sub, forget(seen);
    x > 1 -> remember(seen), stop;
    true -> turn;
}
seq sub {
    a min_time 0.3 -> go(n);
    b commit_while c -> go(x);
    c or_while b -> kick(n), set(n, n - x);
    true -> [stop: 0.2, turn];
}
";

fn stateful() {
    let netlist = trc_lower::compile(STATEFUL, None).expect("compiles");
    assert!(netlist.is_stateful());
    let ring = frames::frames(&netlist, 64, frames::SEED);
    let width = netlist.inputs.len();
    for options in every_option() {
        for mut fast in every_engine(&netlist, options) {
            let mut state = fast.state();
            let before = allocations();
            let (mut changed, mut time) = (0, 0.0);
            for tick in 0..10_000 {
                let frame = &ring[(tick % 64) * width..][..width];
                let memory = state.memory()[1];
                // Time steps of 0 to 0.3 s, so that timers expire.
                time += (tick % 4) as f64 * 0.1;
                fast.step(frame, time, &mut state);
                std::hint::black_box((fast.commands(), fast.goal(), fast.faults()));
                std::hint::black_box(fast.active().map(|(_, a)| a).sum::<f64>());
                if state.memory()[1].to_bits() != memory.to_bits() {
                    changed += 1;
                }
            }
            let after = allocations();
            assert_eq!(
                after - before,
                0,
                "{options:?} {} allocated during ticks on state",
                fast.name()
            );
            assert!(changed > 0, "{options:?}: the memory never changed");
        }
    }
}

/// CONTRACT-2 §6: row chains, selectors, a held binding, outputs whose
/// channel an enumerated variable selects and a sub-sequence called with
/// one, on frames with rows, through every engine (the fast ones carry the
/// held binding and blend the gated outputs in `fast/carry.rs`): the
/// tables are fixed-capacity inputs and the picks a buffer made once.
fn tables() {
    const TEXT: &str = "\
table see(thing: bottle | can | cup, dist, dir: left | centre | right) max 8;
table holding(thing: bottle | can | cup) max 1;
main seq collect {
    holding(T)                                  -> nil;
    see(T, D, _) & D < 0.3 & up(D, 0, 0.3) or_while see(T, _, _) -> grab(T, D);
    see(bottle, D, Dir) & not see(_, _, centre) -> turn(Dir);
    see(T, D, centre) & see(U, E, _) & D < E    -> approach(T, D), avoid(U);
    see(T, D, left) & D < 0.8                   -> fetch(T);
    true                                        -> turn(left);
}
seq fetch(K) {
    near -> grab(K, 0.5);
    true -> turn(right);
}
";
    let netlist = trc_lower::compile(TEXT, None).expect("compiles");
    assert!(netlist.has_tables());
    let mut rng = Rng(7);
    // Slots present or not, enumerated fields valid indices, distances in
    // [0, 1): the frames `trc eval` would make of rows.
    let ring: Vec<Vec<f64>> = (0..64)
        .map(|_| {
            netlist
                .inputs
                .iter()
                .map(|i| match i.kind {
                    trc_ir::InputKind::Truth => f64::from(u8::from(rng.chance(60))),
                    trc_ir::InputKind::Number if i.key.ends_with(".dist") => rng.unit(),
                    trc_ir::InputKind::Number => rng.below(3) as f64,
                })
                .collect()
        })
        .collect();
    for options in every_option() {
        for mut engine in every_engine(&netlist, options) {
            let mut state = engine.state();
            let before = allocations();
            let mut sink = 0.0;
            for tick in 0..5_000 {
                engine.step(&ring[tick % ring.len()], tick as f64 * 0.1, &mut state);
                sink += engine.commands().iter().sum::<f64>();
                sink += engine.active().map(|(_, a)| a).sum::<f64>();
                std::hint::black_box((engine.goal(), engine.faults(), state.memory()));
            }
            let after = allocations();
            assert_eq!(
                after - before,
                0,
                "{options:?} {} allocated during ticks with tables",
                engine.name()
            );
            assert!(sink.is_finite() && sink > 0.0);
        }
    }
}

/// A generated netlist with numeric gates (`libm` calls among them),
/// computed action values and a declared channel, on frames that make some
/// of those values NaN or infinite, through every engine, the JIT's machine
/// code included: recording the faults allocates nothing either.
fn arithmetic() {
    // With the JIT, crisp, one netlist on its walk and one on its decision
    // table, whose code computes the fired blocks' action values.
    let kinds: &[bool] = if cfg!(feature = "jit") {
        &[false, true]
    } else {
        &[false]
    };
    for &table in kinds {
        arithmetic_on(table);
    }
}

/// Whether crisp `netlist` runs on the JIT's decision table (whose engine,
/// unlike the walk, names no fired blocks).
fn on_table(netlist: &trc_ir::Netlist) -> bool {
    let crisp = EvalOptions {
        mode: Mode::Crisp,
        ..EvalOptions::default()
    };
    JitEngine::new(netlist, crisp).is_some_and(|jit| jit.fired().is_none())
}

fn arithmetic_on(table: bool) {
    // The first generated netlist with all of that whose frames fault.
    let (netlist, ring) = (0..200)
        .find_map(|seed| {
            let netlist = Build::new(seed).netlist();
            let mut rng = Rng(seed);
            let ring: Vec<(Vec<f64>, f64)> =
                (0..64).map(|t| frame(&mut rng, &netlist, t)).collect();
            let mut reference = Evaluator::new(&netlist, EvalOptions::default());
            let mut state = reference.state();
            let faults = ring
                .iter()
                .filter(|(values, time)| {
                    reference.step(values, *time, &mut state);
                    !reference.faults().is_empty()
                })
                .count();
            let wanted = netlist.has_arithmetic()
                && netlist.channels.iter().any(|c| c.declared)
                && faults >= 4
                && on_table(&netlist) == table;
            wanted.then_some((netlist, ring))
        })
        .expect("a generated netlist with arithmetic whose frames fault");
    for options in every_option() {
        for mut fast in every_engine(&netlist, options) {
            let mut state = fast.state();
            let before = allocations();
            let mut faults = 0;
            for tick in 0..10_000 {
                let (values, time) = &ring[tick % ring.len()];
                fast.step(values, *time, &mut state);
                // Commands are finite whatever the faults (settle).
                assert!(fast.commands().iter().all(|c| c.is_finite()));
                std::hint::black_box((fast.goal(), fast.activation(0)));
                std::hint::black_box(fast.active().map(|(_, a)| a).sum::<f64>());
                faults += fast.faults().len();
            }
            let after = allocations();
            assert_eq!(
                after - before,
                0,
                "{options:?} {} allocated during ticks on arithmetic",
                fast.name()
            );
            assert!(faults > 0, "{options:?}: no faults recorded");
        }
    }
}
