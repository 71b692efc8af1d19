//! `trc check` through the binary: every program in `tests/check/` against
//! its snapshot (the exact diagnostics), and the example programs clean.

use crate::util::{root, temp_dir, trc};

#[test]
fn check_fixtures_give_their_diagnostics() {
    insta::glob!("../check", "*.tr", |path: &std::path::Path| {
        let file = path
            .strip_prefix(root())
            .expect("inside the repository")
            .to_string_lossy()
            .into_owned();
        // Fixtures named `world_*` are checked against the default world.
        let mut args = vec!["check", file.as_str()];
        if file.contains("world_") {
            args.extend(["--world", "programs/botworld.ron"]);
        }
        let out = trc(&args, "");
        assert!(!out.stderr.contains("panicked"), "{file}: {}", out.stderr);
        let name = path
            .file_stem()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        insta::with_settings!({ snapshot_suffix => name, prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("check", format!("exit {}\n{}", out.code, out.stderr));
        });
    });
}

#[test]
fn example_programs_are_clean_in_the_default_world() {
    let programs = std::fs::read_dir(root().join("programs")).expect("programs/");
    for entry in programs {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "tr") {
            continue;
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let file = format!("programs/{name}");
        // A program for a scripted world is checked without Botworld.
        let scripted = crate::examples::SCRIPTED.iter().any(|(p, _)| *p == name);
        let mut args = vec!["check", file.as_str(), "--deny-warnings"];
        if !scripted {
            args.extend(["--world", "programs/botworld.ron"]);
        }
        let out = trc(&args, "");
        assert_eq!(out.code, 0, "{file}:\n{}", out.stderr);
        assert!(
            out.stderr.contains("no problems found"),
            "{file}:\n{}",
            out.stderr
        );
    }
}

#[test]
fn warnings_exit_0_unless_denied() {
    let out = trc(&["check", "tests/check/dead_rules.tr"], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stderr.contains("warning[T0002]"));
    let out = trc(
        &["check", "tests/check/dead_rules.tr", "--deny-warnings"],
        "",
    );
    assert_eq!(out.code, 1);
}

#[test]
fn compile_and_run_print_warnings_unless_quiet() {
    // Never `-o /dev/null`: the suite runs as root in CI.
    let netlist = temp_dir("warnings")
        .join("dead_rules.ron")
        .display()
        .to_string();
    let out = trc(
        &["compile", "tests/check/dead_rules.tr", "-o", &netlist],
        "",
    );
    assert_eq!(out.code, 0);
    assert!(out.stderr.contains("warning[T0002]"), "{}", out.stderr);
    let out = trc(
        &[
            "compile",
            "tests/check/dead_rules.tr",
            "-o",
            &netlist,
            "--quiet",
        ],
        "",
    );
    assert_eq!(out.code, 0);
    assert!(out.stderr.is_empty(), "{}", out.stderr);
    let out = trc(
        &[
            "run",
            "tests/check/incomplete.tr",
            "--ticks",
            "3",
            "--format",
            "none",
        ],
        "",
    );
    assert!(out.stderr.contains("warning[T0001]"), "{}", out.stderr);
    let out = trc(
        &[
            "run",
            "tests/check/incomplete.tr",
            "--ticks",
            "3",
            "--format",
            "none",
            "-q",
        ],
        "",
    );
    assert!(!out.stderr.contains("warning"), "{}", out.stderr);
}

