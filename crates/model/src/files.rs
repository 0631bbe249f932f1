//! Input files read with bounds, and output files written whole or not at all.
//!
//! An output is checked when it enters ([`Output::file`], [`Output::dir`]) before any work starts,
//! staged while the command works ([`Outputs`]) and committed at the end, all outputs of a command
//! together or none of them:
//!
//! - a **regular file** (existing or new) is written to a temporary file beside it, flushed, synced
//!   and renamed over it at the commit;
//! - a **symbolic link** is followed (up to [`MAX_LINKS`] links): the file it names is written whole,
//!   with the temporary file in that file's directory; the link itself stays a link;
//! - any other **existing node** (a character or block device such as a null device, a FIFO) is
//!   never replaced: it is opened and written through at the commit, and a write error (ENOSPC on a
//!   full device) is an error naming the path. A FIFO blocks until it has a reader, as the shell's
//!   `>` does;
//! - a **directory** output (a flag that names a directory of files) is created if it is missing,
//!   with its parents; its files follow the rules above. A new directory is staged whole beside its
//!   target and renamed into place at the commit.
//!
//! The parent directory of a file output must exist and be writable; a socket, a directory where a
//! file is expected and a file where a directory is expected are refused before the work starts.
//! The commit writes the nodes first and renames the staged files after: a node that fails replaces
//! no file, and a command dropped before its commit (an error) leaves no temporary file and no new
//! output behind.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
/// A temporary file that removes itself when dropped ([`Output::temp_file`]; tempfile's).
pub use tempfile::TempPath;
use tempfile::{NamedTempFile, TempDir};

/// Largest input file the program reads (bytes): a URDF or trajectory file is kilobytes; anything
/// near this is not one.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Read a text input file: only a regular file (a FIFO, a device or a directory is an error, so
/// nothing blocks), at most [`MAX_INPUT_BYTES`], UTF-8 with an optional byte-order mark dropped.
pub fn read_input(path: &Path) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a FIFO, device or directory cannot be read as input)",
        ));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!(
                "{} bytes: larger than the {MAX_INPUT_BYTES}-byte input limit",
                meta.len()
            ),
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!("larger than the {MAX_INPUT_BYTES}-byte input limit"),
        ));
    }
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Most symbolic links followed from an output path to its file (as the kernel's ELOOP limit).
pub const MAX_LINKS: usize = 40;

/// What an output flag names: one file, or a directory that files are written into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// One file (`--csv FILE`, `--rrd FILE`, `--out FILE`).
    File,
    /// A directory of files (`--plots DIR`, `--csv DIR` of the suite, `montecarlo --out DIR`).
    Dir,
}

/// Whether an output error is the user's argument (checked before the work: exit code 2) or a
/// failure while writing (exit code 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFault {
    /// The path cannot be an output of this kind (missing parent, a directory, a socket, …).
    Argument,
    /// Writing, syncing or renaming failed (a full device, an I/O error).
    Write,
}

/// An output that cannot be checked or written: the path as the user gave it, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {why}", path.display())]
pub struct OutputError {
    /// The output path as given.
    pub path: PathBuf,
    /// What is wrong, in a few words.
    pub why: String,
    /// The user's argument, or a failed write.
    pub fault: OutputFault,
}

impl OutputError {
    fn argument(path: &Path, why: impl Into<String>) -> Self {
        OutputError {
            path: path.to_path_buf(),
            why: why.into(),
            fault: OutputFault::Argument,
        }
    }
    fn write(path: &Path, e: impl std::fmt::Display) -> Self {
        OutputError {
            path: path.to_path_buf(),
            why: e.to_string(),
            fault: OutputFault::Write,
        }
    }
}

/// Where a checked output goes, symbolic links resolved.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Target {
    /// A regular file, existing or new: written whole by a rename.
    Regular(PathBuf),
    /// An existing device or FIFO: written through, never replaced.
    Node(PathBuf),
    /// An existing directory.
    Dir(PathBuf),
    /// A directory to create, with its parents; `base` is its nearest existing ancestor.
    NewDir { path: PathBuf, base: PathBuf },
}

/// An output path checked before the work starts ([`Output::file`], [`Output::dir`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Output {
    given: PathBuf,
    target: Target,
}

/// Follow the symbolic links of `path` (the last component's; directories above are the
/// kernel's to follow) to the path of the file it names, existing or not.
fn resolve_links(given: &Path) -> Result<PathBuf, OutputError> {
    let mut p = given.to_path_buf();
    for _ in 0..=MAX_LINKS {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&p)
                    .map_err(|e| OutputError::argument(given, format!("reading the link: {e}")))?;
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(OutputError::argument(
        given,
        format!("more than {MAX_LINKS} symbolic links (a loop?)"),
    ))
}

