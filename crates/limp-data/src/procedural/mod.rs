//! The procedural shape family: a quadruped creature on one closed genus-0 template mesh,
//! deformed by style (non-isometric proportions) and pose (near-isometric articulation).
//!
//! Construction, once per [`TemplateOptions`]:
//! 1. a skeleton of 13 round-cone bones as a smooth-union signed distance field;
//! 2. its zero level set by surface nets on a grid whose spacing is chosen for the requested
//!    vertex count, checked to be a closed, oriented, connected manifold with Euler
//!    characteristic 2 (the grid is refined until it is);
//! 3. an optional decimation step ([`TemplateDecimator`]; none by default);
//! 4. tangential relaxation with re-projection onto the level set, for well-shaped triangles;
//! 5. skinning weights from each vertex's distance to every bone's surface.
//!
//! Any `(style, pose)` is then one linear-blend skinning pass of the template
//! ([`ProceduralFamily::shape`]); all shapes share the template's faces and vertex order.

mod creature;
mod isosurface;
mod linear;
mod sdf;

pub use creature::{BONE_NAMES, NUM_BONES, PoseParameters, StyleParameters};

use crate::{DataError, DatasetManifest, ShapeEntry, Split};
use creature::{
    Affine, Bone, CollisionCheck, bone_transforms, rest_skeleton, skin, skinning_weights,
};
use limp_mesh::TriMesh;
use linear::{Vector, sub};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How the template mesh is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TemplateOptions {
    /// Approximate vertex count of the template (the result is within about 10 %).
    /// Supported range 800–20 000; the default is 2 000.
    pub target_vertices: usize,
    /// Blend radius of the smooth union of bones, in creature units (body length ≈ 3.2).
    pub union_blend_radius: f64,
    /// Width of the skinning-weight blend between bones, in creature units.
    pub skinning_blend_width: f64,
    /// Distance over which the skinning weights are then smoothed along the surface, in
    /// creature units: `(length / mean edge)²` rounds of averaging each vertex's weights with
    /// its neighbours' (a diffusion over about this distance, whatever the resolution). It
    /// spreads every joint's bend so that large poses keep the triangles well shaped; 0 keeps
    /// the distance-based weights (records written before this option read as 0).
    #[serde(default)]
    pub skinning_smoothing_length: f64,
    /// Rounds of tangential relaxation of the extracted surface.
    pub relaxation_iterations: usize,
    /// `1` (default): extract the isosurface at the target resolution. Above 1: extract this
    /// many times the target vertex count and decimate with [`QuadricDecimation`].
    pub decimation_oversampling: f64,
}

impl Default for TemplateOptions {
    fn default() -> Self {
        Self {
            target_vertices: 2000,
            union_blend_radius: 0.12,
            skinning_blend_width: 0.12,
            skinning_smoothing_length: 0.88,
            relaxation_iterations: 10,
            decimation_oversampling: 1.0,
        }
    }
}

/// A quality decimation step between isosurface extraction and relaxation: the template is
/// extracted with about `oversampling()` times the target vertex count, then decimated to the
/// target. The result must keep the surface closed and genus 0 (it is checked again).
pub trait TemplateDecimator {
    /// How many times the target vertex count the isosurface should have before decimation.
    fn oversampling(&self) -> f64;
    /// Decimates `mesh` to about `target_vertices` vertices.
    fn decimate(&self, mesh: TriMesh, target_vertices: usize) -> Result<TriMesh, DataError>;
}

/// No decimation: the isosurface is extracted directly at the target resolution.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoDecimation;

impl TemplateDecimator for NoDecimation {
    fn oversampling(&self) -> f64 {
        1.0
    }

    fn decimate(&self, mesh: TriMesh, _target_vertices: usize) -> Result<TriMesh, DataError> {
        Ok(mesh)
    }
}

/// Quadric-error edge collapse (`limp-decimate`, Garland–Heckbert with quality guards) from an
/// isosurface with `oversampling` times the target vertex count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadricDecimation {
    /// Vertex count of the isosurface over the target (default 4).
    pub oversampling: f64,
}

