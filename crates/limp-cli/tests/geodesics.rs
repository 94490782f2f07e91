//! Runs the built `limp` binary: `limp geodesics` writes a readable `.npy` with one row per
//! source and zeros at the sources, and reports bad sources.

use std::process::Command;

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
