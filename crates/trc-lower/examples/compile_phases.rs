//! Times each compile phase on generated programs, to see which one grows
//! faster than the program:
//! `cargo run --release -p trc-lower --example compile_phases [RULES...]`.
//!
//! Flat programs are one sequence; nested ones split the rules over four
//! sequences, each level's last rule calling the next. Each phase is the
//! minimum over `TRC_REPS` runs (default 3), so that a busy machine's noise
//! inflates the figures less; "×" is the ratio to the previous size.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

fn program(rules: usize, nested: bool) -> String {
    let levels = if nested { 4 } else { 1 };
    let per = rules / levels;
    let pool = rules / 2 + 1;
    let mut text = String::new();
    for level in 0..levels {
        let main = if level == 0 { "main " } else { "" };
        writeln!(text, "{main}seq s{level} {{").unwrap();
        for j in 0..per - 1 {
            let i = level * per + j;
            writeln!(
                text,
                "    p{} & !p{} | up(x{}, 0, 1) -> move({});",
                i % pool,
                (i * 7) % pool,
                i % 5,
                (i % 10) as f64 / 10.0
            )
            .unwrap();
        }
        if level + 1 < levels {
            writeln!(text, "    true -> s{};", level + 1).unwrap();
        } else {
            writeln!(text, "    true -> rotate;").unwrap();
        }
        writeln!(text, "}}").unwrap();
    }
    text
}

/// The minimum time of each phase over `reps` runs: parse, resolve, lower, to_ron.
fn measure(text: &str, reps: usize) -> [Duration; 4] {
    let mut best = [Duration::MAX; 4];
    for _ in 0..reps {
        let t = Instant::now();
        let file = trc_syntax::parse(text).expect("parses");
        let parse = t.elapsed();
        let t = Instant::now();
        let program = trc_lower::resolve::resolve(&file, None).expect("resolves");
        let resolve = t.elapsed();
        let t = Instant::now();
        let netlist = trc_lower::lower::lower(&program, text).expect("lowers");
        let lower = t.elapsed();
        let t = Instant::now();
        let ron = netlist.to_ron();
        let ser = t.elapsed();
        std::hint::black_box(ron);
        for (b, d) in best.iter_mut().zip([parse, resolve, lower, ser]) {
            *b = (*b).min(d);
        }
    }
    best
}

fn main() {
    let reps = std::env::var("TRC_REPS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(3);
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("sizes are rule counts"))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![25_000, 50_000, 100_000, 200_000]
    } else {
        sizes
    };
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "| program | rules | parse | × | resolve | × | lower | × | compile | × | to_ron | × |"
    );
    println!(
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for nested in [false, true] {
        let mut prev: Option<[Duration; 5]> = None;
        for &rules in &sizes {
            let [parse, resolve, lower, ser] = measure(&program(rules, nested), reps);
            let row = [parse, resolve, lower, parse + resolve + lower, ser];
            let mut line = format!("| {} | {rules} |", if nested { "nested" } else { "flat" });
            for (i, d) in row.iter().enumerate() {
                let ratio = prev.map_or("—".to_string(), |p| {
                    format!("{:.2}", d.as_secs_f64() / p[i].as_secs_f64())
                });
                write!(line, " {:.1} ms | {ratio} |", ms(*d)).unwrap();
            }
            println!("{line}");
            prev = Some(row);
        }
    }
}
