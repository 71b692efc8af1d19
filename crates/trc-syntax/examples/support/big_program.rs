//! The generated 100 000-rule program that the parser's examples time.

pub fn program() -> String {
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
    text
}
