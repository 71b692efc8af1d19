//! CONTRACT-2 §5's state across engines and modes: every engine carries it,
//! equal to the reference to the bit tick by tick (activations, commands,
//! goal, faults, memory), a stateless program keeps an empty state, and on
//! crisp frames the fuzzy rules of §5 give the crisp ones; for random
//! programs with persistence, timers, timed sequences, discrete actions and
//! memory over random frame sequences with random time steps.

use proptest::prelude::*;

use crate::common::any_options;
use trc_baselines::interp::{Interpreter, NaiveCircuit, Tree};
use trc_eval::{
    Blend, ChainEngine, Engine, EvalOptions, Evaluator, JitEngine, Mode, State, TNorm, engine,
};

const PERCEPTS: [&str; 4] = ["a", "b", "c", "d"];

/// One rule: its condition, its persistence, its actions.
fn rule() -> impl Strategy<Value = String> {
    let cond = (0..4usize, 0..4usize, any::<bool>()).prop_map(|(x, y, and)| {
        format!(
            "{} {} {}",
            PERCEPTS[x],
            if and { "&" } else { "|" },
            PERCEPTS[y]
        )
    });
    let persistence = prop_oneof![
        Just(String::new()),
        (0..4usize).prop_map(|c| format!(" or_while {}", PERCEPTS[c])),
        (0..4usize).prop_map(|c| format!(" commit_while {}", PERCEPTS[c])),
        (1..20u32).prop_map(|d| format!(" min_time {}", f64::from(d) / 10.0)),
        (0..4usize, 1..20u32).prop_map(|(c, d)| format!(
            " or_while {} min_time {}",
            PERCEPTS[c],
            f64::from(d) / 10.0
        )),
    ];
    let action = prop_oneof![
        Just("go".to_string()),
        Just("shoot".to_string()),
        Just("go, remember(seen)".to_string()),
        Just("set(n, n + 1)".to_string()),
        (1..10u32, 1..10u32).prop_map(|(x, y)| format!(
            "[go: {}, (turn, shoot): {}, stop]",
            f64::from(x) / 10.0,
            f64::from(y) / 10.0
        )),
        (1..10u32).prop_map(|x| format!("[turn: {}, go: 0.2]", f64::from(x) / 10.0)),
    ];
    (cond, persistence, action).prop_map(|(c, p, a)| format!("    {c}{p} -> {a};\n"))
}

fn program() -> impl Strategy<Value = String> {
    prop::collection::vec(rule(), 1..6).prop_map(|rules| {
        format!(
            "action shoot discrete;\nmem seen;\nmem n = 0;\nmain seq s {{\n{}    seen -> stop;\n    true -> turn;\n}}\n",
            rules.concat()
        )
    })
}

/// Frames of 0/1 percepts, each with a time step of 0 to 0.5 s.
fn frames() -> impl Strategy<Value = Vec<([bool; 4], u32)>> {
    prop::collection::vec((any::<[bool; 4]>(), 0..6u32), 1..40)
}

fn options(mode: Mode) -> EvalOptions {
    EvalOptions {
        mode,
        tnorm: TNorm::Min,
        blend: Blend::Sum,
        cut: 1.0,
    }
}

