//! `trc run`: whole-trace snapshots, formats, exit codes and errors.

use crate::util::{temp_dir, trc};

/// The rules active tick by tick in a jsonl trace, repeats collapsed, with
/// the number of blocked ticks and the summary line.
fn digest(jsonl: &str) -> String {
    let mut seq: Vec<String> = Vec::new();
    let mut blocked = 0;
    for line in jsonl.lines() {
        if line.contains("\"blocked\":true") {
            blocked += 1;
        }
        let key = match line.find("\"active\":{") {
            Some(start) => {
                let rest = &line[start + 10..];
                let active = &rest[..rest.find('}').unwrap()];
                let ids: Vec<&str> = active
                    .split(',')
                    .filter_map(|kv| kv.split('"').nth(1))
                    .collect();
                ids.join(" + ")
            }
            None => line.to_string(),
        };
        if seq.last() != Some(&key) {
            seq.push(key);
        }
    }
    format!("blocked ticks: {blocked}\n{}\n", seq.join("\n"))
}

const WORLDS: [&str; 6] = [
    "",
    "programs/worlds/bar_east.ron",
    "programs/worlds/bar_north.ron",
    "programs/worlds/bar_diagonal.ron",
    "programs/worlds/bar_behind.ron",
    "programs/worlds/obstacle.ron",
];

fn run_args<'a>(program: &'a str, world: &'a str, mode: &'a str) -> Vec<&'a str> {
    let mut args = vec!["run", program, "--mode", mode, "--format", "jsonl"];
    if !world.is_empty() {
        args.extend(["--world", world]);
    }
    args
}

/// Every program/world pair in both modes: the collapsed rule sequence,
/// blocked count and summary (whole traces of these would be megabytes).
#[test]
fn rule_sequences_of_every_program_and_world() {
    for program in ["programs/bar_grab.tr", "programs/guarded_bar_grab.tr"] {
        for world in WORLDS {
            for mode in ["crisp", "fuzzy"] {
                let out = trc(&run_args(program, world, mode), "");
                assert!(out.code == 0 || out.code == 3, "{}", out.stderr);
                let name = format!(
                    "seq_{}_{}_{mode}",
                    program
                        .trim_start_matches("programs/")
                        .trim_end_matches(".tr"),
                    if world.is_empty() {
                        "default"
                    } else {
                        world
                            .trim_start_matches("programs/worlds/")
                            .trim_end_matches(".ron")
                    }
                );
                insta::assert_snapshot!(name, digest(&out.stdout));
            }
        }
    }
}

/// Whole traces of the short runs, tick by tick.
#[test]
fn whole_jsonl_traces() {
    for (name, args) in [
        (
            "trace_bar_grab_default_crisp",
            run_args("programs/bar_grab.tr", "", "crisp"),
        ),
        (
            "trace_bar_grab_default_fuzzy",
            run_args("programs/bar_grab.tr", "", "fuzzy"),
        ),
        (
            "trace_guarded_obstacle_crisp",
            run_args(
                "programs/guarded_bar_grab.tr",
                "programs/worlds/obstacle.ron",
                "crisp",
            ),
        ),
    ] {
        let out = trc(&args, "");
        assert_eq!(out.code, 0, "{}", out.stderr);
        insta::assert_snapshot!(name, out.stdout);
    }
}

/// In `obstacle.ron` the obstacle stands on the straight path to the
/// midline zone. Plain bar_grab has no rule for it: it touches it at a
/// glancing angle and, by Botworld's contact rule, slides round it to the
/// goal (before the contact rule it froze there and never arrived). The
/// guarded program steers round it without touching it.
#[test]
fn plain_bar_grab_slides_round_the_obstacle_and_guarded_avoids_it() {
    let world = "programs/worlds/obstacle.ron";
    for mode in ["crisp", "fuzzy"] {
        let plain = trc(&run_args("programs/bar_grab.tr", world, mode), "");
        assert_eq!(plain.code, 0, "{mode}: {}", plain.stderr);
        let (records, summary) = jsonl(&plain.stdout);
        assert_eq!(summary["end"], "goal");
        let blocked = summary["blocked_ticks"].as_u64().unwrap();
        assert!(blocked > 0, "{mode}: the bot touches the obstacle");
        // Every blocked tick slid: the bot moved on while touching.
        for pair in records.windows(2) {
            if pair[0]["blocked"] == true {
                let (a, b) = (&pair[0]["bot"], &pair[1]["bot"]);
                let dx = b["x"].as_f64().unwrap() - a["x"].as_f64().unwrap();
                let dy = b["y"].as_f64().unwrap() - a["y"].as_f64().unwrap();
                assert!(
                    dx.hypot(dy) > 0.0,
                    "{mode}: froze at tick {}",
                    pair[0]["tick"]
                );
            }
        }
        let guarded = trc(&run_args("programs/guarded_bar_grab.tr", world, mode), "");
        assert_eq!(guarded.code, 0, "{mode}: {}", guarded.stderr);
        assert!(!guarded.stdout.contains("\"blocked\""), "{mode}");
        assert!(
            guarded.stdout.contains("grab_bar.5/guarded_move.2"),
            "{mode}"
        );
    }
}