impl Default for QuadricDecimation {
    fn default() -> Self {
        Self { oversampling: 4.0 }
    }
}

impl TemplateDecimator for QuadricDecimation {
    fn oversampling(&self) -> f64 {
        self.oversampling
    }

    fn decimate(&self, mesh: TriMesh, target_vertices: usize) -> Result<TriMesh, DataError> {
        limp_decimate::decimate(&mesh, &limp_decimate::DecimateOptions::vertices(target_vertices))
            .map(|decimated| decimated.to_mesh())
            .map_err(|error| DataError::Template { message: format!("decimation: {error}") })
    }
}

/// Size and triangle quality of the template.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TemplateStats {
    /// `#V`.
    pub num_vertices: usize,
    /// `#F` (= 2 `#V` − 4 for a closed genus-0 triangle mesh).
    pub num_faces: usize,
    /// Smallest corner angle, degrees.
    pub min_angle_degrees: f64,
    /// Largest corner angle, degrees.
    pub max_angle_degrees: f64,
    /// Share of corner angles below 20°.
    pub fraction_below_20_degrees: f64,
    /// Mean edge length, creature units.
    pub mean_edge_length: f64,
    /// Grid spacing the isosurface was extracted at.
    pub grid_spacing: f64,
}

/// The template mesh with its skeleton and skinning weights: any (style, pose) on demand.
#[derive(Debug, Clone)]
pub struct ProceduralFamily {
    bones: Vec<Bone>,
    template: TriMesh,
    weights: Vec<Vec<(u32, f64)>>,
    stats: TemplateStats,
}

impl ProceduralFamily {
    /// Builds the template, decimating when `options.decimation_oversampling > 1`.
    pub fn new(options: &TemplateOptions) -> Result<Self, DataError> {
        if options.decimation_oversampling > 1.0 {
            let decimator = QuadricDecimation { oversampling: options.decimation_oversampling };
            Self::with_decimator(options, &decimator)
        } else {
            Self::with_decimator(options, &NoDecimation)
        }
    }

