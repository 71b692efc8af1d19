//! Every engine computes what the reference [`Evaluator`] computes.
//!
//! Over the same random programs and frames as `eisa_matches_naive` (crisp,
//! crisp with a lower cut, and fuzzy with all three T-norms, every blend):
//! the fast evaluator with each strategy gives every rule's activation, every
//! command and the goal equal to the reference's to the bit; the
//! tree-walking interpreter and the naive figure-2b circuit within 1e-9.

mod common;

use common::{Gen, frame};
use proptest::prelude::*;
use trc_netlist::interp::{Interpreter, NaiveCircuit, Tree};
use trc_netlist::ir::Node;
use trc_netlist::{Blend, EvalOptions, Evaluator, FastEvaluator, Mode, Strategy, TNorm, resolve};

const TOLERANCE: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOLERANCE
}

fn check(seed: u64, mode: Mode, tnorm: TNorm) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let text = g.program();
    let file =
        trc_syntax::parse(&text).map_err(|d| TestCaseError::fail(format!("{d:?}\n{text}")))?;
    let program =
        resolve::resolve(&file, None).map_err(|d| TestCaseError::fail(format!("{d:?}\n{text}")))?;
    let netlist = trc_netlist::lower::lower(&program, &text)
        .map_err(|d| TestCaseError::fail(format!("{d:?}\n{text}")))?;
    let tree =
        Tree::new(&program, &netlist).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    let blend = [Blend::Sum, Blend::Average, Blend::Max][g.rng.below(3)];
    let cut = if mode == Mode::Crisp && g.rng.chance(30) {
        0.5
    } else {
        1.0
    };
    let options = EvalOptions {
        mode,
        tnorm,
        blend,
        cut,
    };
    let mut reference = Evaluator::new(&netlist, options);
    let mut auto = FastEvaluator::new(&netlist, options);
    let mut full = FastEvaluator::with_strategy(&netlist, options, Strategy::Full);
    let mut lazy = FastEvaluator::with_strategy(&netlist, options, Strategy::Lazy);
    let mut chain = FastEvaluator::with_strategy(&netlist, options, Strategy::Chain);
    let mut table = FastEvaluator::with_strategy(&netlist, options, Strategy::Table);
    let leaves = netlist
        .nodes
        .iter()
        .filter(|n| matches!(n, Node::Percept(_) | Node::Member(..) | Node::Cmp(..)))
        .count();
    prop_assert_eq!(
        table.is_table(),
        mode == Mode::Crisp && leaves <= trc_netlist::fast::table::MAX_LEAVES
    );
    prop_assert!(
        chain.is_chained(),
        "a compiled netlist's chains can be fused\n{}",
        text
    );
    prop_assert!(
        lazy.is_lazy(),
        "a compiled netlist has the EISA shape\n{}",
        text
    );
    prop_assert_eq!(auto.is_table(), table.is_table());
    prop_assert_eq!(
        auto.is_lazy(),
        mode == Mode::Crisp
            && !table.is_table()
            && netlist.gate_count() >= trc_netlist::fast::AUTO_LAZY_GATES
    );
    let mut interp = Interpreter::new(&tree, options);
    let mut naive = NaiveCircuit::new(&tree, options);
    for _ in 0..4 {
        let (values, map) = frame(&mut g.rng, &netlist);
        reference.eval(&values);
        for fast in [&mut auto, &mut full, &mut lazy, &mut chain, &mut table] {
            fast.eval(&values);
        }
        interp.eval(&values);
        naive.eval(&values);
        let ctx = || format!("({mode:?}, {tnorm:?}, {blend:?}, cut {cut})\n{text}\nframe {map:?}");
        for (b, block) in netlist.blocks.iter().enumerate() {
            let want = reference.activation(b as u32);
            let got = [
                ("fast auto", auto.activation(b as u32)),
                ("fast full", full.activation(b as u32)),
                ("fast lazy", lazy.activation(b as u32)),
                ("fast chain", chain.activation(b as u32)),
                ("fast table", table.activation(b as u32)),
                ("interp", interp.activation(b as u32)),
                ("naive", naive.activation(b as u32)),
            ];
            for (engine, a) in got {
                // The fast evaluator does the reference's arithmetic in the
                // reference's order: equal to the bit. The baselines walk
                // trees, so they only agree within rounding.
                let exact = engine.starts_with("fast");
                prop_assert!(
                    if exact {
                        a.to_bits() == want.to_bits()
                    } else {
                        close(a, want)
                    },
                    "{}: {engine} {a} vs reference {want} {}",
                    block.id,
                    ctx()
                );
            }
        }
        let want: Vec<f64> = reference.commands().to_vec();
        let all: [(&str, &[f64]); 7] = [
            ("fast auto", auto.commands()),
            ("fast full", full.commands()),
            ("fast lazy", lazy.commands()),
            ("fast chain", chain.commands()),
            ("fast table", table.commands()),
            ("interp", interp.commands()),
            ("naive", naive.commands()),
        ];
        for (engine, got) in all {
            prop_assert_eq!(got.len(), want.len());
            let exact = engine.starts_with("fast");
            for (c, (&x, &y)) in got.iter().zip(&want).enumerate() {
                prop_assert!(
                    if exact {
                        x.to_bits() == y.to_bits()
                    } else {
                        close(x, y)
                    },
                    "channel {c}: {engine} {x} vs reference {y} {}",
                    ctx()
                );
            }
        }
        for fast in [&auto, &full, &lazy, &chain, &table] {
            prop_assert_eq!(
                fast.goal().to_bits(),
                reference.goal().to_bits(),
                "goal {}",
                ctx()
            );
            let got: Vec<(&str, f64)> = fast.active().map(|(b, a)| (b.id.as_str(), a)).collect();
            let want: Vec<(&str, f64)> = reference
                .active()
                .map(|(b, a)| (b.id.as_str(), a))
                .collect();
            prop_assert_eq!(got.len(), want.len(), "active {}", ctx());
            for (x, y) in got.iter().zip(&want) {
                prop_assert!(
                    x.0 == y.0 && x.1.to_bits() == y.1.to_bits(),
                    "active {x:?} vs {y:?} {}",
                    ctx()
                );
            }
        }
        let got: Vec<&str> = interp.active().map(|(b, _)| b.id.as_str()).collect();
        let want: Vec<&str> = reference.active().map(|(b, _)| b.id.as_str()).collect();
        prop_assert_eq!(got, want, "interp active {}", ctx());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn crisp(seed in any::<u64>()) {
        check(seed, Mode::Crisp, TNorm::Min)?;
    }

    #[test]
    fn crisp_product(seed in any::<u64>()) {
        check(seed, Mode::Crisp, TNorm::Product)?;
    }

    #[test]
    fn fuzzy_min(seed in any::<u64>()) {
        check(seed, Mode::Fuzzy, TNorm::Min)?;
    }

    #[test]
    fn fuzzy_product(seed in any::<u64>()) {
        check(seed, Mode::Fuzzy, TNorm::Product)?;
    }

    #[test]
    fn fuzzy_lukasiewicz(seed in any::<u64>()) {
        check(seed, Mode::Fuzzy, TNorm::Lukasiewicz)?;
    }
}

