//! `programs/bottle_collector.tr` in a small scripted world, driven tick by
//! tick over `trc eval` (one JSON frame with `"time"` in, one line out, as a
//! controller in a loop would): the timed search sequence cycles with its
//! durations, `commit_while` keeps the approach while the camera briefly
//! loses the bottle, and the memory counter counts the bottles dropped in
//! the bin, up to the goal.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use serde_json::{Value, json};

use crate::util::{root, temp_dir};

const PROGRAM: &str = "programs/bottle_collector.tr";
/// Seconds per tick, and how far one tick of `rotate(1)` turns and one of
/// `move(1)` goes.
const TICKS_PER_SECOND: u32 = 10;
const SPEED: f64 = 0.1;
/// The proximity sensor's range, the gripper's reach, and the distances at
/// which the camera loses the bottle (an occlusion on the way in).
const NEAR: f64 = 1.5;
const CLOSE: f64 = 0.25;
const OCCLUDED: (f64, f64) = (0.82, 1.25);

/// A bottle: the ticks of `rotate` until the bot faces it, and its distance
/// once faced.
struct Bottle {
    turn: u32,
    distance: f64,
}

struct World {
    bottles: VecDeque<Bottle>,
    holding: bool,
    /// The distance to the bin while holding a bottle.
    bin: f64,
}

/// What the world shows the program on one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Percepts {
    seen: bool,
    near: bool,
    close: bool,
    holding: bool,
    at_bin: bool,
}

impl World {
    fn new() -> World {
        World {
            // The first needs more than one turn step of the search (15
            // ticks); the second less than one; the third more than two.
            bottles: [20, 8, 32]
                .into_iter()
                .map(|turn| Bottle {
                    turn,
                    distance: 2.0,
                })
                .collect(),
            holding: false,
            bin: 0.0,
        }
    }

    fn percepts(&self) -> Percepts {
        let ahead = self
            .bottles
            .front()
            .filter(|b| !self.holding && b.turn == 0);
        let d = ahead.map_or(f64::INFINITY, |b| b.distance);
        Percepts {
            seen: ahead.is_some() && !(OCCLUDED.0 < d && d < OCCLUDED.1),
            near: d < NEAR,
            close: d < CLOSE,
            holding: self.holding,
            at_bin: self.holding && self.bin < 0.05,
        }
    }

    /// Applies one tick's commands.
    fn step(&mut self, commands: &Value) {
        let command = |name: &str| commands[name].as_f64().expect("a command");
        let p = self.percepts();
        if let Some(b) = self.bottles.front_mut().filter(|_| !self.holding) {
            if command("rotate") > 0.0 {
                // Turning while facing the bottle turns away from it: a
                // whole turn is 2π / 0.05 ≈ 126 ticks.
                b.turn = if b.turn == 0 { 125 } else { b.turn - 1 };
            } else if b.turn == 0 {
                b.distance -= command("move") * SPEED;
            }
        }
        if command("grab") > 0.0 && p.close {
            self.holding = true;
            self.bin = 1.0;
        } else if self.holding {
            self.bin -= command("move") * SPEED;
        }
        if command("release") > 0.0 && p.at_bin {
            self.holding = false;
            self.bottles.pop_front();
        }
    }
}

/// One tick as the program saw it and answered.
struct Tick {
    percepts: Percepts,
    active: Vec<String>,
    commands: Value,
    collected: f64,
}

impl Tick {
    fn command(&self, name: &str) -> f64 {
        self.commands[name].as_f64().expect("a command")
    }

    fn chose(&self, rule: &str) -> bool {
        self.active.iter().any(|r| r == rule)
    }
}

/// Runs `program` against the world until its goal or 400 ticks.
fn drive(program: &str, mode: &str) -> Vec<Tick> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trc"))
        .args(["eval", "--mode", mode, program])
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("trc starts");
    let mut input = child.stdin.take().expect("stdin");
    let mut output = BufReader::new(child.stdout.take().expect("stdout"));
    let mut world = World::new();
    let mut ticks = Vec::new();
    for n in 0..400u32 {
        let p = world.percepts();
        let bit = |b: bool| u8::from(b);
        // Times as exact decimals (n / 10, not n · 0.1), so that the
        // steps' durations are whole ticks.
        let frame = json!({
            "time": f64::from(n) / f64::from(TICKS_PER_SECOND),
            "bottle_seen": bit(p.seen),
            "bottle_near": bit(p.near),
            "bottle_close": bit(p.close),
            "holding": bit(p.holding),
            "at_bin": bit(p.at_bin),
        });
        writeln!(input, "{frame}").expect("a frame");
        let mut line = String::new();
        output.read_line(&mut line).expect("a line");
        assert!(!line.is_empty(), "trc eval stopped at tick {n}");
        let v: Value = serde_json::from_str(&line).expect("JSON");
        let tick = Tick {
            percepts: p,
            active: v["active"].as_object().unwrap().keys().cloned().collect(),
            commands: v["commands"].clone(),
            collected: v["memory"]["collected"].as_f64().expect("the counter"),
        };
        world.step(&tick.commands);
        let done = tick.chose("collect.1");
        ticks.push(tick);
        if done {
            break;
        }
    }
    drop(input);
    let status = child.wait().expect("trc ends");
    assert!(status.success(), "trc eval failed");
    ticks
}

