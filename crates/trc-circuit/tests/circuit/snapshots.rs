//! Snapshots of the DOT output (both forms) and the stats of every example
//! program in `programs/` and every circuit fixture in `tests/circuits/`.
//!
//! A changed snapshot is a changed diagram: review it (`cargo insta review`)
//! as you would review the picture.

use std::path::Path;

use trc_circuit::{Form, dot, stats};

fn check(dir: &str, path: &Path) {
    let text = std::fs::read_to_string(path).expect("readable program");
    let netlist = trc_lower::compile(&text, None)
        .unwrap_or_else(|d| panic!("{} does not compile: {d:?}", path.display()));
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("file stem");
    insta::with_settings!({ snapshot_suffix => format!("{dir}_{stem}"), prepend_module_to_snapshot => false }, {
        insta::assert_snapshot!("eisa", dot(&netlist, Form::Eisa));
        insta::assert_snapshot!("naive", dot(&netlist, Form::Naive));
        insta::assert_snapshot!("stats", stats(&netlist).to_table());
    });
}

#[test]
fn example_programs() {
    insta::glob!("../../../../programs", "*.tr", |path| check(
        "programs", path
    ));
}

#[test]
fn circuit_fixtures() {
    insta::glob!("../../../../tests/circuits", "*.tr", |path| check(
        "circuits", path
    ));
}

#[test]
fn output_is_deterministic() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/circuits/hierarchy.tr"),
    )
    .expect("fixture");
    for form in [Form::Eisa, Form::Naive] {
        let a = dot(&trc_lower::compile(&text, None).expect("compiles"), form);
        let b = dot(&trc_lower::compile(&text, None).expect("compiles"), form);
        assert_eq!(a, b);
    }
}
