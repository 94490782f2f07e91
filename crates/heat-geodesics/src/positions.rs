//! Vertex positions in the forms callers hold them: `f64` triples (borrowed as they are),
//! `f32` triples (converted once), and with the `nalgebra` feature nalgebra's points, vectors
//! and `3 × n` matrices.

use std::borrow::Cow;

/// Vertex positions the solver accepts: anything that can be seen as `&[[f64; 3]]`.
///
/// `f64` triples are borrowed without a copy; `f32` triples (and, with the `nalgebra` feature,
/// `Point3`, `Vector3` and `Matrix3xX` values) are converted to `f64` once per call, before
/// anything else happens, so the results are those of the converted positions, bit for bit.
/// The gradients ([`crate::HeatGradient`]) are `f64` in every case.
///
/// ```
/// use heat_geodesics::Positions;
/// let single: [[f32; 3]; 2] = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.25]];
/// assert_eq!(single.to_f64_positions()[1], [1.0, 0.5, 0.25]);
/// ```
pub trait Positions {
    /// The positions as `f64` triples: borrowed where they already are, converted otherwise.
    fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]>;
}

impl Positions for [[f64; 3]] {
    fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
        Cow::Borrowed(self)
    }
}

impl Positions for [[f32; 3]] {
    fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
        Cow::Owned(self.iter().map(|p| p.map(f64::from)).collect())
    }
}

/// Containers of the slices above: arrays and vectors (so that `&positions` works for a
/// `Vec` or an array as it does for a slice).
macro_rules! containers_of {
    ($($element:ty),*) => {$(
        impl<const N: usize> Positions for [$element; N] {
            fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
                self[..].to_f64_positions()
            }
        }

        impl Positions for Vec<$element> {
            fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
                self[..].to_f64_positions()
            }
        }
    )*};
}

containers_of!([f64; 3], [f32; 3]);

#[cfg(feature = "nalgebra")]
mod nalgebra_positions {
    use super::Positions;
    use nalgebra::{Matrix3xX, Point3, Vector3};
    use std::borrow::Cow;

    /// nalgebra's points and vectors, copied into `f64` triples.
    macro_rules! nalgebra_points {
        ($($element:ty),*) => {$(
            impl Positions for [$element] {
                fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
                    Cow::Owned(self.iter().map(|p| [p[0], p[1], p[2]].map(f64::from)).collect())
                }
            }
        )*};
    }

    nalgebra_points!(Point3<f64>, Point3<f32>, Vector3<f64>, Vector3<f32>);
    containers_of!(Point3<f64>, Point3<f32>, Vector3<f64>, Vector3<f32>);

    /// A `3 × n` matrix, one column per vertex (column-major, so the `f64` matrix is borrowed
    /// as `n` triples without a copy).
    impl Positions for Matrix3xX<f64> {
        fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
            Cow::Borrowed(self.as_slice().as_chunks::<3>().0)
        }
    }

    impl Positions for Matrix3xX<f32> {
        fn to_f64_positions(&self) -> Cow<'_, [[f64; 3]]> {
            Cow::Owned(self.column_iter().map(|c| [c[0], c[1], c[2]].map(f64::from)).collect())
        }
    }
}