/// The `blocked` percept at a tick is whether the previous tick's move was
/// blocked: the records' `"blocked":true` (which `blocked_ticks` counts)
/// shifted by one.
#[test]
fn the_blocked_percept_agrees_with_the_blocked_records() {
    let dir = temp_dir("blocked_percept");
    let program = dir.join("bump.tr");
    // Drive on; back off for as long as the last move was blocked.
    std::fs::write(
        &program,
        "main seq bump {\n    false -> nil;\n    blocked -> move(-1);\n    true -> move;\n}\n",
    )
    .unwrap();
    let out = trc(
        &[
            "run",
            program.to_str().unwrap(),
            "--world",
            "programs/worlds/bar_east.ron",
            "--format",
            "jsonl",
            "--ticks",
            "400",
        ],
        "",
    );
    assert_eq!(out.code, 3, "{}", out.stderr);
    let (records, summary) = jsonl(&out.stdout);
    let was_blocked: Vec<bool> = records.iter().map(|r| r["blocked"] == true).collect();
    let count = was_blocked.iter().filter(|b| **b).count() as u64;
    assert_eq!(summary["blocked_ticks"].as_u64(), Some(count));
    assert!(count > 0, "the bot reaches the edge");
    assert_eq!(records[0]["percepts"]["blocked"], 0.0);
    for (i, r) in records.iter().enumerate().skip(1) {
        let sensed = r["percepts"]["blocked"].as_f64().unwrap();
        assert_eq!(sensed, f64::from(u8::from(was_blocked[i - 1])), "tick {i}");
    }
}

#[test]
fn jsonl_is_byte_identical_across_runs() {
    let args = run_args("programs/bar_grab.tr", "", "fuzzy");
    assert_eq!(trc(&args, "").stdout, trc(&args, "").stdout);
}

#[test]
fn first_record_and_summary_match_the_contract() {
    let out = trc(&["run", "programs/bar_grab.tr", "--format", "jsonl"], "");
    assert_eq!(out.code, 0);
    let first = out.stdout.lines().next().unwrap();
    assert_eq!(
        first,
        r#"{"tick":0,"time":0.0,"bot":{"x":2.0,"y":3.0,"heading":0.0,"holding":null},"percepts":{"is_grabbing":0.0,"at_bar_center":0.0,"facing_bar":0.0,"on_bar_midline":0.0,"facing_midline_zone":0.2222222222222224},"active":{"grab_bar.6":1.0},"commands":{"move":0.0,"rotate":1.0,"grab":0.0}}"#
    );
    assert_eq!(
        out.stdout.lines().last().unwrap(),
        r#"{"end":"goal","ticks":361,"time":36.1,"blocked_ticks":0,"faults":0,"rule_ticks":{"grab_bar.1":1,"grab_bar.2":1,"grab_bar.3":25,"grab_bar.4":95,"grab_bar.5":123,"grab_bar.6":117}}"#
    );
    // One record per tick 0..=361.
    assert_eq!(out.stdout.lines().count(), 363);
}

#[test]
fn csv_table_and_none_formats() {
    let csv = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--format",
            "csv",
            "--ticks",
            "3",
        ],
        "",
    );
    assert_eq!(csv.code, 3);
    insta::assert_snapshot!("csv_3_ticks", csv.stdout);
    assert_eq!(
        csv.stderr,
        "no goal after 3 ticks (0.3 s)\n\
         note: rule `grab_bar.6` (true -> rotate) led the last 3 ticks (from tick 0)\n"
    );
    let table = trc(&["run", "programs/bar_grab.tr", "--ticks", "3"], "");
    assert_eq!(table.code, 3);
    insta::assert_snapshot!("table_3_ticks", table.stdout);
    let none = trc(&["run", "programs/bar_grab.tr", "--format", "none"], "");
    assert_eq!(none.code, 0);
    assert_eq!(none.stdout, "goal after 361 ticks (36.1 s)\n");
}