/// The directory a file `p` lives in ("." for a bare name).
fn parent_of(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Check that a file can be created in `dir` (by creating and removing one): permissions, a
/// read-only or immutable directory and a full inode table all show here, before the work.
fn probe_writable(given: &Path, dir: &Path) -> Result<(), OutputError> {
    let probe = dir.join(format!(".lsms-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(OutputError::argument(
            given,
            format!("cannot write in {}: {e}", dir.display()),
        )),
    }
}

/// What kind of node `m` is, for error lines.
fn node_kind(m: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = m.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_file() {
        "a regular file"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

impl Output {
    /// Check `path` as a file output: a regular file or a new one in a writable directory, a
    /// device or a FIFO (written through), symbolic links followed.
    pub fn file(path: &Path) -> Result<Output, OutputError> {
        let to = resolve_links(path)?;
        let target = match std::fs::metadata(&to) {
            Ok(m) if m.is_file() => {
                probe_writable(path, &parent_of(&to))?;
                Target::Regular(to)
            }
            Ok(m) if m.is_dir() => {
                return Err(OutputError::argument(
                    path,
                    "is a directory; a file is expected here",
                ))
            }
            Ok(m) => {
                use std::os::unix::fs::FileTypeExt;
                if m.file_type().is_socket() {
                    return Err(OutputError::argument(
                        path,
                        "is a socket; it cannot be written",
                    ));
                }
                Target::Node(to)
            }
            // Missing, or a path through a file ("afile/x"): its directory says which.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                let dir = parent_of(&to);
                match std::fs::metadata(&dir) {
                    Ok(d) if d.is_dir() => {}
                    Ok(d) => {
                        return Err(OutputError::argument(
                            path,
                            format!("{} is {}, not a directory", dir.display(), node_kind(&d)),
                        ))
                    }
                    Err(_) => {
                        return Err(OutputError::argument(
                            path,
                            format!("the directory {} does not exist", dir.display()),
                        ))
                    }
                }
                probe_writable(path, &dir)?;
                Target::Regular(to)
            }
            Err(e) => return Err(OutputError::argument(path, e.to_string())),
        };
        Ok(Output {
            given: path.to_path_buf(),
            target,
        })
    }

    /// Check `path` as a directory output: an existing writable directory, or a new one (created
    /// with its parents at the commit) under a writable ancestor.
    pub fn dir(path: &Path) -> Result<Output, OutputError> {
        let to = resolve_links(path)?;
        let target = match std::fs::metadata(&to) {
            Ok(m) if m.is_dir() => {
                probe_writable(path, &to)?;
                Target::Dir(to)
            }
            Ok(m) => {
                return Err(OutputError::argument(
                    path,
                    format!("is {}; a directory is expected here", node_kind(&m)),
                ))
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                // The nearest existing ancestor must be a writable directory.
                let mut base = parent_of(&to);
                loop {
                    match std::fs::metadata(&base) {
                        Ok(m) if m.is_dir() => break,
                        Ok(m) => {
                            return Err(OutputError::argument(
                                path,
                                format!("{} is {}, not a directory", base.display(), node_kind(&m)),
                            ))
                        }
                        Err(e) => {
                            let up = parent_of(&base);
                            if up == base {
                                return Err(OutputError::argument(path, e.to_string()));
                            }
                            base = up;
                        }
                    }
                }
                probe_writable(path, &base)?;
                Target::NewDir { path: to, base }
            }
            Err(e) => return Err(OutputError::argument(path, e.to_string())),
        };
        Ok(Output {
            given: path.to_path_buf(),
            target,
        })
    }

    /// The path as the user gave it (for messages).
    pub fn path(&self) -> &Path {
        &self.given
    }

    /// Whether this output is a regular file (existing or new), as opposed to a device or FIFO
    /// written through, or a directory.
    pub fn is_regular_file(&self) -> bool {
        matches!(self.target, Target::Regular(_))
    }

    /// A new, empty temporary file for the content of this file output, that [`Outputs::adopt`]
    /// puts in place (it is removed when dropped): beside a regular file (so that the rename stays
    /// in its directory), in the system's temporary directory for a node (never beside it: that
    /// would put files into `/dev`).
    pub fn temp_file(&self) -> Result<TempPath, OutputError> {
        let name = |p: &Path| {
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "out".into())
        };
        let (dir, name) = match &self.target {
            Target::Regular(to) => (parent_of(to), name(to)),
            Target::Node(to) => (std::env::temp_dir(), format!("lsms-{}", name(to))),
            Target::Dir(_) | Target::NewDir { .. } => {
                return Err(OutputError::argument(
                    &self.given,
                    "is a directory; a file is expected here",
                ))
            }
        };
        // The mode of a file the shell's `>` would create (0666 less the umask), not tempfile's
        // private 0600: the output is the user's file.
        use std::os::unix::fs::PermissionsExt;
        tempfile::Builder::new()
            .prefix(&format!(".{name}.tmp-"))
            .permissions(std::fs::Permissions::from_mode(0o666))
            .tempfile_in(&dir)
            .map(NamedTempFile::into_temp_path)
            .map_err(|e| OutputError::write(&self.given, e))
    }

    /// The regular file this output resolves to, when it is one (symbolic links followed).
    pub fn regular_path(&self) -> Option<&Path> {
        match &self.target {
            Target::Regular(p) => Some(p),
            _ => None,
        }
    }
}

