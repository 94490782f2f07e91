//! Options of the decimator and of its final edge-flip pass.

/// When decimation stops.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Target {
    /// Collapse edges until exactly this many vertices remain.
    Vertices(usize),
    /// Collapse every edge whose collapse error (see [`crate::Decimated::error`]) stays at or
    /// below this distance, in the units of the positions.
    Error(f64),
}

/// Where the vertex that survives a collapse is placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Placement {
    /// Minimize the summed quadric (solve its 3×3 system); when the system is singular, the
    /// best point of the edge segment. Only for a single mesh.
    Optimal,
    /// Keep one endpoint where it is ("half-edge collapse"): the output vertices are a subset
    /// of the input vertices. Required for a collection.
    VertexSubset,
}

/// Options of [`crate::decimate`] and [`crate::decimate_collection`].
///
/// Build with [`DecimateOptions::vertices`] or [`DecimateOptions::error`] and adjust fields.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DecimateOptions {
    /// When to stop.
    pub target: Target,
    /// Placement of the surviving vertex.
    pub placement: Placement,
    /// Weight of the boundary quadrics (planes through each boundary edge, perpendicular to its
    /// face) relative to the face quadrics; large values keep boundaries in place.
    pub boundary_weight: f64,
    /// A collapse may not rotate the normal of any face it moves by more than this (degrees).
    /// Folds are rejected whatever this value.
    pub max_normal_deviation_degrees: f64,
    /// Sliver guard: a collapse (or a flip) may not create a triangle with a larger angle than
    /// this (degrees) unless the faces it replaces already had a larger one.
    pub max_angle_degrees: f64,
    /// Sliver guard: a collapse may not create a triangle with a smaller angle than this
    /// (degrees) unless the faces it replaces already had a smaller one.
    pub min_angle_degrees: f64,
    /// Weight of the triangle-quality term of the collapse cost (0 disables it). The term is
    /// `quality_weight · h⁴ · b`, where `h` is the mean edge length of the input and
    /// `b ∈ [0, 1]` grows with the largest angle of the created triangles.
    pub quality_weight: f64,
    /// Run a final pass of edge flips towards a Delaunay triangulation (vertices do not move).
    pub delaunay_flips: bool,
    /// A flip is allowed only where the two triangles meet at a dihedral angle below this
    /// (degrees) before and after the flip, so flips never fold or crease the surface.
    pub max_flip_dihedral_degrees: f64,
}

impl DecimateOptions {
    /// Options that stop at exactly `num_vertices` vertices, with the default guards.
    pub fn vertices(num_vertices: usize) -> Self {
        Self::with_target(Target::Vertices(num_vertices))
    }

    /// Options that collapse while the collapse error stays below `max_error`.
    pub fn error(max_error: f64) -> Self {
        Self::with_target(Target::Error(max_error))
    }

    fn with_target(target: Target) -> Self {
        Self {
            target,
            placement: Placement::VertexSubset,
            boundary_weight: 100.0,
            max_normal_deviation_degrees: 60.0,
            max_angle_degrees: 150.0,
            min_angle_degrees: 5.0,
            quality_weight: 1.0,
            delaunay_flips: true,
            max_flip_dihedral_degrees: 20.0,
        }
    }

    /// Returns a description of the first inconsistent field, if any.
    pub(crate) fn check(&self) -> Result<(), String> {
        if let Target::Error(e) = self.target
            && !(e.is_finite() && e >= 0.0)
        {
            return Err(format!("target error must be finite and non-negative, got {e}"));
        }
        let angles = [
            ("max_normal_deviation_degrees", self.max_normal_deviation_degrees, 0.0, 180.0),
            ("max_angle_degrees", self.max_angle_degrees, 60.0, 180.0),
            ("min_angle_degrees", self.min_angle_degrees, 0.0, 60.0),
            ("max_flip_dihedral_degrees", self.max_flip_dihedral_degrees, 0.0, 180.0),
        ];
        for (name, value, low, high) in angles {
            if !(value >= low && value <= high) {
                return Err(format!("{name} must lie in [{low}, {high}], got {value}"));
            }
        }
        for (name, value) in
            [("boundary_weight", self.boundary_weight), ("quality_weight", self.quality_weight)]
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} must be finite and non-negative, got {value}"));
            }
        }
        Ok(())
    }
}
