//! The circuit sizes grow as the paper says: naive wires as n(n+1)/2 in the
//! rules of a sequence, EISA wires linearly.

use trc_circuit::{Form, FormStats, chain_program, dot, stats};

fn sizes(n: usize) -> (FormStats, FormStats) {
    let netlist = trc_lower::compile(&chain_program(n), None).expect("generated program compiles");
    let s = stats(&netlist);
    assert_eq!(s.rules, n);
    assert_eq!(s.condition_gates, 0, "each rule reads one percept");
    (s.eisa, s.naive)
}

#[test]
fn exact_formulas_for_generated_chains() {
    for n in [1, 2, 6, 10, 20, 40, 80] {
        let (eisa, naive) = sizes(n);
        let actions = n - 1; // every rule but the goal does `move`
        assert_eq!(eisa.gates, 3 * n, "n = {n}");
        assert_eq!(eisa.wires, 5 * n + actions, "n = {n}");
        assert_eq!(naive.gates, 2 * n - 1, "n = {n}");
        assert_eq!(
            naive.wires,
            n * (n + 1) / 2 + 2 * n - 1 + actions,
            "n = {n}"
        );
    }
}

#[test]
fn naive_wires_have_constant_second_differences_eisa_constant_first() {
    // Equally spaced n so that differences are comparable.
    let ns = [10, 20, 30, 40, 50, 60, 70, 80];
    let eisa: Vec<i64> = ns.iter().map(|&n| sizes(n).0.wires as i64).collect();
    let naive: Vec<i64> = ns.iter().map(|&n| sizes(n).1.wires as i64).collect();
    let diff = |v: &[i64]| v.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>();
    let e1 = diff(&eisa);
    assert!(
        e1.iter().all(|&d| d == e1[0]),
        "EISA first differences {e1:?}"
    );
    let n2 = diff(&diff(&naive));
    assert!(
        n2.iter().all(|&d| d == n2[0] && d > 0),
        "naive second differences {n2:?}"
    );
    // Step 10: the n(n+1)/2 term's second difference is 10 * 10.
    assert_eq!(n2[0], 100);
}

#[test]
fn ten_thousand_rules_render_to_dot() {
    let netlist = trc_lower::compile(&chain_program(10_000), None).expect("compiles");
    let text = dot(&netlist, Form::Eisa);
    assert!(text.starts_with("digraph"));
    assert!(text.contains("b9999 [shape=record"));
    assert!(text.contains("b9998:q:s -> b9999:e:n"));
    // The naive form of 10 000 rules has 50 million wires; a smaller chain
    // checks that it scales too.
    let netlist = trc_lower::compile(&chain_program(1_000), None).expect("compiles");
    let naive = dot(&netlist, Form::Naive);
    assert!(naive.contains("not998 -> and999;"));
}
