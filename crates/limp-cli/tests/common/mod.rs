//! Helpers shared by the tests that run the built `limp` binary: a scratch directory per test,
//! running the binary, and reading what it printed.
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

pub fn text(path: &Path) -> &str {
    path.to_str().unwrap()
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}
