//! The JIT's interface when the `jit` feature is off: neither the netlist
//! nor the table's index can be compiled, so [`JitEngine::new`] always
//! declines and [`engine`](super::engine) picks the chain engine.
//!
//! The types cannot be built (each holds an [`Infallible`]), so the JIT
//! engine's code that matches on them compiles unchanged and is never reached.
//!
//! [`JitEngine::new`]: super::JitEngine::new

use std::convert::Infallible;

use super::Actions;
use super::carry::StateReads;
use super::shape::Shape;
use crate::eval::EvalOptions;
use trc_ir::Netlist;

#[derive(Debug, Clone)]
pub(super) struct Jit {
    /// Present because the plans read it; never built.
    pub act: Vec<f64>,
    never: Infallible,
}

impl Jit {
    /// Always `None`: there is no code generator in this build.
    pub fn new(_: &Netlist, _: &Shape, _: &EvalOptions, _: StateReads) -> Option<Jit> {
        None
    }

    pub fn run(&mut self, _: &[f64], _: f64, _: &mut Actions) {
        match self.never {}
    }

    pub fn is_crisp(&self) -> bool {
        match self.never {}
    }

    pub fn hand(&mut self, _: &mut [f64]) {
        match self.never {}
    }

    pub fn updates(&self) -> bool {
        match self.never {}
    }

    pub fn fired(&self) -> &[u32] {
        match self.never {}
    }

    pub fn commands(&self) -> &[f64] {
        match self.never {}
    }

    pub fn goal(&self) -> f64 {
        match self.never {}
    }
}

#[derive(Debug, Clone)]
pub(super) struct Index {
    never: Infallible,
}

impl Index {
    /// Always `None`: the table finds its entry with interpreted compares.
    pub fn new(
        _: &Netlist,
        _: &[u32],
        _: &EvalOptions,
        _: Option<&Classes>,
        _: StateReads,
    ) -> Option<Index> {
        None
    }

    pub fn run(&mut self, _: &[f64], _: f64) -> usize {
        match self.never {}
    }

    pub fn commands(&self) -> &[f64] {
        match self.never {}
    }

    pub fn hand(&mut self, _: &mut [f64]) {
        match self.never {}
    }

    pub fn updates(&self) -> bool {
        match self.never {}
    }

    pub fn fault_words(&self) -> &[f64] {
        match self.never {}
    }
}

/// As the `jit` module's: the entries of a table grouped by the blocks
/// they fire.
#[derive(Debug, Clone)]
pub(super) struct Classes {
    pub of_entry: Vec<u32>,
    pub fired: Vec<Vec<u32>>,
}
