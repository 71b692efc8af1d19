//! `trc compile`: the netlist as RON (default) or JSON.

use std::process::ExitCode;

use crate::CmdResult;
use crate::cli::{CompileArgs, NetlistFormat};
use crate::program::{load_and_warn, write_output};

pub fn run(args: &CompileArgs) -> CmdResult {
    let netlist = load_and_warn(&args.program, args.entry.as_deref(), 1.0, args.quiet)?;
    let text = match args.format {
        NetlistFormat::Ron => netlist.to_ron(),
        NetlistFormat::Json => netlist.to_json(),
    };
    write_output(args.output.as_deref(), &text)?;
    Ok(ExitCode::SUCCESS)
}
