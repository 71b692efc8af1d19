//! Reading a PROGRAM argument (a `.tr` source or a compiled netlist) and
//! writing outputs whole or not at all.

use std::io::Write;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

use trc_diagnostics::{Diagnostic, offset_of};
use trc_ir::Netlist;

use crate::failure::Failure;

/// Reads a file as UTF-8, with a located message on failure.
pub fn read_text(path: &Path) -> Result<String, Failure> {
    let bytes = std::fs::read(path)
        .map_err(|e| Failure::message(format!("error: cannot read `{}`: {e}", path.display())))?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
        let d = Diagnostic::error("the file is not valid UTF-8")
            .with_code("E0006")
            .with_primary(offset..offset + 1, "invalid byte here")
            .with_help("save the file as UTF-8");
        Failure::located(path.display().to_string(), &text, vec![d])
    })
}

/// Whether `text` at `path` is a netlist rather than `.tr` source: by
/// extension, else by its first character (`(` for RON, `{` for JSON; no
/// `.tr` file can start with either).
pub fn is_netlist(path: &Path, text: &str) -> bool {
    match path.extension().and_then(|e| e.to_str()) {
        Some("ron" | "json") => true,
        Some("tr") => false,
        _ => matches!(text.trim_start().chars().next(), Some('(' | '{')),
    }
}

/// Compiles or reads the program at `path`.
pub fn load(path: &Path, entry: Option<&str>) -> Result<Netlist, Failure> {
    let text = read_text(path)?;
    load_text(path, &text, entry)
}

/// Compiles or reads `text`, the contents of the program at `path`.
pub fn load_text(path: &Path, text: &str, entry: Option<&str>) -> Result<Netlist, Failure> {
    let name = path.display().to_string();
    if is_netlist(path, text) {
        let netlist = Netlist::from_text(text).map_err(|e| {
            let at = offset_of(text, e.line.max(1), e.column.max(1));
            let d = Diagnostic::error(format!("not a valid netlist: {}", e.message))
                .with_code("E0007")
                .with_primary(at..at, "here")
                .with_help("netlists are written by `trc compile`; recompile the `.tr` program");
            Failure::located(name.clone(), text, vec![d])
        })?;
        if let Some(entry) = entry
            && entry != netlist.entry
        {
            return Err(Failure::message(format!(
                "error: `{name}` is a netlist compiled for entry `{}`, not `{entry}`\n  \
                 = help: recompile the `.tr` program with `--entry {entry}`",
                netlist.entry
            )));
        }
        return Ok(netlist);
    }
    trc_lower::compile(text, entry).map_err(|diags| Failure::located(name, text, diags))
}

/// Parses `.tr` source, with a located failure.
pub fn parse_source(name: &str, text: &str) -> Result<trc_syntax::File, Failure> {
    trc_syntax::parse(text).map_err(|d| Failure::located(name, text, vec![d]))
}

/// Resolves and lowers a parsed program, keeping the resolved view (which
/// `trc check`'s lints need) beside the netlist.
pub fn resolve_and_lower<'a>(
    name: &str,
    text: &str,
    file: &'a trc_syntax::File,
    entry: Option<&str>,
) -> Result<(trc_lower::resolve::Program<'a>, Netlist), Failure> {
    let program =
        trc_lower::resolve::resolve(file, entry).map_err(|d| Failure::located(name, text, d))?;
    let netlist =
        trc_lower::lower::lower(&program, text).map_err(|d| Failure::located(name, text, d))?;
    Ok((program, netlist))
}

/// A program as [`load_and_warn`] read it.
pub struct Loaded {
    pub netlist: Netlist,
    /// The program's text and the name it is shown under, for diagnostics.
    pub name: String,
    pub text: String,
    /// The syntax tree of a `.tr` source; `None` for a netlist, which has no
    /// spans. `trc run` locates binding errors with it.
    pub file: Option<trc_syntax::File>,
}

/// Like [`load`], and for a `.tr` source also prints `trc check`'s warnings
/// for a run in `mode` (crisp threshold `cut`) to stderr unless `quiet`. The source is parsed
/// once, here; what later steps need of it comes back in [`Loaded`].
pub fn load_and_warn(
    path: &Path,
    entry: Option<&str>,
    mode: trc_eval::Mode,
    cut: f64,
    quiet: bool,
) -> Result<Loaded, Failure> {
    let text = read_text(path)?;
    let name = path.display().to_string();
    if is_netlist(path, &text) {
        let netlist = load_text(path, &text, entry)?;
        return Ok(Loaded {
            netlist,
            name,
            text,
            file: None,
        });
    }
    let file = parse_source(&name, &text)?;
    let (program, netlist) = resolve_and_lower(&name, &text, &file, entry)?;
    if !quiet {
        let warnings = trc_check::policy::compile_warnings(&program, &netlist, mode, cut);
        trc_report::emit(
            &trc_report::Source::at_line(name.as_str(), &text, 1),
            &warnings,
        )
        .map_err(stderr_failed)?;
    }
    Ok(Loaded {
        netlist,
        name,
        text,
        file: Some(file),
    })
}