#[test]
fn the_fast_engines_carry_state_and_a_stateless_program_keeps_none() {
    let stateful = trc_lower::compile(
        "mem seen;\nmain seq s { a or_while b -> go; seen -> nil; true -> remember(seen); }\n",
        None,
    )
    .expect("compiles");
    let fast = if cfg!(feature = "jit") {
        "jit"
    } else {
        "chain"
    };
    for mode in [Mode::Crisp, Mode::Fuzzy] {
        assert_eq!(
            JitEngine::new(&stateful, options(mode)).is_some(),
            cfg!(feature = "jit")
        );
        assert!(ChainEngine::new(&stateful, options(mode)).is_some());
        assert_eq!(engine(&stateful, options(mode)).name(), fast);
    }
    // `commit_while` too (`fast/carry.rs` rechains it), in the entry and
    // in a sub-sequence, and a committed rule that calls one.
    let committed = trc_lower::compile(
        "main seq s { a commit_while b -> go; c -> t; d commit_while a -> t; true -> stop; }\n\
         seq t { b commit_while a -> go; a commit_while c -> stop; true -> nil; }\n",
        None,
    )
    .expect("compiles");
    for mode in [Mode::Crisp, Mode::Fuzzy] {
        assert_eq!(engine(&committed, options(mode)).name(), fast);
        assert!(ChainEngine::new(&committed, options(mode)).is_some());
    }
    let stateless =
        trc_lower::compile("main seq s { a -> go; true -> stop; }\n", None).expect("compiles");
    assert!(!stateless.is_stateful());
    assert!(State::new(&stateless).memory().is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// CONTRACT-2 §5: "with crisp inputs this is exactly the crisp rule".
    #[test]
    fn fuzzy_state_on_crisp_frames_is_the_crisp_state(text in program(), frames in frames()) {
        let netlist = trc_lower::compile(&text, None).expect("compiles");
        let mut crisp = Evaluator::new(&netlist, options(Mode::Crisp));
        let mut fuzzy = Evaluator::new(&netlist, options(Mode::Fuzzy));
        let (mut sc, mut sf) = (State::new(&netlist), State::new(&netlist));
        let order: Vec<usize> = netlist
            .inputs
            .iter()
            .map(|i| PERCEPTS.iter().position(|p| *p == i.key).expect("a percept"))
            .collect();
        let mut time = 0.0;
        for (tick, (frame, step)) in frames.iter().enumerate() {
            time += f64::from(*step) / 10.0;
            let inputs: Vec<f64> = order.iter().map(|&p| f64::from(u8::from(frame[p]))).collect();
            prop_assert_eq!(sc.memory(), sf.memory(), "memory before tick {}", tick);
            crisp.step(&inputs, time, &mut sc);
            fuzzy.step(&inputs, time, &mut sf);
            let mut chosen = 0;
            for b in 0..netlist.blocks.len() as u32 {
                let (c, f) = (crisp.activation(b), fuzzy.activation(b));
                prop_assert_eq!(c.to_bits(), f.to_bits(), "block {} at tick {}\n{}", b, tick, text);
                if c > 0.0 {
                    chosen += 1;
                }
            }
            // One rule per tick in the one instance.
            prop_assert_eq!(chosen, 1, "tick {}\n{}", tick, text);
            for (c, f) in crisp.commands().iter().zip(fuzzy.commands()) {
                prop_assert_eq!(c.to_bits(), f.to_bits(), "tick {}\n{}", tick, text);
            }
        }
    }
}

/// A condition over the truth percepts `a`, `b`, `c` and the numeric
/// percept `x`.
fn percept_condition() -> impl Strategy<Value = String> {
    prop_oneof![
        (0..3usize, 0..3usize, any::<bool>()).prop_map(|(p, q, and)| format!(
            "{} {} !{}",
            ["a", "b", "c"][p],
            if and { "&" } else { "|" },
            ["a", "b", "c"][q]
        )),
        Just("up(x, 0, 3) & !b".to_string()),
        Just("x > 1".to_string()),
        Just("a".to_string()),
    ]
}

/// ... or over the memories `seen` and `n` too.
fn condition() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => percept_condition(),
        1 => prop_oneof![
            Just("a & seen".to_string()),
            Just("!seen | c".to_string()),
            Just("n > 2".to_string()),
            Just("b & n <= x".to_string()),
        ],
    ]
}

