//! Writing a file all or nothing: into a temporary file beside it, synced, then renamed over
//! the target. This mirrors `limp_mesh::write_atomic` (same temporary names, same guarantees)
//! because this crate depends on no other crate of the workspace.

use std::fs::{self, File, OpenOptions};
use std::io::{self, ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of the threads of one process (the PID tells processes
/// apart).
static NEXT_TEMPORARY: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` through `.NAME.PID-N.tmp` in the same folder, synced before it is
/// renamed over `path`; on any error the temporary file is removed and `path` is untouched. A
/// replaced file keeps its permissions, a symbolic link is followed, and a path that is no
/// regular file (`/dev/null`) is written in place.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let target = match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    };
    let existing = fs::metadata(&target).ok();
    if existing.as_ref().is_some_and(|m| !m.is_file() && !m.is_dir()) {
        return File::create(&target)?.write_all(bytes);
    }
    let (temporary, mut file) = create_temporary(&target)?;
    let result = (|| {
        file.write_all(bytes)?;
        if let Some(metadata) = existing.as_ref().filter(|m| m.is_file()) {
            file.set_permissions(metadata.permissions())?;
        }
        // Synced before the rename, so the new name never points at data not on disk.
        file.sync_all()?;
        drop(file);
        fs::rename(&temporary, &target)
    })();
    if result.is_err() {
        // Best effort: the write already failed, and its error is the one to report.
        let _ = fs::remove_file(&temporary);
    }
    result
}

fn create_temporary(target: &Path) -> io::Result<(PathBuf, File)> {
    let name = target.file_name().ok_or_else(|| {
        io::Error::new(ErrorKind::InvalidInput, "the path names no file (it ends in `..`)")
    })?;
    let folder = match target.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    // A name can only exist already when a process of the same PID was killed mid-write.
    let mut attempts = 0;
    loop {
        let n = NEXT_TEMPORARY.fetch_add(1, Ordering::Relaxed);
        let mut temporary_name = std::ffi::OsString::from(".");
        temporary_name.push(name);
        temporary_name.push(format!(".{}-{n}.tmp", std::process::id()));
        let temporary = folder.join(temporary_name);
        match OpenOptions::new().write(true).create_new(true).open(&temporary) {
            Ok(file) => return Ok((temporary, file)),
            Err(error) if error.kind() == ErrorKind::AlreadyExists && attempts < 16 => {
                attempts += 1;
            }
            Err(error) => return Err(error),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn replaces_a_file_or_leaves_it_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("limp-render-file-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(dir.join("folder/inside")).unwrap();
        let path = dir.join("out.png");
        fs::write(&path, b"old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        // A file cannot be renamed over a non-empty folder: the rename fails, and the
        // temporary file goes.
        assert!(write_atomic(&dir.join("folder"), b"data").is_err());
        assert_eq!(listing(&dir), ["folder", "out.png"]);
        fs::remove_dir_all(dir).unwrap();
    }
}
