//! The cross-engine tests, one binary (each test binary links the whole
//! dependency graph again, Cranelift included; one per crate keeps the
//! build short): every engine equal to the reference, the EISA chain equal
//! to the naive circuit, and no allocation per tick.

// Each test module uses its own part of the generators.
mod arith_netlists;
#[allow(dead_code)]
mod common;
mod eisa_matches_naive;
mod engines_match;
mod expr_programs;
mod jit_arith;
mod no_alloc;
mod state;
mod table_engines;
mod tables;
