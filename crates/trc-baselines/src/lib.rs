//! Baselines for benchmarks and oracles for tests; not part of the core and
//! never published.
//!
//! [`naive`] evaluates the naive semantic circuit straight from the syntax
//! tree, the oracle of the property tests. [`interp`] holds the tree-walking
//! interpreter and Katz's naive circuit that `trc bench --engine interp|naive`
//! and the benches compare against. [`frames`] generates the benches' input
//! frames from a fixed seed.

pub mod frames;
pub mod interp;
pub mod naive;
