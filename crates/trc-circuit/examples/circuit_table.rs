//! Prints the markdown table of gates and wires in `docs/circuits.md` for
//! generated single-sequence programs ([`trc_circuit::chain_program`]), and
//! how long compiling and drawing the 10 000-rule program takes.
//!
//! ```text
//! cargo run --release --example circuit_table -p trc-circuit
//! ```

use std::time::Instant;

use trc_circuit::{Form, chain_program, dot, stats};

fn main() {
    println!(
        "| rules | EISA gates | EISA wires | naive gates | naive wires | naive / EISA wires |"
    );
    println!("| ---: | ---: | ---: | ---: | ---: | ---: |");
    for n in [6, 10, 100, 1_000, 10_000] {
        let netlist =
            trc_lower::compile(&chain_program(n), None).expect("generated program compiles");
        let s = stats(&netlist);
        println!(
            "| {n} | {} | {} | {} | {} | {:.1} |",
            s.eisa.gates,
            s.eisa.wires,
            s.naive.gates,
            s.naive.wires,
            s.naive.wires as f64 / s.eisa.wires as f64
        );
    }

    let text = chain_program(10_000);
    let start = Instant::now();
    let netlist = trc_lower::compile(&text, None).expect("compiles");
    let compiled = start.elapsed();
    let mut best = f64::INFINITY;
    let mut bytes = 0;
    for _ in 0..5 {
        let start = Instant::now();
        let out = dot(&netlist, Form::Eisa);
        best = best.min(start.elapsed().as_secs_f64());
        bytes = out.len();
    }
    eprintln!(
        "\n10 000 rules: compile {:.1} ms; EISA DOT {:.1} ms (best of 5), {:.1} MB",
        compiled.as_secs_f64() * 1e3,
        best * 1e3,
        bytes as f64 / 1e6
    );
    // The naive form of 10 000 rules would have 50 million edges; time 1 000.
    let netlist = trc_lower::compile(&chain_program(1_000), None).expect("compiles");
    let start = Instant::now();
    let out = dot(&netlist, Form::Naive);
    eprintln!(
        "1 000 rules: naive DOT {:.1} ms, {:.1} MB",
        start.elapsed().as_secs_f64() * 1e3,
        out.len() as f64 / 1e6
    );
}
