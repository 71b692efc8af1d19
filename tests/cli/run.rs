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

#[test]
fn plain_bar_grab_is_blocked_by_the_obstacle_and_guarded_is_not() {
    let world = "programs/worlds/obstacle.ron";
    let plain = trc(&run_args("programs/bar_grab.tr", world, "crisp"), "");
    assert_eq!(plain.code, 3);
    assert!(plain.stdout.contains("\"blocked\":true"));
    assert!(
        plain
            .stdout
            .ends_with("{\"end\":\"ticks\",\"ticks\":5000,\"time\":500.0}\n")
    );
    let guarded = trc(
        &run_args("programs/guarded_bar_grab.tr", world, "crisp"),
        "",
    );
    assert_eq!(guarded.code, 0);
    assert!(!guarded.stdout.contains("\"blocked\""));
    assert!(guarded.stdout.contains("grab_bar.5/guarded_move.2"));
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
        r#"{"tick":0,"time":0.0,"bot":{"x":2.0,"y":3.0,"heading":0.0,"holding":null},"active":{"grab_bar.6":1.0},"commands":{"move":0.0,"rotate":1.0,"grab":0.0}}"#
    );
    assert_eq!(
        out.stdout.lines().last().unwrap(),
        r#"{"end":"goal","ticks":361,"time":36.1}"#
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
    assert_eq!(csv.stderr, "no goal after 3 ticks (0.3 s)\n");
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
    assert_eq!(out.stdout, "{\"end\":\"ticks\",\"ticks\":0,\"time\":0.0}\n");
}

#[test]
fn unknown_percept_names_the_nearest() {
    let dir = temp_dir("run-percept");
    let path = dir.join("p.tr");
    std::fs::write(&path, "seq s { is_grabing -> nil; true -> rotate; }\n").unwrap();
    let out = trc(&["run", path.to_str().unwrap()], "");
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("`is_grabing`"), "{}", out.stderr);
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
