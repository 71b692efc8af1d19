//! `trc bench`: the `--json` record's fields for every engine (not timings).

use serde_json::Value;

use crate::util::trc;

fn bench_json(args: &[&str]) -> serde_json::Map<String, Value> {
    let mut all = vec!["bench", "programs/bar_grab.tr", "--ticks", "200", "--json"];
    all.extend_from_slice(args);
    let out = trc(&all, "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert_eq!(out.stdout.lines().count(), 1, "one line: {}", out.stdout);
    match serde_json::from_str(out.stdout.trim()) {
        Ok(Value::Object(map)) => map,
        other => panic!("not a JSON object: {other:?}\n{}", out.stdout),
    }
}

#[test]
fn json_fields_for_every_engine_and_mode() {
    for engine in ["netlist", "interp", "naive"] {
        for mode in ["crisp", "fuzzy"] {
            let map = bench_json(&["--engine", engine, "--mode", mode]);
            let keys: Vec<&str> = map.keys().map(String::as_str).collect();
            assert_eq!(
                keys,
                [
                    "engine",
                    "mode",
                    "gates",
                    "ticks",
                    "ns_per_tick",
                    "gate_evals_per_sec"
                ],
                "{engine} {mode}"
            );
            assert_eq!(map["engine"], engine);
            assert_eq!(map["mode"], mode);
            // bar_grab.tr: 15 gates (netlist gate count, whatever the engine).
            assert_eq!(map["gates"], 15);
            assert_eq!(map["ticks"], 200);
            let ns = map["ns_per_tick"]
                .as_f64()
                .expect("ns_per_tick is a number");
            let evals = map["gate_evals_per_sec"].as_f64().expect("a number");
            assert!(ns > 0.0 && evals > 0.0, "{map:?}");
            // gate_evals_per_sec = gates × N / time = gates / ns_per_tick × 1e9.
            let want = 15.0 / ns * 1e9;
            assert!((evals - want).abs() <= want * 1e-6, "{evals} vs {want}");
        }
    }
}

#[test]
fn default_engine_is_the_netlist_and_tnorm_is_accepted() {
    let map = bench_json(&["--mode", "fuzzy", "--tnorm", "lukasiewicz"]);
    assert_eq!(map["engine"], "netlist");
    assert_eq!(map["mode"], "fuzzy");
}

#[test]
fn readable_line_without_json() {
    let out = trc(&["bench", "programs/bar_grab.tr", "--ticks", "100"], "");
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert!(
        out.stdout.contains("netlist crisp, 15 gates, 100 ticks"),
        "{}",
        out.stdout
    );
    assert!(out.stdout.contains("ns/tick"), "{}", out.stdout);
    // Where Cranelift is built in, a small program runs as machine code;
    // without it, on the interpreted chain engine.
    let expected = if cfg!(feature = "jit") {
        "(jit engine)"
    } else {
        "(chain engine)"
    };
    assert!(out.stdout.contains(expected), "{}", out.stdout);
    let out = trc(
        &[
            "bench",
            "programs/bar_grab.tr",
            "--ticks",
            "100",
            "--mode",
            "fuzzy",
        ],
        "",
    );
    assert!(out.stdout.contains(expected), "{}", out.stdout);
}

#[test]
fn interp_needs_the_source_not_a_netlist() {
    let dir = crate::util::temp_dir("bench-netlist");
    let path = dir.join("bar_grab.ron");
    let path = path.to_str().expect("utf-8 path");
    let out = trc(&["compile", "programs/bar_grab.tr", "-o", path], "");
    assert_eq!(out.code, 0, "{}", out.stderr);
    let ok = trc(&["bench", path, "--ticks", "10", "--json"], "");
    assert_eq!(ok.code, 0, "{}", ok.stderr);
    let bad = trc(&["bench", path, "--engine", "interp", "--ticks", "10"], "");
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("needs the `.tr` source"),
        "{}",
        bad.stderr
    );
}

#[test]
fn zero_ticks_and_bad_engine_are_usage_errors() {
    let out = trc(&["bench", "programs/bar_grab.tr", "--ticks", "0"], "");
    assert_eq!(out.code, 2, "{}", out.stderr);
    let out = trc(&["bench", "programs/bar_grab.tr", "--engine", "jit"], "");
    assert_eq!(out.code, 2, "{}", out.stderr);
}

/// `--dt` spaces the ticks in time, so that a program with `min_time`
/// (CONTRACT-2 §5) is timed with its timers running out and restarting,
/// on every engine that carries the state; a `dt` that is not a positive
/// number of seconds is bad usage, as for `trc eval`.
#[test]
fn dt_spaces_the_ticks_for_timers() {
    for engine in ["netlist", "interp", "naive"] {
        let out = trc(
            &[
                "bench",
                "programs/bar_grab_min_time.tr",
                "--ticks",
                "200",
                "--dt",
                "0.05",
                "--engine",
                engine,
                "--json",
            ],
            "",
        );
        assert_eq!(out.code, 0, "{engine}: {}", out.stderr);
        assert!(out.stdout.contains("\"ns_per_tick\""), "{}", out.stdout);
    }
    for dt in ["0", "-1", "nan", "inf"] {
        let out = trc(
            &["bench", "programs/bar_grab.tr", &format!("--dt={dt}")],
            "",
        );
        assert_eq!(out.code, 2, "--dt {dt}: {}", out.stderr);
        assert!(
            out.stderr.contains("not a positive number of seconds"),
            "{}",
            out.stderr
        );
    }
}