    /// Builds the template with a custom decimation step (`options.decimation_oversampling` is
    /// ignored: the decimator says its own oversampling).
    pub fn with_decimator(
        options: &TemplateOptions,
        decimator: &dyn TemplateDecimator,
    ) -> Result<Self, DataError> {
        validate_template_options(options)?;
        let bones = rest_skeleton();
        let cones: Vec<sdf::RoundCone> = bones.iter().map(|bone| bone.cone).collect();
        let blend = options.union_blend_radius;
        let field = |p: Vector| sdf::union_distance(&cones, blend, p);

        // === Extract: pick the grid spacing for the vertex count, refine until manifold
        let oversampling = decimator.oversampling();
        if !(oversampling.is_finite() && oversampling >= 1.0) {
            return Err(DataError::InvalidOption {
                option: "TemplateDecimator::oversampling",
                message: format!("{oversampling} (must be at least 1)"),
            });
        }
        let wanted = options.target_vertices as f64 * oversampling;
        // A first extraction at a coarse probe spacing measures vertices per unit spacing⁻²:
        // surface nets put about one vertex per grid-cell face the surface crosses.
        let probe_spacing = 0.1;
        let probe = extract(&cones, blend, &field, probe_spacing, [0.0; 3]);
        let mut spacing = probe_spacing * (probe.positions.len() as f64 / wanted).sqrt();
        // One secant correction from the count at that spacing brings it within a few percent.
        let first = extract(&cones, blend, &field, spacing, [0.0; 3]);
        spacing *= (first.positions.len() as f64 / wanted).sqrt();
        let mut attempts = Vec::new();
        let mut extracted = loop {
            // Where a thin gap between two bones straddles a grid cell, a cell face can hold
            // a saddle and the surface pinches to a non-manifold edge; shifting the grid by a
            // fraction of a cell moves the samples off it while keeping the resolution. The
            // shifts are the fractional parts of multiples of irrational numbers (a
            // low-discrepancy sequence), so that successive attempts sample new positions.
            let shift = [0.618_034, 0.414_214, 0.732_051]
                .map(|step| (attempts.len() as f64 * step).fract());
            let candidate = extract(&cones, blend, &field, spacing, shift);
            match isosurface::check_closed_genus_zero(candidate.positions.len(), &candidate.faces) {
                Ok(()) => break candidate,
                Err(message) => attempts
                    .push(format!("spacing {spacing:.4}, grid shift {shift:.2?}: {message}")),
            }
            // Loop exit on failure: eight shifts without a manifold surface means features
            // thinner than the grid resolves; the caller can ask for more vertices.
            if attempts.len() == 8 {
                return Err(DataError::Template { message: attempts.join("; ") });
            }
        };

        // === Decimate (pluggable), then check the topology again
        if oversampling > 1.0 {
            let mesh = TriMesh::new(extracted.positions, extracted.faces);
            let decimated = decimator.decimate(mesh, options.target_vertices)?;
            isosurface::check_closed_genus_zero(decimated.num_vertices(), &decimated.faces)
                .map_err(|message| DataError::Template {
                    message: format!("after decimation: {message}"),
                })?;
            extracted =
                isosurface::Extracted { positions: decimated.positions, faces: decimated.faces };
        }

        // === Relax toward well-shaped triangles, staying on the surface
        let gradient_step = 1e-4 * spacing;
        let gradient = |p: Vector| sdf::union_gradient(&cones, blend, p, gradient_step);
        // Relaxation and Delaunay flips alternate: flips remove the obtuse pairs that
        // relaxation cannot, relaxation evens out the valences that flips create.
        // Valence-3 vertices are merged away first: no flip can improve their needles.
        for round in 0..3 {
            let iterations = options.relaxation_iterations / 3
                + usize::from(round < options.relaxation_iterations % 3);
            isosurface::remove_valence_three(&mut extracted.positions, &mut extracted.faces);
            isosurface::relax(
                &mut extracted.positions,
                &extracted.faces,
                &field,
                &gradient,
                iterations,
            );
            isosurface::flip_to_delaunay(&extracted.positions, &mut extracted.faces);
        }
        isosurface::check_closed_genus_zero(extracted.positions.len(), &extracted.faces).map_err(
            |message| DataError::Template { message: format!("after relaxation: {message}") },
        )?;
        let template = TriMesh::new(extracted.positions, extracted.faces);
        let stats = template_stats(&template, spacing);
        if stats.min_angle_degrees < 1.0 {
            return Err(DataError::Template {
                message: format!(
                    "a triangle has a {:.3}° angle after relaxation",
                    stats.min_angle_degrees
                ),
            });
        }

        // === Skinning weights from distances to bone surfaces
        let weights: Vec<Vec<(u32, f64)>> = template
            .positions
            .iter()
            .map(|&p| skinning_weights(&bones, p, options.skinning_blend_width))
            .collect();
        let smoothing = (options.skinning_smoothing_length / stats.mean_edge_length).powi(2);
        let weights = smooth_weights(&template, weights, smoothing.round() as usize);
        Ok(Self { bones, template, weights, stats })
    }

    /// The template: neutral style, rest pose.
    pub fn template(&self) -> &TriMesh {
        &self.template
    }

    /// Size and quality of the template.
    pub fn stats(&self) -> TemplateStats {
        self.stats
    }

    /// The skinning weights of vertex `vertex`: `(bone, weight)` pairs summing to 1.
    pub fn skinning_weights(&self, vertex: usize) -> &[(u32, f64)] {
        &self.weights[vertex]
    }

    /// The creature with proportions `style` in pose `pose`: the template's faces, new positions.
    pub fn shape(
        &self,
        style: &StyleParameters,
        pose: &PoseParameters,
    ) -> Result<TriMesh, DataError> {
        if !style.is_valid() {
            return Err(DataError::InvalidOption {
                option: "style",
                message: format!("{style:?} (factors must be finite and positive)"),
            });
        }
        if !pose.is_valid() {
            return Err(DataError::InvalidOption {
                option: "pose",
                message: format!(
                    "{} rotations (expected {NUM_BONES}, all finite)",
                    pose.rotations.len()
                ),
            });
        }
        let transforms: Vec<Affine> = bone_transforms(&self.bones, style, pose);
        let positions = skin(&self.template.positions, &self.weights, &transforms);
        Ok(TriMesh::new(positions, self.template.faces.clone()))
    }
}

