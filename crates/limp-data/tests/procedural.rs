//! The procedural family end to end: template topology and quality, skinning identities,
//! determinism, and the isometry claims (pose changes geodesics little, style changes them a lot).

use heat_geodesics::{HeatOptions, Sources, geodesic_distances};
use limp_data::variation::variation;
use limp_data::{
    PoseParameters, ProceduralFamily, ProceduralOptions, StyleParameters, TemplateOptions,
    edge_graph_distances, mean_relative_change,
};
use limp_decimate::metrics::sliver_faces;
use limp_mesh::TriMesh;
use proptest::prelude::*;
use std::collections::HashSet;
use std::sync::OnceLock;

/// The default family, built once for all tests of this file.
fn family() -> &'static ProceduralFamily {
    static FAMILY: OnceLock<ProceduralFamily> = OnceLock::new();
    FAMILY.get_or_init(|| ProceduralFamily::new(&TemplateOptions::default()).unwrap())
}

/// V − E + F, counting undirected edges.
fn euler_characteristic(mesh: &TriMesh) -> i64 {
    let edges: HashSet<(u32, u32)> = mesh
        .faces
        .iter()
        .flat_map(|f| (0..3).map(move |c| (f[c].min(f[(c + 1) % 3]), f[c].max(f[(c + 1) % 3]))))
        .collect();
    mesh.num_vertices() as i64 - edges.len() as i64 + mesh.num_faces() as i64
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn template_is_a_valid_closed_genus_zero_mesh_of_good_triangles() {
    let family = family();
    let template = family.template();
    template.validate().unwrap();
    assert_eq!(euler_characteristic(template), 2);
    assert_eq!(template.connected_components().count, 1);
    assert_eq!(template.genus().unwrap(), 0);
    assert_eq!(template.euler_characteristic(), 2);
    let stats = family.stats();
    assert_eq!(stats.num_faces, 2 * stats.num_vertices - 4);
    assert!((1800..=2200).contains(&stats.num_vertices), "{stats:?}");
    // Measured 21.5° / 117.3° at the default resolution.
    assert!(stats.min_angle_degrees > 20.0 && stats.max_angle_degrees < 125.0, "{stats:?}");
}

#[test]
fn vertex_count_follows_the_target() {
    for target in [1000, 2500] {
        let options = TemplateOptions { target_vertices: target, ..TemplateOptions::default() };
        let family = ProceduralFamily::new(&options).unwrap();
        let count = family.template().num_vertices() as f64;
        assert!((count / target as f64 - 1.0).abs() < 0.1, "{target}: {count}");
        assert_eq!(euler_characteristic(family.template()), 2);
        assert!(family.stats().min_angle_degrees > 10.0, "{:?}", family.stats());
    }
}

#[test]
fn decimated_template_is_closed_genus_zero_with_the_exact_count() {
    let options = TemplateOptions {
        target_vertices: 1000,
        decimation_oversampling: 3.0,
        ..TemplateOptions::default()
    };
    let family = ProceduralFamily::new(&options).unwrap();
    let template = family.template();
    template.validate().unwrap();
    assert_eq!((template.euler_characteristic(), template.genus().unwrap()), (2, 0));
    // Quadric decimation reaches the exact count; valence-3 merges may remove a few more.
    assert!((990..=1000).contains(&template.num_vertices()), "{}", template.num_vertices());
    assert!(family.stats().min_angle_degrees > 15.0, "{:?}", family.stats());
}

#[test]
fn neutral_rest_shape_is_the_template() {
    let family = family();
    let shape = family.shape(&StyleParameters::NEUTRAL, &PoseParameters::rest()).unwrap();
    assert_eq!(shape.faces, family.template().faces);
    for (a, b) in shape.positions.iter().zip(&family.template().positions) {
        assert!(distance(*a, *b) < 1e-12);
    }
}

#[test]
fn skinning_weights_are_a_partition_of_unity() {
    let family = family();
    for vertex in 0..family.template().num_vertices() {
        let weights = family.skinning_weights(vertex);
        let total: f64 = weights.iter().map(|w| w.1).sum();
        assert!((total - 1.0).abs() < 1e-12 && weights.iter().all(|w| w.1 > 0.0), "{vertex}");
    }
}

#[test]
fn vertices_of_one_bone_move_rigidly_under_pose() {
    // Unsmoothed weights, so that the middle of every bone follows that bone alone.
    let sharp = TemplateOptions { skinning_smoothing_length: 0.0, ..TemplateOptions::default() };
    let family = &ProceduralFamily::new(&sharp).unwrap();
    let options = ProceduralOptions::default();
    let style = options.style(3);
    let rest = family.shape(&style, &PoseParameters::rest()).unwrap();
    let posed = family.shape(&style, &options.pose(5)).unwrap();
    // Vertices skinned by one bone only: their pairwise distances are kept exactly.
    let mut bones_with_rigid_vertices = 0;
    for bone in 0..limp_data::NUM_BONES as u32 {
        let rigid: Vec<usize> = (0..rest.num_vertices())
            .filter(|&v| family.skinning_weights(v) == [(bone, 1.0)])
            .take(40)
            .collect();
        bones_with_rigid_vertices += usize::from(rigid.len() >= 10);
        for &a in &rigid {
            for &b in &rigid {
                let before = distance(rest.positions[a], rest.positions[b]);
                let after = distance(posed.positions[a], posed.positions[b]);
                assert!((before - after).abs() < 1e-9, "bone {bone}: {before} vs {after}");
            }
        }
    }
    assert!(bones_with_rigid_vertices >= 6, "{bones_with_rigid_vertices} bones");
}

#[test]
fn styles_and_poses_are_deterministic_per_index() {
    let options = ProceduralOptions { seed: 11, ..ProceduralOptions::default() };
    let wider = ProceduralOptions { num_styles: 50, num_poses: 50, ..options.clone() };
    assert_eq!(options.style(4), wider.style(4));
    assert_eq!(options.pose(7), wider.pose(7));
    assert_ne!(options.style(4), options.style(5));
    let other_seed = ProceduralOptions { seed: 12, ..options.clone() };
    assert_ne!(options.pose(7), other_seed.pose(7));
    let again = ProceduralFamily::new(&TemplateOptions::default()).unwrap();
    assert_eq!(again.template(), family().template());
}

/// Geodesic distances from 64 spread sources by the heat method (robust, t = h²) and by
/// Dijkstra on the edge graph, for styles × poses of the default options.
fn isometry_changes() -> [(f64, f64); 2] {
    let family = family();
    let options = ProceduralOptions::default();
    let n = family.template().num_vertices();
    let sources: Vec<u32> = (0..64).map(|i| (i * n / 64) as u32).collect();
    let heat = |mesh: &TriMesh| {
        geodesic_distances(
            &mesh.positions,
            &mesh.faces,
            &Sources::Vertices(sources.clone()),
            &HeatOptions::default(),
        )
        .unwrap()
        .values
    };
    let dijkstra = |mesh: &TriMesh| edge_graph_distances(&mesh.positions, &mesh.faces, &sources);
    let shapes: Vec<Vec<TriMesh>> = (0..3)
        .map(|s| {
            (0..3).map(|p| family.shape(&options.style(s), &options.pose(p)).unwrap()).collect()
        })
        .collect();
    let mut out = [(0.0, 0.0); 2];
    for (slot, metric) in out.iter_mut().zip([&heat as &dyn Fn(&TriMesh) -> Vec<f64>, &dijkstra]) {
        let distances: Vec<Vec<Vec<f64>>> =
            shapes.iter().map(|row| row.iter().map(metric).collect()).collect();
        let (mut pose_changes, mut style_changes) = (Vec::new(), Vec::new());
        for s in 0..3 {
            for p in 0..3 {
                for q in p + 1..3 {
                    pose_changes.push(mean_relative_change(&distances[s][p], &distances[s][q]));
                    style_changes.push(mean_relative_change(&distances[p][s], &distances[q][s]));
                }
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        *slot = (mean(&pose_changes), mean(&style_changes));
    }
    out
}

#[test]
fn pose_is_near_isometric_and_style_is_not() {
    let [(heat_pose, heat_style), (graph_pose, graph_style)] = isometry_changes();
    // Targets of the design, after FAUST (heat method on its 2 500-vertex registrations: a
    // subject in two poses 4.85 %, two subjects in one pose 6.20 %): poses change geodesics
    // below 8 %, styles by more than 1.25 times as much.
    for (name, pose, style) in [("heat", heat_pose, heat_style), ("graph", graph_pose, graph_style)]
    {
        assert!(pose < 0.08, "{name}: pose change {pose}");
        assert!(style > 1.25 * pose, "{name}: style change {style} against pose {pose}");
    }
}

#[test]
fn the_default_dataset_moves_as_much_as_faust_and_keeps_good_triangles() {
    // What `limp prepare --procedural` writes by default: 4 styles × 5 poses, 1 000 vertices.
    let options = ProceduralOptions {
        template: TemplateOptions { target_vertices: 1000, ..TemplateOptions::default() },
        ..ProceduralOptions::default()
    };
    let family = ProceduralFamily::new(&options.template).unwrap();
    let mut shapes = Vec::new();
    let (mut styles, mut poses) = (Vec::new(), Vec::new());
    for s in 0..4 {
        for p in 0..5 {
            shapes.push(family.shape(&options.style(s), &options.pose(p)).unwrap());
            styles.push(s.to_string());
            poses.push(p.to_string());
        }
    }
    let views: Vec<&[[f64; 3]]> = shapes.iter().map(|m| m.positions()).collect();
    fn labels(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    let measured = variation(&views, &labels(&styles), &labels(&poses));
    // FAUST's poses move the points by 9.3 % of the diameter; the family before the spine
    // joint and the wider ranges by 3.3 %.
    let pose = measured.pose.unwrap().mean_percent;
    assert!((6.5..12.0).contains(&pose), "pose change {pose} %");
    let style = measured.style.unwrap().mean_percent;
    assert!(style > 3.0, "style change {style} % (FAUST: 3.3 %)");
    for (k, shape) in shapes.iter().enumerate() {
        let thin = sliver_faces(shape.positions(), shape.faces(), 10.0, 165.0);
        assert!(thin.is_empty(), "shape {k}: faces {thin:?} have an angle below 10° or above 165°");
    }
}

#[test]
fn invalid_parameters_are_errors() {
    let family = family();
    let mut style = StyleParameters::NEUTRAL;
    style.leg_girth = f64::NAN;
    assert!(family.shape(&style, &PoseParameters::rest()).is_err());
    let pose = PoseParameters { rotations: vec![[0.0; 3]; 3] };
    assert!(family.shape(&StyleParameters::NEUTRAL, &pose).is_err());
    let tiny = TemplateOptions { target_vertices: 10, ..TemplateOptions::default() };
    assert!(ProceduralFamily::new(&tiny).is_err());
    let bad = ProceduralOptions { test_poses: 10, ..ProceduralOptions::default() };
    assert!(bad.validate().is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn any_style_and_pose_gives_a_finite_shape_on_the_template(seed in any::<u64>(), amplitude in 0.0..1.5f64) {
        let options = ProceduralOptions { seed, pose_amplitude: amplitude, ..ProceduralOptions::default() };
        let style = options.style(0);
        prop_assert!(style.leg_girth <= style.max_leg_girth() + 1e-12);
        let shape = family().shape(&style, &options.pose(0)).unwrap();
        prop_assert_eq!(&shape.faces, &family().template().faces);
        prop_assert!(shape.positions.iter().flatten().all(|c| c.is_finite()));
        // Every triangle keeps a positive area (no collapse by skinning).
        let degenerate = shape.faces.iter().position(|f| {
            let [a, b, c] = f.map(|v| shape.positions[v as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let cross = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
            (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt() < 1e-8
        });
        prop_assert!(degenerate.is_none(), "face {:?}", degenerate);
    }
}