/// One staged output of an [`Outputs`] transaction; a temporary file or directory removes
/// itself when dropped.
#[derive(Debug)]
enum Staged {
    /// A written temporary file to rename onto its target.
    Rename {
        tmp: TempPath,
        to: PathBuf,
        given: PathBuf,
    },
    /// A written temporary file to copy into a node.
    Through {
        tmp: TempPath,
        to: PathBuf,
        given: PathBuf,
    },
    /// A staged new directory to rename onto its target (after creating its parents).
    NewDir {
        tmp: TempDir,
        to: PathBuf,
        given: PathBuf,
    },
}

/// The outputs of one command, staged while it works and committed together at its end
/// ([`Outputs::commit`]); dropped without a commit, it removes what it staged and leaves every
/// target as it was.
#[derive(Debug, Default)]
pub struct Outputs {
    staged: Vec<Staged>,
}

/// Write `bytes` to the open file `f`, flushed and synced.
fn write_synced(mut f: &std::fs::File, bytes: &[u8]) -> std::io::Result<()> {
    f.write_all(bytes)?;
    f.flush()?;
    f.sync_all()
}

impl Outputs {
    /// An empty transaction.
    pub fn new() -> Self {
        Self::default()
    }

    /// Take over `tmp`, a temporary file of [`Output::temp_file`] that the caller wrote (for
    /// example a recording streamed while the command worked): it is put in place at the commit,
    /// or removed if the transaction is dropped.
    pub fn adopt(&mut self, out: &Output, tmp: TempPath) -> Result<(), OutputError> {
        let given = out.given.clone();
        let staged = match &out.target {
            Target::Regular(to) => Staged::Rename {
                tmp,
                to: to.clone(),
                given,
            },
            Target::Node(to) => Staged::Through {
                tmp,
                to: to.clone(),
                given,
            },
            Target::Dir(_) | Target::NewDir { .. } => {
                return Err(OutputError::argument(
                    &out.given,
                    "is a directory; a file is expected here",
                ));
            }
        };
        self.staged.push(staged);
        Ok(())
    }

    /// Stage `bytes` as the whole content of the file output `out`.
    pub fn write(&mut self, out: &Output, bytes: &[u8]) -> Result<(), OutputError> {
        let tmp = out.temp_file()?;
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&tmp)
            .map_err(|e| OutputError::write(&out.given, e))?;
        write_synced(&f, bytes).map_err(|e| OutputError::write(&out.given, e))?;
        self.adopt(out, tmp)
    }

    /// Stage `bytes` as the file `name` in the directory output `dir`. A file of that name that
    /// exists in an existing directory follows the rules of a file output (a link is followed, a
    /// device written through).
    pub fn write_in(&mut self, dir: &Output, name: &str, bytes: &[u8]) -> Result<(), OutputError> {
        match &dir.target {
            Target::Dir(d) => {
                let file = Output::file(&d.join(name)).map_err(|mut e| {
                    e.path = dir.given.join(name);
                    e
                })?;
                self.write(&file, bytes)
            }
            Target::NewDir { path, base } => {
                let staged_dir = self.new_dir(dir, path, base)?;
                let at = dir.given.join(name);
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(staged_dir.join(name))
                    .map_err(|e| OutputError::write(&at, e))?;
                write_synced(&f, bytes).map_err(|e| OutputError::write(&at, e))
            }
            Target::Regular(_) | Target::Node(_) => Err(OutputError::argument(
                &dir.given,
                "is a file; a directory is expected here",
            )),
        }
    }

    /// The staged directory of the new directory output `path`, made on first use in `base`.
    fn new_dir(&mut self, dir: &Output, path: &Path, base: &Path) -> Result<PathBuf, OutputError> {
        if let Some(tmp) = self.staged.iter().find_map(|s| match s {
            Staged::NewDir { tmp, to, .. } if to == path => Some(tmp.path().to_path_buf()),
            _ => None,
        }) {
            return Ok(tmp);
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}.tmp-"))
            .tempdir_in(base)
            .map_err(|e| OutputError::write(&dir.given, e))?;
        let at = tmp.path().to_path_buf();
        self.staged.push(Staged::NewDir {
            tmp,
            to: path.to_path_buf(),
            given: dir.given.clone(),
        });
        Ok(at)
    }

    /// Put every staged output in place: the nodes are written through first (a failure there
    /// replaces no file), then the files and new directories are renamed onto their targets.
    pub fn commit(mut self) -> Result<(), OutputError> {
        // Nodes first: open without creating or truncating, copy, and keep the node.
        for s in &self.staged {
            if let Staged::Through { tmp, to, given } = s {
                let through = (|| {
                    let mut node = std::fs::OpenOptions::new().write(true).open(to)?;
                    let mut from = std::fs::File::open(tmp)?;
                    std::io::copy(&mut from, &mut node)?;
                    node.flush()
                })();
                through.map_err(|e| OutputError::write(given, e))?;
            }
        }
        let mut result = Ok(());
        for s in std::mem::take(&mut self.staged) {
            let done = match s {
                Staged::Rename { tmp, to, given } => tmp
                    .persist(&to)
                    .map(|_| ())
                    .map_err(|e| OutputError::write(&given, e.error)),
                Staged::NewDir { tmp, to, given } => {
                    let made = to
                        .parent()
                        .filter(|p| !p.as_os_str().is_empty())
                        .map_or(Ok(()), std::fs::create_dir_all)
                        .and_then(|()| std::fs::rename(tmp.path(), &to));
                    match made {
                        // Renamed: the directory is the target's now, not the stage's to remove.
                        Ok(()) => {
                            let _ = tmp.keep();
                            Ok(())
                        }
                        Err(e) => Err(OutputError::write(&given, e)),
                    }
                }
                // Written through above; the temporary file goes with it.
                Staged::Through { .. } => Ok(()),
            };
            if result.is_ok() {
                result = done;
            }
        }
        result
    }
}

