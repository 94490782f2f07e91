//! Runs the built `limp` binary: `limp geodesics` writes a readable `.npy` with one row per
//! source and zeros at the sources, reports bad sources, writes all or nothing, never over its
//! mesh, and checks its arguments and output path before the solve.

use std::process::Command;

mod common;
use common::{limp, limp_with_file_limit, listing, scratch, stderr, text};

const MESH: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../heat-geodesics/tests/data/bumpy_decimated.off");

#[test]
fn writes_one_row_per_source_as_npy() {
    let output =
        std::env::temp_dir().join(format!("limp-cli-geodesics-{}.npy", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_limp"))
        .args([
            "geodesics",
            MESH,
            "-o",
            output.to_str().unwrap(),
            "--sources",
            "0,7,7",
            "--t-coef",
            "2",
        ])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stdout).contains("n = 1001"));
    let bytes = std::fs::read(&output).unwrap();
    let length = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + length]).unwrap();
    assert!(header.contains("'shape': (3, 1001)"), "{header}");
    let values: Vec<f64> = bytes[10 + length..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(values.len(), 3 * 1001);
    assert_eq!((values[0], values[1001 + 7], values[2 * 1001 + 7]), (0.0, 0.0, 0.0));
    assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0));
    std::fs::remove_file(&output).unwrap();
}

#[test]
fn reports_a_source_out_of_range() {
    let run = Command::new(env!("CARGO_BIN_EXE_limp"))
        .args(["geodesics", MESH, "-o", "/dev/null", "--sources", "5000"])
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("source 5000 is out of range"));
}

#[test]
fn a_failed_write_leaves_the_existing_output_and_no_temporary_file() {
    let dir = scratch("geodesics-file-limit");
    let output = dir.join("distances.npy");
    std::fs::write(&output, b"the previous output").unwrap();
    // 3 rows of 1001 doubles take 24 kB, past the limit of 10 to 20 kB.
    let run =
        limp_with_file_limit(20, &["geodesics", MESH, "-o", text(&output), "--sources", "0,1,2"]);
    assert!(!run.status.success(), "the write cannot fit under the limit");
    assert!(stderr(&run).contains("distances.npy"), "{}", stderr(&run));
    assert_eq!(std::fs::read(&output).unwrap(), b"the previous output");
    assert_eq!(listing(&dir), ["distances.npy"], "no temporary file is left");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_output_that_is_the_mesh_is_refused() {
    let dir = scratch("geodesics-same-file");
    let mesh = dir.join("mesh.off");
    std::fs::copy(MESH, &mesh).unwrap();
    let before = std::fs::read(&mesh).unwrap();
    // Spelled otherwise, the same file: paths are compared canonicalized.
    let same = dir.join(".").join("mesh.off");
    let run = limp(&["geodesics", text(&mesh), "-o", text(&same), "--sources", "0"]);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains("is the input"), "{message}");
    assert!(message.contains(text(&same)) && message.contains(text(&mesh)), "{message}");
    assert_eq!(std::fs::read(&mesh).unwrap(), before);
    assert_eq!(listing(&dir), ["mesh.off"]);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_missing_output_folder_is_refused_before_the_solve() {
    let dir = scratch("geodesics-no-folder");
    let output = dir.join("nodir").join("x.npy");
    // Source 5000 is out of range: the solve would fail, but the output path is checked first.
    let run = limp(&["geodesics", MESH, "-o", text(&output), "--sources", "5000"]);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains(text(&output)) && message.contains("does not exist"), "{message}");
    assert!(!message.contains("out of range"), "{message}");
    // A folder is no output file.
    let run = limp(&["geodesics", MESH, "-o", text(&dir)]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("is a folder"), "{}", stderr(&run));
    assert_eq!(listing(&dir), Vec::<String>::new());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn time_steps_that_are_not_finite_and_positive_are_refused_naming_the_option() {
    let dir = scratch("geodesics-time-step");
    let output = dir.join("distances.npy");
    std::fs::write(&output, b"the previous output").unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--t-coef", "nan"], "--t-coef NaN"),
        (&["--t-coef", "0"], "--t-coef 0"),
        (&["--t", "inf"], "--t inf"),
        (&["--t=-1"], "--t -1"),
        (&["--sources", "1,x"], "--sources"),
    ];
    for (options, expected) in cases {
        let mut args = vec!["geodesics", MESH, "-o", text(&output)];
        args.extend_from_slice(options);
        let run = limp(&args);
        assert!(!run.status.success(), "{options:?}");
        assert!(stderr(&run).contains(expected), "{options:?}: {}", stderr(&run));
        assert_eq!(std::fs::read(&output).unwrap(), b"the previous output", "{options:?}");
    }
    assert_eq!(listing(&dir), ["distances.npy"]);
    std::fs::remove_dir_all(dir).unwrap();
}
