//! End-to-end tests of the `trc` binary and data-driven snapshot suites.
//!
//! One test binary with modules, as ripgrep does: each module drives the real
//! binary through `CARGO_BIN_EXE_trc` or the libraries directly.

mod bad;
mod bench;
mod blocks;
mod bottles;
mod check;
mod compile_eval;
mod dot;
mod examples;
mod fuzz;
mod help_examples;
mod netlists;
mod output;
mod percepts;
mod plot;
mod readme;
mod run;
mod state;
mod sweep;
mod tables;
mod util;
mod values;
