//! Generated benchmark programs, the frame ring, and the hand-written native
//! bar_grab (the floor an interpreter of any kind can approach).

#![allow(dead_code)]

use std::fmt::Write;

/// Program sizes, in rules.
pub const SIZES: [usize; 5] = [10, 100, 1_000, 10_000, 100_000];

/// A flat program of `rules` rules over a pool of percepts, or the same rules
/// split over four sequences nested four deep (each level's last rule,
/// `true`, calls the next level).
pub fn program(rules: usize, nested: bool) -> String {
    let levels = if nested { 4 } else { 1 };
    let per = (rules / levels).max(2);
    let pool = (rules / 2).max(8);
    let mut rng = trc_baselines::frames::SplitMix(rules as u64 * 31 + levels as u64);
    let mut pick = |n: usize| (rng.next_u64() % n as u64) as usize;
    let mut text = String::new();
    for level in 0..levels {
        let main = if level == 0 { "main " } else { "" };
        writeln!(text, "{main}seq s{level} {{").unwrap();
        for i in 0..per - 1 {
            let (a, b, c) = (pick(pool), pick(pool), pick(pool));
            let cond = match i % 4 {
                0 => format!("p{a} & !p{b}"),
                1 => format!("(p{a} | up(x{c}, 0, 1)) & p{b}"),
                2 => format!("p{a} & very p{b} | x{c} > 1.5"),
                _ => format!("somewhat p{a} & !(p{b} | p{c})"),
            };
            let action = ["move(0.5)", "rotate(-1)", "grab", "move, rotate(0.25)"][i % 4];
            writeln!(text, "    {cond} -> {action};").unwrap();
        }
        if level + 1 < levels {
            writeln!(text, "    true -> s{};", level + 1).unwrap();
        } else {
            writeln!(text, "    true -> rotate;").unwrap();
        }
        writeln!(text, "}}").unwrap();
    }
    text
}

pub const BAR_GRAB: &str = include_str!("../../../../programs/bar_grab.tr");

/// bar_grab.tr as an if/else chain. Inputs in the netlist's order
/// (is_grabbing, at_bar_center, facing_bar, on_bar_midline,
/// facing_midline_zone); commands in its channel order (grab, move, rotate).
#[inline(never)]
pub fn native_crisp(x: &[f64], cut: f64) -> [f64; 3] {
    let t = |v: f64| v >= cut;
    let (grabbing, center, facing, midline, zone) = (t(x[0]), t(x[1]), t(x[2]), t(x[3]), t(x[4]));
    if grabbing {
        [0.0, 0.0, 0.0]
    } else if center && facing {
        [1.0, 0.0, 0.0]
    } else if midline && facing {
        [0.0, 1.0, 0.0]
    } else if midline {
        [0.0, 0.0, 1.0]
    } else if zone {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// bar_grab.tr in fuzzy (min) form: the running enable carried down the rules.
#[inline(never)]
pub fn native_fuzzy_min(x: &[f64]) -> [f64; 3] {
    let ks = [x[0], x[1].min(x[2]), x[3].min(x[2]), x[3], x[4], 1.0];
    let channel = [usize::MAX, 0, 1, 2, 1, 2];
    let mut out = [0.0; 3];
    let mut e: f64 = 1.0;
    for i in 0..6 {
        let a = e.min(ks[i]);
        e = e.min(1.0 - ks[i]);
        if channel[i] != usize::MAX {
            out[channel[i]] += a;
        }
    }
    out.map(|c| c.clamp(-1.0, 1.0))
}
