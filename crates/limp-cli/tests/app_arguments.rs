//! Runs the built `limp` binary: the subcommands that use a trained run (encode, decode,
//! interpolate, transfer, sample, complete, eval) refuse options out of range and unusable
//! output paths first, naming the option, before the run is opened or anything is written. No
//! run is trained here: the run named does not exist, so an error about the run would mean the
//! arguments were not checked first.

mod common;
use common::{limp, listing, scratch, stderr, text};

#[test]
fn options_out_of_range_are_refused_before_the_run_is_opened() {
    let dir = scratch("app-options");
    let run = dir.join("no-run");
    let out = dir.join("out");
    let (run, out) = (text(&run), text(&out));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["encode", run, "shape", "-o", out, "--panel-size", "0"], "--panel-size 0"),
        (vec!["encode", run, "shape", "-o", out, "--panel-size", "100000"], "--panel-size"),
        (vec!["sample", run, "-o", out, "--up-axis", "3"], "--up-axis 3"),
        (vec!["sample", run, "-o", out, "--sigma=-1"], "--sigma -1"),
        (vec!["sample", run, "-o", out, "--count", "0"], "--count 0"),
        (
            vec!["interpolate", run, "a", "b", "-o", out, "--max-distortion", "nan"],
            "--max-distortion NaN",
        ),
        (vec!["interpolate", run, "a", "b", "-o", out, "--steps", "1"], "--steps 1"),
        (
            vec!["transfer", run, "--style", "a", "--pose", "b", "-o", out, "--steps", "0"],
            "--steps 0",
        ),
        (
            vec![
                "transfer",
                run,
                "--style",
                "a",
                "--pose",
                "b",
                "-o",
                out,
                "--grid",
                "a",
                "b",
                "c",
                "d",
                "--grid-size",
                "1",
            ],
            "--grid-size 1",
        ),
        (vec!["complete", run, "part.ply", "-o", out, "--step", "inf"], "--step inf"),
        (
            vec!["complete", run, "part.ply", "-o", out, "--prior-weight=-0.5"],
            "--prior-weight -0.5",
        ),
        (vec!["decode", run, "codes.json", "-o", out, "--format", "stl"], "--format stl"),
        (vec!["eval", "--run", run, "-o", out, "--up-axis", "7"], "--up-axis 7"),
        (vec!["eval", "--run", run, "-o", out, "--yaw", "nan"], "--yaw NaN"),
    ];
    for (args, expected) in cases {
        let result = limp(&args);
        assert!(!result.status.success(), "{args:?}");
        let message = stderr(&result);
        assert!(message.contains(expected), "{args:?}: {message}");
        assert!(!message.contains("no-run"), "{args:?} opened the run first: {message}");
    }
    assert_eq!(listing(&dir), Vec::<String>::new(), "nothing is written");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn unusable_output_folders_and_outputs_that_are_inputs_are_refused_first() {
    let dir = scratch("app-outputs");
    let run = dir.join("no-run");
    let file = dir.join("a-file");
    std::fs::write(&file, b"not a folder").unwrap();
    let below_a_file = file.join("out");
    let result = limp(&["sample", text(&run), "-o", text(&below_a_file)]);
    assert!(!result.status.success());
    let message = stderr(&result);
    assert!(message.contains("--out") && message.contains("is not a folder"), "{message}");
    let result = limp(&["eval", "--run", text(&run), "-o", text(&below_a_file)]);
    assert!(!result.status.success());
    assert!(stderr(&result).contains("is not a folder"), "{}", stderr(&result));

    // Completing an earlier completion into the same folder would overwrite the scan.
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let partial = out.join("completion.ply");
    std::fs::write(&partial, b"the scan").unwrap();
    let result = limp(&["complete", text(&run), text(&partial), "-o", text(&out)]);
    assert!(!result.status.success());
    let message = stderr(&result);
    assert!(message.contains("is the input") && message.contains("completion.ply"), "{message}");
    assert_eq!(std::fs::read(&partial).unwrap(), b"the scan");
    std::fs::remove_dir_all(dir).unwrap();
}
