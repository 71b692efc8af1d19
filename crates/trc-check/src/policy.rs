//! Which checks each command runs, within which budget, in which order.
//!
//! This is policy, not presentation, so it lives in the library: `trc check`
//! and the warnings `trc compile` and `trc run` print must agree, and any
//! other front end (the Python module, an editor) gets the same findings by
//! calling these two functions.

use trc_diagnostics::{Diagnostic, Severity};
use trc_ir::Netlist;
use trc_lower::resolve::Program;

use crate::Budget;

/// Every warning `trc check` gives a `.tr` program, without a world: the
/// lints and the logic checks under crisp threshold `cut` within `budget`,
/// in source order.
pub fn warnings(
    program: &Program<'_>,
    netlist: &Netlist,
    cut: f64,
    budget: Budget,
) -> Vec<Diagnostic> {
    let mut found = crate::lints::lints(program);
    found.extend(crate::analyse_within(netlist, cut, budget));
    sort(&mut found);
    found
}

/// `trc compile` and `trc run` run the logic checks only up to this many
/// rules: each rule is one SAT query over the whole sequence, so the checks
/// grow quadratically (docs/checks.md), and compiling must stay fast.
pub const LOGIC_CHECKS_IN_COMPILE: usize = 1_000;

/// The warnings `trc compile` and `trc run` print: [`warnings`] within
/// [`Budget::COMPILE`], or for a program of more than
/// [`LOGIC_CHECKS_IN_COMPILE`] rules the lints and note T0009.
pub fn compile_warnings(program: &Program<'_>, netlist: &Netlist, cut: f64) -> Vec<Diagnostic> {
    if netlist.blocks.len() <= LOGIC_CHECKS_IN_COMPILE {
        return warnings(program, netlist, cut, Budget::COMPILE);
    }
    let mut found = crate::lints::lints(program);
    sort(&mut found);
    let mut note = Diagnostic::warning(format!(
        "completeness and dead rules not checked: the program has {} rules, more than {}",
        netlist.blocks.len(),
        LOGIC_CHECKS_IN_COMPILE
    ))
    .with_code("T0009")
    .with_help("run `trc check` for the full analysis (docs/checks.md says how long it takes)");
    note.severity = Severity::Note;
    found.push(note);
    found
}

/// Puts findings in source order (by where their primary label starts, then
/// by code), the order every command prints them in.
pub fn sort(found: &mut [Diagnostic]) {
    found.sort_by_key(|d| (d.primary_span().map_or(0, |s| s.start), d.code));
}
