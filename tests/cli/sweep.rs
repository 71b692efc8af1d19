//! `trc sweep`: the same seed gives the same table and rows whatever
//! `--jobs`; the CSV has one row per run; bad input is exit 1 or 2.

use crate::util::{temp_dir, trc};

#[test]
fn same_seed_same_results_with_one_job_or_two() {
    let dir = temp_dir("sweep_jobs");
    let mut outputs = Vec::new();
    for jobs in ["1", "2"] {
        let csv = dir.join(format!("jobs{jobs}.csv"));
        let out = trc(
            &[
                "sweep",
                "programs/bar_grab.tr",
                "--starts",
                "8",
                "--seed",
                "3",
                "--jobs",
                jobs,
                "--csv",
                csv.to_str().unwrap(),
            ],
            "",
        );
        assert_eq!(out.code, 0, "{}", out.stderr);
        // Not a terminal: no progress bar on stderr.
        assert_eq!(out.stderr, "");
        outputs.push((out.stdout, std::fs::read_to_string(&csv).unwrap()));
    }
    assert_eq!(outputs[0], outputs[1]);
    let (table, csv) = &outputs[0];
    assert!(
        table.contains("\ncrisp ") && table.contains("\nfuzzy "),
        "{table}"
    );
    let mut rows = csv::Reader::from_reader(csv.as_bytes());
    let header: Vec<String> = rows.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "mode",
            "start",
            "x",
            "y",
            "heading",
            "end",
            "ticks",
            "blocked_ticks",
            "max_step"
        ]
    );
    let records: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 16);
    // Both modes run from the same starts.
    for i in 0..8 {
        assert_eq!(records[i][0], *"crisp");
        assert_eq!(records[i + 8][0], *"fuzzy");
        let start = |r: &csv::StringRecord| {
            r.iter()
                .skip(1)
                .take(4)
                .map(String::from)
                .collect::<Vec<_>>()
        };
        assert_eq!(start(&records[i]), start(&records[i + 8]));
    }
    // Another seed, other starts.
    let other = trc(
        &[
            "sweep",
            "programs/bar_grab.tr",
            "--starts",
            "8",
            "--seed",
            "4",
        ],
        "",
    );
    assert_ne!(other.stdout, *table);
}

#[test]
fn one_mode_and_bad_input() {
    let out = trc(
        &[
            "sweep",
            "programs/bar_grab.tr",
            "--starts",
            "3",
            "--mode",
            "fuzzy",
        ],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(
        out.stdout.contains("\nfuzzy ") && !out.stdout.contains("\ncrisp "),
        "{}",
        out.stdout
    );
    let out = trc(&["sweep", "programs/bar_grab.tr", "--starts", "0"], "");
    assert_eq!(out.code, 2, "{}", out.stderr);
    let out = trc(
        &[
            "sweep",
            "programs/bar_grab.tr",
            "--starts",
            "2",
            "--jobs",
            "0",
        ],
        "",
    );
    assert_eq!(out.code, 2, "{}", out.stderr);
    let out = trc(&["sweep", "tests/no_such.tr", "--starts", "2"], "");
    assert_eq!(out.code, 1, "{}", out.stderr);
    // A binding error is located in the source, as for `trc run`.
    let dir = temp_dir("sweep_bad");
    let program = dir.join("typo.tr");
    std::fs::write(
        &program,
        "seq s {\n  is_grabing -> nil;\n  true -> rotate;\n}\n",
    )
    .unwrap();
    let out = trc(&["sweep", program.to_str().unwrap(), "--starts", "2"], "");
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(out.stderr.contains("typo.tr:2:3"), "{}", out.stderr);
    // ... and names the world whose percepts the suggestion comes from.
    let out = trc(
        &[
            "sweep",
            program.to_str().unwrap(),
            "--starts",
            "2",
            "--world",
            "programs/worlds/obstacle.ron",
        ],
        "",
    );
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(
        out.stderr
            .contains("the world `programs/worlds/obstacle.ron` has no percept `is_grabing`")
            && out.stderr.contains("did you mean `is_grabbing`?"),
        "{}",
        out.stderr
    );
}
