//! `trc dot`: the program's circuit as Graphviz DOT, in EISA or naive form.

use std::process::ExitCode;

use crate::cli::{DotArgs, FormArg};
use crate::failure::CmdResult;
use crate::program::{load, write_output};

pub fn run(args: &DotArgs) -> CmdResult {
    let netlist = load(&args.program, args.entry.as_deref())?;
    let form = match args.form {
        FormArg::Eisa => trc_circuit::Form::Eisa,
        FormArg::Naive => trc_circuit::Form::Naive,
    };
    write_output(args.output.as_deref(), &trc_circuit::dot(&netlist, form))?;
    Ok(ExitCode::SUCCESS)
}