/// Write `bytes` to the file output `path` whole (the rules of [`Output::file`]): a one-output
/// [`Outputs`] transaction.
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let out = Output::file(path)?;
    let mut outputs = Outputs::new();
    outputs.write(&out, bytes)?;
    outputs.commit()
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_are_read_and_a_byte_order_mark_is_dropped() {
        let dir = std::env::temp_dir().join(format!("lsms-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("t.csv");
        std::fs::write(&f, "\u{feff}t,theta0_deg\n").unwrap();
        assert_eq!(read_input(&f).unwrap(), "t,theta0_deg\n");
        let e = read_input(&dir).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        // A FIFO (private, never the machine's /dev) is refused without being opened.
        let fifo = dir.join("pipe");
        if std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
        {
            let e = read_input(&fifo).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("lsms-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.csv");
        write_whole(&target, b"old").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        write_whole(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // A target that is a directory cannot be replaced: the write fails, nothing is left behind.
        let sub = dir.join("sub");
        std::fs::create_dir_all(sub.join("x")).unwrap();
        assert!(write_whole(&sub, b"data").is_err());
        assert!(sub.join("x").is_dir());
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn outputs_commit_together_and_a_dropped_transaction_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("lsms-outputs-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.csv"), b"old a").unwrap();
        let a = Output::file(&dir.join("a.csv")).unwrap();
        let b = Output::file(&dir.join("b.csv")).unwrap();
        let figs = Output::dir(&dir.join("new/figs")).unwrap();
        assert!(a.is_regular_file() && b.is_regular_file() && !figs.is_regular_file());
        // Dropped before its commit: nothing replaced, nothing new, no temporary file.
        {
            let mut t = Outputs::new();
            t.write(&a, b"new a").unwrap();
            t.write(&b, b"new b").unwrap();
            t.write_in(&figs, "f.png", b"png").unwrap();
        }
        let names = |d: &Path| -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(d)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        assert_eq!(names(&dir), ["a.csv"]);
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), b"old a");
        // Committed: all of them, the new directory with its parents.
        let mut t = Outputs::new();
        t.write(&a, b"new a").unwrap();
        t.write(&b, b"new b").unwrap();
        t.write_in(&figs, "f.png", b"png").unwrap();
        t.write_in(&figs, "g.png", b"png2").unwrap();
        t.commit().unwrap();
        assert_eq!(names(&dir), ["a.csv", "b.csv", "new"]);
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), b"new a");
        assert_eq!(names(&dir.join("new/figs")), ["f.png", "g.png"]);
        // A directory output that is a file, and a file output that is a directory, are refused.
        let e = Output::dir(&dir.join("a.csv")).unwrap_err();
        assert_eq!(e.fault, OutputFault::Argument);
        assert!(e.to_string().contains("a directory is expected"), "{e}");
        let e = Output::file(&dir.join("new")).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        let e = Output::file(&dir.join("none/x.csv")).unwrap_err();
        assert!(e.to_string().contains("does not exist"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
