//! Shape completion: the latent code whose decoding best covers a partial scan.
//!
//! This is based on: Cosmo et al., "LIMP" (ECCV 2020), supplementary §"Shape completion of real
//! scans", which follows Litany et al., "Deformable Shape Completion with Graph Convolutional
//! Autoencoders" (CVPR 2018): search the latent space for a code whose decoding overlaps the
//! part, the overlap measured by the asymmetric Chamfer distance part → completion.
//!
//! The part P is a point set (a partial mesh's vertices or a point cloud) with no known
//! correspondence and in an unknown rigid pose. We minimize over the code z and a rigid motion
//! M (proper rotation + translation, applied to the part)
//!
//! `E(z, M) = mean_{p ∈ P} min_v |M p − dec(z)_v|² + λ · mean_k u_k²`, `z = μ + s ⊙ u`,
//!
//! with μ, s the per-dimension mean and standard deviation of the training codes (u is the
//! whitened code; λ = 0 by default). Nearest neighbours come from a k-d tree over the decoded
//! vertices, rebuilt after every step. The minimization:
//!
//! 1. starts: the mean code and every given training code. For each, a pose search: 168
//!    rotations (the cube group times ±45° turns) × 7 placements of the part's centroid, each
//!    refined by a few ICP iterations (nearest neighbours, then orthogonal Procrustes without
//!    reflections) on a subsample of the part; the best few refined on the whole part;
//! 2. the `restarts` training codes with the lowest energy after the pose search, and the mean
//!    code, are optimized: alternately one point-to-plane ICP step on M and one gradient step on
//!    u with a backtracking line search, the gradient coming from the decoder's VJP
//!    ([`ShapeCodec::decode_code_vjp`]) with the correspondences held fixed (the energy is
//!    piecewise smooth in z; its gradient is exact between changes of the nearest neighbours).
//!    Every accepted step lowers the energy;
//! 3. the result is the lowest-energy restart.

use limp_data::align::{Reflections, RigidMotion, align};
use limp_mesh::vector::{cross, dot, sub};
use limp_model::ShapeCodec;

use crate::error::{AppError, check_points};
use crate::model::{check_code, check_faces};
use crate::nearest::{ChamferDistance, NearestNeighbors};
use crate::sample::CodeStatistics;

/// Options of [`complete`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompletionOptions {
    /// Training codes optimized in full after the pose search (the best ones by energy); the
    /// mean code is always optimized too.
    pub restarts: usize,
    /// ICP iterations of the fine stage of the pose search (per refined candidate).
    pub icp_iterations: usize,
    /// Alternations of an ICP step and a gradient step on the code, per restart (at most: a
    /// restart stops at a local minimum).
    pub iterations: usize,
    /// Initial length of the gradient step, in whitened units (standard deviations of the
    /// training codes); the line search halves and doubles it.
    pub step: f64,
    /// λ, the weight of the prior `mean_k u_k²` (0: the Chamfer term alone, as in the paper).
    pub prior_weight: f64,
}

impl Default for CompletionOptions {
    fn default() -> Self {
        Self { restarts: 3, icp_iterations: 20, iterations: 150, step: 0.1, prior_weight: 0.0 }
    }
}

/// Where a restart started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartCode {
    /// The mean of the training codes.
    Mean,
    /// Training code `index` (in the order given to [`complete`]).
    Training(usize),
}

/// One restart's energies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestartReport {
    /// Its start.
    pub start: StartCode,
    /// Chamfer distance after the pose search, before any change of the code.
    pub initial: ChamferDistance,
    /// Chamfer distance of its best state.
    pub best: ChamferDistance,
}

