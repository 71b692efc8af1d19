//! The binary's streams, files and flags under stress (issue 11): `-o` onto
//! symlinks, FIFOs and devices; closed and full standard streams; thousands
//! of warnings on one long line; out-of-range flag values.

use crate::util::trc;

/// Every flag with a range refuses a value outside it as bad usage: exit 2,
/// with clap's message naming the flag, before any input is read.
#[test]
fn out_of_range_flags_are_usage_errors() {
    let p = "programs/bar_grab.tr";
    let cases: &[&[&str]] = &[
        &["eval", p, "--cut", "0"],
        &["eval", p, "--cut", "2"],
        &["eval", p, "--cut=-0.5"],
        &["eval", p, "--cut", "NaN"],
        &["run", p, "--cut", "0"],
        &["run", p, "--cut", "1.5"],
        &["run", p, "--ticks=-1"],
        &["check", p, "--cut", "0"],
        &["check", p, "--cut", "2"],
        &["bench", p, "--cut", "0"],
        &["bench", p, "--ticks", "0"],
    ];
    for args in cases {
        let out = trc(args, "");
        assert_eq!(out.code, 2, "trc {}: {}", args.join(" "), out.stderr);
        let flag = args[2].split('=').next().unwrap_or_default();
        assert!(
            out.stderr.contains(flag) && out.stderr.contains("error:"),
            "trc {}: {}",
            args.join(" "),
            out.stderr
        );
        assert!(
            out.stdout.is_empty(),
            "trc {}: {}",
            args.join(" "),
            out.stdout
        );
    }
}