/// A rule of the random stateful programs: a condition, a persistence
/// (`or_while`, `min_time` with a literal or computed duration,
/// `commit_while` with or without `min_time`), and actions among plain ones with literal or computed
/// values, timed sequences with literal and computed step durations and
/// discrete steps, discrete actions whose argument changes, memory writes
/// and a call of a sub-sequence that keeps state of its own.
fn stateful_rule() -> impl Strategy<Value = String> {
    let persistence = prop_oneof![
        Just(String::new()),
        Just(String::new()),
        condition().prop_map(|c| format!(" or_while {c}")),
        (1..20u32).prop_map(|d| format!(" min_time {}", f64::from(d) / 10.0)),
        Just(" min_time 0.1 * n".to_string()),
        (condition(), 1..20u32)
            .prop_map(|(c, d)| format!(" or_while {c} min_time {}", f64::from(d) / 10.0)),
        condition().prop_map(|c| format!(" commit_while {c}")),
        (condition(), 1..20u32)
            .prop_map(|(c, d)| format!(" commit_while {c} min_time {}", f64::from(d) / 10.0)),
    ];
    let action = prop_oneof![
        Just("go".to_string()),
        Just("go(x - n)".to_string()),
        Just("shoot".to_string()),
        Just("kick(x)".to_string()),
        Just("kick(n), go(0.5)".to_string()),
        Just("go, remember(seen)".to_string()),
        Just("forget(seen), turn(2)".to_string()),
        Just("set(n, n + 1)".to_string()),
        Just("set(n, x / (n - 2)), go".to_string()),
        Just("sub".to_string()),
        (1..10u32, 1..10u32).prop_map(|(x, y)| format!(
            "[go: {}, (turn, shoot): {}, stop]",
            f64::from(x) / 10.0,
            f64::from(y) / 10.0
        )),
        (1..10u32).prop_map(|x| format!(
            "[turn: {}, (kick(n), set(n, n + x)): 0.1 * x, go: 0.2]",
            f64::from(x) / 10.0
        )),
        Just("[remember(seen): 0.3, forget(seen)]".to_string()),
    ];
    prop_oneof![
        6 => (condition(), persistence, action).prop_map(|(c, p, a)| format!("    {c}{p} -> {a};\n")),
        // A committed rule that calls the sub-sequence, whose chain starts
        // from the rule's activation, not the chain's (`fast/carry.rs`).
        1 => (condition(), condition())
            .prop_map(|(c, h)| format!("    {c} commit_while {h} -> sub;\n")),
    ]
}

/// ... in a program whose sub-sequence commits (once, twice) or not.
fn stateful_program() -> impl Strategy<Value = String> {
    let first = prop_oneof![Just("min_time 0.3"), Just("commit_while !a")];
    let second = prop_oneof![Just("or_while a"), Just("commit_while a | x > 1")];
    (prop::collection::vec(stateful_rule(), 1..7), first, second).prop_map(|(rules, first, second)| {
        format!(
            "action shoot discrete;\naction kick(v) discrete;\nmem seen;\nmem n = 0;\n\
             main seq s {{\n{}    seen -> stop;\n    true -> turn;\n}}\n\
             seq sub {{\n    b {first} -> go(n);\n    c {second} -> kick(x), remember(seen);\n    true -> [stop: 0.2, turn];\n}}\n",
            rules.concat()
        )
    })
}

/// Frames of fuzzy or crisp truth percepts and a number, each with a time
/// step of 0 to 0.5 s, or now and then a long one.
fn stateful_frames() -> impl Strategy<Value = Vec<([f64; 3], f64, f64)>> {
    let truth = prop_oneof![Just(0.0), Just(1.0), Just(0.3), Just(0.5), Just(0.8)];
    let number = prop_oneof![Just(-1.0), Just(0.0), Just(0.4), Just(2.0), Just(5.0)];
    let step = prop_oneof![
        4 => (0..6u32).prop_map(|s| f64::from(s) / 10.0),
        1 => Just(3.0),
    ];
    prop::collection::vec(([truth.clone(), truth.clone(), truth], number, step), 1..40)
}

