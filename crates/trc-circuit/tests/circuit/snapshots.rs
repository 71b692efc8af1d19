//! Snapshots of the DOT output (both forms) and the stats of every example
//! program in `programs/` and every circuit fixture in `tests/circuits/`.
//!
//! A changed snapshot is a changed diagram: review it (`cargo insta review`)
//! as you would review the picture.

use std::path::Path;

use trc_circuit::{Form, dot, stats};

/// A `.tr` program compiled, or a netlist file (`.ron`) read.
pub fn load(path: &Path) -> trc_ir::Netlist {
    let text = std::fs::read_to_string(path).expect("readable program");
    if path.extension().is_some_and(|e| e == "ron") {
        return trc_ir::Netlist::from_text(&text)
            .unwrap_or_else(|e| panic!("{} is not a netlist: {e:?}", path.display()));
    }
    trc_lower::compile(&text, None)
        .unwrap_or_else(|d| panic!("{} does not compile: {d:?}", path.display()))
}

fn check(dir: &str, path: &Path) {
    let netlist = load(path);
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("file stem");
    for form in [Form::Eisa, Form::Naive] {
        let text = dot(&netlist, form);
        let missing = undeclared(&text);
        assert!(
            missing.is_empty(),
            "{}: edges reach nodes the diagram never declares, which Graphviz draws as bare \
             ellipses named after the id: {missing:?}",
            path.display()
        );
    }
    insta::with_settings!({ snapshot_suffix => format!("{dir}_{stem}"), prepend_module_to_snapshot => false }, {
        insta::assert_snapshot!("eisa", dot(&netlist, Form::Eisa));
        insta::assert_snapshot!("naive", dot(&netlist, Form::Naive));
        insta::assert_snapshot!("stats", stats(&netlist).to_table());
    });
}

/// The ends of `a -> b` edges (ports such as `b4:a` taken off) that no
/// `id [...]` line declares.
fn undeclared(text: &str) -> Vec<String> {
    let mut declared = std::collections::HashSet::new();
    let mut ends = Vec::new();
    for line in text.lines().map(str::trim) {
        if let Some((from, rest)) = line.split_once(" -> ") {
            let to = rest.split([' ', ';']).next().unwrap_or("");
            for end in [from, to] {
                ends.push(end.split(':').next().unwrap_or(end).to_string());
            }
        } else if let Some((id, _)) = line.split_once(" [")
            && !id.contains(' ')
        {
            declared.insert(id.to_string());
        }
    }
    ends.retain(|e| !declared.contains(e));
    ends.sort();
    ends.dedup();
    ends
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

/// Netlists written by hand (`tests/circuits/*.ron`): numeric gates, until
/// the `.tr` syntax for expressions can say them.
#[test]
fn circuit_netlists() {
    insta::glob!("../../../../tests/circuits", "*.ron", |path| check(
        "netlists", path
    ));
}

/// Each maximal numeric sub-expression is one hexagon labelled with what it
/// computes, fed by the percepts it reads; the operations inside it are not
/// drawn one by one, and a computed action value is `channel × expr`.
#[test]
fn numeric_expressions_are_one_node_each() {
    let netlist =
        load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/circuits/arithmetic.ron"));
    let text = dot(&netlist, Form::Eisa);
    let hexagons: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("shape=hexagon"))
        .collect();
    assert_eq!(hexagons.len(), 4, "{text}");
    for label in [
        "abs(bar_bearing)",
        "bar_distance * 2 - 1",
        "clamp(bar_distance * 0.5, -1, 1)",
        "clamp(bar_bearing * 2, -1, 1)",
    ] {
        let quoted = format!("label=\"{label}\", shape=hexagon");
        assert!(
            hexagons.iter().any(|l| l.contains(&quoted)),
            "{label}: {text}"
        );
    }
    // Edges from the percepts each expression reads, into the comparison.
    assert!(text.contains("  p0 -> n5;\n"), "{text}");
    assert!(text.contains("  p1 -> n17;\n"), "{text}");
    assert!(
        text.contains("  n5 -> g7;\n  p2 -> g7;\n") || text.contains("  p2 -> g7;\n  n5 -> g7;\n"),
        "{text}"
    );
    assert!(text.contains("  n17 -> g18;\n"), "{text}");
    assert!(text.contains("  now -> g29;\n"), "{text}");
    assert!(
        text.contains("label=\"move × clamp(bar_distance * 0.5, -1, 1)\""),
        "{text}"
    );
    assert!(text.contains("  n26 -> a1 [style=dotted];\n"), "{text}");
    // No operation is drawn as a gate of its own.
    assert!(!text.contains("label=\"bar_distance * 2\""), "{text}");
    let s = stats(&netlist);
    assert_eq!((s.numeric_gates, s.condition_gates), (9, 5));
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