#[test]
fn zero_ticks_runs_no_tick() {
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--ticks",
            "0",
            "--format",
            "jsonl",
        ],
        "",
    );
    assert_eq!(out.code, 3);
    assert_eq!(
        out.stdout,
        "{\"end\":\"ticks\",\"ticks\":0,\"time\":0.0,\"blocked_ticks\":0,\"faults\":0,\
         \"rule_ticks\":{\"grab_bar.1\":0,\"grab_bar.2\":0,\"grab_bar.3\":0,\"grab_bar.4\":0,\
         \"grab_bar.5\":0,\"grab_bar.6\":0}}\n"
    );
}

#[test]
fn unknown_percept_names_the_nearest() {
    let dir = temp_dir("run-percept");
    let path = dir.join("p.tr");
    std::fs::write(&path, "seq s { is_grabing -> nil; true -> rotate; }\n").unwrap();
    let out = trc(&["run", path.to_str().unwrap()], "");
    assert_eq!(out.code, 1);
    // Which world lacks it: the suggestions are that world's names.
    assert!(
        out.stderr
            .contains("the world `programs/botworld.ron` has no percept `is_grabing`"),
        "{}",
        out.stderr
    );
    let out = trc(
        &[
            "run",
            path.to_str().unwrap(),
            "--world",
            "programs/worlds/obstacle.ron",
        ],
        "",
    );
    assert!(
        out.stderr
            .contains("the world `programs/worlds/obstacle.ron` has no percept"),
        "{}",
        out.stderr
    );
    assert!(
        out.stderr.contains("did you mean `is_grabbing`"),
        "{}",
        out.stderr
    );
}

/// `trc run` and `trc check --world` bind through the same code, so they
/// report the same errors: every one, with its code, located in the source;
/// for a compiled netlist the same errors without a location.
#[test]
fn binding_errors_are_those_of_check_located_or_not() {
    let dir = temp_dir("run-binding");
    let source = dir.join("p.tr");
    let netlist = dir.join("p.ron");
    std::fs::write(&source, "seq s { is_grabing -> nil; true -> jump; }\n").unwrap();
    let (source, netlist) = (source.to_str().unwrap(), netlist.to_str().unwrap());
    assert_eq!(trc(&["compile", "-q", source, "-o", netlist], "").code, 0);
    let world = "programs/botworld.ron";
    // The rendered errors, each a block up to the next blank line.
    let errors = |stderr: &str| -> Vec<String> {
        stderr
            .split("\n\n")
            .filter(|b| b.trim_start().starts_with("error["))
            .map(|b| b.trim().to_string())
            .collect()
    };
    let run = trc(&["run", "-q", source, "--world", world], "");
    let check = trc(&["check", source, "--world", world], "");
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert_eq!(errors(&run.stderr), errors(&check.stderr), "{}", run.stderr);
    assert!(run.stderr.contains("error[T0010]") && run.stderr.contains("error[T0011]"));
    assert!(run.stderr.contains("p.tr:1:9"), "{}", run.stderr);

    let run = trc(&["run", netlist, "--world", world], "");
    let check = trc(&["check", netlist, "--world", world], "");
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert_eq!(errors(&run.stderr), errors(&check.stderr), "{}", run.stderr);
    assert!(
        run.stderr.contains("did you mean `is_grabbing`"),
        "{}",
        run.stderr
    );
    assert!(!run.stderr.contains("-->"), "{}", run.stderr);
}

#[test]
fn bad_world_file_is_located() {
    let dir = temp_dir("run-world");
    let path = dir.join("w.ron");
    std::fs::write(
        &path,
        "(\n    bot: (position: (2.0, 3.0)),\n    bars: [,\n)\n",
    )
    .unwrap();
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--world",
            path.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 1);
    let loc = format!("{}:", path.display());
    assert!(out.stderr.contains(&loc), "{}", out.stderr);
    let after = &out.stderr[out.stderr.find(&loc).unwrap() + loc.len()..];
    let mut parts = after.split(':');
    assert!(
        parts.next().unwrap().parse::<usize>().is_ok(),
        "{}",
        out.stderr
    );
    assert!(
        parts
            .next()
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse::<usize>()
            .is_ok()
    );
}

