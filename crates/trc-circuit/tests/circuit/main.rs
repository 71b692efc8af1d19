//! trc-circuit's integration tests, one binary (each test binary links the
//! whole dependency graph again; one per crate keeps the build short).

mod graphviz;
mod growth;
mod snapshots;