/// Bounding box of the bones (smooth union with radius `blend`) with a margin, then surface nets at `spacing` on a grid shifted by
/// `shift` (fractions of a cell, each in `[0, 1)`).
fn extract(
    cones: &[sdf::RoundCone],
    blend: f64,
    field: &(dyn Fn(Vector) -> f64 + Sync),
    spacing: f64,
    shift: [f64; 3],
) -> isosurface::Extracted {
    let mut lower = [f64::INFINITY; 3];
    let mut upper = [f64::NEG_INFINITY; 3];
    for cone in cones {
        for (centre, radius) in [(cone.a, cone.radius_a), (cone.b, cone.radius_b)] {
            for axis in 0..3 {
                lower[axis] = lower[axis].min(centre[axis] - radius);
                upper[axis] = upper[axis].max(centre[axis] + radius);
            }
        }
    }
    // Each smooth minimum lies at most blend / 4 below the plain minimum, so the field is at
    // least (min over bones) − (#bones − 1)·blend / 4 and the surface lies within that distance
    // of the bones' box; two more spacings keep the grid's outer points outside.
    let margin = (cones.len() - 1) as f64 * blend / 4.0 + 2.0 * spacing;
    let lower: Vector = std::array::from_fn(|axis| lower[axis] - margin - shift[axis] * spacing);
    isosurface::surface_nets(field, lower, upper.map(|u| u + margin), spacing)
}

fn validate_template_options(options: &TemplateOptions) -> Result<(), DataError> {
    if !(800..=20_000).contains(&options.target_vertices) {
        return Err(DataError::InvalidOption {
            option: "target_vertices",
            message: format!("{} (supported: 800 to 20000)", options.target_vertices),
        });
    }
    if !(options.decimation_oversampling.is_finite()
        && (1.0..=16.0).contains(&options.decimation_oversampling))
    {
        return Err(DataError::InvalidOption {
            option: "decimation_oversampling",
            message: format!("{} (supported: 1 to 16)", options.decimation_oversampling),
        });
    }
    let positive = [
        ("union_blend_radius", options.union_blend_radius),
        ("skinning_blend_width", options.skinning_blend_width),
    ];
    for (option, value) in positive {
        if !(value.is_finite() && value > 0.0 && value < 1.0) {
            return Err(DataError::InvalidOption {
                option,
                message: format!("{value} (must be in (0, 1))"),
            });
        }
    }
    let smoothing = options.skinning_smoothing_length;
    if !(smoothing.is_finite() && (0.0..=3.0).contains(&smoothing)) {
        return Err(DataError::InvalidOption {
            option: "skinning_smoothing_length",
            message: format!("{smoothing} (supported: 0 to 3)"),
        });
    }
    Ok(())
}

fn template_stats(mesh: &TriMesh, spacing: f64) -> TemplateStats {
    let mut min_angle = f64::INFINITY;
    let mut max_angle: f64 = 0.0;
    let mut below = 0usize;
    let mut edge_sum = 0.0;
    for face in &mesh.faces {
        for angle in isosurface::corner_angles(&mesh.positions, *face) {
            let degrees = angle.to_degrees();
            min_angle = min_angle.min(degrees);
            max_angle = max_angle.max(degrees);
            below += usize::from(degrees < 20.0);
        }
        for corner in 0..3 {
            let a = mesh.positions[face[corner] as usize];
            let b = mesh.positions[face[(corner + 1) % 3] as usize];
            edge_sum += linear::norm(sub(a, b));
        }
    }
    TemplateStats {
        num_vertices: mesh.num_vertices(),
        num_faces: mesh.num_faces(),
        min_angle_degrees: min_angle,
        max_angle_degrees: max_angle,
        fraction_below_20_degrees: below as f64 / (3 * mesh.num_faces()) as f64,
        mean_edge_length: edge_sum / (3 * mesh.num_faces()) as f64,
        grid_spacing: spacing,
    }
}

