//! CONTRACT-2 §6 on the fast engines: the JIT and the chain engine accept
//! netlists with tables (row chains, selectors, gated outputs, held
//! bindings) and give the reference [`Evaluator`]'s bits tick by tick:
//! every block's activation, every command, the goal, the faults and the
//! whole state (registers, memory, held bindings), in every mode, T-norm,
//! blend and cut.
//!
//! Hand-written programs, one per feature of §6 that reaches the circuit
//! (a generated program of any shape is `tables.rs`'s), each on random
//! frames: a random number of rows in each table (0 to its `max`), fields
//! drawn from a handful of values so that ties between slots are common
//! (the first maximum must win), `−0.0` among them (a `min` tie shows its
//! sign), and random time steps for the timers.

use proptest::prelude::*;
use trc_eval::{Blend, ChainEngine, Engine, EvalOptions, Evaluator, JitEngine, Mode, State, TNorm};
use trc_ir::{FieldKind, InputKind, Netlist};

use crate::common::Rng;

/// The programs, each with what it covers.
const PROGRAMS: &[(&str, &str)] = &[
    (
        "one binding atom",
        "table t(x) max 4;
         action move(speed: -1..1);
         main seq s { t(X) & X > 0.2 -> move(X); a -> go; true -> nil; }",
    ),
    (
        "two binding atoms: their combinations, the first atom outermost",
        "table t(x) max 3;
         table u(y) max 3;
         action move(speed: -1..1);
         main seq s {
             t(X) & u(Y) & up(Y, 0, 1) & X > -0.5 -> move(X - Y), turn(Y);
             t(X) & b -> move(X);
             true -> stop;
         }",
    ),
    (
        "not over a table atom, with and without a bound variable",
        "table t(x) max 3;
         table u(y) max 2;
         main seq s {
             t(X) & not u(X) & up(X, 0, 1) -> go(X);
             a & not t(_) -> turn;
             true -> stop;
         }",
    ),
    (
        "atoms binding nothing: `_` and literals",
        "table t(x, y) max 3;
         main seq s {
             t(_, 0.5) & a -> go;
             t(_, _) | b -> turn;
             true -> stop;
         }",
    ),
    (
        "enumerated variables selecting channels (gated outputs)",
        "table see(thing: bottle | can | cup, dist, dir: left | centre | right) max 4;
         table holding(thing: bottle | can | cup) max 1;
         main seq collect {
             holding(T) -> nil;
             see(T, D, _) & D < 0.3 & up(D, 0, 0.3) -> grab(T, D);
             see(bottle, D, Dir) & not see(_, _, centre) -> turn(Dir);
             see(T, D, centre) & see(U, E, _) & D < E -> approach(T, D), avoid(U);
             true -> turn(left);
         }",
    ),
    (
        "name fields compared with == and !=",
        "table bar(id: name, d) max 4;
         action move(speed: -1..1);
         main seq s {
             bar(N, D) & N == a & D > 0 -> move(D);
             bar(N, D) & N != b & a -> move(-D);
             bar(c, D) -> go(D);
             true -> stop;
         }",
    ),
    (
        "held bindings with or_while and min_time",
        "table t(x) max 3;
         table see(thing: bottle | can, dist) max 3;
         action move(speed: -1..1);
         main seq s {
             t(X) & X > 0.5 or_while a min_time 0.3 -> move(X);
             see(T, D) & D < 0.5 or_while see(T, _) -> grab(T, D);
             t(X) & X < 0 min_time 0.2 -> move(X), turn;
             true -> stop;
         }",
    ),
    (
        "a table rule in a sub-sequence, with a run-time argument",
        "table t(x) max 3;
         table see(thing: bottle | can, dist) max 2;
         action move(speed: -1..1);
         main seq s {
             a -> sub;
             see(T, D) & D < 0.5 -> fetch(T);
             true -> nil;
         }
         seq sub { t(X) & X > 0 or_while b -> move(X); true -> stop; }
         seq fetch(K) { t(X) & X > 0.5 -> grab(K), move(X); true -> turn; }",
    ),
    (
        "numeric and name run-time arguments of a stateless sub-sequence",
        "table t(x) max 3;
         table bar(id: name, d) max 2;
         action move(speed: -1..1);
         main seq s {
             t(X) & X > -0.5 -> go(X);
             bar(N, D) & D > 0 -> approach(N, D);
             true -> nil;
         }
         seq go(V) { V > 0.5 -> move(V); a -> move(-V); true -> stop; }
         seq approach(M, E) { M == a -> move(E); true -> turn; }",
    ),
    (
        "numeric and name run-time arguments of sub-sequences that keep state: a new instance \
         when they change",
        "table t(x) max 3;
         table bar(id: name, d) max 2;
         action move(speed: -1..1);
         action grab(x) discrete;
         mem n = 0;
         main seq s {
             t(X) & X > -0.5 -> go(X);
             bar(N, D) & D > 0 min_time 0.2 -> approach(N, D);
             true -> nil;
         }
         seq go(V) {
             V > 0.5 min_time 0.3 -> move(V);
             a or_while b -> move(-V);
             c -> [(turn, set(n, V)): V + 0.2, stop];
             true -> stop;
         }
         seq approach(M, E) { M == a commit_while b -> move(E); true -> turn, grab(E); }",
    ),
];

