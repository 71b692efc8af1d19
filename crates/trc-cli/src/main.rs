//! `trc`: the command-line front end.
//!
//! Only this crate knows clap, reads files and renders diagnostics. Every
//! command returns an exit code or a [`Failure`]; `main` maps them to the
//! contract's exit codes (0 success, 1 bad input, 2 bad usage, 3 goal not
//! reached) in one place.

mod cli;
mod cmd_bench;
mod cmd_check;
mod cmd_compile;
mod cmd_dot;
mod cmd_eval;
mod cmd_run;
mod cmd_stats;
mod program;
mod report;

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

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

/// The compiler recurses over condition nesting (bounded by the parser's and
/// lowering's limits); a large stack makes those limits, not the platform's
/// default stack, the only bound.
const STACK_SIZE: usize = 256 * 1024 * 1024;

/// Prints clap's help, version or usage error, with its exit code (0 or 2).
/// Unlike `clap::Error::exit`, a failed write of help or version to stdout is
/// exit 1, as for every other command's output; a closed pipe is still 0.
fn usage(e: &clap::Error) -> ExitCode {
    let code = u8::try_from(e.exit_code()).unwrap_or(2);
    let printed = e.print().and_then(|()| std::io::stdout().flush());
    match printed {
        Err(err) if !e.use_stderr() && err.kind() != std::io::ErrorKind::BrokenPipe => {
            let _ = writeln!(std::io::stderr(), "error: cannot write output: {err}");
            ExitCode::from(1)
        }
        _ => ExitCode::from(code),
    }
}

fn main() -> ExitCode {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return usage(&e),
    };
    let worker = std::thread::Builder::new()
        .name("trc".into())
        .stack_size(STACK_SIZE)
        .spawn(move || cli::dispatch(args));
    let result = match worker {
        Ok(handle) => handle.join(),
        Err(e) => {
            // Writes to stderr are allowed to fail here and below: the exit
            // code is 1 either way, and there is nowhere else to report to.
            let _ = writeln!(
                std::io::stderr(),
                "error: cannot start the compiler thread: {e}"
            );
            return ExitCode::from(1);
        }
    };
    match result {
        Ok(Ok(code)) => code,
        Ok(Err(Failure::Message(message))) => {
            let _ = writeln!(std::io::stderr(), "{}", message.trim_end());
            ExitCode::from(1)
        }
        Ok(Err(Failure::Diagnostics {
            name,
            text,
            first_line,
            diagnostics,
        })) => {
            let _ = report::emit(
                &report::Source::at_line(name, &text, first_line),
                &diagnostics,
            );
            ExitCode::from(1)
        }
        // A panic is a bug in trc; the panic hook has printed it.
        Err(_) => ExitCode::from(101),
    }
}
