//! `cargo bench -p trc-baselines --bench state`: the cost of CONTRACT-2 §5's
//! state (issue 14's targets), every engine of a row measured side by side
//! in one process, interleaved as `--bench table` measures them
//! ([`measure_all`], the same method: the minimum of 7 rounds of at least
//! 30 ms per engine), printed as the tables of `docs/performance.md`
//! ("State").
//!
//! - bar_grab.tr with `min_time` on two rules against plain bar_grab.tr and
//!   against the same logic written in Rust ([`native_min_time_crisp`],
//!   [`native_min_time_fuzzy`], checked equal to the netlist's commands on
//!   every tick before timing);
//! - a 1 000-rule program (`--bench table`'s flat one) with persistence on
//!   every tenth rule against the tree-walking interpreter, which carries
//!   the same persistence, and against the same program without it.
//!
//! Each tick is at `tick × 0.05` s, so that timers run out and restart.

mod support;

use support::{fmt_ns, measure_all};

use std::hint::black_box;

use trc_baselines::frames;
use trc_baselines::interp::{Interpreter, Tree};
use trc_eval::{ChainEngine, Engine, EvalOptions, Mode, TNorm, engine};
use trc_lower::resolve;

const DT: f64 = 0.05;

/// bar_grab.tr with `min_time` on rules 4 and 5: once chosen, each stays
/// a candidate for 0.2 s and 0.3 s unless a rule above it takes over.
const BAR_GRAB_MIN_TIME: &str = "
main seq grab_bar {
    is_grabbing                            -> nil;
    at_bar_center & facing_bar             -> grab;
    on_bar_midline & facing_bar            -> move;
    on_bar_midline min_time 0.2            -> rotate;
    facing_midline_zone min_time 0.3       -> move;
    true                                   -> rotate;
}
";

const DURATIONS: [f64; 2] = [0.2, 0.3];

/// What the hand-written controller keeps for rules 4 and 5: each one's
/// activation on the previous tick and the start of its stretch.
#[derive(Debug, Clone, Copy)]
struct Timers {
    held: [f64; 2],
    start: [f64; 2],
}

impl Timers {
    fn new() -> Timers {
        Timers {
            held: [0.0; 2],
            start: [f64::NAN; 2],
        }
    }

    /// Rule `4 + j`'s activation `a` ends the tick.
    #[inline(always)]
    fn update(&mut self, j: usize, a: f64, time: f64) {
        if a >= 0.5 {
            if self.held[j] < 0.5 {
                self.start[j] = time;
            }
        } else {
            self.start[j] = f64::NAN;
        }
        self.held[j] = a;
    }

    /// Whether rule `4 + j` is kept by its timer at `time`.
    #[inline(always)]
    fn kept(&self, j: usize, time: f64) -> bool {
        self.held[j] >= 0.5 && time - self.start[j] < DURATIONS[j]
    }
}

/// [`BAR_GRAB_MIN_TIME`] as an if/else chain with two timers.
#[inline(never)]
fn native_min_time_crisp(x: &[f64], cut: f64, time: f64, s: &mut Timers) -> [f64; 3] {
    let t = |v: f64| v >= cut;
    let (grabbing, center, facing, midline, zone) = (t(x[0]), t(x[1]), t(x[2]), t(x[3]), t(x[4]));
    let rule = if grabbing {
        1
    } else if center && facing {
        2
    } else if midline && facing {
        3
    } else if midline || s.kept(0, time) {
        4
    } else if zone || s.kept(1, time) {
        5
    } else {
        6
    };
    for j in 0..2 {
        s.update(j, if rule == 4 + j { 1.0 } else { 0.0 }, time);
    }
    match rule {
        1 => [0.0, 0.0, 0.0],
        2 => [1.0, 0.0, 0.0],
        3 | 5 => [0.0, 1.0, 0.0],
        _ => [0.0, 0.0, 1.0],
    }
}

/// [`BAR_GRAB_MIN_TIME`] in fuzzy (min) form: `K' = max(K, min(p, [age <
/// D]))` for rules 4 and 5, the running enable carried down the rules.
#[inline(never)]
fn native_min_time_fuzzy(x: &[f64], time: f64, s: &mut Timers) -> [f64; 3] {
    let timer = |j: usize| {
        let age = time - s.start[j];
        s.held[j].min(if age < DURATIONS[j] { 1.0 } else { 0.0 })
    };
    let ks = [
        x[0],
        x[1].min(x[2]),
        x[3].min(x[2]),
        x[3].max(timer(0)),
        x[4].max(timer(1)),
        1.0,
    ];
    let channel = [usize::MAX, 0, 1, 2, 1, 2];
    let mut out = [0.0; 3];
    let mut e: f64 = 1.0;
    let mut act = [0.0; 6];
    for i in 0..6 {
        let a = e.min(ks[i]);
        e = e.min(1.0 - ks[i]);
        act[i] = a;
        if channel[i] != usize::MAX {
            out[channel[i]] += a;
        }
    }
    s.update(0, act[3], time);
    s.update(1, act[4], time);
    out.map(|c| c.clamp(-1.0, 1.0))
}

