//! Positions in other forms than `f64` triples: `f32` triples, (with the `nalgebra` feature)
//! nalgebra points, vectors and `3 × n` matrices, and (with the `ndarray` feature) `n × 3`
//! arrays give, bit for bit, the answers of the same positions as `f64` triples.

mod common;

use common::{Mesh, Random, icosphere, jitter};
use heat_geodesics::{
    HeatGeodesicSolver, HeatOptions, Positions, Sources, SurfacePoint, distance_from,
    distance_from_points, geodesic_distances,
};

/// A jittered icosphere in f32, and the same mesh with those positions converted to f64.
fn single_and_double() -> (Vec<[f32; 3]>, Mesh) {
    let mesh = jitter(&icosphere(2), 0.05, &mut Random(61));
    let single: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let positions = single.iter().map(|p| p.map(f64::from)).collect();
    (single, Mesh { positions, faces: mesh.faces })
}

#[test]
fn f32_positions_give_the_f64_answer_of_the_converted_positions() {
    let (single, Mesh { positions: double, faces }) = single_and_double();
    let options = HeatOptions::default();
    assert_eq!(
        geodesic_distances(&single, &faces, &Sources::All, &options).unwrap(),
        geodesic_distances(&double, &faces, &Sources::All, &options).unwrap()
    );
    assert_eq!(
        distance_from(&single[..], &faces, 7, &options).unwrap(),
        distance_from(&double[..], &faces, 7, &options).unwrap()
    );
    let points = [SurfacePoint::Face { face: 3, barycentric: [0.2, 0.3, 0.5] }];
    assert_eq!(
        distance_from_points(&single, &faces, &points, &options).unwrap(),
        distance_from_points(&double, &faces, &points, &options).unwrap()
    );
    let mut solver = HeatGeodesicSolver::new(double.len(), &faces, options).unwrap();
    let sources = Sources::Vertices(vec![1, 40, 2]);
    let (d_single, state_single) = solver.forward(&single, &sources).unwrap();
    let (d_double, state_double) = solver.forward(&double, &sources).unwrap();
    assert_eq!(d_single, d_double);
    let bar = vec![1.0; d_single.values.len()];
    assert_eq!(state_single.vjp(&bar).unwrap(), state_double.vjp(&bar).unwrap());
    // The f64 input is borrowed, not copied.
    assert!(matches!(double.to_f64_positions(), Ok(std::borrow::Cow::Borrowed(_))));
    // Non-finite f32 coordinates are refused like f64 ones.
    let mut broken = single.clone();
    broken[5][1] = f32::NAN;
    assert_eq!(
        solver.prefactor(&broken),
        Err(heat_geodesics::HeatError::NonFinitePosition { vertex: 5 })
    );
}

#[cfg(feature = "nalgebra")]
#[test]
fn nalgebra_positions_give_the_answer_of_the_same_triples() {
    use nalgebra::{Matrix3xX, Point3, Vector3};
    let (single, Mesh { positions: double, faces }) = single_and_double();
    let options = HeatOptions::default();
    let expected = distance_from(&double, &faces, 11, &options).unwrap();
    let points: Vec<Point3<f64>> = double.iter().map(|p| Point3::from(*p)).collect();
    let vectors: Vec<Vector3<f32>> = single.iter().map(|p| Vector3::from(*p)).collect();
    let matrix =
        Matrix3xX::from_columns(&double.iter().map(|p| Vector3::from(*p)).collect::<Vec<_>>());
    let matrix_f32 = matrix.map(|c| c as f32);
    assert_eq!(distance_from(&points, &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&points[..], &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&vectors, &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&matrix, &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&matrix_f32, &faces, 11, &options).unwrap(), expected);
    // The f64 matrix is column-major: borrowed as triples without a copy.
    assert!(matches!(matrix.to_f64_positions(), Ok(std::borrow::Cow::Borrowed(_))));
}

#[cfg(feature = "ndarray")]
#[test]
fn ndarray_positions_give_the_answer_of_the_same_triples() {
    use heat_geodesics::HeatError;
    use ndarray::{Array2, ArrayView2};
    use std::borrow::Cow;
    let (single, Mesh { positions: double, faces }) = single_and_double();
    let n = double.len();
    let options = HeatOptions::default();
    let expected = distance_from(&double, &faces, 11, &options).unwrap();
    let array = Array2::from(double.clone());
    assert_eq!(array.dim(), (n, 3));
    let view: ArrayView2<f32> = ArrayView2::from_shape((n, 3), single.as_flattened()).unwrap();
    // 3 × n in standard layout, one column per vertex: its transpose is not contiguous by rows.
    let columns = Array2::from_shape_fn((3, n), |(c, v)| double[v][c]);
    assert_eq!(distance_from(&array, &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&array.view(), &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&view, &faces, 11, &options).unwrap(), expected);
    assert_eq!(distance_from(&columns.t(), &faces, 11, &options).unwrap(), expected);
    // Standard layout in f64 is borrowed; the transposed view is copied.
    assert!(matches!(array.to_f64_positions(), Ok(Cow::Borrowed(_))));
    assert!(matches!(columns.t().to_f64_positions(), Ok(Cow::Owned(_))));

    // The gradient goes back into an array of the same shape.
    let mut solver = HeatGeodesicSolver::new(n, &faces, options.clone()).unwrap();
    let (d, state) = solver.forward(&array, &Sources::Vertices(vec![3])).unwrap();
    let gradient = Array2::from(state.vjp(&vec![1.0; d.values.len()]).unwrap().positions);
    assert_eq!(gradient.dim(), (n, 3));

    // Any other shape is refused, naming it; a 3 × n array is told to pass its transpose.
    let wide = Array2::<f64>::zeros((n, 4));
    assert_eq!(
        distance_from(&wide, &faces, 11, &options),
        Err(HeatError::PositionsShape { rows: n, columns: 4 })
    );
    let error = solver.prefactor(&columns).unwrap_err();
    assert_eq!(error, HeatError::PositionsShape { rows: 3, columns: n });
    assert!(error.to_string().contains("pass its transpose"), "{error}");
    assert!(!HeatError::PositionsShape { rows: 4, columns: 2 }.to_string().contains("transpose"));
    // The point-cloud solver takes the same arrays, and refuses the same shapes.
    let cloud = heat_geodesics::point_cloud_distances(
        &array,
        &Sources::Vertices(vec![11]),
        &heat_geodesics::PointCloudOptions::default(),
    )
    .unwrap();
    assert_eq!(cloud.num_vertices, n);
    assert_eq!(
        heat_geodesics::PointCloudHeatSolver::new(&wide, Default::default()).unwrap_err(),
        heat_geodesics::PointCloudError::Heat(HeatError::PositionsShape { rows: n, columns: 4 })
    );
}
