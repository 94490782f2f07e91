//! `limp_data::prepare` as a library: a small FAUST-like collection of procedural creatures
//! (one template, so one connectivity) prepared to a lower resolution, what the report, the
//! provenance record and the kept-vertex map say, the cache on a second run, and the typed
//! errors of bad inputs and outputs.

use limp_data::prepare::{
    DecimationRecord, Layout, PrepareError, PrepareOptions, PrepareRecord, Reduction,
    read_kept_vertices,
};
use limp_data::{
    DataError, Dataset, DatasetManifest, HeatGeodesicDistances, LoadOptions, ProceduralFamily,
    ProceduralOptions, Split, TemplateOptions, read_shape, write_shape,
};
use limp_mesh::TriMesh;
use std::path::Path;

/// Writes `tr_reg_XXX.ply` for each id (subject id / 10 is the style, id % 10 the pose) of a
/// procedural family on an 800-vertex template.
fn write_faust_like(dir: &Path, ids: &[u32]) -> Vec<TriMesh> {
    let family = ProceduralFamily::new(&TemplateOptions {
        target_vertices: 800,
        ..TemplateOptions::default()
    })
    .unwrap();
    let options = ProceduralOptions::default();
    ids.iter()
        .map(|&id| {
            let style = options.style((id / 10) as usize);
            let mesh = family.shape(&style, &options.pose((id % 10) as usize)).unwrap();
            write_shape(&dir.join(format!("tr_reg_{id:03}.ply")), &mesh).unwrap();
            mesh
        })
        .collect()
}

fn options(vertices: usize) -> PrepareOptions {
    PrepareOptions { vertices, ..PrepareOptions::new(Layout::Faust) }
}

#[test]
fn a_collection_is_decimated_jointly_recorded_and_its_targets_cached() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, data) = (dir.path().join("raw"), dir.path().join("data"));
    std::fs::create_dir(&raw).unwrap();
    let ids = [0, 1, 10, 80];
    let inputs = write_faust_like(&raw, &ids);
    let report = limp_data::prepare::prepare(&raw, &data, &options(300)).unwrap();

    // The report: 300 vertices kept as a subset, one collapse sequence, four targets computed.
    assert_eq!(report.kept_vertices.len(), 300);
    assert!(report.kept_vertices.windows(2).all(|w| w[0] < w[1]));
    let Reduction::Decimated { num_collapses, .. } = report.reduction else {
        panic!("not decimated: {:?}", report.reduction)
    };
    assert_eq!(num_collapses, inputs[0].num_vertices() - 300);
    assert_eq!(report.targets.map(|t| (t.computed, t.cached)), Some((4, 0)));
    assert_eq!(
        report.stages.iter().map(|s| s.0).collect::<Vec<_>>(),
        ["scan", "read", "check", "decimate", "quality", "write", "targets"]
    );
    assert!(report.quality.hausdorff.0 > 0.0 && report.quality.hausdorff.0 < 0.05);

    // The files: each output vertex is its input vertex; the map and the record read back.
    assert_eq!(read_kept_vertices(&data).unwrap(), report.kept_vertices);
    for (id, input) in ids.iter().zip(&inputs) {
        let mesh = read_shape(&data.join(format!("tr_reg_{id:03}.ply")), true).unwrap();
        for (output, &vertex) in report.kept_vertices.iter().enumerate() {
            assert_eq!(mesh.positions[output], input.positions[vertex as usize]);
        }
    }
    let record = PrepareRecord::read(&data).unwrap();
    assert_eq!((record.input.vertices, record.output.vertices), (inputs[0].num_vertices(), 300));
    assert_eq!(record.output.faces, report.output_faces);
    assert_eq!(record.variation, report.quality.variation);
    assert!(
        matches!(record.decimation, DecimationRecord::Decimated { collapses, .. } if collapses == num_collapses)
    );
    assert_eq!(record.layout, "faust");

    // The manifest: FAUST's labels, split, up axis, and the metric of its targets.
    let manifest = DatasetManifest::read(&data).unwrap();
    assert_eq!(manifest.up_axis, Some(1));
    assert_eq!(manifest.indices_of(Split::Test), vec![3]);
    assert_eq!(manifest.target_metric(), HeatGeodesicDistances::default());
    let fingerprint = HeatGeodesicDistances::default().fingerprint();
    assert_eq!(manifest.targets.fingerprint.as_deref(), Some(fingerprint.as_str()));

    // Again: the previous dataset is replaced, the cache read back.
    let again = limp_data::prepare::prepare(&raw, &data, &options(300)).unwrap();
    assert_eq!(again.targets.map(|t| (t.computed, t.cached)), Some((0, 4)));
    assert_eq!(again.kept_vertices, report.kept_vertices);
    let dataset = Dataset::load(&data, &LoadOptions::default()).unwrap();
    let (targets, counts) = dataset.targets(&[3, 0]).unwrap();
    assert_eq!((counts.cached, targets.len(), targets[0].values.len()), (2, 2, 300 * 300));
}

