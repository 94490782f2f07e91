//! Runs the built `limp train`: Ctrl-C writes a checkpoint and exits with 130, so that
//! `limp train && limp eval` does not go on as if training had finished.

mod common;

use common::*;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

/// Writes a small procedural dataset of 2 styles × `poses` poses (`test_poses` of each held
/// out) to `out`.
fn procedural(out: &std::path::Path, poses: usize, test_poses: usize) {
    procedural_with(out, poses, test_poses, &[]);
}

/// [`procedural`] with more `limp prepare` arguments (`--seed 7`, say).
fn procedural_with(out: &std::path::Path, poses: usize, test_poses: usize, extra: &[&str]) {
    let (poses, test_poses) = (poses.to_string(), test_poses.to_string());
    let mut args = vec!["prepare", "--procedural", "--styles", "2", "--poses", &poses];
    args.extend(["--test-poses", &test_poses, "--vertices", "800", "--out", text(out)]);
    args.extend(extra);
    limp_ok(&args);
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_a_checkpoint_and_exits_with_130() {
    let dir = scratch("ctrl-c");
    let (data, run) = (dir.join("data"), dir.join("run"));
    procedural(&data, 2, 1);
    let mut child = Command::new(env!("CARGO_BIN_EXE_limp"))
        .args(["train", "--recipe", "procedural", "--data", text(&data), "--out", text(&run)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the loop runs, then send SIGINT as a terminal's Ctrl-C does.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while !line.starts_with("training steps") {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "limp train ended before training");
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    // SAFETY: `kill` on the PID of a child we spawned and have not waited for.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let rest: Vec<String> = stderr.lines().map_while(Result::ok).collect();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{}", rest.join("\n"));
    assert!(run.join("checkpoint.safetensors").is_file(), "{}", rest.join("\n"));
    // The run goes on from there.
    let steps = limp_train::trainer::read_metrics(&run.join("metrics.jsonl")).unwrap().len();
    let total = limp_train::Recipe::Procedural.config().unwrap().schedule.schedule().total_steps();
    assert!(steps < total, "the run was not interrupted ({steps} of {total} steps)");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A weighted term that can never run (no isometric pair in the training shapes) is reported at
/// the start, also when stderr is not a terminal; a temporary checkpoint left by a killed
/// process is removed.
#[test]
fn a_term_without_pairs_is_reported_and_stale_temporaries_are_removed() {
    let dir = scratch("no-pairs");
    let (data, run) = (dir.join("data"), dir.join("run"));
    // Two styles of one pose each, all for training: no two shapes share a style.
    procedural(&data, 1, 0);
    std::fs::create_dir_all(&run).unwrap();
    let stale = run.join("checkpoint.safetensors.tmp-999999");
    std::fs::write(&stale, b"half a checkpoint").unwrap();
    let output = limp_ok(&[
        "train",
        "--recipe",
        "procedural-quick",
        "--data",
        text(&data),
        "--out",
        text(&run),
        "--iterations",
        "2",
    ]);
    let printed = stderr(&output);
    assert!(printed.contains("disent-int is off"), "{printed}");
    assert!(!stale.exists(), "the stale temporary checkpoint is still there");
    assert!(run.join("checkpoint.safetensors").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--resume` on another dataset of the same vertex count is refused before any step, and
/// accepted with `--allow-other-data`.
#[test]
fn resuming_on_other_data_is_refused_unless_allowed() {
    let dir = scratch("other-data");
    let (data, other, run) = (dir.join("data"), dir.join("other"), dir.join("run"));
    procedural(&data, 2, 0);
    // The same vertex count, the same names and labels: only the poses differ.
    procedural_with(&other, 2, 0, &["--seed", "7"]);
    fn train<'a>(
        data: &'a std::path::Path,
        run: &'a std::path::Path,
        extra: &[&'a str],
    ) -> Vec<&'a str> {
        let mut args = vec!["train", "--recipe", "procedural-quick", "--data", text(data)];
        args.extend(["--out", text(run), "--iterations"]);
        args.extend(extra);
        args
    }
    limp_ok(&train(&data, &run, &["2"]));
    let record = std::fs::read_to_string(run.join("dataset.json")).unwrap();
    let refused = limp(&train(&other, &run, &["4", "--resume"]));
    let message = stderr(&refused);
    assert!(!refused.status.success(), "{message}");
    assert!(message.contains("trained on other data"), "{message}");
    // Nothing was rewritten: the run still names its own dataset.
    assert_eq!(std::fs::read_to_string(run.join("dataset.json")).unwrap(), record);
    assert_eq!(limp_train::trainer::read_metrics(&run.join("metrics.jsonl")).unwrap().len(), 2);
    limp_ok(&train(&other, &run, &["4", "--resume", "--allow-other-data"]));
    assert_eq!(limp_train::trainer::read_metrics(&run.join("metrics.jsonl")).unwrap().len(), 4);
    assert_ne!(std::fs::read_to_string(run.join("dataset.json")).unwrap(), record);
    std::fs::remove_dir_all(&dir).unwrap();
}
