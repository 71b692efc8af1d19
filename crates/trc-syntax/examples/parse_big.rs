//! Parses one generated 100 000-rule program, for profiling the parser:
//! `cargo run --release -p trc-syntax --example parse_big`.

#[path = "support/big_program.rs"]
mod big_program;

fn main() {
    let text = big_program::program();
    let t = std::time::Instant::now();
    let file = trc_syntax::parse(&text).expect("parses");
    println!("{} items in {:?}", file.items.len(), t.elapsed());
}
