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
        let file = format!("programs/{}", path.file_name().unwrap().to_string_lossy());
        let out = trc(
            &[
                "check",
                &file,
                "--world",
                "programs/botworld.ron",
                "--deny-warnings",
            ],
            "",
        );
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