/// A bar's name may hold commas and quotes; the CSV trace quotes it, so a
/// CSV reader sees the header's number of columns on every row and the name
/// intact in `bot.holding` once the bot grabs the bar.
#[test]
fn csv_quotes_names_with_commas_and_quotes() {
    let name = r#"a,"b",9999"#;
    let world = std::fs::read_to_string(crate::util::root().join("programs/botworld.ron"))
        .expect("default world")
        .replace(r#""a""#, &format!("{name:?}"));
    let path = temp_dir("csv-names").join("world.ron");
    std::fs::write(&path, world).expect("world written");
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--world",
            &path.display().to_string(),
            "--format",
            "csv",
        ],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let mut reader = csv::Reader::from_reader(out.stdout.as_bytes());
    let header = reader.headers().expect("a header row").clone();
    let holding = header
        .iter()
        .position(|h| h == "bot.holding")
        .expect("a bot.holding column");
    let rows: Vec<csv::StringRecord> = reader
        .records()
        .collect::<Result<_, _>>()
        .expect("every row is CSV");
    assert_eq!(rows.len(), 362, "one row per tick, goal at tick 361");
    for row in &rows {
        assert_eq!(row.len(), header.len(), "columns of {row:?}");
    }
    assert_eq!(&rows[rows.len() - 1][holding], name);
    assert_eq!(&rows[0][holding], "");
}

/// The summary line and one record of a jsonl trace, parsed.
fn jsonl(stdout: &str) -> (Vec<serde_json::Value>, serde_json::Value) {
    let mut records: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    let summary = records.pop().expect("a summary line");
    (records, summary)
}

