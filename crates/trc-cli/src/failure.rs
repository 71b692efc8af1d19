//! What a command returns: an exit code, or a failure on bad input that
//! `main` prints. It has a module of its own so that every command and
//! `main` depend on it, and no command depends on `main`.

use std::process::ExitCode;

/// A command's failure on bad input, printed to stderr by `main`; exit code 1.
#[derive(Debug)]
pub enum Failure {
    /// A message with no source text to point into (I/O, usage of values).
    Message(String),
    /// Diagnostics located in a text: a file, or one line of a stream.
    Diagnostics {
        name: String,
        text: String,
        first_line: usize,
        diagnostics: Vec<trc_diagnostics::Diagnostic>,
    },
}

impl Failure {
    pub fn message(text: impl Into<String>) -> Self {
        Failure::Message(text.into())
    }

    pub fn located(
        name: impl Into<String>,
        text: &str,
        diagnostics: Vec<trc_diagnostics::Diagnostic>,
    ) -> Self {
        Failure::Diagnostics {
            name: name.into(),
            text: text.to_string(),
            first_line: 1,
            diagnostics,
        }
    }
}

pub type CmdResult = Result<ExitCode, Failure>;
