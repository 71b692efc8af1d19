//! `trc plot` and `trc run --plot`: the picture of a run, its errors.

use crate::util::{temp_dir, trc};

fn svg_doc_check(svg: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    // One row label per rule of bar_grab.
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter(|n| n.text().is_some_and(|t| t.trim().starts_with("grab_bar.")))
        .count()
}

#[test]
fn plot_of_a_trace_equals_run_plot() {
    let dir = temp_dir("plot_same");
    let jsonl = dir.join("run.jsonl");
    let run = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--mode",
            "fuzzy",
            "--format",
            "jsonl",
        ],
        "",
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    std::fs::write(&jsonl, &run.stdout).unwrap();

    let from_trace = dir.join("from_trace.svg");
    let out = trc(
        &[
            "plot",
            jsonl.to_str().unwrap(),
            "-o",
            from_trace.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(
        (out.code, out.stdout.as_str(), out.stderr.as_str()),
        (0, "", "")
    );

    let from_run = dir.join("from_run.svg");
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--mode",
            "fuzzy",
            "--format",
            "none",
            "--plot",
            from_run.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.stdout, "goal after 353 ticks (35.3 s)\n");
    let a = std::fs::read_to_string(&from_trace).unwrap();
    let b = std::fs::read_to_string(&from_run).unwrap();
    assert_eq!(svg_doc_check(&a), 6);
    assert!(
        a == b,
        "`trc plot` of the trace and `trc run --plot` differ"
    );
}

#[test]
fn png_when_asked() {
    let dir = temp_dir("plot_png");
    let out_png = dir.join("run.png");
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--format",
            "none",
            "--plot",
            out_png.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let bytes = std::fs::read(&out_png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
}

#[test]
fn a_failed_run_is_plotted_too() {
    let dir = temp_dir("plot_fail");
    let svg = dir.join("blocked.svg");
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--world",
            "programs/worlds/obstacle.ron",
            "--ticks",
            "300",
            "--format",
            "none",
            "--plot",
            svg.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 3, "{}", out.stderr);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("no goal after 300 ticks"),
        "the caption says how the run ended"
    );
}

#[test]
fn bad_trace_lines_are_located() {
    let dir = temp_dir("plot_bad");
    let out_svg = dir.join("out.svg");
    let cases = [
        (
            "{\"tick\":0,\"time\":0.0,\"bot\":{\"x\":1,\"y\":1,\"heading\":0}}\n{\"tick\":1,\"time\":oops}\n",
            ":2:18",
            "not a JSON record: expected value\n",
        ),
        ("{\"tick\":0,\"time\":0.0}\n", ":1:1", "no `bot` object"),
        ("\n", ":", "no tick record"),
    ];
    for (i, (text, at, message)) in cases.iter().enumerate() {
        let trace = dir.join(format!("bad{i}.jsonl"));
        std::fs::write(&trace, text).unwrap();
        let out = trc(
            &[
                "plot",
                trace.to_str().unwrap(),
                "-o",
                out_svg.to_str().unwrap(),
            ],
            "",
        );
        assert_eq!(out.code, 1, "{}", out.stderr);
        let name = format!("bad{i}.jsonl{at}");
        assert!(out.stderr.contains(&name), "{name}: {}", out.stderr);
        assert!(out.stderr.contains(message), "{}", out.stderr);
        assert!(!out_svg.exists(), "nothing is written on an error");
    }
}

#[test]
fn an_unwritable_output_is_exit_1_and_leaves_the_old_file() {
    let dir = temp_dir("plot_unwritable");
    let jsonl = dir.join("run.jsonl");
    let run = trc(&["run", "programs/bar_grab.tr", "--format", "jsonl"], "");
    std::fs::write(&jsonl, &run.stdout).unwrap();
    let missing = dir.join("no/such/dir/out.svg");
    let out = trc(
        &[
            "plot",
            jsonl.to_str().unwrap(),
            "-o",
            missing.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 1);
    assert!(
        out.stderr.contains("cannot write")
            && out.stderr.contains("there is no directory")
            && !out.stderr.contains(".trc.tmp"),
        "{}",
        out.stderr
    );
    // `trc run --plot` says so before the run, not after it.
    let out = trc(
        &[
            "run",
            "programs/bar_grab.tr",
            "--plot",
            missing.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 1);
    assert!(
        out.stderr.contains("there is no directory"),
        "{}",
        out.stderr
    );
    assert_eq!(out.stdout, "", "the run went ahead");
    // A name that is neither SVG nor PNG is refused, and nothing written.
    for (cmd, name) in [("plot", "out.pdf"), ("run", "out.jpg")] {
        let path = dir.join(name);
        let args: Vec<&str> = match cmd {
            "plot" => vec![
                "plot",
                jsonl.to_str().unwrap(),
                "-o",
                path.to_str().unwrap(),
            ],
            _ => vec![
                "run",
                "programs/bar_grab.tr",
                "--plot",
                path.to_str().unwrap(),
            ],
        };
        let out = trc(&args, "");
        assert_eq!(out.code, 1, "{}", out.stderr);
        assert!(
            out.stderr.contains("a picture is SVG or PNG"),
            "{}",
            out.stderr
        );
        assert!(!path.exists(), "{name} was written");
    }
    // A directory as output.
    let out = trc(
        &["plot", jsonl.to_str().unwrap(), "-o", dir.to_str().unwrap()],
        "",
    );
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("directory"), "{}", out.stderr);
    // A world that does not load is located.
    let world = dir.join("w.ron");
    std::fs::write(&world, "(size: (1.0,").unwrap();
    let out_svg = dir.join("out.svg");
    std::fs::write(&out_svg, "old").unwrap();
    let out = trc(
        &[
            "plot",
            jsonl.to_str().unwrap(),
            "-o",
            out_svg.to_str().unwrap(),
            "--world",
            world.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("w.ron:1:"), "{}", out.stderr);
    assert_eq!(std::fs::read_to_string(&out_svg).unwrap(), "old");
}
