//! Parses one generated 100 000-rule program, for profiling the parser:
//! `cargo run --release -p trc-syntax --example parse_big`.
fn main() {
    let mut text = String::from("main seq big {\n");
    for i in 0..100_000 {
        text.push_str(&format!(
            "    p{} & !p{} | up(x{}, 0, 1) -> move({});\n",
            i % 50001,
            (i * 7) % 50001,
            i % 5,
            (i % 10) as f64 / 10.0
        ));
    }
    text.push_str("    true -> rotate;\n}\n");
    let t = std::time::Instant::now();
    let file = trc_syntax::parse(&text).expect("parses");
    println!("{} items in {:?}", file.items.len(), t.elapsed());
}
