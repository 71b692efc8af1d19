//! Times each compile phase on generated flat programs, to see which one
//! grows faster than the program: `cargo run --release -p trc-netlist --example compile_phases`.

use std::time::Instant;

fn program(rules: usize) -> String {
    let mut text = String::from("main seq big {\n");
    for i in 0..rules {
        text.push_str(&format!(
            "    p{} & !p{} | up(x{}, 0, 1) -> move({});\n",
            i % (rules / 2 + 1),
            (i * 7) % (rules / 2 + 1),
            i % 5,
            (i % 10) as f64 / 10.0
        ));
    }
    text.push_str("    true -> rotate;\n}\n");
    text
}

fn main() {
    println!("| rules | parse | resolve | lower | to_ron |");
    println!("| ---: | ---: | ---: | ---: | ---: |");
    for rules in [10_000, 20_000, 40_000, 80_000, 100_000, 200_000] {
        let text = program(rules);
        let t = Instant::now();
        let file = trc_syntax::parse(&text).expect("parses");
        let parse = t.elapsed();
        let t = Instant::now();
        let program = trc_netlist::resolve::resolve(&file, None).expect("resolves");
        let resolve = t.elapsed();
        let t = Instant::now();
        let netlist = trc_netlist::lower::lower(&program, &text).expect("lowers");
        let lower = t.elapsed();
        let t = Instant::now();
        let ron = netlist.to_ron();
        let ser = t.elapsed();
        std::hint::black_box(ron);
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "| {rules} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms |",
            ms(parse),
            ms(resolve),
            ms(lower),
            ms(ser)
        );
    }
}