/// Related atoms over one number: `x < 3 | x >= 3` covers the line, and
/// `x < 3 | x > 3` leaves exactly 3 uncovered.
#[test]
fn numeric_atoms_are_reasoned_over_as_intervals() {
    let dir = crate::util::temp_dir("intervals");
    let complete = dir.join("complete.tr");
    std::fs::write(&complete, "seq s { d < 3 -> move; d >= 3 -> rotate; }\n").unwrap();
    let out = trc(
        &["check", &complete.to_string_lossy(), "--deny-warnings"],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let gap = dir.join("gap.tr");
    std::fs::write(&gap, "seq s { d < 3 -> move; d > 3 -> rotate; }\n").unwrap();
    let out = trc(&["check", &gap.to_string_lossy()], "");
    assert!(
        out.stderr.contains("no rule fires when d = 3"),
        "{}",
        out.stderr
    );
}

/// Runs `trc check`, `trc compile` and `trc run` on `program` (written to a
/// temp file) and returns their outputs; none may panic.
fn check_compile_run(name: &str, program: &str) -> [crate::util::Output; 3] {
    let dir = temp_dir(name);
    let file = dir.join(format!("{name}.tr")).display().to_string();
    let netlist = dir.join(format!("{name}.ron")).display().to_string();
    std::fs::write(&file, program).unwrap();
    let outs = [
        trc(&["check", &file], ""),
        trc(&["compile", &file, "-o", &netlist], ""),
        trc(&["run", &file, "--ticks", "3", "--format", "none"], ""),
    ];
    for out in &outs {
        assert!(
            out.code != 101 && !out.stderr.contains("panicked"),
            "{program}\n{}",
            out.stderr
        );
    }
    outs
}

/// A percept read both as a truth value and as a number is one truth input
/// (docs/language.md); the checker once panicked on it, in all three commands
/// and on the netlist too.
#[test]
fn a_percept_read_both_ways_is_checked() {
    let [check, compile, run] =
        check_compile_run("both_ways", "main seq s { x & x < 0.5 -> a; true -> b; }\n");
    // In crisp mode `x` needs x ≥ 1, which `x < 0.5` excludes.
    for out in [&check, &compile, &run] {
        assert!(
            out.stderr.contains("rule `s.1` never fires"),
            "{}",
            out.stderr
        );
    }
    assert_eq!(check.code, 0, "{}", check.stderr);
    assert_eq!(compile.code, 0, "{}", compile.stderr);
    // The default world has no percept `x`: a located error, not a panic.
    assert_eq!(run.code, 1, "{}", run.stderr);

    // The netlist's `Cmp` reads the truth input.
    let netlist = temp_dir("both_ways").join("both_ways.ron");
    let file = netlist.with_extension("tr");
    std::fs::write(&file, "main seq s { x & x < 0.5 -> a; true -> b; }\n").unwrap();
    let netlist = netlist.display().to_string();
    let out = trc(
        &["compile", &file.display().to_string(), "-o", &netlist],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let out = trc(&["check", &netlist], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(
        out.stderr.contains("rule `s.1` never fires"),
        "{}",
        out.stderr
    );

    // The slip of the issue: a truth reading of a distance. Its counterexample
    // is a truth value in [0, 1] that fails both readings.
    let [check, ..] = check_compile_run(
        "distance_slip",
        "main seq s { bar_distance < 3 & bar_distance -> move; }\n",
    );
    assert!(
        check
            .stderr
            .contains("no rule fires when bar_distance = 0.5"),
        "{}",
        check.stderr
    );
}

/// −0 and +0 are one endpoint: lookups once missed the merged one and panicked.
#[test]
fn negative_zero_is_zero() {
    let [check, compile, run] = check_compile_run(
        "negative_zero",
        "main seq s { x < -0 -> move; x > 0 -> rotate; true -> nil; }\n",
    );
    // Complete, and no rule is dead (only the goal lint T0003 applies).
    for out in [&check, &compile, &run] {
        assert!(
            !out.stderr.contains("T0001") && !out.stderr.contains("T0002"),
            "{}",
            out.stderr
        );
    }
    assert_eq!(check.code, 0, "{}", check.stderr);
    assert_eq!(compile.code, 0, "{}", compile.stderr);
}

/// "n + 1 pigeons in n holes" over truth percepts `p_i_j`: every pigeon in
/// some hole, no two pigeons in one hole. Unsatisfiable, and exponential for
/// a CDCL solver.
fn pigeonhole(n: usize) -> String {
    let some: Vec<String> = (1..=n + 1)
        .map(|i| {
            let holes: Vec<String> = (1..=n).map(|j| format!("p_{i}_{j}")).collect();
            format!("({})", holes.join(" | "))
        })
        .collect();
    let mut exclusive = Vec::new();
    for j in 1..=n {
        for a in 1..=n + 1 {
            for b in a + 1..=n + 1 {
                exclusive.push(format!("!(p_{a}_{j} & p_{b}_{j})"));
            }
        }
    }
    format!(
        "main seq s {{\n    done -> nil;\n    {} & {} -> move;\n    true -> rotate;\n}}\n",
        some.join(" & "),
        exclusive.join(" & ")
    )
}

/// The logic checks have a budget: `compile` and `run` are not held up by a
/// hard condition (this one took half a minute unbounded; the figures are in
/// docs/checks.md), and say that the checks were cut short instead of
/// claiming anything. The note is the proof that the budget, not the
/// solver's luck, ended the query; the time is not asserted here.
#[test]
fn a_hard_condition_does_not_delay_compile_or_run() {
    let dir = temp_dir("pigeonhole");
    let file = dir.join("p.tr").display().to_string();
    std::fs::write(&file, pigeonhole(8)).unwrap();
    let netlist = dir.join("p.ron").display().to_string();
    let compile = ["compile", file.as_str(), "-o", netlist.as_str()];
    let run = ["run", file.as_str(), "--ticks", "3", "--format", "none"];
    for args in [&compile[..], &run[..]] {
        let out = trc(args, "");
        assert!(out.stderr.contains("note[T0013]"), "{}", out.stderr);
        assert!(!out.stderr.contains("T0002"), "{}", out.stderr);
    }
}

/// Whether `trc compile` runs the logic checks is decided by the program's
/// size, not by a clock: a program past the work bound gets note T0009 and
/// the same warnings on every run, however busy the machine.
#[test]
fn compile_checks_are_bounded_by_size_so_warnings_are_the_same_every_run() {
    let dir = temp_dir("work_bound");
    // 802 rules over ~4 800 gates: 3.8 M rule-gates, past the bound.
    let mut text = String::from("main seq big {\n    g -> nil;\n");
    for i in 0..800 {
        text.push_str(&format!("    p{i} & x > {i} -> move;\n"));
    }
    text.push_str("    true -> rotate;\n}\n");
    let program = dir.join("big.tr");
    std::fs::write(&program, &text).expect("program");
    let (p, out) = (
        program.display().to_string(),
        dir.join("big.ron").display().to_string(),
    );
    let first = trc(&["compile", &p, "-o", &out], "");
    assert_eq!(first.code, 0, "{}", first.stderr);
    assert!(first.stderr.contains("note[T0009]"), "{}", first.stderr);
    assert!(first.stderr.contains("rule-gates"), "{}", first.stderr);
    assert!(!first.stderr.contains("T0013"), "{}", first.stderr);
    for _ in 0..2 {
        assert_eq!(trc(&["compile", &p, "-o", &out], "").stderr, first.stderr);
    }
}

/// T0014 is about crisp mode: `trc compile` and a crisp `trc run` print it,
/// a fuzzy run (where the triangle blends as written) and a cut that gives
/// it room do not.
#[test]
fn crisp_cut_warning_shows_where_crisp_mode_runs() {
    let program = "tests/check/crisp_cut.tr";
    let netlist = temp_dir("crisp_cut")
        .join("crisp_cut.ron")
        .display()
        .to_string();
    let out = trc(&["compile", program, "-o", &netlist], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stderr.contains("warning[T0014]"), "{}", out.stderr);
    let run = |extra: &[&str]| {
        let mut args = vec!["run", program, "--ticks", "2", "--format", "none"];
        args.extend_from_slice(extra);
        trc(&args, "").stderr
    };
    let crisp = run(&["--mode", "crisp"]);
    assert!(crisp.contains("warning[T0014]"), "{crisp}");
    assert!(crisp.contains("--cut 0.5"), "{crisp}");
    let fuzzy = run(&["--mode", "fuzzy"]);
    assert!(!fuzzy.contains("T0014"), "{fuzzy}");
    let lower = run(&["--cut", "0.5"]);
    assert!(!lower.contains("T0014"), "{lower}");
}

/// A one-rule netlist over number inputs `inputs` whose condition is node
/// `condition` of `nodes`, its negation node `not`, and the constant 1 the
/// last node, written as RON.
fn one_rule_netlist(inputs: &[&str], nodes: &[&str], condition: usize, not: usize) -> String {
    let inputs: Vec<String> = inputs
        .iter()
        .map(|k| format!("(key: \"{k}\", name: \"{k}\", args: [], kind: Number)"))
        .collect();
    let one = nodes.len() - 1;
    let nodes = nodes.join(", ");
    format!(
        "(format: \"trc-netlist\", version: 5, entry: \"s\", inputs: [{}], nodes: [{nodes}], \
         instances: [(seq: \"s\", args: [], caller: None, enable: {one}, blocks: [0])], \
         blocks: [(id: \"s.1\", instance: 0, enable: {one}, input: {condition}, quelch: {not}, \
         activate: {condition}, condition: \"c\", action: \"move\", span: (0, 0))], \
         channels: [(key: \"move\", lo: -1.0, hi: 1.0, declared: false)], \
         actions: [(block: 0, channel: 0, value: Const(1.0))], goal: {condition})",
        inputs.join(", ")
    )
}

/// Over arithmetic the solver's model is only a lead: `trc check` prints a
/// counterexample only when the circuit confirms it (here `trc eval` on the
/// printed frame fires no rule), and says "unknown" (T0013) where the
/// abstraction's case is impossible (`!(x > y & y > x)` is always true).
#[test]
fn arithmetic_counterexamples_are_confirmed_or_unknown() {
    let dir = temp_dir("arithmetic_check");
    let square = dir.join("square.ron");
    std::fs::write(
        &square,
        one_rule_netlist(
            &["x"],
            &[
                "Value(0)",
                "Binary(Mul, 0, 0)",
                "Num(4.0)",
                "Compare(1, Lt, 2)",
                "Not(3)",
                "Const(1.0)",
            ],
            3,
            4,
        ),
    )
    .unwrap();
    let square = square.display().to_string();
    let out = trc(&["check", &square], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
    let when = out
        .stderr
        .split("no rule fires when x = ")
        .nth(1)
        .expect("a counterexample");
    let x: f64 = when.lines().next().unwrap().parse().expect("a number");
    let eval = trc(&["eval", &square], &format!("{{\"x\": {x}}}\n"));
    assert_eq!(eval.code, 0, "{}", eval.stderr);
    assert!(
        eval.stdout.contains("\"active\":{}"),
        "x = {x}: {}",
        eval.stdout
    );

    let never = dir.join("never.ron");
    std::fs::write(
        &never,
        one_rule_netlist(
            &["x", "y"],
            &[
                "Value(0)",
                "Value(1)",
                "Compare(0, Gt, 1)",
                "Compare(1, Gt, 0)",
                "And(2, 3)",
                "Not(4)",
                "Const(1.0)",
            ],
            5,
            4,
        ),
    )
    .unwrap();
    let out = trc(
        &["check", &never.display().to_string(), "--deny-warnings"],
        "",
    );
    assert_eq!(out.code, 0, "a note, not a warning: {}", out.stderr);
    assert!(out.stderr.contains("note[T0013]"), "{}", out.stderr);
    assert!(!out.stderr.contains("not complete"), "{}", out.stderr);
}

/// CONTRACT-2 §7: a counterexample of a program with tables is a frame a
/// user could send, rows and all, and evaluating the circuit on it fires
/// no rule of the sequence. The solver fills slots out of order and fields
/// with any number; what is printed has the rows first, enumerated values
/// by name and texts quoted.
#[test]
fn table_counterexamples_are_frames_the_circuit_confirms() {
    let dir = temp_dir("table_check");
    let programs = [
        // An empty table, or a row whose distance is too far.
        (
            "near",
            "table see(thing: a | b, d) max 2;\n\
             main seq s {\n    see(T, D) & D < 1 -> go(T);\n    x -> rest;\n}\n",
            "see = [",
            "",
        ),
        // A `name` field compared with a text, and one compared with
        // nothing the program names.
        (
            "names",
            "table bar(id: name, d) max 3;\n\
             main seq s {\n    bar(I, D) & I == gold -> fetch(D);\n    \
             bar(I, D) & I != gold & D < 0.5 -> skip;\n    not bar(_, _) -> search;\n}\n",
            "bar = [[\"other1\", ",
            "",
        ),
        // Two tables, negation as failure and an enumerated literal.
        (
            "blocks",
            "table on(top: a | b | c, below: a | b | c | floor) max 4;\n\
             table holding(block: a | b | c) max 1;\n\
             main seq s {\n    holding(B) & not on(_, c) -> put(B);\n    \
             on(X, floor) & not on(_, X) -> pick(X);\n}\n",
            "on = [",
            "",
        ),
        // Only the tables the sequence's case reads are written: `s1`'s
        // case reads `a` (and `p`), not `s2`'s `b`.
        (
            "two",
            "table a(x) max 1;\ntable b(y) max 1;\n\
             main seq s {\n    p -> s1;\n    true -> s2;\n}\n\
             seq s1 {\n    a(X) & X > 1 -> go;\n}\n\
             seq s2 {\n    b(Y) & Y > 1 -> stop;\n    true -> idle;\n}\n",
            "a = [",
            "b = ",
        ),
    ];
    for (name, source, rows, unread) in programs {
        let path = dir.join(format!("{name}.tr"));
        std::fs::write(&path, source).unwrap();
        let path = path.display().to_string();
        let out = trc(&["check", &path], "");
        assert_eq!(out.code, 0, "{name}: {}", out.stderr);
        let when = out
            .stderr
            .split("no rule fires when ")
            .nth(1)
            .unwrap_or_else(|| panic!("{name}: a counterexample: {}", out.stderr));
        let when = when.lines().next().unwrap();
        assert!(when.contains(rows), "{name}: the table's rows: {when}");
        assert!(
            unread.is_empty() || !when.contains(unread),
            "{name}: a table the case does not read: {when}"
        );
        // A frame gives every table; a table the case does not read is
        // not printed (as an input it does not read is not), and empty.
        let mut frame = frame_json(when);
        for table in source.split("table ").skip(1) {
            let name = table.split('(').next().unwrap();
            if !when.contains(&format!("{name} = ")) {
                frame.insert_str(frame.len() - 1, &format!(", {name:?}: []"));
            }
        }
        let eval = trc(&["eval", &path], &format!("{frame}\n"));
        assert_eq!(eval.code, 0, "{name}: {frame}: {}", eval.stderr);
        // No rule of the sequence the finding names is active (rule ids
        // end in `SEQ.N`; its callers' may be).
        let seq = out.stderr.split("sequence `").nth(1).unwrap();
        let seq = seq.split('`').next().unwrap();
        let line: serde_json::Value = serde_json::from_str(eval.stdout.trim()).unwrap();
        let active = line["active"].as_object().expect("activations");
        assert!(
            active.keys().all(|id| !id
                .rsplit('/')
                .next()
                .unwrap()
                .starts_with(&format!("{seq}."))),
            "{name}: {frame} fires a rule of `{seq}`: {}",
            eval.stdout
        );
    }
}

/// `k = v, t = [[…], …]` as a JSON frame: the assignments are split at
/// the commas outside brackets.
fn frame_json(when: &str) -> String {
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in when.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&when[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&when[start..]);
    let fields: Vec<String> = parts
        .iter()
        .map(|p| {
            let (key, value) = p.split_once(" = ").expect("key = value");
            format!("{:?}: {}", key.trim(), value.trim())
        })
        .collect();
    format!("{{{}}}", fields.join(", "))
}
