//! Every shipped example works: each program in `programs/` reaches its
//! goal in the worlds and the modes its header names, and its header names
//! them (a newcomer starts from these files).

use crate::util::{root, trc};

/// Each program and the worlds its header names: `Default` the default
/// world, `Free` every world of `programs/worlds/` with a free path to the
/// bar (and the default one).
const EXAMPLES: &[(&str, Worlds)] = &[
    ("bar_grab.tr", Worlds::Default),
    ("bar_grab_min_time.tr", Worlds::Default),
    ("fetch.tr", Worlds::Default),
    ("fuzzy_seek.tr", Worlds::Default),
    ("guarded_bar_grab.tr", Worlds::Free),
    ("proportional_grab.tr", Worlds::Default),
    ("table_seek.tr", Worlds::Free),
    ("wall_follower.tr", Worlds::Default),
];

#[derive(Clone, Copy)]
enum Worlds {
    Default,
    Free,
}

/// The worlds of `programs/worlds/` in which no program can reach the bar.
const NO_FREE_PATH: &[&str] = &["boxed_in.ron"];

fn worlds(which: Worlds) -> Vec<String> {
    let mut worlds = vec!["programs/botworld.ron".to_string()];
    if let Worlds::Free = which {
        let mut free: Vec<String> = std::fs::read_dir(root().join("programs/worlds"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".ron") && !NO_FREE_PATH.contains(&n.as_str()))
            .map(|n| format!("programs/worlds/{n}"))
            .collect();
        free.sort();
        assert!(!free.is_empty(), "no worlds in programs/worlds/");
        worlds.extend(free);
    }
    worlds
}

/// Programs for a world other than Botworld: each is driven, to its goal
/// in both modes, by the test its header names.
pub const SCRIPTED: &[(&str, &str)] = &[
    ("bottle_collector.tr", "tests/cli/bottles.rs"),
    ("tower_builder.tr", "tests/cli/blocks.rs"),
];

#[test]
fn every_program_reaches_its_goal_where_its_header_says() {
    let mut shipped: Vec<String> = std::fs::read_dir(root().join("programs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tr"))
        .collect();
    shipped.sort();
    let mut listed: Vec<&str> = EXAMPLES
        .iter()
        .map(|e| e.0)
        .chain(SCRIPTED.iter().map(|e| e.0))
        .collect();
    listed.sort();
    assert_eq!(shipped, listed, "every program in programs/ is listed here");
    for (program, test) in SCRIPTED {
        let text = std::fs::read_to_string(root().join("programs").join(program)).unwrap();
        assert!(
            text.contains(test),
            "{program}'s header names no test {test}"
        );
        assert!(root().join(test).exists(), "{test}");
        for mode in ["crisp", "fuzzy"] {
            assert!(
                text.contains(&format!("--mode {mode}")),
                "{program}: {mode}"
            );
        }
    }
    for (program, which) in EXAMPLES {
        let path = format!("programs/{program}");
        let text = std::fs::read_to_string(root().join(&path)).unwrap();
        let header: String = text
            .lines()
            .take_while(|l| l.starts_with("///"))
            .collect::<Vec<_>>()
            .join(" ");
        for mode in ["crisp", "fuzzy"] {
            assert!(
                header.contains(&format!("--mode {mode}")),
                "{program}'s header does not name --mode {mode}"
            );
        }
        for world in worlds(*which) {
            // The header names each world by its file name at least.
            let file = world.rsplit('/').next().unwrap();
            assert!(
                header.contains(file),
                "{program}'s header names no world {world}"
            );
            for mode in ["crisp", "fuzzy"] {
                let out = trc(
                    &[
                        "run", &path, "--world", &world, "--mode", mode, "--format", "none",
                    ],
                    "",
                );
                assert_eq!(
                    out.code, 0,
                    "{program} in {world}, {mode}: {}{}",
                    out.stdout, out.stderr
                );
                assert!(out.stdout.starts_with("goal after"), "{}", out.stdout);
            }
        }
    }
}
