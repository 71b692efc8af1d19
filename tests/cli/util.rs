//! A small command builder for running the real `trc` binary.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The repository root (two levels above the CLI crate's manifest).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("repository root")
}

pub struct Output {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `trc ARGS` in the repository root with `stdin` piped in.
pub fn trc(args: &[&str], stdin: &str) -> Output {
    trc_bytes(args, stdin.as_bytes())
}

/// [`trc`] with stdin given as bytes, which need not be UTF-8.
pub fn trc_bytes(args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trc"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("trc starts");
    let mut pipe = child.stdin.take().expect("stdin");
    let input = stdin.to_vec();
    let writer = std::thread::spawn(move || {
        let _ = pipe.write_all(&input);
    });
    let out = child.wait_with_output().expect("trc runs");
    writer.join().expect("stdin writer");
    Output {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(out.stderr).expect("utf-8 stderr"),
    }
}

/// A fresh temporary directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A worked example of `docs/language.md`: the text of the section headed
/// `### Worked example: NAME` (from the heading on), and its first two code
/// blocks (the program, then the example that runs it).
pub fn worked_example(name: &str) -> (String, [String; 2]) {
    let docs = std::fs::read_to_string(root().join("docs/language.md")).unwrap();
    let heading = format!("### Worked example: {name}");
    let section = &docs[docs.find(&heading).expect("the section")..];
    let blocks: Vec<&str> = section.split("```\n").skip(1).step_by(2).take(2).collect();
    (
        section.to_string(),
        [blocks[0].to_string(), blocks[1].to_string()],
    )
}

/// A program's lines as the docs show it: without trailing blanks, empty
/// lines or comment lines.
pub fn code_lines(text: &str) -> Vec<String> {
    text.lines()
        .map(str::trim_end)
        .filter(|l| !l.is_empty() && !l.trim_start().starts_with("//"))
        .map(String::from)
        .collect()
}

/// The line a worked example's section says its example `prints `…``.
pub fn printed_line(section: &str) -> &str {
    section
        .split("prints `")
        .nth(1)
        .and_then(|s| s.split('`').next())
        .expect("the printed line")
}