#[test]
fn the_bottle_collector_searches_commits_and_counts() {
    for mode in ["crisp", "fuzzy"] {
        let ticks = drive(PROGRAM, mode);
        let last = ticks.last().expect("ticks");
        assert!(
            last.chose("collect.1"),
            "{mode}: the goal after three bottles"
        );
        assert_eq!(last.collected, 3.0);
        // The goal does nothing: every command 0.
        for name in ["move", "rotate", "grab", "release"] {
            assert_eq!(last.command(name), 0.0, "{mode}: {name} at the goal");
        }

        // The timed search, `[rotate(1): 1.5, move(1): 1]`: in each stretch
        // of the search rule, 15 ticks of rotate, 10 of move, and again, from
        // its first step each time the rule becomes chosen anew.
        let mut stretches = Vec::new();
        let mut run: Vec<&Tick> = Vec::new();
        for t in &ticks {
            if t.chose("collect.6") {
                run.push(t);
            } else if !run.is_empty() {
                stretches.push(std::mem::take(&mut run));
            }
        }
        assert_eq!(stretches.len(), 3, "{mode}: one search per bottle");
        for stretch in &stretches {
            for (k, t) in stretch.iter().enumerate() {
                let (rotate, forward) = if k % 25 < 15 { (1.0, 0.0) } else { (0.0, 1.0) };
                assert_eq!(
                    (t.command("rotate"), t.command("move")),
                    (rotate, forward),
                    "{mode}: tick {k} of a search"
                );
            }
        }
        // Each search ends when the bottle is in sight: after 20, 8 and 32
        // ticks of rotation, that is 30 ticks (15 turning, 10 moving, 5
        // turning), 8, and 52 (two whole cycles, then 2 ticks turning).
        let lengths: Vec<usize> = stretches.iter().map(Vec::len).collect();
        assert_eq!(lengths, [30, 8, 52], "{mode}");

        // `commit_while bottle_near & !bottle_close`: while the camera has
        // lost the bottle up close, the approach stays chosen (creeping at
        // half speed), though its condition `bottle_seen` is false and the
        // search below it would take over.
        let lost: Vec<&Tick> = ticks
            .iter()
            .filter(|t| !t.percepts.seen && t.percepts.near && !t.percepts.close)
            .collect();
        assert!(
            lost.len() >= 3 * 8,
            "{mode}: each approach loses the bottle"
        );
        for t in &lost {
            assert!(t.chose("collect.5/approach.2"), "{mode}: {:?}", t.active);
            assert_eq!(t.command("move"), 0.5);
        }
        // Once in the gripper's reach the commitment ends: the grab rule
        // above it fires, and `grab`, a discrete action, pulses once.
        let grabs: Vec<usize> = (0..ticks.len())
            .filter(|&i| ticks[i].command("grab") > 0.0)
            .collect();
        assert_eq!(grabs.len(), 3, "{mode}: one grab per bottle");
        for &i in &grabs {
            assert!(ticks[i].chose("collect.4") && ticks[i].percepts.close);
            assert!(
                !ticks[i - 1].chose("collect.4"),
                "a pulse as the rule starts"
            );
        }

        // The counter: `set(collected, collected + 1)` acts once per drop,
        // and is read from the next tick on.
        let releases: Vec<usize> = (0..ticks.len())
            .filter(|&i| ticks[i].command("release") > 0.0)
            .collect();
        assert_eq!(releases.len(), 3, "{mode}: one release per bottle");
        let mut count = 0.0;
        for (i, t) in ticks.iter().enumerate() {
            assert_eq!(t.collected, count, "{mode}: the counter at tick {i}");
            if releases.contains(&i) {
                count += 1.0;
            }
        }
    }
}

/// Without the commitment, the search takes over as soon as the camera
/// loses the bottle, though the proximity sensor still has it: what
/// `commit_while` is for.
#[test]
fn without_commit_while_the_search_takes_over_when_the_bottle_is_lost() {
    let text = std::fs::read_to_string(root().join(PROGRAM)).unwrap();
    let plain = text.replace(" commit_while bottle_near & !bottle_close", "");
    assert_ne!(plain, text, "the program commits");
    let path = temp_dir("bottles").join("no_commit.tr");
    std::fs::write(&path, plain).unwrap();
    let ticks = drive(path.to_str().unwrap(), "crisp");
    let first_lost = ticks
        .iter()
        .find(|t| !t.percepts.seen && t.percepts.near && !t.percepts.holding)
        .expect("the camera loses the bottle");
    assert!(first_lost.chose("collect.6"), "{:?}", first_lost.active);
    assert_eq!(first_lost.command("rotate"), 1.0);
}

/// docs/language.md shows the program as it is shipped (without its doc
/// comments), and its `echo … | trc eval` example prints what it says.
#[test]
fn the_language_docs_show_the_bottle_collector_as_shipped() {
    let (section, blocks) = crate::util::worked_example("a bottle collector");
    let shipped = std::fs::read_to_string(root().join(PROGRAM)).unwrap();
    assert_eq!(
        crate::util::code_lines(&blocks[0]),
        crate::util::code_lines(&shipped)
    );
    let frame = blocks[1].split('\'').nth(1).expect("a frame in quotes");
    let out = crate::util::trc(&["eval", PROGRAM], &format!("{frame}\n"));
    assert_eq!(out.code, 0, "{}", out.stderr);
    let printed = crate::util::printed_line(&section);
    assert_eq!(out.stdout.trim_end(), printed);
}
