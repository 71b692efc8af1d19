//! Evaluation of an EISA netlist, tick by tick, crisp or fuzzy.
//!
//! [`eval`] is the reference evaluator (T-norms, blending); [`fast`] is the
//! evaluator the runner uses, equal to the reference to the bit. Only this
//! crate knows Cranelift, and only with the `jit` feature (default on).

pub mod eval;
pub mod fast;

pub use eval::{Blend, EvalOptions, Evaluator, Mode, TNorm};
pub use fast::{FastEvaluator, Strategy};