/// A grid of `num_styles × num_poses` creatures, deterministic from `seed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProceduralOptions {
    /// Seed of the styles and poses.
    pub seed: u64,
    /// Number of styles `S`.
    pub num_styles: usize,
    /// Number of poses `P` (shared by all styles: pose `p` has the same joint angles in every style).
    pub num_poses: usize,
    /// The last `test_poses` poses of every style form the test split.
    pub test_poses: usize,
    /// Every style factor is uniform in `[style_low, style_high]`.
    pub style_low: f64,
    /// See `style_low`.
    pub style_high: f64,
    /// Scale of the pose ranges (1 = the ranges of [`PoseParameters::random`], bends ≤ 80°).
    pub pose_amplitude: f64,
    /// Mesh file extension written: `ply` (binary), `obj` or `off`.
    pub file_extension: String,
    /// The template.
    pub template: TemplateOptions,
}

impl Default for ProceduralOptions {
    fn default() -> Self {
        Self {
            seed: 0,
            num_styles: 10,
            num_poses: 10,
            test_poses: 2,
            style_low: 0.7,
            style_high: 1.35,
            pose_amplitude: 1.0,
            file_extension: "ply".into(),
            template: TemplateOptions::default(),
        }
    }
}

impl ProceduralOptions {
    /// Checks the counts and ranges.
    pub fn validate(&self) -> Result<(), DataError> {
        let invalid = |option, message: String| Err(DataError::InvalidOption { option, message });
        if self.num_styles == 0 || self.num_poses == 0 {
            return invalid(
                "num_styles / num_poses",
                format!("{} × {} (both must be positive)", self.num_styles, self.num_poses),
            );
        }
        if self.test_poses >= self.num_poses {
            return invalid(
                "test_poses",
                format!(
                    "{} of {} poses (at least one must train)",
                    self.test_poses, self.num_poses
                ),
            );
        }
        if !(self.style_low.is_finite()
            && self.style_high.is_finite()
            && 0.2 <= self.style_low
            && self.style_low <= self.style_high
            && self.style_high <= 3.0)
        {
            return invalid(
                "style_low / style_high",
                format!("[{}, {}] (need 0.2 ≤ low ≤ high ≤ 3)", self.style_low, self.style_high),
            );
        }
        if !(self.pose_amplitude.is_finite() && (0.0..=1.5).contains(&self.pose_amplitude)) {
            return invalid(
                "pose_amplitude",
                format!("{} (supported: 0 to 1.5)", self.pose_amplitude),
            );
        }
        if !matches!(self.file_extension.as_str(), "ply" | "obj" | "off") {
            return invalid(
                "file_extension",
                format!("`{}` (ply, obj or off)", self.file_extension),
            );
        }
        validate_template_options(&self.template)
    }

    /// Style `s`; independent of `num_styles` (each style has its own ChaCha stream).
    pub fn style(&self, style: usize) -> StyleParameters {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(2 * style as u64);
        StyleParameters::random(&mut rng, self.style_low, self.style_high)
    }

    /// Pose `p`; independent of `num_poses`. Draws of [`PoseParameters::random`] on pose `p`'s
    /// own stream until one keeps every two bones that are apart in the rest pose apart (by
    /// `COLLISION_MARGIN`, girths taken [`POSE_GIRTH_MARGIN`]× the template's since a pose
    /// serves every style): no leg swings into another or into the body, no tail into a thigh.
    pub fn pose(&self, pose: usize) -> PoseParameters {
        /// Loop exit: at the largest supported amplitude a clear pose takes a few draws.
        const MAX_DRAWS: usize = 10_000;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(2 * pose as u64 + 1);
        let bones = creature::rest_skeleton();
        let check = CollisionCheck::new(&bones, &StyleParameters::NEUTRAL, POSE_GIRTH_MARGIN);
        for _ in 0..MAX_DRAWS {
            let candidate = PoseParameters::random(&mut rng, self.pose_amplitude);
            if check.colliding(&candidate).is_empty() {
                return candidate;
            }
        }
        panic!("no collision-free pose in {MAX_DRAWS} draws at amplitude {}", self.pose_amplitude)
    }

