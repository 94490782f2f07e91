//! The metrics against their definitions, on a synthetic family with an oracle model whose code
//! is (style parameter | pose parameter): its swaps are exact, so the disentanglement error is
//! zero; a model that mixes the two blocks is caught.

use std::path::Path;

use heat_geodesics::Sources;
use limp_data::align::diameter;
use limp_eval::metrics::{self, EvalShape, aligned_distance};
use limp_eval::{EvalData, EvalOptions, EvalSplit, evaluate};
use limp_model::{
    CheckpointError, Encoding, ExternalLoss, LatentPlan, LatentSplit, Mode, ModelConfig,
    ModelError, Preset, ShapeCodec, StepReport,
};

const STYLES: [f64; 3] = [1.0, 1.35, 1.7];
const POSES: [f64; 3] = [0.0, 0.6, 1.2];

/// Style s stretches the sphere along x (not isometric); pose p twists it about y by p·y
/// radians (close to isometric).
fn shape(template: &[[f64; 3]], style: f64, pose: f64) -> Vec<[f64; 3]> {
    template
        .iter()
        .map(|&[x, y, z]| {
            let x = x * style;
            let (s, c) = (pose * y).sin_cos();
            [c * x + s * z, y, -s * x + c * z]
        })
        .collect()
}

struct Family {
    template: Vec<[f64; 3]>,
    data: EvalData,
}

fn family() -> Family {
    let mesh = limp_mesh::generators::icosphere(2);
    let options = limp_data::HeatGeodesicDistances::default().options;
    let mut shapes = Vec::new();
    for (s, &style) in STYLES.iter().enumerate() {
        for (p, &pose) in POSES.iter().enumerate() {
            let positions = shape(&mesh.positions, style, pose);
            let geodesic = heat_geodesics::geodesic_distances(
                &positions,
                &mesh.faces,
                &Sources::All,
                &options,
            )
            .unwrap()
            .values
            .iter()
            .map(|&d| d as f32)
            .collect();
            shapes.push(EvalShape {
                name: format!("s{s}p{p}"),
                style: s.to_string(),
                pose: p.to_string(),
                test: p == 2,
                positions,
                geodesic,
            });
        }
    }
    Family { template: mesh.positions, data: EvalData { faces: mesh.faces, shapes, heat: options } }
}

/// Encodes a shape of the family as its (style, pose) parameters (found by matching the grid),
/// decodes parameters into the family's shape, then moves every decoded point by `map` (the
/// identity unless a test says otherwise). With `mixed`, decoding reads the blocks swapped.
/// It computes in f64; the [`ShapeCodec`] interface rounds shapes to f32 on the way in and
/// decodings on the way out, as a network's does. It is never trained.
struct Oracle<'a> {
    family: &'a Family,
    mixed: bool,
    map: Box<dyn Fn([f64; 3]) -> [f64; 3]>,
    config: ModelConfig,
}

impl<'a> Oracle<'a> {
    fn new(family: &'a Family, mixed: bool) -> Self {
        // Only N and the split are read: the widths of a preset are those of no network here.
        let mut config = ModelConfig::preset(Preset::Small, family.template.len());
        config.latent = LatentSplit { intrinsic: 1, extrinsic: 1 };
        Self { family, mixed, map: Box::new(|p| p), config }
    }

    /// The oracle with every decoded point moved by `map`.
    fn mapped(self, map: impl Fn([f64; 3]) -> [f64; 3] + 'static) -> Self {
        Self { map: Box::new(map), ..self }
    }
}

impl ShapeCodec for Oracle<'_> {
    fn config(&self) -> &ModelConfig {
        &self.config
    }
    fn mode(&self) -> Mode {
        Mode::Eval
    }
    fn set_mode(&mut self, _: Mode) {}
    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError> {
        let as_f32 = |x: &[[f64; 3]]| x.iter().map(|p| p.map(|c| c as f32)).collect::<Vec<_>>();
        let mean: Vec<f32> = positions
            .chunks(self.family.template.len())
            .flat_map(|x| {
                let k = self.family.data.shapes.iter().position(|s| as_f32(&s.positions) == x);
                let k = k.expect("a shape of the family");
                [STYLES[k / 3] as f32, POSES[k % 3] as f32]
            })
            .collect();
        let batch = mean.len() / 2;
        Ok(Encoding { log_variance: vec![0.0; mean.len()], mean, batch, latent: 2 })
    }
    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError> {
        Ok(codes
            .chunks(2)
            .flat_map(|z| {
                let (style, pose) = (f64::from(z[0]), f64::from(z[1]));
                if self.mixed {
                    shape(&self.family.template, 1.0 + pose / 2.0, style - 1.0)
                } else {
                    shape(&self.family.template, style, pose)
                }
            })
            .map(|p| (self.map)(p).map(|c| c as f32))
            .collect())
    }
    fn decode_vjp(
        &mut self,
        _: &[f32],
        _: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError> {
        unreachable!("the evaluation pulls nothing back")
    }
    fn step(&self) -> u64 {
        0
    }
    fn set_learning_rate(&mut self, _: f64) {}
    fn train_step(
        &mut self,
        _: &[[f32; 3]],
        _: &LatentPlan,
        _: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError> {
        unreachable!("the oracle is never trained")
    }
    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)> {
        None
    }
    fn save_checkpoint(&self, _: &Path) -> Result<(), CheckpointError> {
        unreachable!("the oracle is never saved")
    }
}

