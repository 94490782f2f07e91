//! Dataset directories end to end: scan a layout, write the manifest, load, check
//! correspondence, fill and reuse the target cache, sample pairs; and the procedural writer.

use limp_data::{
    CacheOutcome, DataError, Dataset, DatasetManifest, HeatGeodesicDistances, LoadOptions,
    PairKind, PairSampler, ProceduralOptions, ProceduralRecord, RebuildReason, Split,
    TemplateOptions, scan_faust, write_procedural_dataset, write_shape,
};
use limp_mesh::TriMesh;
use limp_mesh::generators::octahedron;

/// An octahedron stretched along x by `1 + id / 100`: same faces, different geometry per id.
fn shape(id: u32) -> TriMesh {
    let mut mesh = octahedron();
    for p in &mut mesh.positions {
        p[0] *= 1.0 + f64::from(id) / 100.0;
    }
    mesh
}

#[test]
fn faust_layout_loads_and_caches() {
    let dir = tempfile::tempdir().unwrap();
    for id in [0, 1, 12, 85] {
        write_shape(&dir.path().join(format!("tr_reg_{id:03}.ply")), &shape(id)).unwrap();
    }
    let manifest = scan_faust(dir.path()).unwrap();
    manifest.write(dir.path()).unwrap();
    let dataset = Dataset::load(dir.path(), &LoadOptions::default()).unwrap();
    assert_eq!((dataset.len(), dataset.num_vertices()), (4, 6));
    assert_eq!(dataset.indices_of(Split::Test), vec![3]);
    assert_eq!(dataset.manifest.shapes[2].style, "1");
    assert_eq!(dataset.manifest.shapes[2].pose, "2");

    let cache = dataset.default_cache();
    let first = dataset.target_matrices(&limp_losses::EuclideanMetric, &cache).unwrap();
    assert!(first.iter().all(|m| m.outcome == CacheOutcome::Built(RebuildReason::Missing)));
    let again = dataset.target_matrices(&limp_losses::EuclideanMetric, &cache).unwrap();
    assert!(again.iter().all(|m| m.outcome == CacheOutcome::Hit));
    // Entry (0, 1) of shape 12: |(1.12, 0, 0) − (−1.12, 0, 0)|, stored in f32.
    assert!((again[2].get(0, 1) - 2.24).abs() < 1e-6);

    // Editing one mesh rebuilds its entry only.
    write_shape(&dataset.shape_path(1), &shape(40)).unwrap();
    let edited = Dataset::load(dir.path(), &LoadOptions::default()).unwrap();
    let outcomes: Vec<CacheOutcome> = edited
        .target_matrices(&limp_losses::EuclideanMetric, &cache)
        .unwrap()
        .iter()
        .map(|m| m.outcome)
        .collect();
    assert_eq!(outcomes[1], CacheOutcome::Built(RebuildReason::Input));
    assert!([0, 2, 3].iter().all(|&i| outcomes[i] == CacheOutcome::Hit));
}

#[test]
fn loader_names_the_file_that_breaks_correspondence() {
    let dir = tempfile::tempdir().unwrap();
    write_shape(&dir.path().join("tr_reg_000.off"), &shape(0)).unwrap();
    write_shape(&dir.path().join("tr_reg_001.off"), &limp_mesh::generators::icosphere(1)).unwrap();
    scan_faust(dir.path()).unwrap().write(dir.path()).unwrap();
    let error = Dataset::load(dir.path(), &LoadOptions::default()).unwrap_err();
    assert!(
        matches!(error, DataError::VertexCountMismatch { found: 42, expected: 6, .. }),
        "{error}"
    );
    assert!(error.to_string().contains("tr_reg_001.off"), "{error}");

    // Same vertex count, faces renumbered: rejected unless shared faces are not required.
    let mut renumbered = shape(0);
    renumbered.faces.rotate_left(1);
    write_shape(&dir.path().join("tr_reg_001.off"), &renumbered).unwrap();
    let error = Dataset::load(dir.path(), &LoadOptions::default()).unwrap_err();
    assert!(matches!(error, DataError::FacesMismatch { face: 0, .. }), "{error}");
    let relaxed = LoadOptions { require_shared_faces: false, ..LoadOptions::default() };
    assert_eq!(Dataset::load(dir.path(), &relaxed).unwrap().len(), 2);

    std::fs::write(dir.path().join("tr_reg_001.off"), "OFF\n6 1 0\n").unwrap();
    let error = Dataset::load(dir.path(), &relaxed).unwrap_err();
    assert!(
        matches!(error, DataError::Mesh { .. }) && error.to_string().contains("tr_reg_001.off"),
        "{error}"
    );
    // One message per cause: the text is complete and no cause is chained behind it (anyhow's
    // `{:#}` would print it a second time).
    assert!(std::error::Error::source(&error).is_none(), "{error:?}");
    assert_eq!(error.to_string().matches("tr_reg_001.off").count(), 1, "{error}");
    let missing = Dataset::load(dir.path().join("absent"), &relaxed).unwrap_err();
    assert!(std::error::Error::source(&missing).is_none(), "{missing:?}");
    assert!(missing.to_string().contains("absent"), "{missing}");
}

