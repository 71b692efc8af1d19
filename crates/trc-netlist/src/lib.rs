//! From a resolved T-R program to a flat EISA netlist, and its evaluation.
//!
//! Phases, in order: [`resolve`] (names, arity, recursion, entry) ->
//! [`lower`] (instances, EISA blocks, hash-consed gates) -> [`eval`]
//! (one [`Engine`] interface: crisp or fuzzy, T-norms, blending; the
//! reference and the [`fast`] engines). [`naive`] evaluates the naive
//! semantic circuit straight from the syntax tree, as an oracle for tests and
//! a baseline for benchmarks.
//!
//! The netlist knows no world: percepts are named inputs and actions are
//! named channels. Nothing here does I/O.

pub mod eval;
pub mod fast;
pub mod frames;
pub mod interp;
pub mod ir;
pub mod json_frame;
mod locate;
pub mod lower;
pub mod naive;
pub mod resolve;

pub use eval::{Blend, Engine, EvalOptions, Evaluator, Mode, State, TNorm};
pub use fast::{ChainEngine, JitEngine, engine};
pub use ir::Netlist;
pub use trc_diagnostics::Diagnostic;

/// Parses, resolves and lowers `text`; `entry` overrides the entry sequence.
pub fn compile(text: &str, entry: Option<&str>) -> Result<Netlist, Vec<Diagnostic>> {
    let file = trc_syntax::parse(text).map_err(|d| vec![d])?;
    let program = resolve::resolve(&file, entry)?;
    lower::lower(&program, text)
}