    /// The file name of shape `(style, pose)`.
    pub fn file_name(&self, style: usize, pose: usize) -> String {
        format!("style{style:03}_pose{pose:03}.{}", self.file_extension)
    }
}

/// Girth factor of the collision check of [`ProceduralOptions::pose`] (styles' girths reach
/// 1.35 by default, but their bones also move apart as they lengthen).
pub const POSE_GIRTH_MARGIN: f64 = 1.1;

/// The version of the procedural generator: the same options give the same shapes within a
/// version. 2: the spine joint (14 bones), wider pose ranges with the collision check,
/// smoothed skinning weights — pose changes of about 8 % of the diameter (1: 13 bones, 3 %).
pub const GENERATOR_VERSION: u32 = 2;

fn first_generator() -> u32 {
    1
}

/// What `procedural.json` records next to a generated dataset: the options, the template's
/// statistics and every style's and pose's parameters (the ground truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProceduralRecord {
    /// The version of the generator ([`GENERATOR_VERSION`]; records without one are 1).
    #[serde(default = "first_generator")]
    pub generator: u32,
    /// The options the dataset was generated with.
    pub options: ProceduralOptions,
    /// The template.
    pub template: TemplateStats,
    /// `styles[s]`.
    pub styles: Vec<StyleParameters>,
    /// `poses[p]`.
    pub poses: Vec<PoseParameters>,
}

/// Writes a dataset directory: one mesh per (style, pose), `dataset.toml` (style label = `s`,
/// pose label = `p`, the last `test_poses` poses of each style in the test split), and
/// `procedural.json` ([`ProceduralRecord`]). Returns the manifest.
pub fn write_procedural_dataset(
    dir: impl AsRef<Path>,
    options: &ProceduralOptions,
) -> Result<DatasetManifest, DataError> {
    use rayon::prelude::*;
    options.validate()?;
    let dir = dir.as_ref();
    std::fs::create_dir_all(dir).map_err(|error| DataError::io(dir, error))?;
    let family = ProceduralFamily::new(&options.template)?;
    let styles: Vec<StyleParameters> = (0..options.num_styles).map(|s| options.style(s)).collect();
    let poses: Vec<PoseParameters> = (0..options.num_poses).map(|p| options.pose(p)).collect();
    let grid: Vec<(usize, usize)> =
        (0..options.num_styles).flat_map(|s| (0..options.num_poses).map(move |p| (s, p))).collect();
    grid.par_iter().try_for_each(|&(s, p)| {
        let mesh = family.shape(&styles[s], &poses[p])?;
        crate::io::write_shape(&dir.join(options.file_name(s, p)), &mesh)
    })?;
    let shapes = grid
        .iter()
        .map(|&(s, p)| ShapeEntry {
            file: options.file_name(s, p).into(),
            style: s.to_string(),
            pose: p.to_string(),
            split: if p + options.test_poses >= options.num_poses {
                Split::Test
            } else {
                Split::Train
            },
        })
        .collect();
    // The creature stands on the xy plane.
    let manifest = DatasetManifest::new("procedural", shapes)
        .with_up_axis(Some(2))
        .with_layout(Some("procedural".into()));
    manifest.write(dir)?;
    let record = ProceduralRecord {
        generator: GENERATOR_VERSION,
        options: options.clone(),
        template: family.stats(),
        styles,
        poses,
    };
    let path = dir.join("procedural.json");
    let json =
        serde_json::to_string_pretty(&record).expect("options and parameters serialize to JSON");
    std::fs::write(&path, json).map_err(|error| DataError::io(&path, error))?;
    Ok(manifest)
}