#[test]
fn exact_swaps_score_zero_and_mixed_codes_do_not() {
    let family = family();
    let options = EvalOptions { split: EvalSplit::All, ..EvalOptions::default() };
    let report = evaluate(&mut Oracle::new(&family, false), &family.data, &options).unwrap();
    // 3 styles × 3 poses: each shape swaps with the 4 shapes of another style and pose.
    assert_eq!(report.disentanglement.len(), 36);
    assert!(report.disentanglement_percent.unwrap() < 1e-4, "{report:?}");
    assert!(report.reconstruction.iter().all(|r| r.percent_of_diameter < 1e-4));
    // A swap that did nothing would be far off: the baseline is the style shape itself.
    assert!(report.disentanglement_baseline_percent.unwrap() > 1.0);

    let mixed = evaluate(&mut Oracle::new(&family, true), &family.data, &options).unwrap();
    assert!(mixed.disentanglement_percent.unwrap() > 1.0, "{:?}", mixed.disentanglement_percent);
}

/// The interpolation error, recomputed straight from its definition with one-off geodesics.
#[test]
fn interpolation_error_follows_its_definition() {
    let family = family();
    let options = EvalOptions { split: EvalSplit::Train, max_pairs: 5, ..EvalOptions::default() };
    let mut oracle = Oracle::new(&family, false);
    let report = evaluate(&mut oracle, &family.data, &options).unwrap();
    assert_eq!(report.interpolation.len(), 5 * 3);
    let heat = limp_data::HeatGeodesicDistances::default().options;
    let n = family.data.num_vertices();
    let index = |name: &str| family.data.shapes.iter().position(|s| s.name == name).unwrap();
    let mut total = 0.0;
    for sample in &report.interpolation {
        let (i, j) = (index(&sample.first), index(&sample.second));
        assert!(!family.data.shapes[i].test && !family.data.shapes[j].test);
        let codes = oracle
            .encode_shapes(&[&family.data.shapes[i].positions, &family.data.shapes[j].positions])
            .unwrap();
        let code: Vec<f32> = (0..2)
            .map(|k| {
                ((1.0 - sample.alpha) * codes[0][k] as f64 + sample.alpha * codes[1][k] as f64)
                    as f32
            })
            .collect();
        let decoded = oracle.decode_codes(&[code]).unwrap().remove(0);
        let d =
            heat_geodesics::geodesic_distances(&decoded, &family.data.faces, &Sources::All, &heat)
                .unwrap()
                .values;
        let (mut diff, mut target_sum) = (0.0, 0.0);
        for k in 0..n {
            for l in 0..n {
                if k != l {
                    let t = (1.0 - sample.alpha) * family.data.shapes[i].geodesic[k * n + l] as f64
                        + sample.alpha * family.data.shapes[j].geodesic[k * n + l] as f64;
                    diff += (d[k * n + l] - t).abs();
                    target_sum += t;
                }
            }
        }
        let expected = diff / target_sum;
        assert!(
            (sample.error - expected).abs() < 1e-9 * expected.max(1e-3),
            "{sample:?} vs {expected}"
        );
        // Against the decoded endpoints: the target interpolates the reconstructions' geodesics.
        let ends = oracle.decode_codes(&codes).unwrap();
        let end_geodesics: Vec<Vec<f64>> = ends
            .iter()
            .map(|x| {
                heat_geodesics::geodesic_distances(x, &family.data.faces, &Sources::All, &heat)
                    .unwrap()
                    .values
            })
            .collect();
        let (mut diff, mut target_sum) = (0.0, 0.0);
        for k in 0..n * n {
            if k / n != k % n {
                let t =
                    (1.0 - sample.alpha) * end_geodesics[0][k] + sample.alpha * end_geodesics[1][k];
                diff += (d[k] - t).abs();
                target_sum += t;
            }
        }
        let expected_decoded = diff / target_sum;
        let decoded = sample.decoded_endpoints_error.unwrap();
        assert!(
            (decoded - expected_decoded).abs() < 1e-9 * expected_decoded.max(1e-3),
            "{sample:?} vs {expected_decoded}"
        );
        assert_eq!(sample.isometric, family.data.shapes[i].style == family.data.shapes[j].style);
        total += expected;
    }
    let mean = total / report.interpolation.len() as f64;
    assert!((report.interpolation_error.unwrap() - mean).abs() < 1e-12);
    let distortion = report.distortion.unwrap();
    assert_eq!(distortion.count, report.interpolation.len() * n);
    assert!((distortion.mean - mean).abs() < 1e-9, "{} vs {mean}", distortion.mean);
    assert!(distortion.median <= distortion.p90 && distortion.p90 <= distortion.max);
}