/// [`stateful_frames`] as the netlist's input vectors (percepts `a`, `b`,
/// `c` from the truths, `x` the number, in the netlist's input order), each
/// with its time: the running sum of the steps.
fn ticks(netlist: &trc_ir::Netlist, frames: &[([f64; 3], f64, f64)]) -> Vec<(Vec<f64>, f64)> {
    let order: Vec<usize> = netlist
        .inputs
        .iter()
        .map(|i| {
            ["a", "b", "c", "x"]
                .iter()
                .position(|p| *p == i.key)
                .expect("a percept")
        })
        .collect();
    let mut time = 0.0;
    frames
        .iter()
        .map(|(truth, x, step)| {
            time += step;
            let inputs = order
                .iter()
                .map(|&p| if p == 3 { *x } else { truth[p] })
                .collect();
            (inputs, time)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Issue 14 point 3: every engine carries the state through `step`,
    /// equal to the reference to the bit over sequences of frames, each
    /// with a state of its own.
    #[test]
    fn every_engine_carries_the_state_as_the_reference(
        text in stateful_program(),
        frames in stateful_frames(),
        options in any_options(),
    ) {
        let netlist = trc_lower::compile(&text, None).expect("compiles");
        // The fast engines take every stateful program, `commit_while`
        // included (`fast/carry.rs`).
        let chain = ChainEngine::new(&netlist, options);
        prop_assert!(chain.is_some(), "{}", text);
        let jit = JitEngine::new(&netlist, options);
        prop_assert_eq!(jit.is_some(), cfg!(feature = "jit"), "{}", text);
        let mut engines: Vec<Box<dyn Engine + '_>> = vec![engine(&netlist, options)];
        if let Some(chain) = chain {
            engines.push(Box::new(chain));
        }
        if let Some(jit) = jit {
            engines.push(Box::new(jit));
        }
        let mut reference = Evaluator::new(&netlist, options);
        let mut want_state = State::new(&netlist);
        let mut states: Vec<State> = engines.iter().map(|e| e.state()).collect();
        for (tick, (inputs, time)) in ticks(&netlist, &frames).into_iter().enumerate() {
            reference.step(&inputs, time, &mut want_state);
            for (e, state) in engines.iter_mut().zip(&mut states) {
                e.step(&inputs, time, state);
                let ctx = || format!("{} at tick {tick} ({options:?})\n{text}", e.name());
                if let Err(why) = crate::common::same_tick(&netlist, &**e, state, &reference, &want_state) {
                    prop_assert!(false, "{}: {}", why, ctx());
                }
            }
        }
    }
}

/// A program of persistence alone (`or_while`, `min_time`), which the
/// tree-walking interpreter carries.
fn persistence_program() -> impl Strategy<Value = String> {
    let persistence = prop_oneof![
        Just(String::new()),
        percept_condition().prop_map(|c| format!(" or_while {c}")),
        (1..20u32).prop_map(|d| format!(" min_time {}", f64::from(d) / 10.0)),
        Just(" min_time 0.1 * x".to_string()),
        (percept_condition(), 1..20u32)
            .prop_map(|(c, d)| format!(" or_while {c} min_time {}", f64::from(d) / 10.0)),
    ];
    let rule = (percept_condition(), persistence, 0..3usize)
        .prop_map(|(c, p, a)| format!("    {c}{p} -> {};\n", ["go", "turn(2)", "sub"][a]));
    prop::collection::vec(rule, 1..7).prop_map(|rules| {
        format!(
            "main seq s {{\n{}    true -> turn;\n}}\n\
             seq sub {{\n    b min_time 0.3 -> go(x);\n    true -> stop;\n}}\n",
            rules.concat()
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// The interpreter and the naive circuit `trc bench` compares the
    /// engines with carry persistence as the reference does, within rounding.
    #[test]
    fn the_baselines_carry_persistence(
        text in persistence_program(),
        frames in stateful_frames(),
        options in any_options(),
    ) {
        let file = trc_syntax::parse(&text).expect("parses");
        let program = trc_lower::resolve::resolve(&file, None).expect("resolves");
        let netlist = trc_lower::lower::lower(&program, &text).expect("lowers");
        let tree = Tree::new(&program, &netlist).expect("persistence is interpreted");
        let mut interp = Interpreter::new(&tree, options);
        let mut naive = NaiveCircuit::new(&tree, options);
        let mut reference = Evaluator::new(&netlist, options);
        let mut state = State::new(&netlist);
        for (tick, (inputs, time)) in ticks(&netlist, &frames).into_iter().enumerate() {
            reference.step(&inputs, time, &mut state);
            interp.eval_at(&inputs, time);
            naive.eval_at(&inputs, time);
            for b in 0..netlist.blocks.len() as u32 {
                let want = reference.activation(b);
                for (name, got) in [("interp", interp.activation(b)), ("naive", naive.activation(b))] {
                    prop_assert!(
                        (got - want).abs() <= 1e-9,
                        "{} block {} at tick {}: {} vs {} ({:?})\n{}",
                        name, b, tick, got, want, options, text
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Persistence alone (`or_while`, `min_time`): the JIT reads the state
    /// in place and, on the crisp table and in fuzzy code, ends the
    /// registers in the generated code (`fast/carry.rs`'s `StateReads`),
    /// the carry's tight loop otherwise (`Persist::update_plain`). Every
    /// engine equal to the reference to the bit, its whole state included
    /// (the stretch and step slots too), from a state set by hand (a `p`
    /// that is neither 0 nor 1, a stretch begun in the past).
    #[test]
    fn plain_registers_are_the_reference(
        text in persistence_program(),
        frames in stateful_frames(),
        options in any_options(),
        start in prop::collection::vec((prop_oneof![Just(0.0), Just(0.3), Just(0.7), Just(1.0)], prop_oneof![Just(f64::NAN), Just(0.0), Just(-0.2)]), 3),
    ) {
        let netlist = trc_lower::compile(&text, None).expect("compiles");
        let mut engines: Vec<Box<dyn Engine + '_>> = vec![engine(&netlist, options)];
        engines.push(Box::new(ChainEngine::new(&netlist, options).expect("carries the state")));
        if let Some(jit) = JitEngine::new(&netlist, options) {
            engines.push(Box::new(jit));
        }
        let mut want_state = State::new(&netlist);
        for (r, &(p, s)) in start.iter().enumerate().take(netlist.registers.len()) {
            want_state.set_register(r as u32, p, s);
        }
        let mut reference = Evaluator::new(&netlist, options);
        let mut states: Vec<State> = engines.iter().map(|_| want_state.clone()).collect();
        for (tick, (inputs, time)) in ticks(&netlist, &frames).into_iter().enumerate() {
            reference.step(&inputs, time, &mut want_state);
            for (e, state) in engines.iter_mut().zip(&mut states) {
                e.step(&inputs, time, state);
                let ctx = || format!("{} at tick {tick} ({options:?})\n{text}", e.name());
                if let Err(why) = crate::common::same_tick(&netlist, &**e, state, &reference, &want_state) {
                    prop_assert!(false, "{}: {}", why, ctx());
                }
                for r in 0..netlist.registers.len() as u32 {
                    let (p, age) = trc_eval::state::held_and_age(state, r, time);
                    let (want_p, want_age) = trc_eval::state::held_and_age(&want_state, r, time);
                    prop_assert_eq!(p.to_bits(), want_p.to_bits(), "register {}: {}", r, ctx());
                    prop_assert_eq!(age.to_bits(), want_age.to_bits(), "register {}: {}", r, ctx());
                }
                // Every slot, the step's too (NaN and −0 printed as such).
                prop_assert_eq!(format!("{state:?}"), format!("{want_state:?}"), "{}", ctx());
            }
        }
    }
}
