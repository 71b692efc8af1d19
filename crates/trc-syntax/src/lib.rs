//! The `.tr` language: grammar, syntax tree and parse diagnostics.
//!
//! [`parse`] turns source text into a [`File`] whose nodes carry byte spans,
//! or into one [`Diagnostic`] located at the first error. This crate does no
//! I/O and knows nothing of netlists, worlds or how diagnostics are printed.
//! The grammar itself lives in `grammar/tr.pest` at the repository root;
//! `grammar/tr_lean.pest` is the same language, shaped for building trees
//! fast (see the `parser` module). It earns its place by halving the parse
//! time of large programs; `docs/performance.md` ("Two grammars") has the
//! measurement and `examples/grammar_cost.rs` repeats it.

pub mod ast;
mod diagnose;
mod parser;
pub mod uses;

pub use ast::File;
pub use parser::{MAX_NESTING, parse};
pub use trc_diagnostics::{Diagnostic, Span};
pub use uses::Uses;
