//! Latent codes as files: JSON (names, the latent split, one code per shape) and NumPy `.npy`
//! (a `count × L` float32 matrix, C order), both written and read back.

use std::io::Write;
use std::path::Path;

use limp_model::LatentSplit;
use serde::{Deserialize, Serialize};

use crate::error::AppError;

/// Named latent codes of one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatentCodes {
    /// The split `(z_int | z_ext)` of every code.
    pub latent: LatentSplit,
    /// The codes, each `latent.total()` long, with the name of what they encode.
    pub codes: Vec<NamedCode>,
}

/// One code and the name of its shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedCode {
    /// The shape's name (a dataset name or a file stem).
    pub name: String,
    /// The code `z = (z_int | z_ext)`.
    pub code: Vec<f32>,
}

impl LatentCodes {
    /// The codes as plain vectors, in order.
    pub fn vectors(&self) -> Vec<Vec<f32>> {
        self.codes.iter().map(|c| c.code.clone()).collect()
    }

    /// Checks every code's length and finiteness against the split.
    pub fn validate(&self) -> Result<(), AppError> {
        let latent = self.latent.total();
        for (index, code) in self.codes.iter().enumerate() {
            if code.code.len() != latent {
                return Err(AppError::Invalid {
                    what: "codes",
                    reason: format!(
                        "code {index} (`{}`) has {} entries, the latent size is {latent}",
                        code.name,
                        code.code.len()
                    ),
                });
            }
            if let Some(k) = code.code.iter().position(|c| !c.is_finite()) {
                return Err(AppError::Invalid {
                    what: "codes",
                    reason: format!("code {index} (`{}`): entry {k} is not finite", code.name),
                });
            }
        }
        Ok(())
    }

    /// Writes JSON (`.json`) or NumPy (`.npy`, names and split not kept), by extension, all or
    /// nothing ([`limp_mesh::write_atomic`]).
    pub fn write(&self, path: &Path) -> Result<(), AppError> {
        self.validate()?;
        let bytes = match extension(path).as_deref() {
            Some("json") => serde_json::to_vec_pretty(self).expect("codes serialize to JSON"),
            Some("npy") => {
                let values: Vec<f32> = self.codes.iter().flat_map(|c| c.code.clone()).collect();
                npy_bytes(self.codes.len(), self.latent.total(), &values)
            }
            _ => {
                return Err(AppError::CodesFile {
                    path: path.to_path_buf(),
                    reason: "unknown extension (use .json or .npy)".into(),
                });
            }
        };
        // All or nothing: a failed write leaves an existing codes file as it was.
        limp_mesh::write_atomic(path, |file| file.write_all(&bytes))
            .map_err(|source| AppError::Io { path: path.to_path_buf(), source })
    }

    /// Reads a file written by [`write`](Self::write). A `.npy` file carries no split or names:
    /// `split` gives the split (its total must match the columns) and the names are `code<i>`.
    pub fn read(path: &Path, split: LatentSplit) -> Result<Self, AppError> {
        let bytes = std::fs::read(path)
            .map_err(|source| AppError::Io { path: path.to_path_buf(), source })?;
        let bad = |reason: String| AppError::CodesFile { path: path.to_path_buf(), reason };
        let codes = match extension(path).as_deref() {
            Some("json") => {
                let codes: LatentCodes =
                    serde_json::from_slice(&bytes).map_err(|e| bad(e.to_string()))?;
                if codes.latent != split {
                    return Err(bad(format!(
                        "codes of split {}+{}, the model's is {}+{}",
                        codes.latent.intrinsic,
                        codes.latent.extrinsic,
                        split.intrinsic,
                        split.extrinsic
                    )));
                }
                codes
            }
            Some("npy") => {
                let (rows, columns, values) = parse_npy(&bytes).map_err(bad)?;
                if columns != split.total() {
                    return Err(bad(format!(
                        "{columns} columns, the model's latent size is {}",
                        split.total()
                    )));
                }
                let codes = (0..rows)
                    .map(|row| NamedCode {
                        name: format!("code{row}"),
                        code: values[row * columns..(row + 1) * columns].to_vec(),
                    })
                    .collect();
                LatentCodes { latent: split, codes }
            }
            _ => return Err(bad("unknown extension (use .json or .npy)".into())),
        };
        codes.validate().map_err(|e| bad(e.to_string()))?;
        Ok(codes)
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// A row-major `rows × columns` float32 matrix as NumPy `.npy` (format 1.0, `<f4`, C order).
pub fn npy_bytes(rows: usize, columns: usize, values: &[f32]) -> Vec<u8> {
    assert_eq!(values.len(), rows * columns, "npy_bytes: rows × columns values");
    let mut header =
        format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({rows}, {columns}), }}");
    // Magic (6) + version (2) + header length (2) + header, padded with spaces and ended by a
    // newline so that the data starts at a multiple of 64 bytes (the format's requirement).
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + 4 * values.len());
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for value in values {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    bytes
}

