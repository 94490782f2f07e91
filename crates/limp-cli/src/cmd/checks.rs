//! What the subcommands check before any work, so that a bad argument fails in a moment instead
//! of after minutes of computing: output paths whose folder exists and can be written and that
//! are not an input, and numeric options inside their ranges (each error names the option).
//! Also the one way they write a file that is not a mesh: all or nothing.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};

/// Writes `bytes` to `path` all or nothing ([`limp_mesh::write_atomic`]): a failed write leaves
/// an existing file as it was and no temporary file behind.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    limp_mesh::write_atomic(path, |file| file.write_all(bytes))
        .with_context(|| format!("writing {}", path.display()))
}

/// Checks that a file can be written at `path` (given as `option`): not a folder, and its
/// folder exists and takes new files (the write goes through a temporary file beside it).
/// A path that exists and is no regular file (`/dev/null`) is written in place and passes.
pub fn output_file(option: &str, path: &Path) -> Result<()> {
    match fs::metadata(path) {
        Ok(metadata) if metadata.is_dir() => {
            bail!("{option} {}: is a folder; give a file name", path.display())
        }
        Ok(metadata) if !metadata.is_file() => return Ok(()),
        _ => {}
    }
    let folder = folder_of(path);
    ensure!(
        folder.is_dir(),
        "{option} {}: the folder {} does not exist",
        path.display(),
        folder.display()
    );
    writable_folder(folder).with_context(|| format!("{option} {}", path.display()))
}

/// Checks that a folder can be made or filled at `path` (given as `option`): it is a folder
/// that takes new files, or its nearest existing ancestor is one (the folders between are
/// made later).
pub fn output_folder(option: &str, path: &Path) -> Result<()> {
    let mut existing = path;
    while !existing.exists() {
        existing = match existing.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent,
            _ => Path::new("."),
        };
    }
    ensure!(
        existing.is_dir(),
        "{option} {}: {} is not a folder",
        path.display(),
        existing.display()
    );
    writable_folder(existing).with_context(|| format!("{option} {}", path.display()))
}

/// Refuses an output that is one of the inputs (the same file, however spelled: paths are
/// compared canonicalized when both exist), before the output would replace it.
pub fn not_an_input<'a>(output: &Path, inputs: impl IntoIterator<Item = &'a Path>) -> Result<()> {
    let Ok(resolved) = fs::canonicalize(output) else {
        // An output that does not exist yet is no input: inputs exist, or reading fails.
        return Ok(());
    };
    for input in inputs {
        if fs::canonicalize(input).is_ok_and(|i| i == resolved) {
            bail!(
                "the output {} is the input {}; writing it would destroy the input, so give \
                 another output path",
                output.display(),
                input.display()
            );
        }
    }
    Ok(())
}

/// Refuses a value that is NaN, infinite or not above zero.
pub fn positive(option: &str, value: f64) -> Result<()> {
    ensure!(value.is_finite() && value > 0.0, "{option} {value}: must be a finite number > 0");
    Ok(())
}

/// Refuses a value that is NaN, infinite or negative.
pub fn non_negative(option: &str, value: f64) -> Result<()> {
    ensure!(value.is_finite() && value >= 0.0, "{option} {value}: must be a finite number ≥ 0");
    Ok(())
}

/// Refuses a value that is NaN or infinite.
pub fn finite(option: &str, value: f64) -> Result<()> {
    ensure!(value.is_finite(), "{option} {value}: must be a finite number");
    Ok(())
}

/// Refuses a count below `minimum`.
pub fn at_least(option: &str, value: usize, minimum: usize) -> Result<()> {
    ensure!(value >= minimum, "{option} {value}: must be at least {minimum}");
    Ok(())
}

/// Refuses an up axis other than 0, 1 or 2.
pub fn up_axis(option: &str, axis: Option<usize>) -> Result<()> {
    if let Some(axis) = axis {
        ensure!(axis <= 2, "{option} {axis}: must be 0, 1 or 2 (x, y or z)");
    }
    Ok(())
}

/// The folder a file at `path` goes in (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}

/// Checks that `folder` takes new files by making (and removing) an empty one in it: the only
/// test that sees permissions, read-only mounts and ACLs alike.
fn writable_folder(folder: &Path) -> Result<()> {
    let probe: PathBuf = folder.join(format!(".limp-probe-{}", std::process::id()));
    fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .with_context(|| format!("the folder {} does not take new files", folder.display()))?;
    fs::remove_file(&probe)
        .with_context(|| format!("removing the probe file {}", probe.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("limp-cli-checks-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn output_files_need_an_existing_folder_and_are_no_folder() {
        let dir = scratch("files");
        output_file("-o", &dir.join("x.npy")).unwrap();
        output_file("-o", Path::new("/dev/null")).unwrap();
        let error = output_file("-o", &dir.join("nodir/x.npy")).unwrap_err().to_string();
        assert!(
            error.contains("-o") && error.contains("nodir") && error.contains("does not exist")
        );
        let error = output_file("-o", &dir).unwrap_err().to_string();
        assert!(error.contains("is a folder"), "{error}");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0, "the probe is removed");
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn output_folders_may_be_made_below_an_existing_one() {
        let dir = scratch("folders");
        output_folder("--out", &dir.join("a/b/c")).unwrap();
        fs::write(dir.join("file"), b"").unwrap();
        let error = format!("{:#}", output_folder("--out", &dir.join("file/sub")).unwrap_err());
        assert!(error.contains("--out") && error.contains("is not a folder"), "{error}");
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_however_spelled() {
        let dir = scratch("inputs");
        let input = dir.join("mesh.obj");
        fs::write(&input, b"v 0 0 0\n").unwrap();
        let spelled = dir.join(".").join("mesh.obj");
        let error = not_an_input(&spelled, [input.as_path()]).unwrap_err().to_string();
        assert!(error.contains("is the input") && error.contains("mesh.obj"), "{error}");
        not_an_input(&dir.join("other.obj"), [input.as_path()]).unwrap();
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn numbers_outside_their_range_name_the_option() {
        assert!(positive("--t", f64::NAN).unwrap_err().to_string().contains("--t NaN"));
        assert!(positive("--t", 0.0).is_err() && positive("--t", 1e-9).is_ok());
        assert!(non_negative("--w", -1.0).is_err() && non_negative("--w", 0.0).is_ok());
        assert!(finite("--yaw", f64::INFINITY).is_err() && finite("--yaw", -30.0).is_ok());
        assert!(at_least("--steps", 1, 2).unwrap_err().to_string().contains("--steps 1"));
        assert!(up_axis("--up-axis", Some(3)).is_err() && up_axis("--up-axis", None).is_ok());
    }
}
