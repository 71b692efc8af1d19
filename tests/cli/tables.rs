//! CONTRACT-2 §6 end to end: tables in frames, variables bound by table
//! atoms, the first maximising combination, negation as failure, channels
//! selected by enumerated variables; and a property test of the circuit
//! against the contract's semantics written out directly, on random rows.

use proptest::prelude::*;
use serde_json::Value;

use trc_eval::{Engine, EvalOptions, Evaluator, Mode, State, TNorm};
use trc_ir::{NameCodes, Netlist};

use crate::util::{temp_dir, trc};

/// The contract's example.
const COLLECT: &str = "\
table see(thing: bottle | can | cup, dist, dir: left | centre | right) max 8;
table holding(thing: bottle | can | cup) max 1;

main seq collect {
    holding(T)                                  -> nil;
    see(T, D, _) & D < 0.3                      -> grab(T);
    see(bottle, D, Dir) & not see(_, _, centre) -> turn(Dir);
    see(T, D, centre)                           -> approach(T, D);
    true                                        -> turn(left);
}
";

fn compile(text: &str) -> Netlist {
    trc_lower::compile(text, None).unwrap_or_else(|e| panic!("{e:?}"))
}

/// One tick: the activations > 0 by rule id, the commands that are not 0.
type Tick = (Vec<(String, f64)>, Vec<(String, f64)>);

/// Evaluates frames (one JSON object each) through the library, as `trc
/// eval` does, and returns per frame the activations > 0 by rule id and
/// the commands that are not 0.
fn eval(net: &Netlist, options: EvalOptions, frames: &[&str]) -> Vec<Tick> {
    let mut engine = Evaluator::new(net, options);
    let mut state = State::new(net);
    let mut values = vec![0.0; net.inputs.len()];
    let mut names = NameCodes::default();
    frames
        .iter()
        .enumerate()
        .map(|(i, f)| {
            trc_cli::json_frame::read_frame_with(net, f, &mut values, &mut names)
                .unwrap_or_else(|d| panic!("{f}: {d:?}"));
            engine.step(&values, i as f64 * 0.1, &mut state);
            let active = (0..net.blocks.len())
                .map(|b| {
                    (
                        net.block_id(&net.blocks[b]).to_string(),
                        engine.activation(b as u32),
                    )
                })
                .filter(|(_, a)| *a > 0.0)
                .collect();
            let commands = net
                .channels
                .iter()
                .zip(engine.commands())
                .filter(|(_, c)| **c != 0.0)
                .map(|(ch, c)| (ch.key.clone(), *c))
                .collect();
            (active, commands)
        })
        .collect()
}

/// [`eval`]'s commands alone, tick by tick.
fn commands(net: &Netlist, options: EvalOptions, frames: &[&str]) -> Vec<Vec<(String, f64)>> {
    eval(net, options, frames)
        .into_iter()
        .map(|(_, commands)| commands)
        .collect()
}