/// Table rules spread over 300 rules, past the JIT's crisp groups (64
/// rules) and fuzzy chunks (128 blocks): each function computes its own
/// chains, and the conditions read a `hypot` of percepts that rules in
/// later functions only read directly: a gate several functions share, computed once per tick
/// by the first that needs it, which the sharing finds only by seeing
/// through the chains to the gates they read. The other rules rarely hold,
/// so that crisp walks reach the later groups.
fn deep() -> String {
    let mut rules = String::new();
    for i in 0..300 {
        rules += &if i % 25 == 3 {
            format!(
                "    p{} & t(X) & X > hypot(u, v) - {} -> move(X), turn({}), go(abs(X) + 1);\n",
                i % 2,
                f64::from(i) / 100.0,
                i % 7
            )
        } else if [135, 270].contains(&i) {
            format!("    hypot(u, v) > 2.8 & n{i} > 1 -> go({});\n", i % 5)
        } else {
            format!("    n{i} > 1.9 -> go({});\n", i % 5)
        };
    }
    format!(
        "table t(x) max 3;\naction move(speed: -1..1);\nmain seq s {{\n{rules}    true -> stop;\n}}\n"
    )
}

/// Values that tie often, `−0.0` and `+0.0` among them.
const TIES: [f64; 7] = [-0.0, 0.0, 0.25, 0.5, 0.75, 1.0, -0.5];

/// A frame: each table a random number of rows (0 to `max`, in the first
/// slots, as a host fills them), its fields from [`TIES`] or a random
/// number, enumerated ones a valid index, names one of the program's
/// literals' codes or two more; empty slots 0. The other inputs: truth
/// values 0, 1, −0 or random, numbers random.
fn frame(rng: &mut Rng, netlist: &Netlist) -> Vec<f64> {
    let mut values: Vec<f64> = netlist
        .inputs
        .iter()
        .map(|input| match input.kind {
            InputKind::Truth if rng.chance(50) => [0.0, 1.0, -0.0][rng.below(3)],
            InputKind::Truth => rng.unit(),
            InputKind::Number => rng.number(-2.0, 2.0),
        })
        .collect();
    let names = netlist.tables.names.len() + 2;
    for table in &netlist.tables.tables {
        let rows = rng.below(table.max as usize + 1);
        let fields = table.fields.len();
        for slot in 0..table.max as usize {
            let present = slot < rows;
            values[table.present[slot] as usize] = f64::from(u8::from(present));
            for (f, field) in table.fields.iter().enumerate() {
                let v = match &field.kind {
                    _ if !present => 0.0,
                    FieldKind::Number if rng.chance(70) => TIES[rng.below(TIES.len())],
                    FieldKind::Number => rng.number(-1.0, 1.0),
                    FieldKind::Enum(values) => rng.below(values.len()) as f64,
                    FieldKind::Name => rng.below(names) as f64,
                };
                values[table.values[slot * fields + f] as usize] = v;
            }
        }
    }
    values
}

fn options(rng: &mut Rng) -> EvalOptions {
    let mode = [Mode::Crisp, Mode::Fuzzy][rng.below(2)];
    EvalOptions {
        mode,
        tnorm: [TNorm::Min, TNorm::Product, TNorm::Lukasiewicz][rng.below(3)],
        blend: [Blend::Sum, Blend::Average, Blend::Max][rng.below(3)],
        cut: if mode == Mode::Crisp && rng.chance(30) {
            0.5
        } else {
            1.0
        },
    }
}

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

