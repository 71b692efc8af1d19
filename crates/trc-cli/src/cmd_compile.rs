//! `trc compile`: the netlist as RON (default) or JSON.

use std::process::ExitCode;

use crate::CmdResult;
use crate::cli::{CompileArgs, NetlistFormat};
use crate::program::{load, write_output};

pub fn run(args: &CompileArgs) -> CmdResult {
    let netlist = load(&args.program, args.entry.as_deref())?;
    let text = match args.format {
        NetlistFormat::Ron => netlist.to_ron(),
        NetlistFormat::Json => netlist.to_json(),
    };
    write_output(args.output.as_deref(), &text)?;
    Ok(ExitCode::SUCCESS)
}
