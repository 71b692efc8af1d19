//! Evaluation of an EISA netlist, tick by tick, crisp or fuzzy.
//!
//! One interface, [`Engine`]: set up from a validated netlist, then
//! `step(inputs, time, &mut state)` per tick, where [`State`] holds what
//! survives a tick. Three engines implement it: the reference [`Evaluator`]
//! ([`eval`]), the machine-code [`JitEngine`] and the interpreted
//! [`ChainEngine`] ([`fast`]), equal to the reference to the bit; [`engine`]
//! picks the fastest that takes the netlist. Only this crate knows
//! Cranelift, and only with the `jit` feature (default on).

pub mod eval;
pub mod fast;
pub mod state;

pub use eval::{Blend, Engine, EvalOptions, Evaluator, Fault, Mode, TNorm};
pub use fast::{ChainEngine, JitEngine, engine};
pub use state::State;