/// The result of [`complete`].
#[derive(Debug, Clone, PartialEq)]
pub struct Completion {
    /// The code found.
    pub code: Vec<f32>,
    /// Its decoding: the completed shape, in the decoder's frame.
    pub positions: Vec<[f64; 3]>,
    /// The motion that takes the part onto the completion.
    pub motion: RigidMotion,
    /// The part moved by `motion`.
    pub partial_aligned: Vec<[f64; 3]>,
    /// The achieved asymmetric Chamfer distance part → completion.
    pub chamfer: ChamferDistance,
    /// The restart that found it.
    pub start: StartCode,
    /// Every optimized restart, in the order run (the mean code first).
    pub restarts: Vec<RestartReport>,
    /// Pose-search energies of every start (mean first, then the training codes in order).
    pub screening: Vec<(StartCode, ChamferDistance)>,
}

/// The 24 proper rotations of the cube (signed permutation matrices of determinant +1).
pub fn cube_rotations() -> Vec<[[f64; 3]; 3]> {
    let permutations = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut rotations = Vec::with_capacity(24);
    for permutation in permutations {
        // The sign of the permutation: odd permutations need an odd number of sign flips.
        let inversions = (0..3)
            .flat_map(|i| (i + 1..3).map(move |j| (i, j)))
            .filter(|&(i, j)| permutation[i] > permutation[j])
            .count();
        for signs in 0..8u32 {
            let sign = |axis: usize| if signs >> axis & 1 == 1 { -1.0 } else { 1.0 };
            let flips = signs.count_ones() as usize;
            if (inversions + flips) % 2 == 1 {
                continue;
            }
            let mut r = [[0.0; 3]; 3];
            for row in 0..3 {
                r[row][permutation[row]] = sign(row);
            }
            rotations.push(r);
        }
    }
    rotations
}

fn centroid(points: &[[f64; 3]]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for p in points {
        for k in 0..3 {
            c[k] += p[k];
        }
    }
    c.map(|x| x / points.len() as f64)
}

/// Nearest decoded vertex and squared distance of every moved part point.
fn correspondences(tree: &NearestNeighbors, moved: &[[f64; 3]]) -> (Vec<usize>, Vec<f64>) {
    moved.iter().map(|q| tree.nearest(q)).unzip()
}

/// Area-weighted vertex normals (unit; zero where a vertex has no face of positive area).
fn vertex_normals(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut normals = vec![[0.0; 3]; positions.len()];
    for face in faces {
        let [a, b, c] = face.map(|v| positions[v as usize]);
        let (u, w) = (sub(b, a), sub(c, a));
        let n = cross(u, w);
        for &v in face {
            for k in 0..3 {
                normals[v as usize][k] += n[k];
            }
        }
    }
    for n in &mut normals {
        let length = dot(*n, *n).sqrt();
        if length > 0.0 {
            *n = n.map(|x| x / length);
        }
    }
    normals
}

/// The rotation `exp([ω]×)` (Rodrigues' formula).
fn rotation_of(omega: [f64; 3]) -> [[f64; 3]; 3] {
    let angle = dot(omega, omega).sqrt();
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if angle == 0.0 {
        return identity;
    }
    let k = omega.map(|x| x / angle);
    let (s, c) = angle.sin_cos();
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let skew = match (i, j) {
                (0, 1) => -k[2],
                (0, 2) => k[1],
                (1, 0) => k[2],
                (1, 2) => -k[0],
                (2, 0) => -k[1],
                (2, 1) => k[0],
                _ => 0.0,
            };
            identity[i][j] * c + s * skew + (1.0 - c) * k[i] * k[j]
        })
    })
}

/// Solves the 6 × 6 system `a x = b` by Gaussian elimination with partial pivoting; `None` when
/// it is numerically singular (a part that does not fix the pose, e.g. a plane).
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    let scale = (0..6).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    for col in 0..6 {
        let pivot = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        // Relative to the largest diagonal entry: below this the pose is not determined.
        if a[pivot][col].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..6 {
            let factor = a[row][col] / a[col][col];
            for j in col..6 {
                a[row][j] -= factor * a[col][j];
            }
            b[row] -= factor * b[col];
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let rest: f64 = (row + 1..6).map(|j| a[row][j] * x[j]).sum();
        x[row] = (b[row] - rest) / a[row][row];
    }
    Some(x)
}