/// Writes `content` to `path` (see [`write_output_with`]), or to stdout when
/// `path` is `None`.
pub fn write_output(path: Option<&Path>, content: &str) -> Result<(), Failure> {
    write_output_with(path, |out| out.write_all(content.as_bytes()))
}

/// [`write_output`] of what `write` writes, streamed rather than built first.
///
/// A regular file (or a new one) is written whole or not at all: a temporary
/// file beside it, given the old file's mode and owner, is renamed over it. A
/// symlink is followed, so the link stays and its target gets the output.
/// Anything else (a FIFO, a device such as `/dev/null`) is written straight
/// into: a rename would replace the FIFO or the device node itself.
pub fn write_output_with(
    path: Option<&Path>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Failure> {
    let Some(path) = path else {
        let mut out = std::io::stdout().lock();
        return write(&mut out)
            .and_then(|()| out.flush())
            .or_else(ignore_broken_pipe);
    };
    write_file(path, write)
        .map_err(|e| Failure::message(format!("error: cannot write `{}`: {e}", path.display())))
}

fn write_file(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    // What the path finally names, as the kernel resolves it: that also
    // covers links no path can spell, such as `/dev/stdout` on a pipe.
    let existing = match std::fs::metadata(path) {
        Ok(meta) => Some(meta),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(e),
    };
    if let Some(meta) = existing.as_ref().filter(|m| !m.is_file()) {
        if meta.is_dir() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "it is a directory",
            ));
        }
        let mut file = std::fs::OpenOptions::new().write(true).open(path)?;
        return write(&mut file).and_then(|()| file.flush());
    }
    // A regular file or a new one: the temporary file must lie beside the
    // symlinks' final target, so that the rename replaces the target.
    let target = follow_symlinks(path)?;
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let prefix = format!(
        ".{}.",
        target.file_name().unwrap_or_default().to_string_lossy()
    );
    // A new file gets the mode any other tool would give it (0666 less the
    // umask); tempfile's default, 0600, is for secrets.
    let mut tmp = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".trc.tmp")
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir)
        // tempfile names its own random file in the error: say what the
        // user can act on instead.
        .map_err(|e| {
            let why = match std::fs::metadata(dir) {
                Err(_) => no_directory(dir),
                Ok(_) => format!("cannot create a file in `{}`: {}", dir.display(), e.kind()),
            };
            std::io::Error::new(e.kind(), why)
        })?;
    if let Some(meta) = &existing {
        // The replacement keeps the old file's mode exactly (the umask would
        // otherwise narrow it) and, where we may, its owner and group.
        tmp.as_file().set_permissions(meta.permissions())?;
        let _ = std::os::unix::fs::fchown(tmp.as_file(), Some(meta.uid()), Some(meta.gid()));
    }
    let file = tmp.as_file_mut();
    write(file)?;
    file.flush()?;
    file.sync_all()?;
    // On error the temporary file is dropped, which deletes it.
    tmp.persist(&target).map_err(|e| e.error)?;
    Ok(())
}

fn no_directory(dir: &Path) -> String {
    format!("there is no directory `{}`", dir.display())
}

/// The error [`write_output`] would end with when `path`'s directory is
/// not there, said before a long command rather than after it.
pub fn check_output_dir(path: &Path) -> Result<(), Failure> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) if !dir.is_dir() => Err(Failure::message(format!(
            "error: cannot write `{}`: {}",
            path.display(),
            no_directory(dir)
        ))),
        _ => Ok(()),
    }
}

/// The path a chain of symlinks ends at (which need not exist yet).
fn follow_symlinks(path: &Path) -> std::io::Result<PathBuf> {
    // As many links as Linux follows before it gives up with ELOOP.
    const MAX_LINKS: usize = 40;
    let mut current = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let link = std::fs::read_link(&current)?;
                current = match current.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            Ok(_) => return Ok(current),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(current),
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// A closed pipe (`trc ... | head`) ends output quietly, as other Unix tools
/// do; any other error writing stdout is exit 1.
pub fn ignore_broken_pipe(e: std::io::Error) -> Result<(), Failure> {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Ok(())
    } else {
        Err(Failure::message(format!("error: cannot write output: {e}")))
    }
}

/// The failure for an error writing to stderr. `main` still tries to print
/// it, which fails the same way; what remains is exit 1.
pub fn stderr_failed(e: std::io::Error) -> Failure {
    Failure::message(format!("error: cannot write to stderr: {e}"))
}

/// The name the embedded default world goes by in messages: the file it is
/// built from, which `--world` can be given too.
pub const DEFAULT_WORLD_NAME: &str = "programs/botworld.ron";

/// The world of `--world FILE`, or the embedded default, with the name
/// messages call it by.
pub fn load_world(path: Option<&Path>) -> Result<(trc_botworld::World, String), Failure> {
    match path {
        None => Ok((
            trc_botworld::World::default_world(),
            DEFAULT_WORLD_NAME.to_string(),
        )),
        Some(path) => {
            let text = read_text(path)?;
            let name = path.display().to_string();
            let world = trc_botworld::World::from_ron(&text)
                .map_err(|d| Failure::located(name.clone(), &text, vec![d]))?;
            Ok((world, name))
        }
    }
}