/// Program `which` (`PROGRAMS.len()` for [`deep`]) over random frames with `options`: each fast
/// engine, on a state of its own, equal to the reference after every tick.
fn check(which: usize, seed: u64, options: EvalOptions) -> Result<(), TestCaseError> {
    let deep = deep();
    let (what, text) = PROGRAMS
        .get(which)
        .copied()
        .unwrap_or(("table rules over many functions", &deep));
    let netlist = trc_lower::compile(text, None)
        .map_err(|d| TestCaseError::fail(format!("{what}: {d:?}")))?;
    prop_assert!(netlist.has_tables());
    let mut rng = Rng(seed);
    let mut reference = Evaluator::new(&netlist, options);
    let chain = ChainEngine::new(&netlist, options);
    prop_assert!(chain.is_some(), "{}: the chain engine accepts tables", what);
    let jit = JitEngine::new(&netlist, options);
    prop_assert_eq!(
        jit.is_some(),
        cfg!(feature = "jit"),
        "{}: the JIT accepts tables, where it is built",
        what
    );
    let mut fast: Vec<Box<dyn Engine + '_>> = vec![Box::new(chain.unwrap())];
    fast.extend(jit.map(|j| Box::new(j) as Box<dyn Engine + '_>));
    let mut want_state = State::new(&netlist);
    let mut states: Vec<State> = fast.iter().map(|_| State::new(&netlist)).collect();
    let mut time = 0.0;
    for tick in 0..24 {
        time += [0.0, 0.1, 0.2, 0.5][rng.below(4)];
        let inputs = frame(&mut rng, &netlist);
        reference.step(&inputs, time, &mut want_state);
        for (engine, state) in fast.iter_mut().zip(&mut states) {
            engine.step(&inputs, time, state);
            let ctx = || {
                format!(
                    "{what}, {options:?}, tick {tick}, {}\n{inputs:?}",
                    engine.name()
                )
            };
            for b in 0..netlist.blocks.len() as u32 {
                prop_assert_eq!(
                    engine.activation(b).to_bits(),
                    reference.activation(b).to_bits(),
                    "block {}: {} vs {}; {}",
                    netlist.block_id(&netlist.blocks[b as usize]),
                    engine.activation(b),
                    reference.activation(b),
                    ctx()
                );
            }
            prop_assert_eq!(
                bits(engine.commands()),
                bits(reference.commands()),
                "commands {:?} vs {:?}; {}",
                engine.commands(),
                reference.commands(),
                ctx()
            );
            prop_assert_eq!(
                engine.goal().to_bits(),
                reference.goal().to_bits(),
                "goal; {}",
                ctx()
            );
            prop_assert_eq!(
                format!("{:?}", engine.faults()),
                format!("{:?}", reference.faults()),
                "faults; {}",
                ctx()
            );
            // The whole state: registers, memory and held bindings (NaN
            // until first written, which `{:?}` shows as such).
            prop_assert_eq!(
                format!("{state:?}"),
                format!("{want_state:?}"),
                "state; {}",
                ctx()
            );
        }
    }
    Ok(())
}

/// Every program compiles to a netlist that uses what it is about, so that
/// the comparison below covers it.
#[test]
fn the_programs_cover_chains_selectors_gates_and_held_bindings() {
    let netlist = |i: usize| trc_lower::compile(PROGRAMS[i].1, None).expect("compiles");
    assert!(!netlist(0).tables.selectors.is_empty());
    assert!(netlist(1).tables.chains.iter().any(|c| c.atoms.len() == 2));
    assert!(!netlist(4).tables.gated.is_empty());
    assert!(!netlist(5).tables.names.is_empty());
    assert!(!netlist(6).tables.held.is_empty());
    assert!(netlist(6).is_stateful());
    assert!(netlist(7).instances.len() > 2);
    assert!(!netlist(7).tables.held.is_empty());
    assert!(netlist(8).instances.len() == 3);
    assert!(
        netlist(9)
            .registers
            .iter()
            .filter(|r| r.fresh.is_some())
            .count()
            >= 4
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn fast_engines_match_the_reference_on_tables(
        which in 0..=PROGRAMS.len(),
        seed in any::<u64>(),
        opts in any::<u64>(),
    ) {
        check(which, seed, options(&mut Rng(opts)))?;
    }
}

/// Every program in every mode, norm and blend, on a fixed seed: the
/// proptest above draws them at random.
#[test]
fn every_program_and_option() {
    for which in 0..=PROGRAMS.len() {
        for mode in [Mode::Crisp, Mode::Fuzzy] {
            for tnorm in [TNorm::Min, TNorm::Product, TNorm::Lukasiewicz] {
                for blend in [Blend::Sum, Blend::Average, Blend::Max] {
                    let options = EvalOptions {
                        mode,
                        tnorm,
                        blend,
                        cut: 1.0,
                    };
                    if let Err(e) = check(which, 11 + which as u64, options) {
                        panic!("{e}");
                    }
                }
            }
        }
    }
}