/// One point-to-plane ICP step (Chen & Medioni 1992): with each moved part point q_i matched to
/// its nearest vertex x_i of normal n_i, the small motion (ω, τ) minimizing
/// `Σ ((q_i + ω × q_i + τ − x_i) · n_i)²`, applied as `exp([ω]×)` then τ. Point-to-point ICP
/// slides a part along a surface very slowly; this converges in a few steps. Falls back to a
/// point-to-point (Procrustes) step when the system is singular.
fn point_to_plane_step(
    motion: RigidMotion,
    moved: &[[f64; 3]],
    matched: &[[f64; 3]],
    normals: &[[f64; 3]],
    partial: &[[f64; 3]],
) -> RigidMotion {
    let mut normal_matrix = [[0.0; 6]; 6];
    let mut right = [0.0; 6];
    for ((q, x), n) in moved.iter().zip(matched).zip(normals) {
        let c = cross(*q, *n);
        let row = [c[0], c[1], c[2], n[0], n[1], n[2]];
        let residual = dot(sub(*x, *q), *n);
        for i in 0..6 {
            right[i] += row[i] * residual;
            for j in 0..6 {
                normal_matrix[i][j] += row[i] * row[j];
            }
        }
    }
    match solve6(normal_matrix, right) {
        Some(delta) => {
            let turn = rotation_of([delta[0], delta[1], delta[2]]);
            let apply = |m: &[[f64; 3]; 3], v: [f64; 3]| -> [f64; 3] {
                std::array::from_fn(|i| dot(m[i], v))
            };
            let rotation: [[f64; 3]; 3] = std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|k| turn[i][k] * motion.rotation[k][j]).sum())
            });
            let turned = apply(&turn, motion.translation);
            RigidMotion { rotation, translation: std::array::from_fn(|k| turned[k] + delta[3 + k]) }
        }
        None => align(partial, matched, Reflections::Forbid),
    }
}

/// ICP from `motion`: `iterations` point-to-plane steps. Returns the last motion and its
/// Chamfer distance (point to point, measured after the last step).
fn icp(
    tree: &NearestNeighbors,
    decoded: &[[f64; 3]],
    normals: &[[f64; 3]],
    partial: &[[f64; 3]],
    mut motion: RigidMotion,
    iterations: usize,
) -> (RigidMotion, ChamferDistance) {
    for _ in 0..iterations {
        let moved = motion.apply_all(partial);
        let (nearest, _) = correspondences(tree, &moved);
        let matched: Vec<[f64; 3]> = nearest.iter().map(|&v| decoded[v]).collect();
        let matched_normals: Vec<[f64; 3]> = nearest.iter().map(|&v| normals[v]).collect();
        motion = point_to_plane_step(motion, &moved, &matched, &matched_normals, partial);
    }
    let (_, squared) = correspondences(tree, &motion.apply_all(partial));
    (motion, ChamferDistance::from_squared(&squared))
}

/// Rotations of the pose search: the cube group composed with the identity and ±45° turns about
/// each axis (168 rotations; every rotation is within about 35° of one of them).
fn search_rotations() -> Vec<[[f64; 3]; 3]> {
    let turn = |axis: usize, angle: f64| {
        let (s, c) = angle.sin_cos();
        let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        r[i][i] = c;
        r[i][j] = -s;
        r[j][i] = s;
        r[j][j] = c;
        r
    };
    let mut turns = vec![turn(0, 0.0)];
    for axis in 0..3 {
        for angle in [-std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_4] {
            turns.push(turn(axis, angle));
        }
    }
    let product = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    };
    cube_rotations().iter().flat_map(|c| turns.iter().map(move |t| product(c, t))).collect()
}