/// Parses a 2-D (or 1-D: one row) C-order `.npy` of `<f4` or `<f8`: `(rows, columns, values)`.
pub fn parse_npy(bytes: &[u8]) -> Result<(usize, usize, Vec<f32>), String> {
    // Format 1.0 has a 2-byte header length, formats 2.0 and 3.0 a 4-byte one.
    let (length, start) = match bytes {
        [0x93, b'N', b'U', b'M', b'P', b'Y', 1, _, a, b, ..] => {
            (u16::from_le_bytes([*a, *b]) as usize, 10)
        }
        [0x93, b'N', b'U', b'M', b'P', b'Y', 2 | 3, _, a, b, c, d, ..] => {
            (u32::from_le_bytes([*a, *b, *c, *d]) as usize, 12)
        }
        _ => return Err("not a NumPy .npy file (bad magic)".into()),
    };
    let header = bytes
        .get(start..start + length)
        .ok_or("truncated header")
        .and_then(|h| std::str::from_utf8(h).map_err(|_| "header is not text"))?;
    let field = |key: &str| -> Option<&str> {
        let after = header.split(&format!("'{key}':")).nth(1)?;
        Some(after.trim_start())
    };
    let descr = field("descr").ok_or("header has no 'descr'")?;
    let width = if descr.starts_with("'<f4'") {
        4
    } else if descr.starts_with("'<f8'") {
        8
    } else {
        let shown: String = descr.chars().take(8).collect();
        return Err(format!("unsupported dtype {shown} (need '<f4' or '<f8')"));
    };
    if !field("fortran_order").is_some_and(|f| f.starts_with("False")) {
        return Err("only C-order arrays are supported".into());
    }
    let shape = field("shape")
        .and_then(|s| s.strip_prefix('('))
        .and_then(|s| s.split(')').next())
        .ok_or("header has no 'shape'")?;
    let dims: Vec<usize> = shape
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse::<usize>().map_err(|_| format!("bad shape `{shape}`")))
        .collect::<Result<_, _>>()?;
    let (rows, columns) = match dims[..] {
        [columns] => (1, columns),
        [rows, columns] => (rows, columns),
        _ => return Err(format!("a {}-D array (need 1-D or 2-D)", dims.len())),
    };
    let data = &bytes[start + length..];
    let count = rows.checked_mul(columns).ok_or("shape overflows")?;
    if data.len() != count * width {
        return Err(format!(
            "{} data bytes for a {rows} × {columns} array of {width}-byte floats",
            data.len()
        ));
    }
    let values = if width == 4 {
        data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
    } else {
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")) as f32)
            .collect()
    };
    Ok((rows, columns, values))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn split() -> LatentSplit {
        LatentSplit { intrinsic: 3, extrinsic: 1 }
    }

    fn codes() -> LatentCodes {
        LatentCodes {
            latent: split(),
            codes: vec![
                NamedCode { name: "a".into(), code: vec![0.5, -1.25, 3.0, 1e-7] },
                NamedCode { name: "b".into(), code: vec![-0.0, 2.0, 7.5, -3.0] },
            ],
        }
    }

    #[test]
    fn json_and_npy_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let codes = codes();
        let json = dir.path().join("codes.json");
        codes.write(&json).unwrap();
        assert_eq!(LatentCodes::read(&json, split()).unwrap(), codes);
        let npy = dir.path().join("codes.npy");
        codes.write(&npy).unwrap();
        let back = LatentCodes::read(&npy, split()).unwrap();
        assert_eq!(back.vectors(), codes.vectors());
        assert_eq!(back.codes[1].name, "code1");
        let bytes = std::fs::read(&npy).unwrap();
        let length = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + length) % 64, 0, "data aligned to 64 bytes");
    }

    #[test]
    fn mismatched_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("codes.json");
        codes().write(&json).unwrap();
        let other = LatentSplit { intrinsic: 2, extrinsic: 2 };
        let e = LatentCodes::read(&json, other).unwrap_err().to_string();
        assert!(e.contains("codes.json") && e.contains("3+1"), "{e}");
        let npy = dir.path().join("codes.npy");
        codes().write(&npy).unwrap();
        let e = LatentCodes::read(&npy, LatentSplit { intrinsic: 4, extrinsic: 1 })
            .unwrap_err()
            .to_string();
        assert!(e.contains("4 columns") || e.contains("columns"), "{e}");
        let mut bad = codes();
        bad.codes[1].code.pop();
        assert!(bad.write(&json).unwrap_err().to_string().contains("code 1"));
        let txt = dir.path().join("codes.txt");
        assert!(codes().write(&txt).is_err());
    }

    #[test]
    fn a_failed_write_names_the_file_and_leaves_no_temporary() {
        // A file cannot be renamed over a non-empty folder, so the write fails at the end.
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("codes.json");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        let error = codes().write(&target).unwrap_err();
        assert!(matches!(&error, AppError::Io { path, .. } if path == &target), "{error}");
        let names: Vec<_> =
            std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, ["codes.json"]);
    }

    #[test]
    fn reads_float64_npy() {
        let mut bytes = npy_bytes(1, 2, &[0.0, 0.0]);
        // Rewrite as <f8 by hand: same header length (both dtype strings are 4 characters).
        let text = String::from_utf8_lossy(&bytes[10..]).replace("<f4", "<f8");
        bytes.truncate(10);
        bytes.extend_from_slice(&text.as_bytes()[..text.find('\n').unwrap() + 1]);
        bytes.extend_from_slice(&1.5f64.to_le_bytes());
        bytes.extend_from_slice(&(-2.0f64).to_le_bytes());
        assert_eq!(parse_npy(&bytes).unwrap(), (1, 2, vec![1.5, -2.0]));
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = parse_npy(&bytes);
            let mut with_magic = b"\x93NUMPY\x01\x00".to_vec();
            with_magic.extend_from_slice(&bytes);
            let _ = parse_npy(&with_magic);
        }

        #[test]
        fn npy_round_trips(rows in 1usize..5, columns in 1usize..7, seed in 0u32..1000) {
            let values: Vec<f32> =
                (0..rows * columns).map(|i| (i as f32 + seed as f32) * 0.37 - 5.0).collect();
            let parsed = parse_npy(&npy_bytes(rows, columns, &values)).unwrap();
            prop_assert_eq!(parsed, (rows, columns, values));
        }
    }
}
