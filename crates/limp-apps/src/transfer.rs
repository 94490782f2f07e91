//! Style and pose transfer through the split latent code `z = (z_int | z_ext)`: the swap
//! `(z_int(A) | z_ext(B))`, style interpolation at a fixed pose, pose interpolation at a fixed
//! style, and a bilinear grid between four codes.
//!
//! This is based on: Cosmo et al., "LIMP" (ECCV 2020), §4.3 (disentanglement: the swap of
//! `z_ext` and its error against the ground truth; Fig. 7, interpolating one factor while fixing
//! the other) and Fig. 1 (a 2-D grid of decodings between shapes).

use limp_model::{LatentSplit, ShapeCodec};

use crate::error::AppError;
use crate::interpolate::line_alphas;
use crate::model::check_code;

/// Codes from `source` towards `target` in the intrinsic block only (style changes, the pose of
/// `source` stays), at `alphas` ([`LatentSplit::lerp_intrinsic`]).
pub fn style_interpolation_codes(
    source: &[f32],
    target: &[f32],
    alphas: &[f64],
    split: LatentSplit,
) -> Vec<Vec<f32>> {
    alphas.iter().map(|&alpha| split.lerp_intrinsic(source, target, alpha)).collect()
}

/// Codes from `source` towards `target` in the extrinsic block only (pose changes, the style of
/// `source` stays), at `alphas` ([`LatentSplit::lerp_extrinsic`]).
pub fn pose_interpolation_codes(
    source: &[f32],
    target: &[f32],
    alphas: &[f64],
    split: LatentSplit,
) -> Vec<Vec<f32>> {
    alphas.iter().map(|&alpha| split.lerp_extrinsic(source, target, alpha)).collect()
}

/// A `rows × columns` grid of codes of `split`'s width, row-major, bilinear between four corner
/// codes: `corners = [top_left, top_right, bottom_left, bottom_right]`. Cell (r, c) is at
/// `u = c / (columns−1)`, `v = r / (rows−1)`: `(1−v)((1−u) TL + u TR) + v((1−u) BL + u BR)`, so the
/// corner cells are the corner codes exactly.
pub fn bilinear_grid_codes(
    split: LatentSplit,
    corners: [&[f32]; 4],
    rows: usize,
    columns: usize,
) -> Vec<Vec<f32>> {
    assert!(rows >= 2 && columns >= 2, "bilinear_grid_codes: at least 2 × 2");
    let [top_left, top_right, bottom_left, bottom_right] = corners;
    let (us, vs) = (line_alphas(columns), line_alphas(rows));
    let mut codes = Vec::with_capacity(rows * columns);
    for &v in &vs {
        let left = split.lerp(top_left, bottom_left, v);
        let right = split.lerp(top_right, bottom_right, v);
        for &u in &us {
            codes.push(split.lerp(&left, &right, u));
        }
    }
    codes
}

/// Decodings of a transfer between a style shape A and a pose shape B.
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    /// `z_A`, `z_B`.
    pub codes: [Vec<f32>; 2],
    /// `dec(z_int(A) | z_ext(B))`.
    pub swapped: Vec<[f64; 3]>,
    /// `dec(z_int(A) | z_ext(A))` and `dec(z_int(B) | z_ext(B))`: the reconstructions.
    pub reconstructions: [Vec<[f64; 3]>; 2],
    /// The α of the two interpolation rows.
    pub alphas: Vec<f64>,
    /// Pose interpolation at A's style: z_ext from A's to B's (Fig. 7, "fix style").
    pub pose_row: Vec<Vec<[f64; 3]>>,
    /// Style interpolation at B's pose: z_int from B's to A's (Fig. 7, "fix pose"); it ends at
    /// the swap.
    pub style_row: Vec<Vec<[f64; 3]>>,
}

/// Encodes A and B and decodes the swap ([`LatentSplit::swap`]), the reconstructions, and
/// `steps` decodings of each factor's interpolation (`steps ≥ 2`).
pub fn transfer(
    model: &mut dyn ShapeCodec,
    style_shape: &[[f64; 3]],
    pose_shape: &[[f64; 3]],
    steps: usize,
) -> Result<Transfer, AppError> {
    crate::model::check_shape(model, "style shape", style_shape)?;
    crate::model::check_shape(model, "pose shape", pose_shape)?;
    let [a, b]: [Vec<f32>; 2] =
        model.encode_shapes(&[style_shape, pose_shape])?.try_into().expect("one code per shape");
    transfer_codes(model, &a, &b, steps)
}