/// Part points used by the coarse stage of the pose search.
const COARSE_POINTS: usize = 64;
/// Candidates of the coarse stage refined with every part point.
const REFINED_CANDIDATES: usize = 6;
/// ICP iterations of the coarse stage.
const COARSE_ITERATIONS: usize = 4;

/// The best pose of the part on one decoding. Coarse stage: every search rotation, the part's
/// centroid put at the decoding's centroid and at 6 anchors ± a quarter of the decoding's extent
/// along each axis (a part's centroid is not the whole's, and ICP started at the wrong one
/// slides into a local minimum), a few ICP iterations on a subsample of the part. Fine stage:
/// the best candidates refined by `iterations` ICP iterations on the whole part.
fn pose_search(
    decoded: &[[f64; 3]],
    faces: &[[u32; 3]],
    partial: &[[f64; 3]],
    iterations: usize,
) -> Result<(RigidMotion, ChamferDistance), AppError> {
    let tree = NearestNeighbors::new(decoded)?;
    let normals = vertex_normals(decoded, faces);
    let stride = partial.len().div_ceil(COARSE_POINTS).max(1);
    let coarse: Vec<[f64; 3]> = partial.iter().step_by(stride).copied().collect();
    let (cp, cx) = (centroid(partial), centroid(decoded));
    let mut extent = [0.0f64; 3];
    for k in 0..3 {
        let (low, high) = decoded
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p[k]), h.max(p[k])));
        extent[k] = high - low;
    }
    let mut anchors = vec![cx];
    for k in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut anchor = cx;
            anchor[k] += sign * 0.25 * extent[k];
            anchors.push(anchor);
        }
    }
    // === Coarse stage.
    let mut candidates: Vec<(RigidMotion, f64)> = Vec::new();
    for rotation in search_rotations() {
        let rotated = RigidMotion { rotation, translation: [0.0; 3] }.apply(cp);
        for anchor in &anchors {
            let start = RigidMotion {
                rotation,
                translation: std::array::from_fn(|k| anchor[k] - rotated[k]),
            };
            let (motion, chamfer) =
                icp(&tree, decoded, &normals, &coarse, start, COARSE_ITERATIONS);
            candidates.push((motion, chamfer.mean_squared));
        }
    }
    candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
    // === Fine stage.
    let mut best: Option<(RigidMotion, ChamferDistance)> = None;
    for (start, _) in candidates.into_iter().take(REFINED_CANDIDATES) {
        let candidate = icp(&tree, decoded, &normals, partial, start, iterations);
        if best.as_ref().is_none_or(|b| candidate.1.mean_squared < b.1.mean_squared) {
            best = Some(candidate);
        }
    }
    Ok(best.expect("at least one candidate"))
}

/// Halvings of the step before a line search gives up (2⁻¹² of the current step).
const MAX_HALVINGS: usize = 12;

/// The state of one restart.
#[derive(Clone)]
struct State {
    code: Vec<f32>,
    positions: Vec<[f64; 3]>,
    motion: RigidMotion,
    chamfer: ChamferDistance,
    energy: f64,
}

