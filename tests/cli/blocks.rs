//! `programs/tower_builder.tr` in a small blocks world, driven tick by tick
//! over `trc eval`: from 100 seeded random starts of 5 blocks and 100 of 8,
//! each with a random goal tower of all the blocks, the same program builds
//! the tower, in both modes.
//!
//! The world: stacks of numbered blocks on a table (0) and a hand. Each tick
//! it sends the program its `on`, `holding`, `goal` and `placed` tables and
//! applies the one action the program's channels name: `pickup(B)` (a clear
//! block, the hand empty), `stack(B)` (the held block onto a clear block),
//! `put_down` (the held block onto the table). An illegal action, more than
//! one action on a tick, or `stuck` (the program's "this is no blocks
//! world") fails the test: the program must never try one. An episode ends
//! on the first tick the program's first rule (its goal) is chosen, which
//! must be exactly when the world shows the goal tower, and within 4n
//! actions (each block is lifted at most twice, out of the way and into the
//! tower).
//!
//! The program keeps no state (no persistence, memory, timed steps or
//! discrete actions), so one `trc eval` process drives all of a batch's
//! episodes one after the other; the first episodes are replayed in fresh
//! processes to confirm that they answer the same.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use serde_json::{Value, json};
use trc_baselines::frames::SplitMix;

use crate::util::{code_lines, printed_line, root};

const PROGRAM: &str = "programs/tower_builder.tr";
const GOAL_RULE: &str = "build_tower.1";
const EPISODES: u64 = 100;

/// A blocks world: blocks `1..=n` in stacks (bottom first) or in the hand.
#[derive(Debug, Clone)]
struct World {
    stacks: Vec<Vec<u32>>,
    hand: Option<u32>,
    /// The goal tower, bottom first.
    goal: Vec<u32>,
}

/// One arm action.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Act {
    Pickup(u32),
    Stack(u32),
    PutDown,
}

fn below(rng: &mut SplitMix, n: usize) -> usize {
    (rng.next_u64() % n as u64) as usize
}

fn shuffled(rng: &mut SplitMix, n: u32) -> Vec<u32> {
    let mut v: Vec<u32> = (1..=n).collect();
    for i in (1..v.len()).rev() {
        v.swap(i, below(rng, i + 1));
    }
    v
}

impl World {
    /// A random start of `n` blocks: each, in random order, on the table or
    /// on one of the stacks so far, uniformly; in a quarter of the starts
    /// the last block is in the hand. The goal is a random order of all.
    fn random(rng: &mut SplitMix, n: u32) -> World {
        let mut stacks: Vec<Vec<u32>> = Vec::new();
        let order = shuffled(rng, n);
        let hand = (below(rng, 4) == 0).then(|| order[order.len() - 1]);
        for &b in order.iter().filter(|&&b| Some(b) != hand) {
            let k = below(rng, stacks.len() + 1);
            match stacks.get_mut(k) {
                Some(s) => s.push(b),
                None => stacks.push(vec![b]),
            }
        }
        World {
            stacks,
            hand,
            goal: shuffled(rng, n),
        }
    }

    /// What block `b` is on (0: the table), unless it is in the hand.
    fn on(&self, b: u32) -> Option<u32> {
        self.stacks.iter().find_map(|s| {
            let i = s.iter().position(|&x| x == b)?;
            Some(if i == 0 { 0 } else { s[i - 1] })
        })
    }

    fn clear(&self, b: u32) -> bool {
        self.stacks.iter().any(|s| s.last() == Some(&b))
    }

    /// The goal's blocks from the bottom that are in their goal place.
    fn placed(&self) -> &[u32] {
        let mut k = 0;
        while k < self.goal.len()
            && self.on(self.goal[k]) == Some(if k == 0 { 0 } else { self.goal[k - 1] })
        {
            k += 1;
        }
        &self.goal[..k]
    }

    fn at_goal(&self) -> bool {
        self.placed().len() == self.goal.len()
    }

