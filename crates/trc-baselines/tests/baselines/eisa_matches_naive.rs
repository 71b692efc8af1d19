//! The EISA netlist computes exactly the naive semantic circuit.
//!
//! For thousands of random programs (nested parameterised sub-sequences,
//! predicates with parameters, action sets, every operator) and random
//! frames, every rule's activation from the lowered netlist equals the
//! direct evaluation of `T(Enable, !K_1, ..., !K_{i-1}, K_i)` from the syntax
//! tree (`trc_baselines::naive`), in crisp mode and for all three T-norms. In
//! crisp mode, at most one rule of each instance is active.
//!
//! Programs are generated from a proptest-chosen seed by a small generator,
//! so a failure prints the program text and the frame.

use crate::common::{Gen, frame};
use proptest::prelude::*;
use trc_baselines::naive;
use trc_eval::{Blend, Engine, EvalOptions, Evaluator, Mode, State, TNorm};
use trc_lower::resolve;

fn check(seed: u64, mode: Mode, tnorm: TNorm) -> Result<(), TestCaseError> {
    let mut g = Gen::new(seed);
    let text = g.program();
    let file =
        trc_syntax::parse(&text).map_err(|d| TestCaseError::fail(format!("{d:?}\n{text}")))?;
    let program =
        resolve::resolve(&file, None).map_err(|d| TestCaseError::fail(format!("{d:?}\n{text}")))?;
    let netlist = trc_lower::lower::lower(&program, &text)
        .map_err(|d| TestCaseError::fail(format!("{d:?}\n{text}")))?;
    let options = EvalOptions {
        mode,
        tnorm,
        blend: Blend::Sum,
        cut: 1.0,
    };
    let mut evaluator = Evaluator::new(&netlist, options);
    for _ in 0..4 {
        let (values, map) = frame(&mut g.rng, &netlist);
        evaluator.step(&values, 0.0, &mut State::new(&netlist));
        let expected = naive::activations(&program, &map, &options)
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(expected.len(), netlist.blocks.len(), "rule count\n{}", text);
        for (i, (id, want)) in expected.iter().enumerate() {
            let block = &netlist.blocks[i];
            prop_assert_eq!(
                &netlist.block_id(block).to_string(),
                id,
                "rule order\n{}",
                text
            );
            let got = evaluator.activation(i as u32);
            prop_assert!(
                (got - want).abs() <= 1e-9,
                "{id}: EISA {got} vs naive {want} ({mode:?}, {tnorm:?})\n{text}\nframe {map:?}"
            );
        }
        if mode == Mode::Crisp {
            let mut active_per_instance = vec![0; netlist.instances.len()];
            for (i, block) in netlist.blocks.iter().enumerate() {
                let a = evaluator.activation(i as u32);
                prop_assert!(a == 0.0 || a == 1.0, "crisp activation {a}\n{text}");
                if a > 0.0 {
                    active_per_instance[block.instance as usize] += 1;
                }
            }
            prop_assert!(
                active_per_instance.iter().all(|&n| n <= 1),
                "more than one active rule in an instance\n{text}\nframe {map:?}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn crisp(seed in any::<u64>()) {
        check(seed, Mode::Crisp, TNorm::Min)?;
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

/// Katz, section 2.1.3, on the library directly: facing_midline_zone = 0.25
/// with every higher condition 0 gives grab_bar.6 = 0.75 and grab_bar.5 = 0.25.
#[test]
fn the_papers_fuzzy_example() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../programs/bar_grab.tr"
    ))
    .expect("bar_grab.tr");
    let netlist = trc_lower::compile(&text, None).expect("compiles");
    let values: Vec<f64> = netlist
        .inputs
        .iter()
        .map(|i| {
            if i.key == "facing_midline_zone" {
                0.25
            } else {
                0.0
            }
        })
        .collect();
    for tnorm in [TNorm::Min, TNorm::Product] {
        let options = EvalOptions {
            mode: Mode::Fuzzy,
            tnorm,
            ..EvalOptions::default()
        };
        let mut e = Evaluator::new(&netlist, options);
        e.step(&values, 0.0, &mut State::new(&netlist));
        let active: Vec<(String, f64)> = (&e as &dyn Engine)
            .active()
            .map(|(b, a)| (netlist.block_id(b).to_string(), a))
            .collect();
        assert_eq!(
            active,
            vec![
                ("grab_bar.5".to_string(), 0.25),
                ("grab_bar.6".to_string(), 0.75)
            ],
            "{tnorm:?}"
        );
    }
}