/// Finds the code (and the rigid pose of the part) whose decoding best covers `partial`; see the
/// module docs. `faces` mesh the decodings (a trained run's: `TrainedModel::faces`; the ICP
/// steps need their normals). `training_codes` (at least one) give the restarts and the
/// statistics that whiten the code.
pub fn complete(
    model: &mut dyn ShapeCodec,
    faces: &[[u32; 3]],
    partial: &[[f64; 3]],
    training_codes: &[Vec<f32>],
    options: &CompletionOptions,
) -> Result<Completion, AppError> {
    // === Preconditions.
    if partial.len() < 3 {
        return Err(AppError::Invalid {
            what: "partial",
            reason: format!("{} points (a rigid pose needs at least 3)", partial.len()),
        });
    }
    check_points("partial", partial)?;
    if !(options.step.is_finite() && options.step > 0.0) {
        return Err(AppError::Invalid {
            what: "step",
            reason: format!("{} (must be a finite number > 0)", options.step),
        });
    }
    if !(options.prior_weight.is_finite() && options.prior_weight >= 0.0) {
        return Err(AppError::Invalid {
            what: "prior_weight",
            reason: format!("{} (must be a finite number ≥ 0)", options.prior_weight),
        });
    }
    check_faces(model, faces)?;
    for code in training_codes {
        check_code(model, "training code", code)?;
    }
    let statistics = CodeStatistics::from_codes(training_codes)?;
    let (mean, scale) = (&statistics.mean, &statistics.standard_deviation);
    let whiten = |code: &[f32]| -> Vec<f64> {
        code.iter()
            .zip(mean.iter().zip(scale))
            .map(|(&z, (&m, &s))| if s > 0.0 { (f64::from(z) - m) / s } else { 0.0 })
            .collect()
    };
    let unwhiten = |u: &[f64]| -> Vec<f32> {
        u.iter().zip(mean.iter().zip(scale)).map(|(&u, (&m, &s))| (m + s * u) as f32).collect()
    };
    let prior =
        |u: &[f64]| options.prior_weight * u.iter().map(|x| x * x).sum::<f64>() / u.len() as f64;

    // === Pose search on every start.
    let mut starts = vec![(StartCode::Mean, statistics.mean_code())];
    starts.extend(
        training_codes.iter().cloned().enumerate().map(|(i, c)| (StartCode::Training(i), c)),
    );
    let decoded = model.decode_codes(&starts.iter().map(|(_, c)| c.clone()).collect::<Vec<_>>())?;
    let mut screened = Vec::with_capacity(starts.len());
    for ((start, code), positions) in starts.into_iter().zip(decoded) {
        let (motion, chamfer) = pose_search(&positions, faces, partial, options.icp_iterations)?;
        let energy = chamfer.mean_squared + prior(&whiten(&code));
        screened.push((start, State { code, positions, motion, chamfer, energy }));
    }
    let screening = screened.iter().map(|(start, state)| (*start, state.chamfer)).collect();
    let mut chosen: Vec<&(StartCode, State)> = screened[1..].iter().collect();
    chosen.sort_by(|a, b| a.1.energy.total_cmp(&b.1.energy));
    chosen.truncate(options.restarts);
    chosen.insert(0, &screened[0]);

    // === Alternate ICP steps and line-searched gradient steps from each chosen start.
    let count = partial.len() as f64;
    let latent = scale.len() as f64;
    // The energy of a code at a fixed pose: decode, nearest neighbours, Chamfer + prior.
    let evaluate =
        |model: &mut dyn ShapeCodec, u: &[f64], motion: &RigidMotion| -> Result<State, AppError> {
            let code = unwhiten(u);
            let positions = model.decode_codes(std::slice::from_ref(&code))?.remove(0);
            let tree = NearestNeighbors::new(&positions)?;
            let (_, squared) = correspondences(&tree, &motion.apply_all(partial));
            let chamfer = ChamferDistance::from_squared(&squared);
            let energy = chamfer.mean_squared + prior(u);
            Ok(State { code, positions, motion: *motion, chamfer, energy })
        };
    let mut reports = Vec::with_capacity(chosen.len());
    let mut overall: Option<(StartCode, State)> = None;
    for (start, initial) in chosen {
        let mut current = initial.clone();
        let mut u = whiten(&current.code);
        let mut step = options.step;
        for _ in 0..options.iterations {
            // ICP step on the current decoding (kept only if it lowers the energy).
            let tree = NearestNeighbors::new(&current.positions)?;
            let normals = vertex_normals(&current.positions, faces);
            let (motion, chamfer) =
                icp(&tree, &current.positions, &normals, partial, current.motion, 1);
            if chamfer.mean_squared + prior(&u) < current.energy {
                current.motion = motion;
                current.chamfer = chamfer;
                current.energy = chamfer.mean_squared + prior(&u);
            }
            // Gradient with respect to the decoded vertices, correspondences fixed.
            let moved = current.motion.apply_all(partial);
            let (nearest, _) = correspondences(&tree, &moved);
            let mut points_bar = vec![[0.0; 3]; current.positions.len()];
            for (q, &v) in moved.iter().zip(&nearest) {
                for k in 0..3 {
                    points_bar[v][k] += 2.0 * (current.positions[v][k] - q[k]) / count;
                }
            }
            // Pull back to the code, then to the whitened code (z = μ + s ⊙ u).
            let (_, code_gradient) = model.decode_code_vjp(&current.code, &points_bar)?;
            let gradient: Vec<f64> = code_gradient
                .iter()
                .zip(scale)
                .zip(&u)
                .map(|((g, s), u)| g * s + 2.0 * options.prior_weight * u / latent)
                .collect();
            let norm = gradient.iter().map(|g| g * g).sum::<f64>().sqrt();
            if norm == 0.0 {
                break;
            }
            // Backtracking: the step (a whitened length along −∇) halves until the energy, with
            // the correspondences recomputed, goes down; it grows again after a success.
            let mut accepted = false;
            for _ in 0..MAX_HALVINGS {
                let trial: Vec<f64> =
                    u.iter().zip(&gradient).map(|(u, g)| u - step * g / norm).collect();
                let candidate = evaluate(model, &trial, &current.motion)?;
                if candidate.energy < current.energy {
                    current = candidate;
                    u = trial;
                    step *= 2.0;
                    accepted = true;
                    break;
                }
                step *= 0.5;
            }
            if !accepted {
                // No descent at this pose down to a negligible step: a local minimum.
                break;
            }
        }
        reports.push(RestartReport {
            start: *start,
            initial: initial.chamfer,
            best: current.chamfer,
        });
        if overall.as_ref().is_none_or(|(_, o)| current.energy < o.energy) {
            overall = Some((*start, current));
        }
    }
    let (start, best) = overall.expect("the mean code is always optimized");
    Ok(Completion {
        partial_aligned: best.motion.apply_all(partial),
        code: best.code,
        positions: best.positions,
        motion: best.motion,
        chamfer: best.chamfer,
        start,
        restarts: reports,
        screening,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pose_search_finds_the_motion_of_a_cut_part() {
        // 642 vertices: ICP's basin on a vertex set shrinks with the vertex spacing.
        let sphere = limp_mesh::generators::icosphere(3);
        let shape: Vec<[f64; 3]> = sphere
            .positions
            .iter()
            .map(|p| [1.6 * p[0] + 0.2 * p[1] * p[1], p[1], 0.7 * p[2] + 0.3 * (2.0 * p[0]).sin()])
            .collect();
        let kept: Vec<[f64; 3]> =
            shape.iter().copied().filter(|p| p[0] + 0.3 * p[1] > -0.1).collect();
        for (angle, axis) in [(0.4f64, 0usize), (1.3, 1), (2.5, 2), (-2.0, 0)] {
            let (s, c) = angle.sin_cos();
            let mut rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
            rotation[i][i] = c;
            rotation[i][j] = -s;
            rotation[j][i] = s;
            rotation[j][j] = c;
            let motion = RigidMotion { rotation, translation: [0.5, -1.0, 2.0] };
            let partial = motion.apply_all(&kept);
            let (_, chamfer) = pose_search(&shape, &sphere.faces, &partial, 30).unwrap();
            assert!(chamfer.mean < 1e-6, "angle {angle} about axis {axis}: {}", chamfer.mean);
        }
    }

    #[test]
    fn the_cube_group_has_24_distinct_proper_rotations() {
        let rotations = cube_rotations();
        assert_eq!(rotations.len(), 24);
        for (i, r) in rotations.iter().enumerate() {
            let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
                - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            assert_eq!(det, 1.0, "rotation {i}");
            assert!(rotations[..i].iter().all(|q| q != r), "rotation {i} repeats");
        }
    }
}
