//! `trc compile` and `trc eval` through the built binary.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use serde_json::Value;

use crate::util::{temp_dir, trc};

const BAR_GRAB_ZERO: &str =
    r#""is_grabbing":0,"at_bar_center":0,"facing_bar":0,"on_bar_midline":0"#;

fn frame(extra: &str) -> String {
    format!("{{{BAR_GRAB_ZERO},{extra}}}\n")
}

fn parse_lines(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("each output line is JSON"))
        .collect()
}

fn write_program(dir: &std::path::Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write program");
    path.to_string_lossy().into_owned()
}

#[test]
fn compile_prints_a_ron_netlist() {
    let out = trc(&["compile", "programs/bar_grab.tr"], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stdout.contains(r#"format: "trc-netlist""#));
    assert!(out.stdout.contains(r#"id: "grab_bar.6""#));
    assert_eq!(
        out.stdout.matches("(id: ").count(),
        6,
        "one EISA block per rule"
    );
}

#[test]
fn compile_writes_json_to_a_file_and_eval_reads_every_form() {
    let dir = temp_dir("formats");
    let json = dir.join("bar_grab.json");
    let ron = dir.join("bar_grab.ron");
    let json_s = json.to_string_lossy().into_owned();
    let ron_s = ron.to_string_lossy().into_owned();
    let out = trc(
        &[
            "compile",
            "programs/bar_grab.tr",
            "--format",
            "json",
            "-o",
            &json_s,
        ],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stdout.is_empty());
    let parsed: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(parsed["entry"], "grab_bar");
    assert_eq!(parsed["blocks"].as_array().unwrap().len(), 6);
    assert_eq!(
        trc(&["compile", "programs/bar_grab.tr", "-o", &ron_s], "").code,
        0
    );

    let frames = [
        frame(r#""facing_midline_zone":0.25"#),
        frame(r#""facing_midline_zone":1"#),
        r#"{"is_grabbing":false,"at_bar_center":true,"facing_bar":0.9,"on_bar_midline":1,"facing_midline_zone":0}"#.to_string() + "\n",
    ]
    .concat();
    for mode in ["crisp", "fuzzy"] {
        let from_source = trc(&["eval", "programs/bar_grab.tr", "--mode", mode], &frames);
        assert_eq!(from_source.code, 0, "{}", from_source.stderr);
        assert_eq!(from_source.stdout.lines().count(), 3);
        for netlist in [&json_s, &ron_s] {
            let from_netlist = trc(&["eval", netlist, "--mode", mode], &frames);
            assert_eq!(
                from_netlist.stdout, from_source.stdout,
                "{netlist} in {mode} mode"
            );
        }
    }
}

#[test]
fn a_failed_compile_writes_nothing() {
    let dir = temp_dir("nothing-written");
    let out_path = dir.join("out.ron");
    let out = trc(
        &[
            "compile",
            "tests/bad/parse_missing_semicolon.tr",
            "-o",
            &out_path.to_string_lossy(),
        ],
        "",
    );
    assert_eq!(out.code, 1);
    assert!(!out_path.exists(), "no half-written output");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no temporary file left"
    );
}

/// Katz, section 2.1.3: facing_midline_zone = 0.25 and every higher condition
/// 0 leaves the default rule 0.75 active and the move rule 0.25.
#[test]
fn the_papers_fuzzy_example() {
    for tnorm in ["min", "product"] {
        let out = trc(
            &[
                "eval",
                "programs/bar_grab.tr",
                "--mode",
                "fuzzy",
                "--tnorm",
                tnorm,
            ],
            &frame(r#""facing_midline_zone":0.25"#),
        );
        assert_eq!(out.code, 0, "{}", out.stderr);
        let line = &parse_lines(&out.stdout)[0];
        assert_eq!(line["active"]["grab_bar.6"], 0.75, "{tnorm}");
        assert_eq!(line["active"]["grab_bar.5"], 0.25, "{tnorm}");
        assert_eq!(line["active"].as_object().unwrap().len(), 2, "{tnorm}");
        assert_eq!(line["commands"]["move"], 0.25);
        assert_eq!(line["commands"]["rotate"], 0.75);
        assert_eq!(line["commands"]["grab"], 0.0);
    }
    // Crisp mode cuts 0.25 to 0: only the default rule fires, fully.
    let out = trc(
        &["eval", "programs/bar_grab.tr"],
        &frame(r#""facing_midline_zone":0.25"#),
    );
    assert_eq!(
        out.stdout,
        r#"{"active":{"grab_bar.6":1.0},"commands":{"grab":0.0,"move":0.0,"rotate":1.0}}"#
            .to_string()
            + "\n"
    );
}

#[test]
fn crisp_cut_threshold_is_configurable() {
    let input = frame(r#""facing_midline_zone":0.6"#);
    let out = trc(&["eval", "programs/bar_grab.tr", "--cut", "0.5"], &input);
    assert_eq!(
        parse_lines(&out.stdout)[0]["active"],
        serde_json::json!({"grab_bar.5": 1.0})
    );
    let out = trc(&["eval", "programs/bar_grab.tr", "--cut", "0"], &input);
    assert_eq!(out.code, 2);
    assert!(out.stderr.contains("--cut"), "{}", out.stderr);
}

#[test]
fn eval_answers_each_line_before_the_next_arrives() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trc"))
        .args(["eval", "programs/bar_grab.tr", "--mode", "fuzzy"])
        .current_dir(crate::util::root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("trc starts");
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    for zone in ["0.25", "0.5"] {
        stdin
            .write_all(frame(&format!(r#""facing_midline_zone":{zone}"#)).as_bytes())
            .unwrap();
        stdin.flush().unwrap();
        let mut line = String::new();
        // Blocks until trc has flushed its answer: the pipe stays open.
        stdout.read_line(&mut line).unwrap();
        let v: Value = serde_json::from_str(&line).unwrap();
        assert_eq!(
            v["active"]["grab_bar.5"].as_f64().unwrap(),
            zone.parse::<f64>().unwrap()
        );
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());
}

#[test]
fn unused_keys_are_ignored_and_blank_lines_skipped() {
    let input = format!(
        "\n{{{BAR_GRAB_ZERO},\"facing_midline_zone\":1,\"lidar\":[1,2],\"battery\":0.4}}\n"
    );
    let out = trc(&["eval", "programs/bar_grab.tr"], &input);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(
        parse_lines(&out.stdout)[0]["active"],
        serde_json::json!({"grab_bar.5": 1.0})
    );
}

#[test]
fn sub_sequence_ids_and_substituted_percept_keys() {
    let frame = r#"{"is_grabbing(a)":0,"at_bar_center(a)":0,"facing_bar(a)":0,"obstacle_ahead":0,"on_bar_midline(a)":1,"facing_midline_zone(a)":0}"#;
    let out = trc(&["eval", "programs/fetch.tr"], &format!("{frame}\n"));
    assert_eq!(out.code, 0, "{}", out.stderr);
    let line = &parse_lines(&out.stdout)[0];
    assert_eq!(
        line["active"],
        serde_json::json!({"fetch.4": 1.0, "fetch.4/approach.3": 1.0})
    );
    assert_eq!(
        line["commands"],
        serde_json::json!({"grab": 0.0, "rotate": 1.0, "move": 0.0})
    );
}

#[test]
fn action_sets_and_blending() {
    let dir = temp_dir("blend");
    let program = write_program(
        &dir,
        "blend.tr",
        "main seq s {\n  a -> move(0.8), rotate(-0.5);\n  b -> move(0.6);\n  true -> move(-0.2);\n}\n",
    );
    let input = "{\"a\":0.5,\"b\":1}\n";
    let run = |blend: &str| {
        let out = trc(
            &["eval", &program, "--mode", "fuzzy", "--blend", blend],
            input,
        );
        assert_eq!(out.code, 0, "{}", out.stderr);
        parse_lines(&out.stdout)[0].clone()
    };
    // Activations (min): s.1 = 0.5, s.2 = min(0.5, 1) = 0.5, s.3 = 0.
    let sum = run("sum");
    assert_eq!(sum["active"], serde_json::json!({"s.1": 0.5, "s.2": 0.5}));
    assert!((sum["commands"]["move"].as_f64().unwrap() - 0.7).abs() < 1e-12);
    assert_eq!(sum["commands"]["rotate"], -0.25);
    let avg = run("average");
    assert!((avg["commands"]["move"].as_f64().unwrap() - 0.7).abs() < 1e-12);
    // Max: the first of the equally activated contributions wins.
    let max = run("max");
    assert_eq!(max["commands"]["move"], 0.4);
    // Sum clamps to [-1, 1].
    let out = trc(
        &["eval", &program, "--mode", "crisp"],
        "{\"a\":1,\"b\":1}\n",
    );
    assert_eq!(parse_lines(&out.stdout)[0]["commands"]["move"], 0.8);
}

#[test]
fn entry_selection() {
    let dir = temp_dir("entry");
    let program = write_program(
        &dir,
        "two.tr",
        "seq left { a -> nil; true -> rotate(-1); }\nseq right { a -> nil; true -> rotate; }\n",
    );
    let out = trc(&["compile", &program], "");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("--entry"), "{}", out.stderr);
    let out = trc(&["eval", &program, "--entry", "right"], "{\"a\":0}\n");
    assert_eq!(
        parse_lines(&out.stdout)[0]["active"],
        serde_json::json!({"right.2": 1.0})
    );
    let out = trc(&["compile", &program, "--entry", "rihgt"], "");
    assert_eq!(out.code, 1);
    assert!(
        out.stderr.contains("did you mean `right`?"),
        "{}",
        out.stderr
    );
}

#[test]
fn bad_usage_exits_2() {
    assert_eq!(trc(&["compile"], "").code, 2);
    assert_eq!(
        trc(&["eval", "programs/bar_grab.tr", "--mode", "soft"], "").code,
        2
    );
    let help = trc(&["eval", "--help"], "");
    assert_eq!(help.code, 0);
    assert!(help.stdout.contains("Example"), "help shows an example");
}

#[test]
fn missing_file_is_bad_input() {
    let out = trc(&["compile", "programs/no_such_program.tr"], "");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("no_such_program.tr"), "{}", out.stderr);
}

/// No input may overflow the stack: 100 000 prefix operators compile (they are
/// a flat list), 100 000 parentheses are refused with a located message.
#[test]
fn deep_nesting_never_overflows() {
    let dir = temp_dir("deep");
    let bangs = "!".repeat(100_000);
    let program = write_program(
        &dir,
        "bangs.tr",
        &format!("seq s {{ {bangs}x -> move; }}\n"),
    );
    let out = trc(&["eval", &program], "{\"x\":1}\n{\"x\":0}\n");
    assert_eq!(out.code, 0, "{}", out.stderr);
    // An even number of negations is the identity.
    let lines = parse_lines(&out.stdout);
    assert_eq!(lines[0]["active"], serde_json::json!({"s.1": 1.0}));
    assert_eq!(lines[1]["active"], serde_json::json!({}));

    let parens = format!(
        "seq s {{ {}x{} -> move; }}\n",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let program = write_program(&dir, "parens.tr", &parens);
    let out = trc(&["compile", &program], "");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("parens.tr:1:"), "{}", out.stderr);
    assert!(out.stderr.contains("nested more than"), "{}", out.stderr);

    let somewhat = format!(
        "seq s {{ {}x -> move; }}\n",
        "somewhat very ".repeat(50_000)
    );
    let program = write_program(&dir, "hedges.tr", &somewhat);
    let out = dir.join("hedges.ron").display().to_string();
    assert_eq!(trc(&["compile", &program, "-o", &out], "").code, 0);
}

/// A 10 MB program compiles (long `&` chains and many rules are flat lists).
#[test]
fn a_ten_megabyte_program_compiles() {
    let dir = temp_dir("large");
    let mut text = String::with_capacity(10_500_000);
    text.push_str("main seq big {\n");
    let mut i = 0;
    while text.len() < 10_000_000 {
        text.push_str(&format!(
            "    p{i} & q{} | !r{} -> move({});\n",
            i % 97,
            i % 13,
            i % 7
        ));
        i += 1;
    }
    text.push_str("    true -> rotate;\n}\n");
    let program = write_program(&dir, "big.tr", &text);
    let out = trc(&["eval", &program], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
}

/// A percept read both as a truth value and as a number is one truth input.
#[test]
fn a_percept_may_be_both_a_truth_value_and_a_number() {
    let dir = temp_dir("mixed");
    let program = write_program(
        &dir,
        "mixed.tr",
        "seq s { x & x < 0.5 -> move; true -> rotate; }\n",
    );
    let out = trc(
        &["eval", &program, "--mode", "fuzzy"],
        "{\"x\":0.25}\n{\"x\":0.75}\n",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let lines = parse_lines(&out.stdout);
    assert_eq!(
        lines[0]["active"],
        serde_json::json!({"s.1": 0.25, "s.2": 0.75})
    );
    assert_eq!(lines[1]["active"], serde_json::json!({"s.2": 1.0}));
    let out = trc(&["eval", &program], "{\"x\":3}\n");
    assert_eq!(out.code, 1, "a truth input must be in [0, 1]");
}
