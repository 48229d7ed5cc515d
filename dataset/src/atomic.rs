//! Atomic file writes: the one way the project puts a finished file in place.
//!
//! A file is written under a unique temporary name in its own folder (so the rename is
//! atomic on one file system), then renamed over its final name. An error at any point
//! (a full disk, a file-size limit, a killed writer) leaves the final name untouched, and
//! the temporary file is removed when the write fails; only a process killed mid-write
//! leaves one behind, named `.NAME.XXXXXX.partial`, which readers never open.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A temporary file that is removed when dropped unless [`persist`]ed.
pub type TempFile = tempfile::NamedTempFile;

/// A temporary file in the folder of `path`: deleted when dropped, unless [`persist`]ed.
pub fn temp_beside(path: &Path) -> std::io::Result<TempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(".partial");
    // Output files are as readable as any other file the user makes (tempfile's default
    // is owner-only); the umask still applies.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(dir)
}

/// Moves a finished temporary file over `path`.
pub fn persist(tmp: TempFile, path: &Path) -> std::io::Result<()> {
    tmp.persist(path).map(|_| ()).map_err(|e| e.error)
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = temp_beside(path)?;
    tmp.write_all(bytes)?;
    tmp.flush()?;
    persist(tmp, path)
}

/// Writes a file through `fill` (which writes to the path it is given: a library that
/// opens files by name) atomically.
pub fn write_with<E>(
    path: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), WriteError<E>> {
    let tmp = temp_beside(path).map_err(WriteError::Io)?;
    fill(tmp.path()).map_err(WriteError::Fill)?;
    persist(tmp, path).map_err(WriteError::Io)
}

/// The error of [`write_with`]: the temporary file or the rename failed, or the writer did.
#[derive(Debug, thiserror::Error)]
pub enum WriteError<E> {
    /// Creating the temporary file or renaming it.
    #[error("{0}")]
    Io(std::io::Error),
    /// The writer.
    #[error("{0}")]
    Fill(E),
}

/// Whether `path` is a leftover temporary file of an interrupted write.
pub fn is_partial(path: &Path) -> bool {
    path.extension().is_some_and(|x| x == "partial")
}

/// Creates the folder `dir` (and its parents) and removes what interrupted writes left in
/// it; the error says which step failed.
pub fn prepare_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create the output folder: {e}"))?;
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    let list_err = |e: std::io::Error| format!("cannot list {name}/: {e}");
    for entry in std::fs::read_dir(dir).map_err(list_err)? {
        let path = entry.map_err(list_err)?.path();
        if is_partial(&path) {
            std::fs::remove_file(&path)
                .map_err(|e| format!("cannot remove {}: {e}", path.display()))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_the_file_whole_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("report.json");
        write(&p, b"first").unwrap();
        write(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("report.json")]);
    }

    #[test]
    fn two_files_of_one_stem_never_share_a_temporary() {
        // report.json and report.md once both went through report.partial.
        let dir = tempfile::tempdir().unwrap();
        let a = temp_beside(&dir.path().join("report.json")).unwrap();
        let b = temp_beside(&dir.path().join("report.md")).unwrap();
        assert_ne!(a.path(), b.path());
        assert!(is_partial(a.path()) && is_partial(b.path()));
    }

    #[test]
    fn a_failed_writer_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("model.safetensors");
        write(&p, b"old").unwrap();
        let r = write_with(&p, |tmp| {
            std::fs::write(tmp, b"half")?;
            Err::<(), std::io::Error>(std::io::Error::other("disk full"))
        });
        assert!(matches!(r, Err(WriteError::Fill(_))));
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn written_files_are_not_owner_only() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write(&p, b"{}").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode();
        assert_ne!(mode & 0o044, 0, "mode {mode:o}");
    }
}