/// The summary's counts agree with the records they count: blocked ticks,
/// and for each rule the ticks on which it had the greatest activation of
/// its instance (the first on a tie); the percepts are the netlist's
/// inputs, in input order.
#[test]
fn summary_counts_are_those_of_the_records() {
    for (program, world, mode) in [
        (
            "programs/bar_grab.tr",
            "programs/worlds/obstacle.ron",
            "crisp",
        ),
        ("programs/bar_grab.tr", "", "fuzzy"),
        ("programs/fetch.tr", "", "fuzzy"),
    ] {
        let out = trc(&run_args(program, world, mode), "");
        let (records, summary) = jsonl(&out.stdout);
        let blocked = records
            .iter()
            .filter(|r| r.get("blocked").is_some())
            .count();
        assert_eq!(summary["blocked_ticks"], blocked as u64, "{program} {mode}");
        assert_eq!(summary["faults"], 0);
        // An instance is the id up to its last `.`: `fetch.4/approach`.
        let rule_ticks = summary["rule_ticks"].as_object().unwrap();
        let mut counted: std::collections::BTreeMap<String, u64> =
            rule_ticks.keys().map(|k| (k.clone(), 0)).collect();
        for r in &records {
            let mut best: Vec<(&str, &str, f64)> = Vec::new();
            for (id, a) in r["active"].as_object().unwrap() {
                let a = a.as_f64().unwrap();
                let instance = &id[..id.rfind('.').unwrap()];
                match best.iter_mut().find(|b| b.0 == instance) {
                    Some(b) if a > b.2 => *b = (instance, id, a),
                    Some(_) => {}
                    None => best.push((instance, id, a)),
                }
            }
            for (_, id, _) in best {
                *counted.get_mut(id).unwrap() += 1;
            }
        }
        let expected: std::collections::BTreeMap<String, u64> = rule_ticks
            .iter()
            .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
            .collect();
        assert_eq!(counted, expected, "{program} {mode}");
        // Percepts: the netlist's inputs by key, in order, each read once.
        let netlist = trc(&["compile", "-q", program, "--format", "json"], "");
        let netlist: serde_json::Value = serde_json::from_str(&netlist.stdout).unwrap();
        let inputs: Vec<&str> = netlist["inputs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["key"].as_str().unwrap())
            .collect();
        for r in &records {
            let keys: Vec<&str> = r["percepts"]
                .as_object()
                .unwrap()
                .keys()
                .map(String::as_str)
                .collect();
            assert_eq!(keys, inputs);
        }
    }
}

/// An activation below the floor (1e-9) is not active: not listed in jsonl,
/// not shown (as `0.000` or at all) in the table, and leads nothing; the
/// CSV's column for the rule still holds the value computed.
#[test]
fn activations_below_the_floor_are_not_active() {
    let args = |format: &'static str| -> Vec<&'static str> {
        vec![
            "run",
            "tests/run/tiny.tr",
            "--mode",
            "fuzzy",
            "--ticks",
            "1",
            "--format",
            format,
        ]
    };
    let out = trc(&args("jsonl"), "");
    let (records, summary) = jsonl(&out.stdout);
    let active: Vec<&String> = records[0]["active"].as_object().unwrap().keys().collect();
    assert_eq!(active, ["tiny.3"]);
    assert_eq!(summary["rule_ticks"]["tiny.2"], 0);
    let table = trc(&args("table"), "");
    let row = table.stdout.lines().nth(1).unwrap();
    assert!(
        row.ends_with("  tiny.3=1.000") || row.ends_with("  tiny.3"),
        "{row}"
    );
    assert!(!row.contains("tiny.2"), "{row}");
    let csv = trc(&args("csv"), "");
    let mut reader = csv::Reader::from_reader(csv.stdout.as_bytes());
    let header = reader.headers().unwrap().clone();
    let row = reader.records().next().unwrap().unwrap();
    let column = header.iter().position(|h| h == "active.tiny.2").unwrap();
    let a: f64 = row[column].parse().unwrap();
    assert!(a > 0.0 && a < 1e-9, "{a}");
}

/// CSV: one column per percept, then one per rule in rule order, each row as
/// long as the header; the values are those of the jsonl trace.
#[test]
fn csv_has_a_column_per_percept_and_per_rule() {
    let csv = trc(
        &[
            "run",
            "programs/fetch.tr",
            "--format",
            "csv",
            "--ticks",
            "50",
        ],
        "",
    );
    let out = trc(
        &[
            "run",
            "programs/fetch.tr",
            "--format",
            "jsonl",
            "--ticks",
            "50",
        ],
        "",
    );
    let (records, summary) = jsonl(&out.stdout);
    let mut reader = csv::Reader::from_reader(csv.stdout.as_bytes());
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let rules: Vec<String> = summary["rule_ticks"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| format!("active.{k}"))
        .collect();
    let first_rule = header
        .iter()
        .position(|h| h.starts_with("active."))
        .unwrap();
    assert_eq!(header[first_rule..first_rule + rules.len()], rules[..]);
    assert!(header.contains(&"percepts.facing_midline_zone(a)".to_string()));
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), records.len());
    for (row, record) in rows.iter().zip(&records) {
        assert_eq!(row.len(), header.len());
        for (key, v) in record["percepts"].as_object().unwrap() {
            let column = header
                .iter()
                .position(|h| *h == format!("percepts.{key}"))
                .unwrap();
            assert_eq!(row[column].parse::<f64>().unwrap(), v.as_f64().unwrap());
        }
        for (id, a) in record["active"].as_object().unwrap() {
            let column = header
                .iter()
                .position(|h| *h == format!("active.{id}"))
                .unwrap();
            assert_eq!(row[column].parse::<f64>().unwrap(), a.as_f64().unwrap());
        }
    }
}

/// The lines `trc run` adds on stderr after a run that missed the goal.
fn notes(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.starts_with("note: ")).collect()
}

