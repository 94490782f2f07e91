//! Vertex positions in the forms callers hold them: `f64` triples (borrowed as they are),
//! `f32` triples (converted once), with the `nalgebra` feature nalgebra's points, vectors and
//! `3 × n` matrices, and with the `ndarray` feature `n × 3` arrays.

use std::borrow::Cow;

use crate::HeatError;

/// Vertex positions the solver accepts: anything that can be seen as `&[[f64; 3]]`.
///
/// `f64` triples are borrowed without a copy; `f32` triples (and, with the `nalgebra` feature,
/// `Point3`, `Vector3` and `Matrix3xX` values, with the `ndarray` feature `n × 3` arrays) are
/// converted to `f64` once per call, before anything else happens, so the results are those of
/// the converted positions, bit for bit. The gradients ([`crate::HeatGradient`]) are `f64` in
/// every case.
///
/// ```
/// use heat_geodesics::Positions;
/// let single: [[f32; 3]; 2] = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.25]];
/// assert_eq!(single.to_f64_positions()?[1], [1.0, 0.5, 0.25]);
/// # Ok::<(), heat_geodesics::HeatError>(())
/// ```
pub trait Positions {
    /// The positions as `f64` triples: borrowed where they already are, converted otherwise.
    ///
    /// # Errors
    /// [`HeatError::PositionsShape`] for an array whose shape is not `n × 3` (only arrays whose
    /// shape is not in their type can have the wrong one).
    fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError>;
}

impl Positions for [[f64; 3]] {
    fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
        Ok(Cow::Borrowed(self))
    }
}

impl Positions for [[f32; 3]] {
    fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
        Ok(Cow::Owned(self.iter().map(|p| p.map(f64::from)).collect()))
    }
}

/// Containers of the slices above: arrays and vectors (so that `&positions` works for a
/// `Vec` or an array as it does for a slice).
macro_rules! containers_of {
    ($($element:ty),*) => {$(
        impl<const N: usize> Positions for [$element; N] {
            fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
                self[..].to_f64_positions()
            }
        }

        impl Positions for Vec<$element> {
            fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
                self[..].to_f64_positions()
            }
        }
    )*};
}

containers_of!([f64; 3], [f32; 3]);

#[cfg(feature = "nalgebra")]
mod nalgebra_positions {
    use super::Positions;
    use crate::HeatError;
    use nalgebra::{Matrix3xX, Point3, Vector3};
    use std::borrow::Cow;

    /// nalgebra's points and vectors, copied into `f64` triples.
    macro_rules! nalgebra_points {
        ($($element:ty),*) => {$(
            impl Positions for [$element] {
                fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
                    let triples = self.iter().map(|p| [p[0], p[1], p[2]].map(f64::from));
                    Ok(Cow::Owned(triples.collect()))
                }
            }
        )*};
    }

    nalgebra_points!(Point3<f64>, Point3<f32>, Vector3<f64>, Vector3<f32>);
    containers_of!(Point3<f64>, Point3<f32>, Vector3<f64>, Vector3<f32>);

    /// A `3 × n` matrix, one column per vertex (column-major, so the `f64` matrix is borrowed
    /// as `n` triples without a copy).
    impl Positions for Matrix3xX<f64> {
        fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
            Ok(Cow::Borrowed(self.as_slice().as_chunks::<3>().0))
        }
    }

    impl Positions for Matrix3xX<f32> {
        fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
            let triples = self.column_iter().map(|c| [c[0], c[1], c[2]].map(f64::from));
            Ok(Cow::Owned(triples.collect()))
        }
    }
}

#[cfg(feature = "ndarray")]
mod ndarray_positions {
    use super::Positions;
    use crate::HeatError;
    use ndarray::{ArrayBase, Data, Ix2};
    use std::borrow::Cow;

    mod sealed {
        /// The element types of an array of positions: `f64` and `f32`.
        pub trait Coordinate: Copy + Into<f64> {
            /// `values` as triples, when they are `f64` already.
            fn as_f64_triples(values: &[Self]) -> Option<&[[f64; 3]]>;
        }

        impl Coordinate for f64 {
            fn as_f64_triples(values: &[f64]) -> Option<&[[f64; 3]]> {
                Some(values.as_chunks::<3>().0)
            }
        }

        impl Coordinate for f32 {
            fn as_f64_triples(_: &[f32]) -> Option<&[[f64; 3]]> {
                None
            }
        }
    }

    /// An `n × 3` array (`Array2`, `ArrayView2`, …) of `f64` or `f32`, one row per vertex. An
    /// `f64` array in standard (row-major, contiguous) layout is borrowed as `n` triples
    /// without a copy; any other layout (a transposed `3 × n` view: `array.t()`) or `f32` is
    /// copied once.
    impl<S> Positions for ArrayBase<S, Ix2>
    where
        S: Data,
        S::Elem: sealed::Coordinate,
    {
        fn to_f64_positions(&self) -> Result<Cow<'_, [[f64; 3]]>, HeatError> {
            let (rows, columns) = self.dim();
            if columns != 3 {
                return Err(HeatError::PositionsShape { rows, columns });
            }
            if let Some(triples) = self.as_slice().and_then(sealed::Coordinate::as_f64_triples) {
                return Ok(Cow::Borrowed(triples));
            }
            let triples = self.rows().into_iter().map(|r| [r[0].into(), r[1].into(), r[2].into()]);
            Ok(Cow::Owned(triples.collect()))
        }
    }
}