fn bar_grab_table() {
    println!("\n### bar_grab.tr with `min_time` on two rules\n");
    println!(
        "| mode | native fn (plain) | native fn (min_time) | native min_time / plain | engine | plain bar_grab | with min_time | min_time / plain | min_time / native | chain (min_time) | interp (plain) | interp (min_time) |"
    );
    println!("| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    let plain_file = trc_syntax::parse(support::BAR_GRAB).expect("parses");
    let plain_program = resolve::resolve(&plain_file, None).expect("resolves");
    let plain = trc_lower::lower::lower(&plain_program, support::BAR_GRAB).expect("lowers");
    let timed_file = trc_syntax::parse(BAR_GRAB_MIN_TIME).expect("parses");
    let timed_program = resolve::resolve(&timed_file, None).expect("resolves");
    let timed = trc_lower::lower::lower(&timed_program, BAR_GRAB_MIN_TIME).expect("lowers");
    assert_eq!(plain.inputs, timed.inputs);
    assert_eq!(plain.channels, timed.channels);
    let plain_tree = Tree::new(&plain_program, &plain).expect("tree");
    let timed_tree = Tree::new(&timed_program, &timed).expect("tree");
    let ring_len = frames::ring_len(&plain);
    let ring = frames::frames(&plain, ring_len, frames::SEED);
    let w = plain.inputs.len();
    let frame = |i: usize| black_box(&ring[(i % ring_len) * w..][..w]);
    let time = |i: usize| i as f64 * DT;
    for mode in [Mode::Crisp, Mode::Fuzzy] {
        let options = EvalOptions {
            mode,
            ..EvalOptions::default()
        };
        let native = |x: &[f64], t: f64, s: &mut Timers| match mode {
            Mode::Crisp => native_min_time_crisp(x, options.cut, t, s),
            Mode::Fuzzy => native_min_time_fuzzy(x, t, s),
        };
        // The native fn computes what the netlist computes, tick by tick.
        let mut fast = engine(&timed, options);
        let mut state = fast.state();
        let mut timers = Timers::new();
        let mut kept = 0;
        for i in 0..4 * ring_len {
            fast.step(frame(i), time(i), &mut state);
            let want = native(frame(i), time(i), &mut timers);
            assert_eq!(fast.commands(), want, "{mode:?} tick {i}");
            kept += usize::from(
                (timers.held[0] >= 0.5 && frame(i)[3] < options.cut)
                    || (timers.held[1] >= 0.5 && frame(i)[4] < options.cut),
            );
        }
        assert!(kept > 0, "{mode:?}: no timer ever kept a rule");
        let plan = fast.name();
        let mut run_native = |i: usize| {
            black_box(native(frame(i), time(i), &mut timers));
        };
        // The same logic without the timers: what the state costs when it
        // is written by hand, beside what it costs the netlist.
        let mut run_native_plain = |i: usize| {
            black_box(match mode {
                Mode::Crisp => support::native_crisp(frame(i), options.cut),
                Mode::Fuzzy => support::native_fuzzy_min(frame(i)),
            });
        };
        let mut run_timed = |i: usize| {
            fast.step(frame(i), time(i), &mut state);
            black_box(fast.commands());
        };
        let mut plain_fast = engine(&plain, options);
        let mut plain_state = plain_fast.state();
        let mut run_plain = |i: usize| {
            plain_fast.step(frame(i), time(i), &mut plain_state);
            black_box(plain_fast.commands());
        };
        let mut chain = ChainEngine::new(&timed, options).expect("carries the state");
        let mut chain_state = chain.state();
        let mut run_chain = |i: usize| {
            chain.step(frame(i), time(i), &mut chain_state);
            black_box(chain.commands());
        };
        let mut interp_plain = Interpreter::new(&plain_tree, options);
        let mut run_interp_plain = |i: usize| {
            interp_plain.eval_at(frame(i), time(i));
            black_box(interp_plain.commands());
        };
        let mut interp_timed = Interpreter::new(&timed_tree, options);
        let mut run_interp_timed = |i: usize| {
            interp_timed.eval_at(frame(i), time(i));
            black_box(interp_timed.commands());
        };
        let ns = measure_all(&mut [
            &mut run_native_plain,
            &mut run_native,
            &mut run_plain,
            &mut run_timed,
            &mut run_chain,
            &mut run_interp_plain,
            &mut run_interp_timed,
        ]);
        let (native_plain, native, plain_ns, timed_ns, chain_ns, ip, it) =
            (ns[0], ns[1], ns[2], ns[3], ns[4], ns[5], ns[6]);
        println!(
            "| {mode:?} | {} | {} | {:.2}× | {plan} | {} | {} | {:.2}× | {:.1}× | {} | {} | {} |",
            fmt_ns(native_plain),
            fmt_ns(native),
            native / native_plain,
            fmt_ns(plain_ns),
            fmt_ns(timed_ns),
            timed_ns / plain_ns,
            timed_ns / native,
            fmt_ns(chain_ns),
            fmt_ns(ip),
            fmt_ns(it)
        );
    }
}

/// `--bench table`'s flat program of `rules` rules with persistence on
/// every tenth rule, `or_while` and `min_time` in turn.
fn persistent_program(rules: usize) -> String {
    let mut n = 0;
    support::program(rules, false)
        .lines()
        .map(|line| {
            let Some((cond, action)) = line.split_once(" -> ") else {
                return format!("{line}\n");
            };
            n += 1;
            let keep = match n % 20 {
                10 => format!(" or_while p{}", n % 7),
                0 => " min_time 0.3".to_string(),
                _ => String::new(),
            };
            format!("{cond}{keep} -> {action}\n")
        })
        .collect()
}

fn persistence_table(rules: usize) {
    println!("\n### {rules} rules, persistence on every tenth\n");
    println!(
        "| mode | engine | registers | netlist | chain | interp | interp / netlist | stateless netlist | netlist / stateless |"
    );
    println!("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    let plain_text = support::program(rules, false);
    let text = persistent_program(rules);
    let file = trc_syntax::parse(&text).expect("parses");
    let program = resolve::resolve(&file, None).expect("resolves");
    let netlist = trc_lower::lower::lower(&program, &text).expect("lowers");
    let plain = trc_lower::compile(&plain_text, None).expect("compiles");
    // `or_while` reads percepts of its own, so the inputs differ: each
    // program gets its own ring, made the same way.
    let plain_ring = frames::frames(&plain, frames::ring_len(&plain), frames::SEED);
    let plain_w = plain.inputs.len();
    let plain_len = plain_ring.len() / plain_w;
    let plain_frame = |i: usize| black_box(&plain_ring[(i % plain_len) * plain_w..][..plain_w]);
    let tree = Tree::new(&program, &netlist).expect("tree");
    let ring_len = frames::ring_len(&netlist);
    let ring = frames::frames(&netlist, ring_len, frames::SEED);
    let w = netlist.inputs.len();
    let frame = |i: usize| black_box(&ring[(i % ring_len) * w..][..w]);
    let time = |i: usize| i as f64 * DT;
    for (mode, tnorm) in [
        (Mode::Crisp, TNorm::Min),
        (Mode::Fuzzy, TNorm::Min),
        (Mode::Fuzzy, TNorm::Product),
    ] {
        let options = EvalOptions {
            mode,
            tnorm,
            ..EvalOptions::default()
        };
        let mut fast = engine(&netlist, options);
        let mut state = fast.state();
        let plan = fast.name();
        let mut run_fast = |i: usize| {
            fast.step(frame(i), time(i), &mut state);
            black_box(fast.commands());
        };
        let mut chain = ChainEngine::new(&netlist, options).expect("carries the state");
        let mut chain_state = chain.state();
        let mut run_chain = |i: usize| {
            chain.step(frame(i), time(i), &mut chain_state);
            black_box(chain.commands());
        };
        let mut interp = Interpreter::new(&tree, options);
        let mut run_interp = |i: usize| {
            interp.eval_at(frame(i), time(i));
            black_box(interp.commands());
        };
        let mut stateless = engine(&plain, options);
        let mut stateless_state = stateless.state();
        let mut run_stateless = |i: usize| {
            stateless.step(plain_frame(i), time(i), &mut stateless_state);
            black_box(stateless.commands());
        };
        let ns = measure_all(&mut [
            &mut run_fast,
            &mut run_chain,
            &mut run_interp,
            &mut run_stateless,
        ]);
        let (net, chain_ns, interp_ns, plain_ns) = (ns[0], ns[1], ns[2], ns[3]);
        let norm = if mode == Mode::Crisp {
            "crisp".to_string()
        } else {
            format!("fuzzy ({tnorm:?})")
        };
        println!(
            "| {norm} | {plan} | {} | {} | {} | {} | {:.1}× | {} | {:.2}× |",
            netlist.registers.len(),
            fmt_ns(net),
            fmt_ns(chain_ns),
            fmt_ns(interp_ns),
            interp_ns / net,
            fmt_ns(plain_ns),
            net / plain_ns
        );
    }
}

fn main() {
    // Only under `cargo bench` (which passes `--bench`), not `cargo test --benches`.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    bar_grab_table();
    persistence_table(1_000);
}