/// Pushing against an obstacle: the rule that led at the end, for how
/// long, and what the bot was blocked by, as many times as the trace says.
#[test]
fn a_missed_goal_says_what_blocked_the_bot() {
    let args = run_args(
        "programs/bar_grab.tr",
        "programs/worlds/boxed_in.ron",
        "crisp",
    );
    let out = trc(&args, "");
    assert_eq!(out.code, 3);
    let (records, summary) = jsonl(&out.stdout);
    let blocked = summary["blocked_ticks"].as_u64().unwrap();
    assert!(blocked > 4000, "{blocked}");
    // The rule leading at the end, and since when, from the records.
    let last = records.last().unwrap()["active"]
        .as_object()
        .unwrap()
        .clone();
    let lead = last.keys().next().unwrap().clone();
    let since = records.len()
        - records
            .iter()
            .rev()
            .take_while(|r| r["active"].as_object().unwrap().contains_key(&lead))
            .count();
    assert_eq!(
        notes(&out.stderr),
        [
            format!(
                "note: rule `{lead}` (facing_midline_zone -> move) led the last {} ticks \
                 (from tick {since})",
                records.len() - since
            ),
            format!(
                "note: blocked on {blocked} of 5000 ticks: {blocked} against obstacle 2 at (9, 10)"
            ),
        ]
    );
    // The same in every format, and nothing when the goal is reached.
    let none = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--world",
            "programs/worlds/boxed_in.ron",
            "--format",
            "none",
        ],
        "",
    );
    assert_eq!(notes(&none.stderr), notes(&out.stderr));
    // Piped stderr: the notes only, no progress bar.
    assert_eq!(none.stderr.lines().count(), 2, "{}", none.stderr);
    let quiet = trc(
        &[
            "run",
            "-q",
            "programs/bar_grab.tr",
            "--world",
            "programs/worlds/boxed_in.ron",
            "--format",
            "none",
        ],
        "",
    );
    assert_eq!(quiet.stderr, "");
    let goal = trc(&["run", "programs/bar_grab.tr", "--format", "none"], "");
    assert_eq!((goal.code, goal.stderr.as_str()), (0, ""));
}

/// A sub-sequence whose goal holds too early: its `nil` rule leads and
/// every command is 0 — a stall, from the tick the nil rule took over.
#[test]
fn a_missed_goal_says_when_the_bot_stalled() {
    let out = trc(&run_args("tests/run/stall.tr", "", "crisp"), "");
    assert_eq!(out.code, 3);
    let (records, _) = jsonl(&out.stdout);
    let still = |r: &serde_json::Value| {
        r["commands"]
            .as_object()
            .unwrap()
            .values()
            .all(|c| c.as_f64().unwrap() == 0.0)
    };
    let start = records.iter().position(still).unwrap();
    assert!(records[start..].iter().all(still));
    let len = records.len() - start;
    assert_eq!(
        notes(&out.stderr),
        [
            format!(
                "note: rule `stall.2/aim.1` (facing_midline_zone -> nil) led the last {len} ticks \
                 (from tick {start})"
            ),
            format!(
                "note: stalled: every command below 0.001 for {len} ticks (ticks {start}–4999), \
                 led by `stall.2/aim.1` (1.000)"
            ),
        ]
    );
}

/// Two rules cancelling (fuzzy: one turns each way at 0.5) is a stall
/// with both named; the same program in crisp mode flips between them
/// every tick, an oscillation.
#[test]
fn a_missed_goal_says_when_rules_cancel_or_oscillate() {
    let fuzzy = trc(&run_args("tests/run/dither.tr", "", "fuzzy"), "");
    assert_eq!(fuzzy.code, 3);
    let stall = notes(&fuzzy.stderr)
        .into_iter()
        .find(|l| l.starts_with("note: stalled:"))
        .unwrap_or_else(|| panic!("{}", fuzzy.stderr));
    assert!(
        stall.contains("led by `dither.3` (0.500) and `dither.2` (0.500)"),
        "{stall}"
    );
    let crisp = trc(&run_args("tests/run/dither.tr", "", "crisp"), "");
    let (records, _) = jsonl(&crisp.stdout);
    let lead: Vec<String> = records
        .iter()
        .map(|r| {
            r["active"]
                .as_object()
                .unwrap()
                .keys()
                .next()
                .unwrap()
                .clone()
        })
        .collect();
    let switches = lead.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(switches > 1000, "{switches}");
    // The oscillation lasts to the end, so it is the first note, in place
    // of "rule `dither.2` led the last 1 tick", which says nothing.
    let crisp_notes = notes(&crisp.stderr);
    assert!(
        !crisp_notes.iter().any(|l| l.contains("led the last")),
        "{}",
        crisp.stderr
    );
    let oscillation = crisp_notes
        .first()
        .filter(|l| l.starts_with("note: oscillated"))
        .unwrap_or_else(|| panic!("{}", crisp.stderr));
    assert!(
        oscillation.starts_with(&format!(
            "note: oscillated between `dither.3` and `dither.2`: {switches} switches in ticks 0–"
        )),
        "{oscillation}"
    );
}
