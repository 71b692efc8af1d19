//! The netlist IR: a flat EISA netlist of hash-consed gates, its RON and
//! JSON file formats, and the validation that locates a bad file's error.
//!
//! The netlist knows no syntax and no evaluation: lowering (`trc-lower`)
//! produces it, evaluation (`trc-eval`) and analysis (`trc-check`,
//! `trc-circuit`) read it. Percepts are named inputs and actions are named
//! channels. Nothing here does I/O.

mod ir;
mod locate;
pub mod rows;

pub use ir::*;