/// [`transfer`] from the two codes.
pub fn transfer_codes(
    model: &mut dyn ShapeCodec,
    style_code: &[f32],
    pose_code: &[f32],
    steps: usize,
) -> Result<Transfer, AppError> {
    if steps < 2 {
        return Err(AppError::Invalid {
            what: "steps",
            reason: format!("{steps} (at least 2: the endpoints)"),
        });
    }
    check_code(model, "style code", style_code)?;
    check_code(model, "pose code", pose_code)?;
    let split = model.latent_split();
    let alphas = line_alphas(steps);
    let mut codes =
        vec![split.swap(style_code, pose_code), style_code.to_vec(), pose_code.to_vec()];
    codes.extend(pose_interpolation_codes(style_code, pose_code, &alphas, split));
    codes.extend(style_interpolation_codes(pose_code, style_code, &alphas, split));
    let mut decoded = model.decode_codes(&codes)?.into_iter();
    let mut next = || decoded.next().expect("one decoding per code");
    let swapped = next();
    let reconstructions = [next(), next()];
    let pose_row = (0..steps).map(|_| next()).collect();
    let style_row = (0..steps).map(|_| next()).collect();
    Ok(Transfer {
        codes: [style_code.to_vec(), pose_code.to_vec()],
        swapped,
        reconstructions,
        alphas,
        pose_row,
        style_row,
    })
}

/// Decodes the bilinear grid between four shapes' codes (see [`bilinear_grid_codes`]), row-major.
pub fn bilinear_grid(
    model: &mut dyn ShapeCodec,
    corners: [&[f32]; 4],
    rows: usize,
    columns: usize,
) -> Result<Vec<Vec<[f64; 3]>>, AppError> {
    if rows < 2 || columns < 2 {
        return Err(AppError::Invalid {
            what: "grid",
            reason: format!("{rows} × {columns} (at least 2 × 2: the corners)"),
        });
    }
    for corner in corners {
        check_code(model, "grid corner code", corner)?;
    }
    let split = model.latent_split();
    Ok(model.decode_codes(&bilinear_grid_codes(split, corners, rows, columns))?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SPLIT: LatentSplit = LatentSplit { intrinsic: 3, extrinsic: 2 };

    #[test]
    fn block_interpolations_move_one_block() {
        let a = [0.0, 0.0, 0.0, 0.0, 0.0];
        let b = [1.0, 2.0, 3.0, 4.0, 8.0];
        let style = style_interpolation_codes(&a, &b, &[0.0, 0.5, 1.0], SPLIT);
        assert_eq!(style[1], vec![0.5, 1.0, 1.5, 0.0, 0.0]);
        assert_eq!(style[2], SPLIT.swap(&b, &a));
        let pose = pose_interpolation_codes(&a, &b, &[0.0, 0.5, 1.0], SPLIT);
        assert_eq!(pose[0], a.to_vec());
        assert_eq!(pose[1], vec![0.0, 0.0, 0.0, 2.0, 4.0]);
        assert_eq!(pose[2], SPLIT.swap(&a, &b));
    }

    proptest! {
        #[test]
        fn grid_corners_are_exact_and_the_centre_is_the_mean(
            values in proptest::collection::vec(-3.0f32..3.0, 20),
            rows in 2usize..5, columns in 2usize..5,
        ) {
            let c: Vec<&[f32]> = values.chunks(5).collect();
            let grid = bilinear_grid_codes(SPLIT, [c[0], c[1], c[2], c[3]], rows, columns);
            prop_assert_eq!(grid.len(), rows * columns);
            prop_assert_eq!(&grid[0], &c[0].to_vec());
            prop_assert_eq!(&grid[columns - 1], &c[1].to_vec());
            prop_assert_eq!(&grid[(rows - 1) * columns], &c[2].to_vec());
            prop_assert_eq!(&grid[rows * columns - 1], &c[3].to_vec());
            // Bilinear: every cell is the (u, v)-weighted mean of the corners.
            for r in 0..rows {
                for col in 0..columns {
                    let (u, v) = (col as f64 / (columns - 1) as f64, r as f64 / (rows - 1) as f64);
                    for k in 0..5 {
                        let expected = (1.0 - v) * ((1.0 - u) * f64::from(c[0][k]) + u * f64::from(c[1][k]))
                            + v * ((1.0 - u) * f64::from(c[2][k]) + u * f64::from(c[3][k]));
                        prop_assert!((f64::from(grid[r * columns + col][k]) - expected).abs() < 1e-5);
                    }
                }
            }
        }
    }
}
