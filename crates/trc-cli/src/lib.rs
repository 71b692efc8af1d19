//! The library half of `trc`: what both the binary and the integration
//! tests use. Only the JSON frame reader of `trc eval` lives here; the
//! commands themselves stay in the binary.

pub mod json_frame;