#[test]
fn procedural_dataset_is_written_loaded_and_reproducible() {
    let options = ProceduralOptions {
        seed: 3,
        num_styles: 2,
        num_poses: 3,
        test_poses: 1,
        template: TemplateOptions { target_vertices: 1000, ..TemplateOptions::default() },
        ..ProceduralOptions::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_procedural_dataset(dir.path(), &options).unwrap();
    assert_eq!(manifest, DatasetManifest::read(dir.path()).unwrap());
    let dataset = Dataset::load(dir.path(), &LoadOptions::default()).unwrap();
    assert_eq!(dataset.len(), 6);
    assert_eq!(dataset.indices_of(Split::Test), vec![2, 5]);
    assert_eq!(dataset.manifest.shapes[4].file.to_str(), Some("style001_pose001.ply"));
    assert_eq!(
        (dataset.manifest.shapes[4].style.as_str(), dataset.manifest.shapes[4].pose.as_str()),
        ("1", "1")
    );

    // procedural.json holds the ground truth parameters of every style and pose.
    let record: ProceduralRecord =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("procedural.json")).unwrap())
            .unwrap();
    assert_eq!(record.options, options);
    assert_eq!(record.styles[1], options.style(1));
    assert_eq!(record.poses[2], options.pose(2));
    assert_eq!(record.template.num_vertices, dataset.num_vertices());

    // The same options write the same bytes.
    let second = tempfile::tempdir().unwrap();
    write_procedural_dataset(second.path(), &options).unwrap();
    for entry in &manifest.shapes {
        let a = std::fs::read(dir.path().join(&entry.file)).unwrap();
        let b = std::fs::read(second.path().join(&entry.file)).unwrap();
        assert!(a == b, "{} differs between two runs", entry.file.display());
    }

    // Pair samplers over the training split respect the labels.
    let mut sampler = PairSampler::from_manifest(&dataset.manifest, Split::Train, 9);
    assert_eq!(sampler.num_shapes(), 4);
    for _ in 0..50 {
        let (i, j) = sampler.sample(PairKind::Isometric).unwrap();
        let (a, b) = (&dataset.manifest.shapes[i], &dataset.manifest.shapes[j]);
        assert!(
            a.style == b.style
                && a.pose != b.pose
                && a.split == Split::Train
                && b.split == Split::Train
        );
        let (i, j) = sampler.sample(PairKind::NonIsometric).unwrap();
        assert_ne!(dataset.manifest.shapes[i].style, dataset.manifest.shapes[j].style);
    }

    // Geodesic targets through the cache: symmetric, zero on the diagonal, cached.
    let cache = dataset.default_cache();
    let metric = HeatGeodesicDistances::default()
        .metric(dataset.num_vertices(), &dataset.meshes[0].faces)
        .unwrap();
    let geodesic = cache
        .load_or_compute("style000_pose000", &dataset.shape_path(0), &dataset.meshes[0], &metric)
        .unwrap();
    let n = dataset.num_vertices();
    for (row, col) in [(0, 1), (17, n - 1), (n / 2, 3)] {
        assert!((geodesic.get(row, col) - geodesic.get(col, row)).abs() < 1e-5);
        assert!(geodesic.get(row, col) >= 0.0);
    }
    assert!(geodesic.get(5, 5).abs() < 1e-3);
    let reread = cache
        .load_or_compute("style000_pose000", &dataset.shape_path(0), &dataset.meshes[0], &metric)
        .unwrap();
    assert_eq!(reread.outcome, CacheOutcome::Hit);
    assert!(
        cache
            .file_path("style000_pose000", limp_losses::Metric::name(&metric))
            .starts_with(dir.path().join("cache").join(limp_losses::Metric::name(&metric)))
    );
}