/// At α = 0 and 1 an exact model decodes the endpoints, whose geodesics are the targets.
#[test]
fn endpoints_of_an_exact_model_have_no_interpolation_error() {
    let family = family();
    let options = EvalOptions { alphas: vec![0.0, 1.0], max_pairs: 6, ..EvalOptions::default() };
    let report = evaluate(&mut Oracle::new(&family, false), &family.data, &options).unwrap();
    assert_eq!(report.interpolation.len(), 2 * 3, "the 3 test shapes make 3 pairs");
    for sample in &report.interpolation {
        assert!(sample.error < 1e-6, "{sample:?}");
    }
    // The same pairs at α = ½ are not free.
    let options = EvalOptions { alphas: vec![0.5], ..options };
    let report = evaluate(&mut Oracle::new(&family, false), &family.data, &options).unwrap();
    assert!(report.interpolation.iter().all(|s| s.error > 1e-4), "{:?}", report.interpolation);
}

/// The decodings are measured with the dataset's target metric (`EvalData::heat`, from its
/// `dataset.toml`) unless the options name another: an exact model scores zero at the endpoints
/// only when both sides use one definition of the distances.
#[test]
fn decodings_are_measured_with_the_metric_of_the_targets() {
    let mut family = family();
    let options = EvalOptions { alphas: vec![0.0, 1.0], max_pairs: 3, ..EvalOptions::default() };
    let worst = |family: &Family, options: &EvalOptions| {
        let report = evaluate(&mut Oracle::new(family, false), &family.data, options).unwrap();
        report.interpolation.iter().map(|s| s.error).fold(0.0, f64::max)
    };
    assert!(worst(&family, &options) < 1e-6);
    // Another heat time for the decodings than the targets': the endpoints are off.
    let coarse = heat_geodesics::HeatOptions {
        time_step: heat_geodesics::TimeStep::Coefficient(8.0),
        ..family.data.heat.clone()
    };
    let explicit = EvalOptions { heat: Some(coarse.clone()), ..options.clone() };
    let off = worst(&family, &explicit);
    assert!(off > 1e-3, "{off}");
    // The data's metric decides when the options name none.
    family.data.heat = coarse;
    assert!((worst(&family, &options) - off).abs() < 1e-12);
}

/// The oracle's decodings shrunk by 10 %: a reconstruction error that the interpolation error
/// sees at every α, and that the error against the decoded endpoints does not see at all (the
/// heat method with t ∝ h² is scale-equivariant and the distortion is relative).
fn shrunk(family: &Family) -> Oracle<'_> {
    Oracle::new(family, false).mapped(|p| p.map(|c| 0.9 * c))
}

#[test]
fn the_error_against_decoded_endpoints_ignores_the_reconstruction_error() {
    let family = family();
    let options =
        EvalOptions { alphas: vec![0.0, 0.5, 1.0], max_pairs: 3, ..EvalOptions::default() };
    let exact = evaluate(&mut Oracle::new(&family, false), &family.data, &options).unwrap();
    let shrunk = evaluate(&mut shrunk(&family), &family.data, &options).unwrap();
    for (e, s) in exact.interpolation.iter().zip(&shrunk.interpolation) {
        let (e_decoded, s_decoded) =
            (e.decoded_endpoints_error.unwrap(), s.decoded_endpoints_error.unwrap());
        if s.alpha == 0.0 || s.alpha == 1.0 {
            // The endpoint is its own target.
            assert!(s_decoded < 1e-12, "{s:?}");
            assert!(s.error > 0.09, "a 10 % shrink is a 10 % geodesic error: {s:?}");
        } else {
            assert!((s_decoded - e_decoded).abs() < 1e-6, "{s:?} vs {e:?}");
            assert!(e_decoded > 1e-4, "the twist is not an exact metric interpolation: {e:?}");
            assert!(s.error > e.error + 0.05, "{s:?} vs {e:?}");
        }
    }
    // At the endpoints the exact oracle reproduces the data's geodesics and the shrunk one
    // scales them by 0.9: a 10 % error by the definition.
    assert!(exact.endpoint_geodesic_error.unwrap() < 1e-6, "{:?}", exact.endpoint_geodesic_error);
    let shrunk_ends = shrunk.endpoint_geodesic_error.unwrap();
    assert!((shrunk_ends - 0.1).abs() < 1e-5, "{shrunk_ends}");
    for s in shrunk.interpolation.iter().filter(|s| s.alpha == 0.0 || s.alpha == 1.0) {
        assert!((s.error - shrunk_ends).abs() < 1e-5, "α = 0, 1 read the same: {s:?}");
    }
    let mean = shrunk.interpolation.iter().filter_map(|s| s.decoded_endpoints_error).sum::<f64>()
        / shrunk.interpolation.len() as f64;
    assert!((shrunk.interpolation_error_decoded_endpoints.unwrap() - mean).abs() < 1e-15);
}

