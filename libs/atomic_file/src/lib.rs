//! Atomic file output: every file valvetrack writes goes through here, so a crash, a
//! full disk or a killed process never leaves a half-written file under its final name.
//!
//! The content is written to a temporary file in the destination directory (same file
//! system, so the rename is atomic), flushed to disk, renamed over the destination, and
//! the directory entry is synced. The file gets mode 0644 less the umask, like any file a
//! program creates (tempfile's default, 0600, would hide outputs from lab colleagues).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Writes a file atomically; `write` produces its content.
pub fn write_with(path: &Path, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("output");
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".partial");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir)?;
    {
        let mut out = BufWriter::new(tmp.as_file());
        write(&mut out)?;
        out.flush()?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(dir);
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |w| w.write_all(bytes))
}

/// Removes the temporary files that writers killed mid-write (SIGKILL, power loss) left in
/// `dir` (not its subdirectories): the `.NAME.XXXXXX.partial` files of [`write_with`], which a
/// live writer never leaves behind. A run that re-writes a directory calls it first, so the
/// directory ends up as a clean run leaves it. A writer still running there (a worker presumed
/// dead) loses its temporary file and its rename fails with an error; no final name is ever
/// touched. Returns the paths removed; a missing `dir` has none.
pub fn remove_leftovers(dir: &Path) -> io::Result<Vec<std::path::PathBuf>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let mut removed = Vec::new();
    for entry in entries {
        let entry = entry?;
        let name = entry.file_name();
        let is_leftover = name.to_str().is_some_and(|n| n.starts_with('.') && n.ends_with(".partial"));
        if is_leftover && entry.file_type()?.is_file() {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => removed.push(entry.path()),
                // Gone meanwhile (its writer finished or another run removed it): nothing left.
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
    }
    removed.sort();
    Ok(removed)
}

/// Makes the rename durable. Best effort: some file systems refuse to open or sync
/// a directory, and the file itself is already complete either way.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_replaces_and_leaves_no_temporary_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_bytes(&p, b"first").unwrap();
        write_bytes(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
    }

    #[test]
    fn failed_write_keeps_the_old_file_and_no_partial_one() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.bin");
        write_bytes(&p, b"old").unwrap();
        let err = write_with(&p, |w| {
            w.write_all(b"half of the new")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk full");
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn files_are_readable_by_others_like_any_created_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.txt");
        write_bytes(&p, b"x").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        // 0666 less a umask that at least keeps the owner's read/write.
        assert_eq!(mode & 0o600, 0o600);
        assert_eq!(mode & 0o111, 0, "no execute bits");
        assert!(mode & 0o044 != 0 || mode == 0o600, "mode {mode:o}");
    }

    #[test]
    fn leftovers_of_a_killed_writer_are_removed_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        write_bytes(&dir.path().join("report.json"), b"{}").unwrap();
        // What a writer killed between its first byte and its rename leaves.
        let tmp = tempfile::Builder::new().prefix(".mesh.vtk.").suffix(".partial").tempfile_in(dir.path()).unwrap();
        let (_, leftover) = tmp.keep().unwrap();
        std::fs::write(dir.path().join(".hidden"), b"kept").unwrap();
        std::fs::write(dir.path().join("x.partial"), b"kept: not hidden, not ours").unwrap();
        std::fs::create_dir(dir.path().join(".d.partial")).unwrap();
        assert_eq!(remove_leftovers(dir.path()).unwrap(), vec![leftover]);
        let mut names: Vec<_> =
            std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        assert_eq!(names, [".d.partial", ".hidden", "report.json", "x.partial"]);
        assert_eq!(remove_leftovers(&dir.path().join("absent")).unwrap(), Vec::<std::path::PathBuf>::new());
    }

    #[test]
    fn a_writer_whose_temporary_file_was_removed_fails_and_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("late.bin");
        let err = write_with(&p, |w| {
            w.write_all(b"data")?;
            w.flush()?;
            remove_leftovers(dir.path()).map(|_| ())
        })
        .unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::NotFound, "{err}");
        assert!(!p.exists());
    }

    #[test]
    fn missing_directory_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        assert!(write_bytes(&dir.path().join("no/such/dir/x"), b"x").is_err());
    }
}
