//! Parse time of the generated 100 000-rule program with each grammar, for
//! the decision recorded in `docs/performance.md` ("Two grammars"):
//! `cargo run --release -p trc-syntax --example grammar_cost [ROUNDS]`.
//!
//! It prints, as the minimum over ROUNDS rounds (default 9): pest's parse
//! alone with `tr_lean.pest` and with `tr.pest` (walking every pair), and the
//! whole of `trc_syntax::parse` (lean grammar plus building the tree).

use std::time::{Duration, Instant};

use pest::Parser as _;
use pest_derive::Parser;

#[derive(Parser)]
#[grammar = "../../grammar/tr_lean.pest"]
struct Lean;

#[path = "support/big_program.rs"]
mod big_program;
use big_program::program;

mod full {
    #[derive(pest_derive::Parser)]
    #[grammar = "../../grammar/tr.pest"]
    pub struct Full;
}

fn time(f: impl FnOnce()) -> Duration {
    let t = Instant::now();
    f();
    t.elapsed()
}

fn main() {
    let rounds = std::env::args()
        .nth(1)
        .and_then(|n| n.parse().ok())
        .unwrap_or(9);
    let text = program();
    // The three are timed in turn, round after round, so that a machine
    // whose speed drifts slows all three alike; each figure is its minimum.
    let mut best = [Duration::MAX; 3];
    let mut ratios = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let round = [
            time(|| {
                let pairs = Lean::parse(Rule::file, &text).expect("lean parses");
                std::hint::black_box(pairs.flatten().count());
            }),
            time(|| {
                let pairs = full::Full::parse(full::Rule::file, &text).expect("full parses");
                std::hint::black_box(pairs.flatten().count());
            }),
            time(|| {
                std::hint::black_box(trc_syntax::parse(&text).expect("parses"));
            }),
        ];
        ratios.push(round[1].as_secs_f64() / round[0].as_secs_f64());
        for (b, t) in best.iter_mut().zip(round) {
            *b = (*b).min(t);
        }
    }
    ratios.sort_by(f64::total_cmp);
    let [lean, full, whole] = best;
    println!("minimum of {rounds} rounds");
    println!("tr_lean.pest, pest only:   {lean:?}");
    println!("tr.pest, pest only:        {full:?}");
    println!("trc_syntax::parse (lean):  {whole:?}");
    println!(
        "tr.pest / tr_lean.pest, pest only: {:.2} (median of the rounds' ratios {:.2})",
        full.as_secs_f64() / lean.as_secs_f64(),
        ratios[ratios.len() / 2]
    );
    // Building the tree costs what `parse` adds to the lean grammar's pest
    // run; a builder over tr.pest's pairs would cost at least that, so this
    // is a lower bound on the one-grammar parse.
    let build = whole.saturating_sub(lean);
    println!(
        "one grammar (tr.pest) parse, at least: {:?}, {:.2}x trc_syntax::parse",
        full + build,
        (full + build).as_secs_f64() / whole.as_secs_f64()
    );
}