    fn frame(&self) -> Value {
        let n = self.goal.len() as u32;
        let on: Vec<[u32; 2]> = (1..=n).filter_map(|b| self.on(b).map(|u| [b, u])).collect();
        let goal: Vec<[u32; 2]> = (0..self.goal.len())
            .map(|k| [self.goal[k], if k == 0 { 0 } else { self.goal[k - 1] }])
            .collect();
        let placed: Vec<[u32; 1]> = self.placed().iter().map(|&b| [b]).collect();
        let holding: Vec<[u32; 1]> = self.hand.iter().map(|&b| [b]).collect();
        json!({"on": on, "holding": holding, "goal": goal, "placed": placed})
    }

    /// Applies `act`, or says why it is illegal.
    fn apply(&mut self, act: Act) -> Result<(), String> {
        match act {
            Act::Pickup(b) => {
                if self.hand.is_some() || !self.clear(b) {
                    return Err(format!("pickup({b}): the hand is full or {b} is not clear"));
                }
                let s = self
                    .stacks
                    .iter_mut()
                    .find(|s| s.last() == Some(&b))
                    .unwrap();
                s.pop();
                self.hand = Some(b);
                self.stacks.retain(|s| !s.is_empty());
            }
            Act::Stack(b) => {
                let h = self.hand.ok_or(format!("stack({b}) with an empty hand"))?;
                if !self.clear(b) {
                    return Err(format!("stack({b}): {b} is not clear"));
                }
                let s = self
                    .stacks
                    .iter_mut()
                    .find(|s| s.last() == Some(&b))
                    .unwrap();
                s.push(h);
                self.hand = None;
            }
            Act::PutDown => {
                let h = self.hand.ok_or("put_down with an empty hand")?;
                self.stacks.push(vec![h]);
                self.hand = None;
            }
        }
        Ok(())
    }
}

/// A block number from a channel's value.
fn block(v: f64, n: u32) -> Result<u32, String> {
    if v.fract() == 0.0 && (1.0..=f64::from(n)).contains(&v) {
        Ok(v as u32)
    } else {
        Err(format!("{v} is not a block"))
    }
}

/// The action a line's commands name: none (all 0), or exactly one.
fn action(commands: &Value, n: u32) -> Result<Option<Act>, String> {
    let value = |c: &str| {
        commands[c]
            .as_f64()
            .ok_or_else(|| format!("no channel {c} in {commands}"))
    };
    let mut acts = Vec::new();
    let (pickup, stack, put_down) = (value("pickup")?, value("stack")?, value("put_down")?);
    if value("stuck")? != 0.0 {
        return Err("stuck: the program takes the frame for no blocks world's".into());
    }
    if pickup != 0.0 {
        acts.push(Act::Pickup(block(pickup, n)?));
    }
    if stack != 0.0 {
        acts.push(Act::Stack(block(stack, n)?));
    }
    if put_down != 0.0 {
        if put_down != 1.0 {
            return Err(format!("put_down {put_down}"));
        }
        acts.push(Act::PutDown);
    }
    match acts[..] {
        [] => Ok(None),
        [a] => Ok(Some(a)),
        _ => Err(format!("more than one action: {commands}")),
    }
}

/// A `trc eval` process, a frame in and a line out per tick.
struct Eval {
    child: Child,
    input: ChildStdin,
    output: BufReader<ChildStdout>,
}

impl Eval {
    fn new(mode: &str) -> Eval {
        let mut child = Command::new(env!("CARGO_BIN_EXE_trc"))
            .args(["eval", "--mode", mode, PROGRAM])
            .current_dir(root())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("trc starts");
        let input = child.stdin.take().expect("stdin");
        let output = BufReader::new(child.stdout.take().expect("stdout"));
        Eval {
            child,
            input,
            output,
        }
    }

