//! Helpers shared by the tests that run the built `limp` binary: a scratch directory per test,
//! running the binary (also under a file-size limit), and reading what it printed and wrote.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh scratch directory for one test (removed first if a previous run left it).
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("limp-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `limp args…`, whatever its exit status.
pub fn limp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_limp")).args(args).output().expect("the binary runs")
}

/// Runs `limp args…` and fails the test with its stderr unless it succeeds.
pub fn limp_ok(args: &[&str]) -> Output {
    let output = limp(args);
    assert!(output.status.success(), "limp {args:?} failed:\n{}", stderr(&output));
    output
}

/// Runs `limp args…` under `ulimit -f blocks` (512-byte blocks in dash, 1024 in bash), so that
/// a write past a few kilobytes fails, whatever its exit status.
pub fn limp_with_file_limit(blocks: u32, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -f {blocks} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_limp"))
        .args(args)
        .output()
        .expect("sh runs")
}

/// The names in a directory, sorted (to see that no temporary file was left).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

pub fn text(path: &Path) -> &str {
    path.to_str().unwrap()
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}
