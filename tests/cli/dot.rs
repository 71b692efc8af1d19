//! `trc dot` and `trc stats` end to end.

use crate::util::{temp_dir, trc};

#[test]
fn dot_prints_a_digraph_for_bar_grab() {
    let out = trc(&["dot", "programs/bar_grab.tr"], "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert!(out.stdout.starts_with("digraph \"grab_bar\""));
    assert!(out.stdout.contains("b0 [shape=record"));
    assert!(out.stdout.contains("b0:q:s -> b1:e:n"));
}

#[test]
fn dot_naive_form_has_one_conjunction_per_rule() {
    let out = trc(&["dot", "programs/bar_grab.tr", "--form", "naive"], "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert!(out.stdout.contains("and5 [label=\"AND (7 inputs)"));
    assert!(!out.stdout.contains("shape=record"));
}

#[test]
fn dot_writes_to_a_file_and_reads_netlists() {
    let dir = temp_dir("dot-out");
    let netlist = dir.join("bar_grab.json");
    let netlist = netlist.to_str().expect("utf-8 path");
    let compiled = trc(
        &[
            "compile",
            "programs/bar_grab.tr",
            "--format",
            "json",
            "-o",
            netlist,
        ],
        "",
    );
    assert_eq!(compiled.code, 0, "stderr: {}", compiled.stderr);
    let target = dir.join("bar_grab.dot");
    let target = target.to_str().expect("utf-8 path");
    let out = trc(&["dot", netlist, "-o", target], "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert!(out.stdout.is_empty());
    let written = std::fs::read_to_string(target).expect("written");
    assert_eq!(written, trc(&["dot", "programs/bar_grab.tr"], "").stdout);
}

#[test]
fn stats_json_has_the_documented_fields() {
    let out = trc(&["stats", "programs/bar_grab.tr", "--json"], "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert_eq!(out.stdout.lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).expect("one JSON object");
    assert_eq!(v["entry"], "grab_bar");
    assert_eq!(v["rules"], 6);
    assert_eq!(v["instances"], 1);
    assert_eq!(v["sequences"], 1);
    assert_eq!(v["percepts"], 5);
    assert_eq!(v["channels"], 3);
    assert_eq!(v["actions"], 5);
    assert_eq!(v["condition_gates"], 2);
    assert_eq!(v["condition_wires"], 4);
    assert!(v["netlist_gates"].is_u64());
    assert_eq!(v["eisa"]["gates"], 20);
    assert_eq!(v["eisa"]["wires"], 39);
    assert_eq!(v["naive"]["gates"], 13);
    assert_eq!(v["naive"]["wires"], 41);
}

#[test]
fn stats_table_has_both_columns() {
    let out = trc(&["stats", "programs/bar_grab.tr"], "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    let header = out.stdout.lines().nth(1).expect("header row");
    assert!(header.trim_start().starts_with("EISA") && header.ends_with("naive"));
    assert!(
        out.stdout
            .lines()
            .any(|l| l.split_whitespace().eq(["wires", "39", "41"]))
    );
}

#[test]
fn bad_input_exits_1_with_a_located_message() {
    let dir = temp_dir("dot-bad");
    let bad = dir.join("bad.tr");
    std::fs::write(&bad, "seq s {\n    a & -> move;\n}\n").expect("write");
    let bad = bad.to_str().expect("utf-8 path");
    for cmd in ["dot", "stats"] {
        let out = trc(&[cmd, bad], "");
        assert_eq!(out.code, 1, "{cmd}: {}", out.stderr);
        assert!(out.stdout.is_empty(), "{cmd} wrote {}", out.stdout);
        assert!(out.stderr.contains("bad.tr:2:"), "{cmd}: {}", out.stderr);
        assert!(out.stderr.contains("a & -> move;"), "{cmd}: {}", out.stderr);
    }
}

#[test]
fn missing_file_exits_1() {
    let out = trc(&["stats", "no/such/program.tr"], "");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("cannot read"));
}

#[test]
fn unknown_form_is_a_usage_error() {
    let out = trc(&["dot", "programs/bar_grab.tr", "--form", "fancy"], "");
    assert_eq!(out.code, 2);
}