/// A hand-edited netlist whose blocks are not chained as lowering chains them
/// still evaluates correctly: the lazy and chain strategies decline it.
#[test]
fn lazy_declines_a_netlist_of_another_shape() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../programs/bar_grab.tr"
    ))
    .expect("bar_grab.tr");
    let mut netlist = trc_netlist::compile(&text, None).expect("compiles");
    // Rule 3 enabled by rule 1's quelch: skips rule 2's squelch.
    netlist.blocks[2].enable = netlist.blocks[0].quelch;
    let options = EvalOptions::default();
    let mut lazy = FastEvaluator::with_strategy(&netlist, options, Strategy::Lazy);
    assert!(!lazy.is_lazy());
    let mut chain = FastEvaluator::with_strategy(&netlist, options, Strategy::Chain);
    assert!(!chain.is_chained());
    // What they fall back to computes the hand-edited circuit, as the reference does.
    let mut reference = Evaluator::new(&netlist, options);
    let width = netlist.inputs.len();
    let ring = trc_netlist::frames::frames(&netlist, 64, trc_netlist::frames::SEED);
    for frame in ring.chunks(width) {
        reference.eval(frame);
        for fast in [&mut lazy, &mut chain] {
            fast.eval(frame);
            assert_eq!(fast.commands(), reference.commands());
            for b in 0..netlist.blocks.len() as u32 {
                assert_eq!(fast.activation(b), reference.activation(b));
            }
        }
    }
}