#[test]
fn bad_inputs_and_outputs_are_typed_errors_naming_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, data) = (dir.path().join("raw"), dir.path().join("data"));
    std::fs::create_dir(&raw).unwrap();
    let inputs = write_faust_like(&raw, &[0, 1, 2]);
    let no_targets = PrepareOptions { targets: false, ..options(300) };

    // Another connectivity: the faces that differ, and the file that sets them.
    let mut swapped = inputs[2].clone();
    swapped.faces.swap(0, 1);
    write_shape(&raw.join("tr_reg_002.ply"), &swapped).unwrap();
    let error = limp_data::prepare::prepare(&raw, &data, &no_targets).unwrap_err();
    let PrepareError::Data(ref inner) = error else { panic!("{error}") };
    let DataError::FacesMismatch { ref path, face: 0, found, expected, .. } = **inner else {
        panic!("{error}")
    };
    assert!(path.ends_with("tr_reg_002.ply") && found == inputs[2].faces[1]);
    assert_eq!(expected, inputs[0].faces[0]);
    assert!(error.to_string().contains("tr_reg_000.ply"), "{error}");
    assert!(!data.exists(), "a failed prepare wrote {}", data.display());
    write_shape(&raw.join("tr_reg_002.ply"), &inputs[2]).unwrap();

    // Outputs: inside the input, a stranger's folder, another tool's dataset.
    let inside = limp_data::prepare::prepare(&raw, &raw.join("out"), &no_targets).unwrap_err();
    assert!(matches!(inside, PrepareError::Overlap { .. }), "{inside}");
    std::fs::create_dir(&data).unwrap();
    std::fs::write(data.join("notes.txt"), "mine").unwrap();
    let stranger = limp_data::prepare::prepare(&raw, &data, &no_targets).unwrap_err();
    assert!(matches!(stranger, PrepareError::OutputNotEmpty { .. }), "{stranger}");
    DatasetManifest::read(&raw).unwrap_err();
    let scanned = limp_data::scan_faust(&raw).unwrap();
    scanned.write(&data).unwrap();
    let foreign = limp_data::prepare::prepare(&raw, &data, &no_targets).unwrap_err();
    assert!(matches!(foreign, PrepareError::ForeignDataset { .. }), "{foreign}");
    let forced = PrepareOptions { force: true, ..no_targets.clone() };
    let report = limp_data::prepare::prepare(&raw, &data, &forced).unwrap();
    assert_eq!(
        (report.targets, std::fs::read_to_string(data.join("notes.txt")).unwrap()),
        (None, "mine".to_string())
    );

    // Options the layout does not take.
    let split =
        PrepareOptions { split: Some(limp_data::SplitRule::TestEvery(2)), ..no_targets.clone() };
    let refused = limp_data::prepare::prepare(&raw, &dir.path().join("x"), &split).unwrap_err();
    assert!(matches!(refused, PrepareError::SplitNotTaken { layout: Layout::Faust }), "{refused}");
    let zero = limp_data::prepare::prepare(&raw, &dir.path().join("x"), &options(0)).unwrap_err();
    assert!(matches!(zero, PrepareError::NoVertices), "{zero}");
}
