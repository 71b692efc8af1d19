//! How long the exact checks take on generated programs of 100 to 10 000
//! rules: `cargo run --release -p trc-check --example check_scale`.
//!
//! Each rule mixes truth percepts and thresholds on two numeric percepts, so
//! the solver meets related atoms; the last rule is `true`, so the sequence
//! is complete and the search for dead rules has real work on every rule.

use std::time::Instant;

fn program(rules: usize) -> String {
    let mut text = String::from("main seq big {\n    goal -> nil;\n");
    for i in 1..rules - 1 {
        let p = i % 40;
        let q = (i * 7) % 40;
        text.push_str(&format!(
            "    p{p} & !q{q} | d > {} & e <= {} -> move({});\n",
            i % 97,
            (i * 3) % 89,
            (i % 10) as f64 / 10.0
        ));
    }
    text.push_str("    true -> rotate;\n}\n");
    text
}

/// Rules over their own percepts and disjoint distance bands: no dead rule.
fn distinct(rules: usize) -> String {
    let mut text = String::from("main seq big {\n    goal -> nil;\n");
    for i in 1..rules - 1 {
        text.push_str(&format!(
            "    p{i} & d >= {i} & d < {} | q{i} -> move;\n",
            i + 1
        ));
    }
    text.push_str("    true -> rotate;\n}\n");
    text
}

fn main() {
    println!("| program | rules | compile (ms) | check (ms) | findings |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    for (kind, rules) in [
        ("distinct", 100),
        ("distinct", 1_000),
        ("distinct", 10_000),
        ("overlapping", 100),
        ("overlapping", 1_000),
        ("overlapping", 10_000),
    ] {
        let text = if kind == "distinct" {
            distinct(rules)
        } else {
            program(rules)
        };
        let start = Instant::now();
        let netlist = trc_lower::compile(&text, None).expect("generated program compiles");
        let compiled = start.elapsed();
        let start = Instant::now();
        let findings = trc_check::analyse(&netlist, 1.0);
        let checked = start.elapsed();
        println!(
            "| {kind} | {rules} | {:.1} | {:.1} | {} |",
            compiled.as_secs_f64() * 1e3,
            checked.as_secs_f64() * 1e3,
            findings.len()
        );
    }
}