/// Mean relative change between two distance matrices of the same size:
/// `Σ_ij |a_ij − b_ij| / Σ_ij a_ij` (the §8 normalization: mean absolute change over the mean
/// distance of `a`).
pub fn mean_relative_change(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "distance matrices of one size");
    let change: f64 = a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum();
    change / a.iter().sum::<f64>()
}

/// `iterations` rounds of averaging each vertex's skinning weights with its neighbours' (half
/// its own, half their mean), which spreads the bend of every joint over the surface; then
/// every weight is lowered by a floor of 0.02 (at 0 it goes) and the rest normalized.
fn smooth_weights(
    template: &TriMesh,
    weights: Vec<Vec<(u32, f64)>>,
    iterations: usize,
) -> Vec<Vec<(u32, f64)>> {
    if iterations == 0 {
        return weights;
    }
    let neighbors = template.vertex_neighbors();
    let mut dense: Vec<[f64; NUM_BONES]> = weights
        .iter()
        .map(|w| {
            let mut row = [0.0; NUM_BONES];
            for &(bone, weight) in w {
                row[bone as usize] = weight;
            }
            row
        })
        .collect();
    for _ in 0..iterations {
        let previous = dense.clone();
        for (vertex, row) in dense.iter_mut().enumerate() {
            let ring = neighbors.of(vertex);
            if ring.is_empty() {
                continue;
            }
            for bone in 0..NUM_BONES {
                let mean: f64 = ring.iter().map(|&n| previous[n as usize][bone]).sum::<f64>()
                    / ring.len() as f64;
                row[bone] = 0.5 * previous[vertex][bone] + 0.5 * mean;
            }
        }
    }
    // Diffusion leaves a trace of every bone everywhere; lowering every weight by a floor
    // (clamped at 0, then normalized) keeps the middle of each bone rigid and the weights
    // continuous over the surface.
    let floor = 0.02;
    dense
        .iter()
        .map(|row| {
            let mut kept: Vec<(u32, f64)> = row
                .iter()
                .enumerate()
                .filter(|&(_, &w)| w > floor)
                .map(|(bone, &w)| (bone as u32, w - floor))
                .collect();
            creature::normalize(&mut kept);
            kept
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_poses_keep_the_bones_apart_at_every_supported_amplitude() {
        let bones = rest_skeleton();
        let check = CollisionCheck::new(&bones, &StyleParameters::NEUTRAL, POSE_GIRTH_MARGIN);
        for amplitude in [1.0, 1.5] {
            let options = ProceduralOptions { pose_amplitude: amplitude, ..Default::default() };
            for p in 0..40 {
                assert!(check.colliding(&options.pose(p)).is_empty());
            }
        }
    }

    #[test]
    fn smoothing_keeps_a_partition_of_unity_and_spreads_the_joints() {
        let sharp = TemplateOptions {
            target_vertices: 1000,
            skinning_smoothing_length: 0.0,
            ..TemplateOptions::default()
        };
        let smooth = TemplateOptions { skinning_smoothing_length: 0.88, ..sharp.clone() };
        let (sharp, smooth) =
            (ProceduralFamily::new(&sharp).unwrap(), ProceduralFamily::new(&smooth).unwrap());
        assert_eq!(sharp.template(), smooth.template());
        // Vertices whose weights change along the surface (a vertex and a neighbour differ):
        // smoothing widens the joints' bend zones.
        let bending = |family: &ProceduralFamily| {
            let neighbors = family.template().vertex_neighbors();
            (0..family.template().num_vertices())
                .filter(|&v| {
                    neighbors
                        .of(v)
                        .iter()
                        .any(|&n| family.skinning_weights(n as usize) != family.skinning_weights(v))
                })
                .count()
        };
        for v in 0..smooth.template().num_vertices() {
            let weights = smooth.skinning_weights(v);
            let total: f64 = weights.iter().map(|w| w.1).sum();
            assert!((total - 1.0).abs() < 1e-12 && weights.iter().all(|w| w.1 > 0.0));
        }
        let (wide, narrow) = (bending(&smooth), bending(&sharp));
        assert!(wide > narrow, "{wide} vs {narrow}");
    }
}
