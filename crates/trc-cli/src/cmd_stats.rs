//! `trc stats`: circuit size in both forms, as a table or one JSON object.

use std::process::ExitCode;

use crate::cli::StatsArgs;
use crate::failure::CmdResult;
use crate::program::{load, write_output};

pub fn run(args: &StatsArgs) -> CmdResult {
    let netlist = load(&args.program, args.entry.as_deref())?;
    let stats = trc_circuit::stats(&netlist);
    let text = if args.json {
        let mut line = stats.to_json();
        line.push('\n');
        line
    } else {
        stats.to_table()
    };
    write_output(None, &text)?;
    Ok(ExitCode::SUCCESS)
}
