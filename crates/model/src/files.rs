//! Output files written whole or not at all: the bytes go to a temporary file beside the target,
//! which is flushed, synced and renamed over the target only when everything was written.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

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

/// The temporary file beside `path` that [`write_whole`] writes first.
fn temp_beside(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Write `bytes` to `path` whole: to a temporary file beside it, flushed and synced, then renamed
/// over `path`. On any error the temporary file is removed and an existing `path` is untouched.
pub fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_beside(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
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
        if Path::new("/dev/zero").exists() {
            assert!(read_input(Path::new("/dev/zero")).is_err());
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
}
