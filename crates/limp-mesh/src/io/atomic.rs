//! Writing a file all or nothing: into a temporary file beside it, flushed and synced, then
//! renamed over the target, so a failed write (a full disk, a file-size limit, an error of the
//! caller's) leaves an existing file as it was and no temporary file behind.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of the threads of one process (the PID tells processes
/// apart).
static NEXT_TEMPORARY: AtomicU64 = AtomicU64::new(0);

/// Writes the file at `path` through `write`, all or nothing.
///
/// `write` fills a buffered temporary file in the folder of `path` (named
/// `.NAME.PID-N.tmp`, so processes and threads never collide); the file is then flushed,
/// synced to disk and renamed over `path`. Readers of `path` see either the old file or the
/// complete new one. When anything fails — `write`'s own error included — the temporary file
/// is removed and `path` is untouched. A replaced file keeps its permissions.
///
/// A symbolic link is followed (its target is replaced, not the link), and a `path` that is
/// neither a regular file nor absent (`/dev/null`, a FIFO) cannot be renamed over: it is
/// written in place.
///
/// I/O errors do not carry the path; callers add it.
///
/// ```
/// use std::io::Write;
///
/// let path = std::env::temp_dir().join(format!("limp-mesh-doc-{}.txt", std::process::id()));
/// limp_mesh::write_atomic(&path, |file| file.write_all(b"complete"))?;
/// // A failed write leaves the previous file as it was.
/// let failed = limp_mesh::write_atomic(&path, |file| {
///     file.write_all(b"half")?;
///     Err(std::io::Error::other("the caller gives up"))
/// });
/// assert!(failed.is_err());
/// assert_eq!(std::fs::read(&path)?, b"complete");
/// # std::fs::remove_file(&path)?;
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_atomic<E: From<io::Error>>(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
) -> Result<(), E> {
    write_atomic_with(path.as_ref(), write, E::from)
}

/// [`write_atomic`] with the conversion of its own I/O errors given (for error types that
/// want the path, or have no `From<io::Error>`).
pub(crate) fn write_atomic_with<E>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
    io_error: impl Fn(io::Error) -> E,
) -> Result<(), E> {
    let target = resolve_link(path);
    let existing = fs::metadata(&target).ok();
    if let Some(metadata) = &existing
        && !metadata.is_file()
        && !metadata.is_dir()
    {
        // A device or a FIFO: there is no file to replace, only a stream to write.
        let mut writer = BufWriter::new(File::create(&target).map_err(&io_error)?);
        write(&mut writer)?;
        return writer.flush().map_err(io_error);
    }
    let (temporary, file) = create_temporary(&target).map_err(&io_error)?;
    let result = fill_and_rename(file, &temporary, &target, existing.as_ref(), write, &io_error);
    if result.is_err() {
        // Best effort: the write already failed, and its error is the one to report.
        let _ = fs::remove_file(&temporary);
    }
    result
}

fn fill_and_rename<E>(
    file: File,
    temporary: &Path,
    target: &Path,
    existing: Option<&fs::Metadata>,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
    io_error: &impl Fn(io::Error) -> E,
) -> Result<(), E> {
    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    let file = writer.into_inner().map_err(|error| io_error(error.into_error()))?;
    if let Some(metadata) = existing.filter(|m| m.is_file()) {
        file.set_permissions(metadata.permissions()).map_err(io_error)?;
    }
    // Synced before the rename: otherwise a crash soon after could leave the new name
    // pointing at a file whose data never reached the disk.
    file.sync_all().map_err(io_error)?;
    drop(file);
    fs::rename(temporary, target).map_err(io_error)?;
    sync_folder(target);
    Ok(())
}

/// The file a symbolic link points to; `path` itself when it is no link (or a dangling one).
fn resolve_link(path: &Path) -> PathBuf {
    match fs::symlink_metadata(path) {
        Ok(metadata) if metadata.file_type().is_symlink() => {
            fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    }
}

/// The folder a file at `path` lives in (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}

/// Creates a new temporary file beside `target`, never opening one that exists already.
fn create_temporary(target: &Path) -> io::Result<(PathBuf, File)> {
    let name = target.file_name().ok_or_else(|| {
        io::Error::new(ErrorKind::InvalidInput, "the path names no file (it ends in `..`)")
    })?;
    let folder = folder_of(target);
    // A name can only exist already when a process of the same PID was killed mid-write;
    // a few tries step past such leftovers.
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

/// Syncs the folder of `target` so the rename itself is durable. Best effort: some file
/// systems cannot sync a folder, and the data is complete either way.
fn sync_folder(target: &Path) {
    #[cfg(unix)]
    if let Ok(folder) = File::open(folder_of(target)) {
        let _ = folder.sync_all();
    }
    #[cfg(not(unix))]
    let _ = target;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("limp-mesh-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn replaces_a_file_and_leaves_nothing_beside_it() {
        let dir = scratch("replace");
        let path = dir.join("out.txt");
        fs::write(&path, b"old").unwrap();
        write_atomic(&path, |file| file.write_all(b"new content")).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new content");
        assert_eq!(listing(&dir), ["out.txt"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_removes_the_temporary() {
        let dir = scratch("fail");
        let path = dir.join("out.txt");
        fs::write(&path, b"old").unwrap();
        let result = write_atomic(&path, |file| {
            file.write_all(&[b'x'; 100_000])?;
            Err(io::Error::other("the disk is full"))
        });
        assert_eq!(result.unwrap_err().to_string(), "the disk is full");
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(listing(&dir), ["out.txt"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_failed_rename_removes_the_temporary() {
        // A file cannot be renamed over a non-empty folder.
        let dir = scratch("rename");
        let path = dir.join("folder");
        fs::create_dir_all(path.join("inside")).unwrap();
        assert!(write_atomic(&path, |file| file.write_all(b"data")).is_err());
        assert!(path.join("inside").is_dir());
        assert_eq!(listing(&dir), ["folder"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_missing_folder_is_an_error() {
        let path = std::env::temp_dir().join("limp-mesh-atomic-no-such-folder").join("x.txt");
        let error = write_atomic(&path, |file| file.write_all(b"data")).unwrap_err();
        assert_eq!(error.kind(), ErrorKind::NotFound);
    }

    #[test]
    fn a_bare_file_name_is_written_in_the_working_folder() {
        assert_eq!(folder_of(Path::new("x.npy")), Path::new("."));
        assert_eq!(folder_of(Path::new("a/x.npy")), Path::new("a"));
    }

    #[cfg(unix)]
    #[test]
    fn keeps_permissions_and_follows_links() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("links");
        let real = dir.join("real.txt");
        fs::write(&real, b"old").unwrap();
        fs::set_permissions(&real, fs::Permissions::from_mode(0o640)).unwrap();
        let link = dir.join("link.txt");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, |file| file.write_all(b"new")).unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(fs::read(&real).unwrap(), b"new");
        assert_eq!(fs::metadata(&real).unwrap().permissions().mode() & 0o777, 0o640);
        assert_eq!(listing(&dir), ["link.txt", "real.txt"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        write_atomic("/dev/null", |file| file.write_all(b"discarded")).unwrap();
        assert!(fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    }
}