fn pairs(p: &[(&str, f64)]) -> Vec<(String, f64)> {
    p.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

fn crisp() -> EvalOptions {
    EvalOptions::default()
}

fn fuzzy(tnorm: TNorm) -> EvalOptions {
    EvalOptions {
        mode: Mode::Fuzzy,
        tnorm,
        ..EvalOptions::default()
    }
}

#[test]
fn the_contracts_collect_example_picks_the_first_solution() {
    let net = compile(COLLECT);
    let got = eval(
        &net,
        crisp(),
        &[
            // No rows: the fallback.
            r#"{"see":[],"holding":[]}"#,
            // A near can: grab(can), its thing bound by the first atom.
            r#"{"see":[["can",0.2,"left"]],"holding":[]}"#,
            // Two near things: the first row is the first solution.
            r#"{"see":[["cup",0.1,"left"],["can",0.2,"right"]],"holding":[]}"#,
            // A far bottle on the right and nothing in the centre: turn(Dir)
            // drives the channel its value names.
            r#"{"see":[["can",0.5,"left"],["bottle",0.9,"right"]],"holding":[]}"#,
            // Something in the centre: `not see(_, _, centre)` fails; rule 4
            // binds the centre row and passes its distance on.
            r#"{"see":[["bottle",0.9,"right"],{"thing":"cup","dist":0.7,"dir":"centre"}],"holding":[]}"#,
            // Holding something: the goal, whatever is seen.
            r#"{"see":[["can",0.1,"left"]],"holding":[["cup"]]}"#,
        ],
    );
    let want = vec![
        (pairs(&[("collect.5", 1.0)]), pairs(&[("turn(left)", 1.0)])),
        (pairs(&[("collect.2", 1.0)]), pairs(&[("grab(can)", 1.0)])),
        (pairs(&[("collect.2", 1.0)]), pairs(&[("grab(cup)", 1.0)])),
        (pairs(&[("collect.3", 1.0)]), pairs(&[("turn(right)", 1.0)])),
        (
            pairs(&[("collect.4", 1.0)]),
            pairs(&[("approach(cup)", 0.7)]),
        ),
        (pairs(&[("collect.1", 1.0)]), vec![]),
    ];
    assert_eq!(got, want);
}

#[test]
fn in_fuzzy_mode_the_truth_is_the_maximum_and_the_binding_its_first_combination() {
    let text = "\
table see(thing: bottle | can, dist) max 4;
main seq s {
    see(T, D) & down(D, 0, 1) -> approach(T, D);
    true -> wait;
}
";
    let net = compile(text);
    for tnorm in [TNorm::Min, TNorm::Product, TNorm::Lukasiewicz] {
        // Degrees 0.2, 0.6, 0.6: the maximum is 0.6, first reached by the
        // can in row 1, not the later bottle with the same degree, nor the
        // first row.
        let got = eval(
            &net,
            fuzzy(tnorm),
            &[r#"{"see":[["bottle",0.8],["can",0.4],["bottle",0.4]]}"#],
        );
        let a = 1.0 - 0.4;
        let wait = tnorm.and(1.0, 1.0 - a);
        assert_eq!(
            got[0],
            (
                pairs(&[("s.1", a), ("s.2", wait)]),
                pairs(&[("approach(can)", a * 0.4), ("wait", wait)])
            ),
            "{tnorm:?}"
        );
    }
}

#[test]
fn negation_as_failure_keeps_the_outside_variables_fixed() {
    // want(X) & not on(_, X): a wanted block nothing is on.
    let text = "\
table want(block: a | b | c) max 3;
table on(top: a | b | c, under: a | b | c) max 3;
main seq s {
    want(X) & not on(_, X) -> pick(X);
    true -> wait;
}
";
    let net = compile(text);
    let got = eval(
        &net,
        crisp(),
        &[
            // a is covered by b; c is free: the second wanted block.
            r#"{"want":[["a"],["c"]],"on":[["b","a"]]}"#,
            // Both covered: no solution.
            r#"{"want":[["a"],["c"]],"on":[["b","a"],["a","c"]]}"#,
            // Objects keyed by field, in any order.
            r#"{"want":[{"block":"b"}],"on":[{"under":"a","top":"c"}]}"#,
        ],
    );
    assert_eq!(got[0].1, pairs(&[("pick(c)", 1.0)]));
    assert_eq!(got[1].1, pairs(&[("wait", 1.0)]));
    assert_eq!(got[2].1, pairs(&[("pick(b)", 1.0)]));
}

#[test]
fn a_later_atom_naming_a_bound_variable_tests_equality_by_name() {
    // The two tables list the values in different orders: equality is of
    // names, not of indices.
    let text = "\
table see(thing: bottle | can | cup, dist) max 4;
table wanted(thing: cup | can) max 2;
action fetch(what: bottle | can | cup, speed: 0..1);
main seq s {
    see(T, D) & wanted(T) & D < 2 -> fetch(T, 0.5);
    see(T, _) & T != bottle -> look(T);
    true -> wait;
}
";
    let net = compile(text);
    let got = eval(
        &net,
        crisp(),
        &[
            r#"{"see":[["bottle",1],["can",1.5],["cup",0.5]],"wanted":[["cup"],["can"]]}"#,
            r#"{"see":[["bottle",1],["can",3]],"wanted":[["can"]]}"#,
            r#"{"see":[["bottle",1]],"wanted":[["can"]]}"#,
        ],
    );
    // The first row that matches: the can (row 1), not the cup (row 2),
    // although the cup is wanted first.
    assert_eq!(got[0].1, pairs(&[("fetch(can)", 0.5)]));
    assert_eq!(got[1].1, pairs(&[("look(can)", 1.0)]));
    assert_eq!(got[2].1, pairs(&[("wait", 1.0)]));
}

#[test]
fn name_fields_compare_as_text_with_literals_and_with_each_other() {
    let text = "\
table bar(id: name, distance) max 4;
table target(id: name) max 1;
main seq s {
    bar(I, D) & target(I) -> go(D);
    bar(I, D) & I == spare -> slow(D);
    true -> wait;
}
";
    let net = compile(text);
    let got = eval(
        &net,
        crisp(),
        &[
            r#"{"bar":[["x",1],["y",0.5]],"target":[["y"]]}"#,
            r#"{"bar":[["x",1],["spare",0.25]],"target":[["z"]]}"#,
            // A text first seen now gets a new code, equal only to itself.
            r#"{"bar":[["new text",0.75]],"target":[["new text"]]}"#,
            r#"{"bar":[["x",1]],"target":[]}"#,
        ],
    );
    assert_eq!(got[0].1, pairs(&[("go", 0.5)]));
    assert_eq!(got[1].1, pairs(&[("slow", 0.25)]));
    assert_eq!(got[2].1, pairs(&[("go", 0.75)]));
    assert_eq!(got[3].1, pairs(&[("wait", 1.0)]));
}

#[test]
fn a_held_rule_keeps_its_binding_and_bound_values_reach_actions() {
    // CONTRACT-2 §5.3: the chosen rule is evaluated first under the values
    // it was bound to; while that holds it keeps them (TeleoR's "same
    // instantiation"), even when a fresh solution exists or none does.
    let text = "\
table see(thing: bottle | can, dist) max 2;
action approach(speed: 0..1);
main seq s {
    see(T, D) & D < 1 or_while see(T, _) -> approach(D), mark(T);
    true -> wait;
}
";
    let net = compile(text);
    let frames = [
        r#"{"see":[["can",0.5]]}"#,
        // A fresh solution (the bottle) exists, but the can is still seen:
        // the rule keeps the can and its distance.
        r#"{"see":[["bottle",0.2],["can",3]]}"#,
        // No combination satisfies the condition; `or_while` holds it, with
        // the values bound on the last tick they were bound.
        r#"{"see":[["can",3]]}"#,
        // The can is gone: evaluated afresh, the bottle.
        r#"{"see":[["bottle",0.2]]}"#,
        r#"{"see":[]}"#,
    ];
    let want = vec![
        pairs(&[("approach", 0.5), ("mark(can)", 1.0)]),
        pairs(&[("approach", 0.5), ("mark(can)", 1.0)]),
        pairs(&[("approach", 0.5), ("mark(can)", 1.0)]),
        pairs(&[("approach", 0.2), ("mark(bottle)", 1.0)]),
        pairs(&[("wait", 1.0)]),
    ];
    // Crisp inputs: fuzzy mode gives the same ticks, whatever the T-norm.
    for options in [crisp(), fuzzy(TNorm::Min), fuzzy(TNorm::Product)] {
        assert_eq!(commands(&net, options, &frames), want, "{options:?}");
    }
}

#[test]
fn trc_eval_reads_tables_from_source_and_from_a_compiled_netlist() {
    let dir = temp_dir("tables_eval");
    let src = dir.join("collect.tr");
    std::fs::write(&src, COLLECT).unwrap();
    let net = dir.join("collect.json");
    let out = trc(
        &[
            "compile",
            src.to_str().unwrap(),
            "--format",
            "json",
            "-o",
            net.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let frames = "{\"see\":[[\"can\",0.2,\"left\"]],\"holding\":[]}\n\
                  {\"see\":[[\"bottle\",0.9,\"right\"]],\"holding\":[]}\n";
    let mut outputs = Vec::new();
    for program in [&src, &net] {
        let out = trc(&["eval", program.to_str().unwrap()], frames);
        assert_eq!(out.code, 0, "{}", out.stderr);
        let lines: Vec<Value> = out
            .stdout
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines[0]["active"]["collect.2"], 1.0);
        assert_eq!(lines[1]["commands"]["turn(right)"], 1.0);
        outputs.push(out.stdout);
    }
    assert_eq!(outputs[0], outputs[1]);
}

#[test]
fn the_fast_engines_run_tables() {
    let net = compile(COLLECT);
    for options in [crisp(), fuzzy(TNorm::Product)] {
        assert_eq!(
            trc_eval::JitEngine::new(&net, options).is_some(),
            cfg!(feature = "jit")
        );
        assert!(trc_eval::ChainEngine::new(&net, options).is_some());
        let fast = if cfg!(feature = "jit") {
            "jit"
        } else {
            "chain"
        };
        assert_eq!(trc_eval::engine(&net, options).name(), fast);
    }
}

// The property test: a program whose rules use every §6 construct, and
// the contract's semantics computed directly from the rows.

const PROPERTY: &str = "\
table see(thing: a | b | c, dist) max 3;
table hold(thing: c | a) max 2;
main seq s {
    see(T, D) & hold(T) & f -> r1(T, D);
    see(T, D) & not hold(T) & down(D, 0, 1) -> r2(T, D);
    see(T, D) & see(U, E) & D < E & f -> r3(U, E);
    true -> idle;
}
";

const THINGS: [&str; 3] = ["a", "b", "c"];
const HELD: [&str; 2] = ["c", "a"];

#[derive(Debug, Clone)]
struct Frame {
    see: Vec<(usize, f64)>,
    hold: Vec<usize>,
    f: f64,
}

fn frame_strategy() -> impl Strategy<Value = Frame> {
    let dist = prop_oneof![Just(0.0), Just(0.5), Just(1.0), 0.0..1.0f64,];
    (
        prop::collection::vec((0..3usize, dist), 0..=3),
        prop::collection::vec(0..2usize, 0..=2),
        prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
    )
        .prop_map(|(see, hold, f)| Frame { see, hold, f })
}

impl Frame {
    fn json(&self) -> String {
        let see: Vec<String> = self
            .see
            .iter()
            .map(|(t, d)| format!("[\"{}\",{}]", THINGS[*t], serde_json::to_string(d).unwrap()))
            .collect();
        let hold: Vec<String> = self
            .hold
            .iter()
            .map(|h| format!("[\"{}\"]", HELD[*h]))
            .collect();
        format!(
            "{{\"see\":[{}],\"hold\":[{}],\"f\":{}}}",
            see.join(","),
            hold.join(","),
            serde_json::to_string(&self.f).unwrap()
        )
    }
}

/// §6 computed directly: per rule its truth and bound (thing, number), the
/// EISA chain over the rules, the commands by channel.
fn oracle(frame: &Frame, options: EvalOptions) -> (Vec<f64>, Vec<(String, f64)>) {
    let t = options.tnorm;
    let cut = |v: f64| options.cut(v);
    // A slot: present, and its values (absent slots hold 0).
    let see = |k: usize| frame.see.get(k).map(|&(th, d)| (th, d));
    let held = |th: usize| {
        let name = THINGS[th];
        (0..2).any(|k| frame.hold.get(k).is_some_and(|&h| HELD[h] == name))
    };
    let f = cut(frame.f);
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    // The first combination with the greatest truth; combinations with an
    // empty slot have truth 0 (and bind that slot's zeros).
    let first_max = |truths: Vec<(f64, (usize, f64))>| {
        let mut best = (truths[0].0, truths[0].1);
        for &(v, bound) in &truths[1..] {
            if v > best.0 {
                best = (v, bound);
            }
        }
        best
    };
    let slot = |k: usize| see(k).unwrap_or((0, 0.0));
    let present = |k: usize| b(see(k).is_some());
    let r1 = first_max(
        (0..3)
            .map(|k| {
                let (th, d) = slot(k);
                (
                    t.and(t.and(present(k), b(see(k).is_some() && held(th))), f),
                    (th, d),
                )
            })
            .collect(),
    );
    let r2 = first_max(
        (0..3)
            .map(|k| {
                let (th, d) = slot(k);
                let down = cut(1.0 - d.clamp(0.0, 1.0));
                (t.and(t.and(present(k), 1.0 - b(held(th))), down), (th, d))
            })
            .collect(),
    );
    let r3 = first_max(
        (0..9)
            .map(|c| {
                let (i, j) = (c / 3, c % 3);
                let (_, d) = slot(i);
                let (u, e) = slot(j);
                (
                    t.and(t.and(t.and(present(i), present(j)), b(d < e)), f),
                    (u, e),
                )
            })
            .collect(),
    );
    let ks = [r1.0, r2.0, r3.0, 1.0];
    let mut enable = 1.0;
    let mut acts = Vec::new();
    for k in ks {
        acts.push(t.and(enable, k));
        enable = t.and(enable, 1.0 - k);
    }
    let mut commands = Vec::new();
    for (r, (_, (th, v))) in [r1, r2, r3].iter().enumerate() {
        let c = (acts[r] * v).clamp(-1.0, 1.0);
        if c != 0.0 {
            commands.push((format!("r{}({})", r + 1, THINGS[*th]), c));
        }
    }
    if acts[3] != 0.0 {
        commands.push(("idle".to_string(), acts[3]));
    }
    commands.sort_by(|a, b| a.0.cmp(&b.0));
    (acts, commands)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn the_circuit_computes_the_contracts_semantics_on_random_rows(
        frames in prop::collection::vec(frame_strategy(), 1..4),
        mode in 0..4usize,
    ) {
        let options = match mode {
            0 => crisp(),
            1 => fuzzy(TNorm::Min),
            2 => fuzzy(TNorm::Product),
            _ => fuzzy(TNorm::Lukasiewicz),
        };
        let net = compile(PROPERTY);
        let mut engine = Evaluator::new(&net, options);
        let mut state = State::new(&net);
        let mut values = vec![0.0; net.inputs.len()];
        let mut names = NameCodes::default();
        for frame in &frames {
            trc_cli::json_frame::read_frame_with(&net, &frame.json(), &mut values, &mut names)
                .expect("a good frame");
            engine.step(&values, 0.0, &mut state);
            let (acts, mut commands) = oracle(frame, options);
            let got: Vec<f64> = (0..4).map(|b| engine.activation(b)).collect();
            prop_assert_eq!(&got, &acts, "{}", frame.json());
            let mut got: Vec<(String, f64)> = net
                .channels
                .iter()
                .zip(engine.commands())
                .filter(|(_, c)| **c != 0.0)
                .map(|(ch, c)| (ch.key.clone(), *c))
                .collect();
            got.sort_by(|a, b| a.0.cmp(&b.0));
            commands.retain(|(_, c)| *c != 0.0);
            prop_assert_eq!(got, commands, "{}", frame.json());
        }
    }
}

#[test]
fn an_enumerated_run_time_argument_selects_an_instance_and_its_percept_keys() {
    let text = "\
table see(thing: bottle | can, dist, dir: left | right) max 4;

seq face(d) {
    facing(d) -> nil;
    true -> turn(d);
}

main seq s {
    see(bottle, _, Dir) -> face(Dir);
    true -> wait;
}
";
    let net = compile(text);
    // Both keys are inputs every frame gives, one instance per value.
    let keys: Vec<&str> = net.inputs.iter().map(|i| i.key.as_str()).collect();
    assert!(keys.contains(&"facing(left)") && keys.contains(&"facing(right)"));
    let got = eval(
        &net,
        crisp(),
        &[
            r#"{"see":[["bottle",1,"right"]],"facing(left)":0,"facing(right)":0}"#,
            r#"{"see":[["can",1,"left"],["bottle",1,"left"]],"facing(left)":0,"facing(right)":1}"#,
            r#"{"see":[["bottle",1,"right"]],"facing(left)":0,"facing(right)":1}"#,
        ],
    );
    // `face#2` is the call with `right`, the second value of `dir`.
    assert_eq!(
        got[0],
        (
            pairs(&[("s.1", 1.0), ("s.1/face#2.2", 1.0)]),
            pairs(&[("turn(right)", 1.0)])
        )
    );
    assert_eq!(
        got[1],
        (
            pairs(&[("s.1", 1.0), ("s.1/face.2", 1.0)]),
            pairs(&[("turn(left)", 1.0)])
        )
    );
    assert_eq!(
        got[2],
        (pairs(&[("s.1", 1.0), ("s.1/face#2.1", 1.0)]), vec![])
    );
}

#[test]
fn a_committed_rule_commits_while_its_hold_holds_under_its_held_binding() {
    let text = "\
table see(thing: bottle | can, dist) max 2;
main seq s {
    alarm -> stop;
    see(T, D) & D < 1 commit_while see(T, _) -> approach(T);
    true -> wait;
}
";
    let net = compile(text);
    let got = commands(
        &net,
        crisp(),
        &[
            r#"{"see":[["can",0.5]],"alarm":0}"#,
            // Committed: the can is still seen, whatever the alarm says.
            r#"{"see":[["bottle",0.2],["can",3]],"alarm":1}"#,
            // The can is gone: the hold fails under the held binding, so
            // the bottle does not commit the rule; the alarm takes over.
            r#"{"see":[["bottle",0.2]],"alarm":1}"#,
            r#"{"see":[["bottle",0.2]],"alarm":0}"#,
        ],
    );
    assert_eq!(
        got,
        vec![
            pairs(&[("approach(can)", 1.0)]),
            pairs(&[("approach(can)", 1.0)]),
            pairs(&[("stop", 1.0)]),
            pairs(&[("approach(bottle)", 1.0)]),
        ]
    );
}

// Random programs: rules whose conditions are conjunctions of table atoms
// (binding, testing, negated), comparisons of bound numbers and a fuzzy
// percept, their actions selecting channels by bound things; the circuit
// against §6 computed directly.

/// A thing argument: variable T or U, a literal (an index into `THINGS`),
/// or `_`.
#[derive(Debug, Clone, Copy)]
enum Thing {
    Var(usize),
    Lit(usize),
    Any,
}

/// A distance argument: variable D or E, or `_`.
#[derive(Debug, Clone, Copy)]
enum Dist {
    Var(usize),
    Any,
}

#[derive(Debug, Clone)]
enum Part {
    See(bool, Thing, Dist),
    Hold(bool, Thing),
    Below(usize, f64),
    Before(usize, usize),
    F,
}

#[derive(Debug, Clone)]
struct GenRule {
    parts: Vec<Part>,
    thing: Option<usize>,
    dist: Option<usize>,
}

const THING_VARS: [&str; 2] = ["T", "U"];
const DIST_VARS: [&str; 2] = ["D", "E"];

fn part_strategy() -> impl Strategy<Value = Part> {
    let thing = prop_oneof![
        (0..2usize).prop_map(Thing::Var),
        (0..3usize).prop_map(Thing::Lit),
        Just(Thing::Any)
    ];
    let dist = prop_oneof![(0..2usize).prop_map(Dist::Var), Just(Dist::Any)];
    prop_oneof![
        3 => (any::<bool>(), thing.clone(), dist).prop_map(|(n, t, d)| Part::See(n, t, d)),
        2 => (any::<bool>(), thing).prop_map(|(n, t)| Part::Hold(n, t)),
        1 => (0..2usize, prop_oneof![Just(0.25), Just(0.5), Just(0.75)])
            .prop_map(|(v, c)| Part::Below(v, c)),
        1 => (0..2usize, 0..2usize).prop_map(|(a, b)| Part::Before(a, b)),
        1 => Just(Part::F),
    ]
}

/// Random parts made into a rule the compiler accepts: a variable is bound
/// by the first positive atom naming it, negated atoms and comparisons only
/// read bound ones (else `_`, or the part is dropped).
fn repair(raw: Vec<Part>, thing: bool, dist: bool) -> GenRule {
    let (mut things, mut dists) = ([false; 2], [false; 2]);
    let mut parts = Vec::new();
    for p in raw {
        match p {
            Part::See(negated, t, d) => {
                let t = match t {
                    Thing::Var(v) if negated && !things[v] => Thing::Any,
                    other => other,
                };
                let d = match d {
                    Dist::Var(v) if negated && !dists[v] => Dist::Any,
                    other => other,
                };
                if !negated {
                    if let Thing::Var(v) = t {
                        things[v] = true;
                    }
                    if let Dist::Var(v) = d {
                        dists[v] = true;
                    }
                }
                parts.push(Part::See(negated, t, d));
            }
            Part::Hold(negated, t) => {
                let t = match t {
                    Thing::Var(v) if negated && !things[v] => Thing::Any,
                    // A hold variable would be another enumeration; keep the
                    // variables of `see`.
                    Thing::Var(v) if !things[v] => Thing::Any,
                    // `b` is not a value of `hold` (a compile error).
                    Thing::Lit(1) => Thing::Any,
                    other => other,
                };
                parts.push(Part::Hold(negated, t));
            }
            Part::Below(v, _) | Part::Before(v, _) if !dists[v] => {}
            Part::Before(_, w) if !dists[w] => {}
            other => parts.push(other),
        }
    }
    GenRule {
        thing: (thing && things[0]).then_some(0),
        dist: (dist && dists[0]).then_some(0),
        parts,
    }
}

fn program_text(rules: &[GenRule]) -> String {
    let mut text = String::from(
        "table see(thing: a | b | c, dist) max 3;\ntable hold(thing: c | a) max 2;\nmain seq s {\n",
    );
    let thing = |t: Thing| match t {
        Thing::Var(v) => THING_VARS[v].to_string(),
        Thing::Lit(i) => THINGS[i].to_string(),
        Thing::Any => "_".to_string(),
    };
    for (i, r) in rules.iter().enumerate() {
        let parts: Vec<String> = r
            .parts
            .iter()
            .map(|p| match *p {
                Part::See(n, t, d) => format!(
                    "{}see({}, {})",
                    if n { "not " } else { "" },
                    thing(t),
                    match d {
                        Dist::Var(v) => DIST_VARS[v],
                        Dist::Any => "_",
                    }
                ),
                Part::Hold(n, t) => format!("{}hold({})", if n { "not " } else { "" }, thing(t)),
                Part::Below(v, c) => format!("{} < {c}", DIST_VARS[v]),
                Part::Before(a, b) => format!("{} < {}", DIST_VARS[a], DIST_VARS[b]),
                Part::F => "f".to_string(),
            })
            .collect();
        let cond = if parts.is_empty() {
            "true".to_string()
        } else {
            parts.join(" & ")
        };
        let mut args = Vec::new();
        args.extend(r.thing.map(|v| THING_VARS[v]));
        args.extend(r.dist.map(|v| DIST_VARS[v]));
        let action = if args.is_empty() {
            format!("r{i}")
        } else {
            format!("r{i}({})", args.join(", "))
        };
        text.push_str(&format!("    {cond} -> {action};\n"));
    }
    text.push_str("    true -> idle;\n}\n");
    text
}

/// The values of T, U (indices into `THINGS`) and of D, E.
type Bindings = ([usize; 2], [f64; 2]);

/// §6 directly: per rule its truth and bound values, over the combinations
/// of its binding atoms' slots; the EISA chain; the commands.
fn random_oracle(
    rules: &[GenRule],
    frame: &Frame,
    options: EvalOptions,
) -> (Vec<f64>, Vec<(String, f64)>) {
    let t = options.tnorm;
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    let see_row = |k: usize| frame.see.get(k).copied();
    let hold_name = |k: usize| frame.hold.get(k).map(|&h| HELD[h]);
    let mut ks = Vec::new();
    let mut bound_values = Vec::new();
    for r in rules {
        // Binding atoms: positive `see` atoms with a new variable.
        let (mut things, mut dists) = ([false; 2], [false; 2]);
        let mut binders = Vec::new();
        for (i, p) in r.parts.iter().enumerate() {
            if let Part::See(false, th, d) = *p {
                let new_t = matches!(th, Thing::Var(v) if !things[v]);
                let new_d = matches!(d, Dist::Var(v) if !dists[v]);
                if let Thing::Var(v) = th {
                    things[v] = true;
                }
                if let Dist::Var(v) = d {
                    dists[v] = true;
                }
                if new_t || new_d {
                    binders.push(i);
                }
            }
        }
        let combos = 3usize.pow(binders.len() as u32);
        let mut best: Option<(f64, Bindings)> = None;
        for c in 0..combos {
            let slot_of = |j: usize| (c / 3usize.pow((binders.len() - 1 - j) as u32)) % 3;
            let (mut tv, mut dv) = ([0usize; 2], [0.0f64; 2]);
            let (mut tb, mut db) = ([false; 2], [false; 2]);
            let mut acc: Option<f64> = None;
            for (i, p) in r.parts.iter().enumerate() {
                let matches_see = |k: usize,
                                   th: Thing,
                                   d: Dist,
                                   tv: &[usize; 2],
                                   dv: &[f64; 2],
                                   tb: &[bool; 2],
                                   db: &[bool; 2]| {
                    let Some((rt, rd)) = see_row(k) else {
                        return false;
                    };
                    let t_ok = match th {
                        Thing::Var(v) if tb[v] => tv[v] == rt,
                        Thing::Lit(l) => l == rt,
                        _ => true,
                    };
                    let d_ok = match d {
                        Dist::Var(v) if db[v] => dv[v] == rd,
                        _ => true,
                    };
                    t_ok && d_ok
                };
                let x = match *p {
                    Part::See(negated, th, d) => {
                        if let Some(j) = binders.iter().position(|&x| x == i) {
                            let k = slot_of(j);
                            let ok = matches_see(k, th, d, &tv, &dv, &tb, &db);
                            let (rt, rd) = see_row(k).unwrap_or((0, 0.0));
                            if let Thing::Var(v) = th
                                && !tb[v]
                            {
                                (tv[v], tb[v]) = (rt, true);
                            }
                            if let Dist::Var(v) = d
                                && !db[v]
                            {
                                (dv[v], db[v]) = (rd, true);
                            }
                            b(ok)
                        } else {
                            let any = (0..3).any(|k| matches_see(k, th, d, &tv, &dv, &tb, &db));
                            if negated { 1.0 - b(any) } else { b(any) }
                        }
                    }
                    Part::Hold(negated, th) => {
                        let any = (0..2).any(|k| {
                            hold_name(k).is_some_and(|name| match th {
                                Thing::Var(v) => THINGS[tv[v]] == name,
                                Thing::Lit(l) => THINGS[l] == name,
                                Thing::Any => true,
                            })
                        });
                        if negated { 1.0 - b(any) } else { b(any) }
                    }
                    Part::Below(v, c) => b(dv[v] < c),
                    Part::Before(a, w) => b(dv[a] < dv[w]),
                    Part::F => options.cut(frame.f),
                };
                acc = Some(match acc {
                    None => x,
                    Some(a) => t.and(a, x),
                });
            }
            let k = acc.unwrap_or(1.0);
            if best.is_none_or(|(v, _)| k > v) {
                best = Some((k, (tv, dv)));
            }
        }
        let (k, values) = best.expect("one combination at least");
        ks.push(k);
        bound_values.push(values);
    }
    ks.push(1.0);
    let mut enable = 1.0;
    let mut acts = Vec::new();
    for k in &ks {
        acts.push(t.and(enable, *k));
        enable = t.and(enable, 1.0 - k);
    }
    let mut commands = Vec::new();
    for (i, r) in rules.iter().enumerate() {
        let (tv, dv) = bound_values[i];
        let v = r.dist.map_or(1.0, |d| dv[d]);
        let key = match r.thing {
            Some(th) => format!("r{i}({})", THINGS[tv[th]]),
            None => format!("r{i}"),
        };
        let c = (acts[i] * v).clamp(-1.0, 1.0);
        if c != 0.0 {
            commands.push((key, c));
        }
    }
    if acts[rules.len()] != 0.0 {
        commands.push(("idle".to_string(), acts[rules.len()]));
    }
    commands.sort_by(|a, b| a.0.cmp(&b.0));
    (acts, commands)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_programs_with_tables_compute_the_contracts_semantics(
        raw in prop::collection::vec(
            (prop::collection::vec(part_strategy(), 0..4), any::<bool>(), any::<bool>()),
            1..4,
        ),
        frames in prop::collection::vec(frame_strategy(), 1..4),
        mode in 0..4usize,
    ) {
        let rules: Vec<GenRule> = raw.into_iter().map(|(p, t, d)| repair(p, t, d)).collect();
        let text = program_text(&rules);
        let options = match mode {
            0 => crisp(),
            1 => fuzzy(TNorm::Min),
            2 => fuzzy(TNorm::Product),
            _ => fuzzy(TNorm::Lukasiewicz),
        };
        let net = trc_lower::compile(&text, None)
            .unwrap_or_else(|e| panic!("{text}\n{e:?}"));
        let mut engine = Evaluator::new(&net, options);
        let mut state = State::new(&net);
        let mut values = vec![0.0; net.inputs.len()];
        let mut names = NameCodes::default();
        for frame in &frames {
            trc_cli::json_frame::read_frame_with(&net, &frame.json(), &mut values, &mut names)
                .expect("a good frame");
            engine.step(&values, 0.0, &mut state);
            let (acts, commands) = random_oracle(&rules, frame, options);
            let got: Vec<f64> = (0..net.blocks.len() as u32).map(|b| engine.activation(b)).collect();
            prop_assert_eq!(&got, &acts, "{}\n{}", text, frame.json());
            let mut got: Vec<(String, f64)> = net
                .channels
                .iter()
                .zip(engine.commands())
                .filter(|(_, c)| **c != 0.0)
                .map(|(ch, c)| (ch.key.clone(), *c))
                .collect();
            got.sort_by(|a, b| a.0.cmp(&b.0));
            prop_assert_eq!(got, commands, "{}\n{}", text, frame.json());
        }
    }
}

// CONTRACT-2 §6: numeric and `name` variables as run-time arguments of a
// sub-sequence: one instance, its parameters reading the caller's bound
// values.

/// `fetch` passes the bound id and distance on; `approach` reads them in a
/// comparison, an equality with a literal name, a table atom and an
/// action's value.
const FETCH: &str = "\
table bar(id: name, dist) max 3;
action move(speed: -1..1);

seq approach(who, d) {
    d < 0.3 & who == spare -> grab;
    d < 0.3                -> move(min(d * 2, 1));
    bar(who, _) & f        -> move(d / 4), look;
    true                   -> stop;
}

main seq fetch {
    bar(I, D) & D < 2 & g -> approach(I, D);
    true                  -> wait;
}
";

#[test]
fn numeric_and_name_run_time_arguments_are_the_callers_bound_values() {
    let net = compile(FETCH);
    // One instance, whose arguments are the caller's variables.
    assert_eq!(net.instances.len(), 2);
    assert_eq!(
        net.instances[1].args,
        vec![
            trc_ir::ArgValue::Name("I".into()),
            trc_ir::ArgValue::Name("D".into())
        ]
    );
    let got = eval(
        &net,
        crisp(),
        &[
            // The first row with D < 2 is bound: `spare`, near: grab.
            r#"{"bar":[["x",3],["spare",0.2]],"f":1,"g":1}"#,
            // Another near row: move at twice its distance.
            r#"{"bar":[["y",0.25],["spare",0.2]],"f":1,"g":1}"#,
            // Farther: a quarter of its distance, and `look`.
            r#"{"bar":[["z",1.5]],"f":1,"g":1}"#,
            // The same row, `f` false: the fallback of the instance.
            r#"{"bar":[["z",1.5]],"f":0,"g":1}"#,
            // A text seen before keeps its code: `spare` again, far.
            r#"{"bar":[["spare",1]],"f":1,"g":1}"#,
            // No row fits: the instance is not enabled.
            r#"{"bar":[["spare",2]],"f":1,"g":1}"#,
        ],
    );
    let want = vec![
        (
            pairs(&[("fetch.1", 1.0), ("fetch.1/approach.1", 1.0)]),
            pairs(&[("grab", 1.0)]),
        ),
        (
            pairs(&[("fetch.1", 1.0), ("fetch.1/approach.2", 1.0)]),
            pairs(&[("move", 0.5)]),
        ),
        (
            pairs(&[("fetch.1", 1.0), ("fetch.1/approach.3", 1.0)]),
            pairs(&[("move", 0.375), ("look", 1.0)]),
        ),
        (
            pairs(&[("fetch.1", 1.0), ("fetch.1/approach.4", 1.0)]),
            pairs(&[("stop", 1.0)]),
        ),
        (
            pairs(&[("fetch.1", 1.0), ("fetch.1/approach.3", 1.0)]),
            pairs(&[("move", 0.25), ("look", 1.0)]),
        ),
        (pairs(&[("fetch.2", 1.0)]), pairs(&[("wait", 1.0)])),
    ];
    assert_eq!(got, want);
}

#[test]
fn a_run_time_argument_reads_the_held_binding_under_persistence() {
    // The caller holds its binding with `or_while`: while it is held, the
    // callee reads the held distance, not the fresh row's.
    let text = "\
table bar(id: name, dist) max 2;
action move(speed: -1..1);

seq approach(d) {
    true -> move(d);
}

main seq fetch {
    bar(_, D) & D < 1 or_while hold -> approach(D);
    true                           -> wait;
}
";
    let net = compile(text);
    let got = commands(
        &net,
        crisp(),
        &[
            r#"{"bar":[["a",0.5]],"hold":0}"#,
            // The row is gone, the hold holds: the held 0.5.
            r#"{"bar":[],"hold":1}"#,
            // A fresh row, the hold still holding: still the held 0.5.
            r#"{"bar":[["b",0.25]],"hold":1}"#,
            // Released: the fresh row's value.
            r#"{"bar":[["b",0.25]],"hold":0}"#,
        ],
    );
    assert_eq!(
        got,
        vec![
            pairs(&[("move", 0.5)]),
            pairs(&[("move", 0.5)]),
            pairs(&[("move", 0.5)]),
            pairs(&[("move", 0.25)]),
        ]
    );
}

/// CONTRACT-2 §5, "Instances": a call whose numeric or `name` run-time
/// arguments differ from the previous tick's is a new instance, whose state
/// starts afresh. `approach(d)` holds its rule for 1 s with `min_time`, and
/// fires a discrete `beep` when the rule starts: while the argument stays,
/// the hold keeps `move`; when it changes, the new instance holds nothing
/// (`wait`), and when it is chosen again, it beeps again as a rule that
/// starts does.
#[test]
fn a_changed_run_time_argument_is_a_new_instance() {
    let text = "\
table see(thing: bottle | can, dist) max 4;
action beep discrete;

seq approach(d) {
    close min_time 1 -> move(d), beep;
    true             -> wait;
}

main seq s {
    see(_, D) -> approach(D);
    true      -> wait;
}
";
    let net = compile(text);
    for options in [crisp(), fuzzy(TNorm::Min), fuzzy(TNorm::Product)] {
        // The same distance: the hold keeps `move` after `close` goes.
        let kept = commands(
            &net,
            options,
            &[
                r#"{"close":1,"see":[["can",0.25]]}"#,
                r#"{"close":0,"see":[["can",0.25]]}"#,
                r#"{"close":0,"see":[["bottle",0.25]]}"#,
            ],
        );
        assert_eq!(
            kept,
            vec![
                pairs(&[("move", 0.25), ("beep", 1.0)]),
                pairs(&[("move", 0.25)]),
                pairs(&[("move", 0.25)]),
            ],
            "{options:?}"
        );
        // A new distance: a new instance, which holds nothing; chosen again
        // under it, the rule starts (and beeps) again.
        let changed = commands(
            &net,
            options,
            &[
                r#"{"close":1,"see":[["can",0.25]]}"#,
                r#"{"close":0,"see":[["can",0.5]]}"#,
                r#"{"close":1,"see":[["can",0.5]]}"#,
                r#"{"close":1,"see":[["can",0.75]]}"#,
            ],
        );
        assert_eq!(
            changed,
            vec![
                pairs(&[("move", 0.25), ("beep", 1.0)]),
                pairs(&[("wait", 1.0)]),
                pairs(&[("move", 0.5), ("beep", 1.0)]),
                pairs(&[("move", 0.75), ("beep", 1.0)]),
            ],
            "{options:?}"
        );
    }
}

/// `FETCH` by hand for one binding: `approach(I, D)` replaced by a call
/// with literals, so that its parameters are constants, and `who == spare`
/// (a name parameter compares only when bound at run time) by its truth.
fn fetch_with_literals(who: &str, d: f64) -> String {
    FETCH
        .replace(
            "-> approach(I, D);",
            &format!(
                "-> approach({who}, {});",
                serde_json::to_string(&d).unwrap()
            ),
        )
        .replace(
            "who == spare",
            if who == "spare" { "true" } else { "false" },
        )
}

fn fetch_rows() -> impl Strategy<Value = Vec<(usize, f64)>> {
    let dist = prop_oneof![Just(0.0), Just(0.3), Just(2.0), 0.0..3.0f64];
    prop::collection::vec((0..3usize, dist), 0..=3)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// On every frame, the program with run-time arguments gives the same
    /// commands as the program whose call passes, as literals, the values
    /// the caller binds on that frame (its first row with D < 2).
    #[test]
    fn run_time_arguments_give_the_commands_of_the_call_with_literals(
        rows in fetch_rows(),
        f in prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
        g in prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
        mode in 0..4usize,
    ) {
        const IDS: [&str; 3] = ["spare", "x", "y"];
        let options = match mode {
            0 => crisp(),
            1 => fuzzy(TNorm::Min),
            2 => fuzzy(TNorm::Product),
            _ => fuzzy(TNorm::Lukasiewicz),
        };
        let rows_json: Vec<String> = rows
            .iter()
            .map(|(i, d)| format!("[\"{}\",{}]", IDS[*i], serde_json::to_string(d).unwrap()))
            .collect();
        let frame = format!(
            "{{\"bar\":[{}],\"f\":{},\"g\":{}}}",
            rows_json.join(","),
            serde_json::to_string(&f).unwrap(),
            serde_json::to_string(&g).unwrap()
        );
        // The caller's binding; with none, any literals (the instance is
        // not enabled).
        let (who, d) = rows
            .iter()
            .find(|(_, d)| *d < 2.0)
            .map_or(("x", 0.0), |(i, d)| (IDS[*i], *d));
        let run_time = eval(&compile(FETCH), options, &[&frame]);
        let literal = eval(&compile(&fetch_with_literals(who, d)), options, &[&frame]);
        prop_assert_eq!(&run_time[0].1, &literal[0].1, "{}", frame);
        prop_assert_eq!(&run_time[0].0, &literal[0].0, "{}", frame);
    }
}

/// `programs/table_seek.tr` with the actions of its table rules moved into
/// sub-sequences that take the bound bearing as a run-time argument.
const TABLE_SEEK_BY_SEQUENCES: &str = "\
table obstacle(distance, bearing) max 16;
table bar(id: name, distance, bearing) max 8;

action move(speed: -1..1);
action rotate(rate: -1..1);

num turn_to(bearing)   = clamp(bearing * 5, -1, 1);
num speed_for(bearing) = clamp(1 - abs(bearing) * 2, 0, 1);

seq steer(b) {
    true -> rotate(turn_to(b)), move(speed_for(b));
}

seq avoid(b) {
    true -> rotate(-turn_to(b)), move(1);
}

main seq table_seek {
    is_grabbing                                     -> nil;
    at_bar_center & facing_bar                      -> grab;
    on_bar_midline & bar(a, _, B)                   -> steer(B);
    obstacle(D, B) & D < 0.8 & B > -1.6 & B < 1.6   -> avoid(B);
    true                                            -> steer(zone_bearing);
}
";

/// Each tick's bot and commands of a `trc run` jsonl trace.
fn bot_and_commands(trace: &str) -> Vec<(Value, Value)> {
    trace
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|v| v.get("tick").is_some())
        .map(|v| (v["bot"].clone(), v["commands"].clone()))
        .collect()
}

#[test]
fn numeric_run_time_arguments_run_like_the_hand_inlined_program() {
    let dir = temp_dir("tables_seek_by_sequences");
    let program = dir.join("seek.tr");
    std::fs::write(&program, TABLE_SEEK_BY_SEQUENCES).unwrap();
    for mode in ["crisp", "fuzzy"] {
        let run = |p: &str| {
            let out = trc(&["run", p, "--mode", mode, "--format", "jsonl"], "");
            assert_eq!(out.code, 0, "{}", out.stderr);
            bot_and_commands(&out.stdout)
        };
        let inlined = run("programs/table_seek.tr");
        let by_sequences = run(program.to_str().unwrap());
        assert!(inlined.len() > 100, "{mode}: {} ticks", inlined.len());
        assert_eq!(inlined, by_sequences, "{mode}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
