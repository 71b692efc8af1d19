//! From a parsed T-R program to a flat EISA netlist.
//!
//! Phases, in order: [`resolve`] (names, arity, recursion, entry) ->
//! [`lower`] (instances, EISA blocks, hash-consed gates). The result is a
//! [`Netlist`](trc_ir::Netlist); evaluating it is `trc-eval`'s job.

pub mod items;
pub mod lower;
pub mod resolve;
pub mod vars;

use trc_diagnostics::Diagnostic;
use trc_ir::Netlist;

/// Parses, resolves and lowers `text`; `entry` overrides the entry sequence.
pub fn compile(text: &str, entry: Option<&str>) -> Result<Netlist, Vec<Diagnostic>> {
    let file = trc_syntax::parse(text).map_err(|d| vec![d])?;
    let program = resolve::resolve(&file, entry)?;
    lower::lower(&program, text)
}