#[test]
fn a_small_split_falls_back_to_every_shape() {
    let mut family = family();
    for (k, s) in family.data.shapes.iter_mut().enumerate() {
        s.test = k == 0;
    }
    let (pairs, used, note) = metrics::interpolation_pairs(&family.data, EvalSplit::Test);
    assert_eq!((pairs.len(), used), (36, EvalSplit::All));
    assert!(note.unwrap().contains("1 shape"));
}

#[test]
fn helpers_match_their_definitions() {
    let points = [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0]];
    assert!((diameter(&points) - 5.0).abs() < 1e-12);
    // A reflected copy aligns exactly (reflections are allowed).
    let mirrored: Vec<[f64; 3]> = points.iter().map(|p| [-p[0] + 2.0, p[1], p[2]]).collect();
    assert!(aligned_distance(&mirrored, &points) < 1e-9);
    let split = LatentSplit { intrinsic: 2, extrinsic: 1 };
    assert_eq!(split.swap(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]), vec![1.0, 2.0, 6.0]);
    assert_eq!(metrics::evenly_spaced(&[0, 1, 2, 3, 4, 5], 3), vec![0, 2, 4]);
    assert_eq!(split.lerp(&[0.0, 2.0, 0.0], &[1.0, 0.0, 0.0], 0.25), vec![0.25, 1.5, 0.0]);
    // Distortion: a zero target gives infinity where the decoding differs, never NaN.
    let collapsed = metrics::vertex_distortion(&[0.0, 1.0, 1.0, 0.0], &[0.0; 4], 2);
    assert_eq!(collapsed, vec![f64::INFINITY, f64::INFINITY]);
    assert_eq!(metrics::vertex_distortion(&[0.0; 4], &[0.0; 4], 2), vec![0.0, 0.0]);
    let family = family();
    let markdown = limp_eval::report::to_markdown(
        &evaluate(
            &mut Oracle::new(&family, false),
            &family.data,
            &EvalOptions { max_pairs: 2, max_disentanglement_pairs: 2, ..EvalOptions::default() },
        )
        .unwrap(),
        "oracle",
    );
    assert!(markdown.contains("interpolation error") && markdown.contains("Definitions"));
}

#[test]
fn the_frame_of_the_decodings_is_measured() {
    let family = family();
    let options = EvalOptions { split: EvalSplit::All, max_pairs: 1, ..EvalOptions::default() };
    let (s, c) = 30f64.to_radians().sin_cos();
    let tilted = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
    let mirrored = [[-c, s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for (matrix, degrees, is_mirrored) in
        [(identity, Some(0.0), false), (tilted, Some(30.0), false), (mirrored, None, true)]
    {
        // The exact oracle, with every decoding mapped through a fixed orthogonal matrix.
        let mut model = Oracle::new(&family, false).mapped(move |p| {
            [0, 1, 2].map(|r| matrix[r][0] * p[0] + matrix[r][1] * p[1] + matrix[r][2] * p[2])
        });
        let report = evaluate(&mut model, &family.data, &options).unwrap();
        for r in &report.reconstruction {
            // Aligned, the decoding is exact whatever its frame.
            assert!(r.percent_of_diameter < 1e-4, "{r:?}");
            assert_eq!(r.mirrored, is_mirrored, "{r:?}");
            if let Some(degrees) = degrees {
                assert!((r.frame_degrees - degrees).abs() < 1e-6, "{r:?}");
            }
        }
    }
    // The reflection's proper part: `mirrored` = diag(−1, 1, 1)·tilted, so −R is a half turn
    // composed with it; the angle is reported, and a reflection never reads as 0°.
    let (angle, flag) = metrics::frame_of(&mirrored);
    assert!(flag && angle > 1.0, "{angle}");
    assert_eq!(metrics::frame_of(&identity), (0.0, false));
    let (angle, flag) = metrics::frame_of(&tilted);
    assert!(!flag && (angle - 30.0).abs() < 1e-9);
}
