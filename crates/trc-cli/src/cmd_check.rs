//! `trc check`: diagnostics and lints before a program runs (docs/checks.md).

use std::io::Write;
use std::process::ExitCode;

use trc_check::Budget;
use trc_diagnostics::{Diagnostic, Severity};
use trc_ir::Netlist;

use crate::cli::CheckArgs;
use crate::program::{is_netlist, parse_source, read_text, resolve_and_lower, stderr_failed};
use crate::report::{Source, emit};
use crate::{CmdResult, Failure};

/// Every warning `trc check` gives a `.tr` program, without a world: the
/// lints and the logic checks under crisp threshold `cut` within `budget`,
/// in source order.
pub fn warnings(
    program: &trc_lower::resolve::Program<'_>,
    netlist: &Netlist,
    cut: f64,
    budget: Budget,
) -> Vec<Diagnostic> {
    let mut found = trc_check::lints::lints(program);
    found.extend(trc_check::analyse_within(netlist, cut, budget));
    sort(&mut found);
    found
}

/// `trc compile` and `trc run` run the logic checks only up to this many
/// rules: each rule is one SAT query over the whole sequence, so the checks
/// grow quadratically (docs/checks.md), and compiling must stay fast.
pub const LOGIC_CHECKS_IN_COMPILE: usize = 1_000;

/// The warnings `trc compile` and `trc run` print.
pub fn compile_warnings(
    program: &trc_lower::resolve::Program<'_>,
    netlist: &Netlist,
    cut: f64,
) -> Vec<Diagnostic> {
    if netlist.blocks.len() <= LOGIC_CHECKS_IN_COMPILE {
        return warnings(program, netlist, cut, Budget::COMPILE);
    }
    let mut found = trc_check::lints::lints(program);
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

fn sort(found: &mut [Diagnostic]) {
    found.sort_by_key(|d| (d.primary_span().map_or(0, |s| s.start), d.code));
}

pub fn run(args: &CheckArgs) -> CmdResult {
    let name = args.program.display().to_string();
    let text = read_text(&args.program)?;
    let (netlist, mut found, source) = if is_netlist(&args.program, &text) {
        let netlist = crate::program::load_text(&args.program, &text, args.entry.as_deref())?;
        // A netlist has no source to point into: the logic checks only,
        // reported without code frames.
        let mut found = trc_check::analyse(&netlist, args.cut);
        for d in &mut found {
            d.labels.clear();
        }
        (netlist, found, None)
    } else {
        let file = parse_source(&name, &text)?;
        let (program, netlist) = resolve_and_lower(&name, &text, &file, args.entry.as_deref())?;
        let found = warnings(&program, &netlist, args.cut, Budget::CHECK);
        let uses = trc_check::world::Uses::of(&file);
        (netlist, found, Some(uses))
    };
    let mut world_found = Vec::new();
    if let Some(path) = &args.world {
        let world_text = read_text(path)?;
        let world = trc_botworld::World::from_ron(&world_text)
            .map_err(|d| Failure::located(path.display().to_string(), &world_text, vec![d]))?;
        let uses = source.unwrap_or_default();
        found.extend(trc_check::world::check(
            &netlist,
            &trc_runner::Botworld(world.clone()),
            &uses,
        ));
        sort(&mut found);
        world_found = world.lints(&world_text);
        emit(
            &Source::at_line(path.display().to_string(), &world_text, 1),
            &world_found,
        )
        .map_err(stderr_failed)?;
    }
    emit(&Source::at_line(name.as_str(), &text, 1), &found).map_err(stderr_failed)?;
    let all = || found.iter().chain(&world_found);
    let errors = all().filter(|d| d.severity == Severity::Error).count();
    let warnings = all().filter(|d| d.severity == Severity::Warning).count();
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let summary = if errors + warnings == 0 {
        format!("{name}: no problems found")
    } else {
        format!(
            "{name}: {}, {}",
            plural(errors, "error"),
            plural(warnings, "warning")
        )
    };
    writeln!(std::io::stderr(), "{summary}").map_err(stderr_failed)?;
    Ok(if errors > 0 || (args.deny_warnings && warnings > 0) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