    fn tick(&mut self, frame: &Value) -> Value {
        writeln!(self.input, "{frame}").expect("a frame");
        let mut line = String::new();
        self.output.read_line(&mut line).expect("a line");
        assert!(!line.is_empty(), "trc eval stopped at {frame}");
        serde_json::from_str(&line).expect("JSON")
    }

    fn finish(self) {
        drop(self.input);
        let out = self.child.wait_with_output().expect("trc ends");
        assert!(
            out.status.success(),
            "trc eval failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// One episode: the lines `trc eval` wrote, and the actions taken.
struct Episode {
    lines: Vec<Value>,
    actions: usize,
}

/// Drives `world` to the program's goal, failing on an illegal action, a
/// goal report that the world contradicts, or more than 4n actions.
fn episode(eval: &mut Eval, mut world: World, what: &str) -> Episode {
    let n = world.goal.len() as u32;
    let start = format!(
        "{what}: from {:?}, hand {:?}, goal {:?}",
        world.stacks, world.hand, world.goal
    );
    let mut lines = Vec::new();
    for t in 0..=4 * n as usize {
        let v = eval.tick(&world.frame());
        let active = v["active"].as_object().expect("active");
        // Crisp frames: exactly one rule chosen, with activation 1.
        assert_eq!(active.len(), 1, "{start}, tick {t}: {v}");
        assert_eq!(
            active.values().next().unwrap().as_f64(),
            Some(1.0),
            "{start}: {v}"
        );
        let goal = active.contains_key(GOAL_RULE);
        assert_eq!(
            goal,
            world.at_goal(),
            "{start}, tick {t}: {:?} {v}",
            world.stacks
        );
        let act = action(&v["commands"], n).unwrap_or_else(|e| panic!("{start}, tick {t}: {e}"));
        lines.push(v);
        if goal {
            assert_eq!(act, None, "{start}: the goal does nothing");
            return Episode { lines, actions: t };
        }
        let act = act.unwrap_or_else(|| panic!("{start}, tick {t}: no action"));
        world
            .apply(act)
            .unwrap_or_else(|e| panic!("{start}, tick {t}: {:?}: {e}", world.stacks));
    }
    panic!("{start}: no tower after {} actions", 4 * n + 1);
}

fn starts(n: u32) -> Vec<World> {
    (0..EPISODES)
        .map(|i| World::random(&mut SplitMix(0x626c_6f63_6b73 + 1000 * u64::from(n) + i), n))
        .collect()
}

#[test]
fn the_tower_builder_builds_every_tower_of_5_and_of_8_blocks() {
    for n in [5, 8] {
        let starts = starts(n);
        let mut crisp: Vec<Episode> = Vec::new();
        for mode in ["crisp", "fuzzy"] {
            let mut eval = Eval::new(mode);
            let episodes: Vec<Episode> = starts
                .iter()
                .enumerate()
                .map(|(i, w)| {
                    episode(
                        &mut eval,
                        w.clone(),
                        &format!("{mode}, {n} blocks, start {i}"),
                    )
                })
                .collect();
            eval.finish();
            let actions: Vec<usize> = episodes.iter().map(|e| e.actions).collect();
            let (total, most) = (
                actions.iter().sum::<usize>(),
                *actions.iter().max().unwrap(),
            );
            println!("{mode}, {n} blocks: {EPISODES} towers, {total} actions, at most {most}");
            // The figures docs/language.md gives.
            let documented = if n == 5 { (1111, 16) } else { (2162, 26) };
            assert_eq!((total, most), documented, "{mode}, {n} blocks");
            // Every rule but the last (`stuck`, which `action` refuses)
            // leads somewhere: the starts need each of them.
            for r in 1..=5 {
                let rule = format!("build_tower.{r}");
                assert!(
                    episodes
                        .iter()
                        .flat_map(|e| &e.lines)
                        .any(|l| l["active"].get(&rule).is_some()),
                    "{mode}, {n} blocks: {rule} never chosen"
                );
            }
            // The same episodes in a fresh process each answer the same:
            // nothing carries over from one episode to the next.
            for (i, w) in starts.iter().enumerate().take(3) {
                let mut fresh = Eval::new(mode);
                let again = episode(&mut fresh, w.clone(), "fresh");
                fresh.finish();
                assert_eq!(
                    again.lines, episodes[i].lines,
                    "{mode}, {n} blocks, start {i}"
                );
            }
            // Fuzzy mode on crisp frames: the crisp run, line for line.
            if mode == "crisp" {
                crisp = episodes;
            } else {
                for (i, (c, f)) in crisp.iter().zip(&episodes).enumerate() {
                    assert_eq!(c.lines, f.lines, "{n} blocks, start {i}: crisp and fuzzy");
                }
            }
        }
    }
}

/// The simulator itself: legal and illegal actions, and the goal test.
#[test]
fn the_blocks_world_applies_legal_actions_only() {
    let mut w = World {
        stacks: vec![vec![1, 2], vec![3]],
        hand: None,
        goal: vec![3, 1, 2],
    };
    assert_eq!(w.on(2), Some(1));
    assert_eq!(w.placed(), &[3]);
    assert!(w.apply(Act::Pickup(1)).is_err(), "1 is under 2");
    assert!(w.apply(Act::Stack(3)).is_err(), "the hand is empty");
    assert!(w.apply(Act::PutDown).is_err(), "the hand is empty");
    w.apply(Act::Pickup(2)).unwrap();
    assert!(w.apply(Act::Pickup(3)).is_err(), "the hand is full");
    w.apply(Act::PutDown).unwrap();
    w.apply(Act::Pickup(1)).unwrap();
    w.apply(Act::Stack(3)).unwrap();
    w.apply(Act::Pickup(2)).unwrap();
    assert!(!w.at_goal());
    w.apply(Act::Stack(1)).unwrap();
    assert!(w.at_goal());
    assert_eq!(w.stacks, vec![vec![3, 1, 2]]);
    assert_eq!(
        w.frame(),
        json!({"on": [[1, 3], [2, 1], [3, 0]], "holding": [], "goal": [[3, 0], [1, 3], [2, 1]],
               "placed": [[3], [1], [2]]})
    );
    assert_eq!(
        action(
            &json!({"pickup": 2.0, "stack": 0.0, "put_down": 0.0, "stuck": 0.0}),
            3
        ),
        Ok(Some(Act::Pickup(2)))
    );
    assert!(
        action(
            &json!({"pickup": 2.0, "stack": 1.0, "put_down": 0.0, "stuck": 0.0}),
            3
        )
        .is_err()
    );
    assert!(
        action(
            &json!({"pickup": 0.5, "stack": 0.0, "put_down": 0.0, "stuck": 0.0}),
            3
        )
        .is_err()
    );
    assert!(
        action(
            &json!({"pickup": 0.0, "stack": 0.0, "put_down": 0.0, "stuck": 1.0}),
            3
        )
        .is_err()
    );
}

/// docs/language.md shows the program as it is shipped (without its
/// comments), and the `echo … | trc eval` examples of the docs and of the
/// program's header print what the docs say.
#[test]
fn the_language_docs_show_the_tower_builder_as_shipped() {
    let (section, blocks) = crate::util::worked_example("a tower builder");
    let shipped = std::fs::read_to_string(root().join(PROGRAM)).unwrap();
    assert_eq!(code_lines(&blocks[0]), code_lines(&shipped));
    let printed = printed_line(&section);
    for text in [&blocks[1], &shipped] {
        let frame = text.split("echo '").nth(1).expect("an echo");
        let frame = frame.split('\'').next().unwrap();
        let out = crate::util::trc(&["eval", PROGRAM], &format!("{frame}\n"));
        assert_eq!(out.code, 0, "{}", out.stderr);
        assert_eq!(out.stdout.trim_end(), printed);
    }
    assert!(
        shipped.contains("(`\"pickup\":2.0`)"),
        "the header's answer"
    );
}
