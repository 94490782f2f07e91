//! A versioned, checksummed on-disk cache of per-shape target matrices (Euclidean or geodesic
//! distances, `#V × #V`, row-major), rebuilt when the shape or the metric's options change.
//!
//! A cache file is a 48-byte little-endian header followed by the payload:
//!
//! | bytes | field |
//! |---|---|
//! | 0..8 | magic `LIMPMTX\0` |
//! | 8..12 | format version, `u32` ([`CACHE_FORMAT_VERSION`]) |
//! | 12..16 | bytes per scalar, `u32` (4 = f32, 8 = f64) |
//! | 16..24 | `n` (= `#V`), `u64` |
//! | 24..32 | options hash, `u64`: FNV-1a of the metric's [`Metric::name`] and [`Metric::fingerprint`] |
//! | 32..40 | input checksum, `u64`: FNV-1a of the positions and faces ([`mesh_checksum`]) |
//! | 40..48 | payload checksum, `u64`: FNV-1a of the payload bytes |
//! | 48.. | `n·n` scalars, row-major |
//!
//! The metric that fills the cache is any [`limp_losses::Metric`] (the workspace's one distance
//! trait: forward, VJP, fingerprint), evaluated on every row: the cache knows nothing of how the
//! matrix is computed.

use crate::DataError;
use crate::checksum::Fnv1a;
use limp_losses::{Metric, SourceRows};
use limp_mesh::TriMesh;
use std::path::{Path, PathBuf};

/// The cache file format version; files of another version are rebuilt.
pub const CACHE_FORMAT_VERSION: u32 = 1;

const MAGIC: &[u8; 8] = b"LIMPMTX\0";
const HEADER_BYTES: usize = 48;

/// Scalar type of the values stored in cache files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CachePrecision {
    /// 4 bytes per entry (the default: the network trains in f32).
    F32,
    /// 8 bytes per entry.
    F64,
}

impl CachePrecision {
    fn bytes(self) -> u32 {
        match self {
            Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

/// The entries of a target matrix, in the precision they were cached in.
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixValues {
    /// Single precision.
    F32(Vec<f32>),
    /// Double precision.
    F64(Vec<f64>),
}

impl MatrixValues {
    /// Number of entries.
    pub fn len(&self) -> usize {
        match self {
            Self::F32(values) => values.len(),
            Self::F64(values) => values.len(),
        }
    }

    /// Whether there is no entry.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entry `index` as f64.
    pub fn get(&self, index: usize) -> f64 {
        match self {
            Self::F32(values) => f64::from(values[index]),
            Self::F64(values) => values[index],
        }
    }

    /// All entries as f64.
    pub fn to_f64(&self) -> Vec<f64> {
        match self {
            Self::F32(values) => values.iter().map(|&value| f64::from(value)).collect(),
            Self::F64(values) => values.clone(),
        }
    }

    /// All entries as f32 (rounded when stored as f64).
    pub fn to_f32(&self) -> Vec<f32> {
        match self {
            Self::F32(values) => values.clone(),
            Self::F64(values) => values.iter().map(|&value| value as f32).collect(),
        }
    }
}

/// Why a cache entry was (re)computed instead of read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RebuildReason {
    /// No cache file.
    Missing,
    /// Not a cache file, another format version, or another precision.
    Format,
    /// The file was written for another vertex count.
    VertexCount,
    /// The metric's options changed.
    Options,
    /// The mesh changed.
    Input,
    /// The payload is truncated or its checksum does not match.
    Corrupt,
}

/// Whether a matrix came from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CacheOutcome {
    /// Read from a valid cache file.
    Hit,
    /// Computed and written, for the given reason.
    Built(RebuildReason),
}

/// One shape's target matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetMatrix {
    /// `n = #V`; the matrix is `n × n`.
    pub num_vertices: usize,
    /// `n·n` entries, row-major.
    pub values: MatrixValues,
    /// Whether it came from the cache.
    pub outcome: CacheOutcome,
}

impl TargetMatrix {
    /// Entry `(row, col)` as f64.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.values.get(row * self.num_vertices + col)
    }
}

/// A directory of cache files, one subdirectory per metric, one file per shape.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TargetCache {
    /// The cache directory (`<dataset>/cache` by default).
    pub dir: PathBuf,
    /// Precision of newly written files (and the precision a file must have to be read).
    pub precision: CachePrecision,
}

/// FNV-1a 64 of the positions (f64 little-endian bits) and faces (u32 little-endian), with
/// their counts, so that any change of the mesh changes the checksum.
pub fn mesh_checksum(mesh: &TriMesh) -> u64 {
    let mut hash = Fnv1a::new();
    hash.write(&(mesh.num_vertices() as u64).to_le_bytes());
    for position in &mesh.positions {
        for coordinate in position {
            hash.write(&coordinate.to_bits().to_le_bytes());
        }
    }
    hash.write(&(mesh.num_faces() as u64).to_le_bytes());
    for face in &mesh.faces {
        for vertex in face {
            hash.write(&vertex.to_le_bytes());
        }
    }
    hash.finish()
}

/// FNV-1a 64 of a metric's name and fingerprint.
pub fn options_hash(metric: &dyn Metric) -> u64 {
    let mut hash = Fnv1a::new();
    hash.write(metric.name().as_bytes());
    hash.write(&[0]);
    hash.write(metric.fingerprint().as_bytes());
    hash.finish()
}

struct Header {
    version: u32,
    scalar_bytes: u32,
    num_vertices: u64,
    options_hash: u64,
    input_checksum: u64,
    payload_checksum: u64,
}

impl Header {
    fn to_bytes(&self) -> [u8; HEADER_BYTES] {
        let mut bytes = [0u8; HEADER_BYTES];
        bytes[0..8].copy_from_slice(MAGIC);
        bytes[8..12].copy_from_slice(&self.version.to_le_bytes());
        bytes[12..16].copy_from_slice(&self.scalar_bytes.to_le_bytes());
        bytes[16..24].copy_from_slice(&self.num_vertices.to_le_bytes());
        bytes[24..32].copy_from_slice(&self.options_hash.to_le_bytes());
        bytes[32..40].copy_from_slice(&self.input_checksum.to_le_bytes());
        bytes[40..48].copy_from_slice(&self.payload_checksum.to_le_bytes());
        bytes
    }

    fn from_bytes(bytes: &[u8]) -> Option<Self> {
        if bytes.len() < HEADER_BYTES || &bytes[0..8] != MAGIC {
            return None;
        }
        let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        Some(Self {
            version: u32_at(8),
            scalar_bytes: u32_at(12),
            num_vertices: u64_at(16),
            options_hash: u64_at(24),
            input_checksum: u64_at(32),
            payload_checksum: u64_at(40),
        })
    }
}

impl TargetCache {
    /// A cache in `dir` writing f32 payloads.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into(), precision: CachePrecision::F32 }
    }

    /// The same cache writing `precision` payloads.
    pub fn with_precision(mut self, precision: CachePrecision) -> Self {
        self.precision = precision;
        self
    }

    /// The cache file of shape `name` for the metric named `metric_name`
    /// ([`Metric::name`]).
    pub fn file_path(&self, name: &str, metric_name: &str) -> PathBuf {
        self.dir.join(metric_name).join(format!("{name}.bin"))
    }

    /// Reads the matrix of shape `name` if its cache file is valid for `mesh` and `metric`;
    /// otherwise computes it (every row of `metric` on the mesh's positions: a metric bound to a
    /// connectivity must be bound to the mesh's faces), writes the file (atomically: temporary
    /// file, then rename) and returns it. `source` names the mesh file in errors.
    pub fn load_or_compute(
        &self,
        name: &str,
        source: &Path,
        mesh: &TriMesh,
        metric: &dyn Metric,
    ) -> Result<TargetMatrix, DataError> {
        let path = self.file_path(name, metric.name());
        let expected = Header {
            version: CACHE_FORMAT_VERSION,
            scalar_bytes: self.precision.bytes(),
            num_vertices: mesh.num_vertices() as u64,
            options_hash: options_hash(metric),
            input_checksum: mesh_checksum(mesh),
            payload_checksum: 0,
        };
        let reason = match std::fs::read(&path) {
            Ok(bytes) => match self.decode(&bytes, &expected) {
                Ok(values) => {
                    return Ok(TargetMatrix {
                        num_vertices: mesh.num_vertices(),
                        values,
                        outcome: CacheOutcome::Hit,
                    });
                }
                Err(reason) => reason,
            },
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => RebuildReason::Missing,
            Err(error) => return Err(DataError::io(&path, error)),
        };

        // === Compute and check the matrix
        let n = mesh.num_vertices();
        let values = metric
            .forward(&mesh.positions, &SourceRows::All)
            .map(|forward| forward.distances)
            .map_err(|error| DataError::MetricFailed {
                path: source.into(),
                metric: metric.name().into(),
                message: error.to_string(),
            })?;
        check_matrix(&values, n, source, metric.name())?;
        let values = match self.precision {
            CachePrecision::F32 => MatrixValues::F32(values.iter().map(|&v| v as f32).collect()),
            CachePrecision::F64 => MatrixValues::F64(values),
        };

        // === Write header + payload
        let payload = encode_payload(&values);
        let mut header = expected;
        header.payload_checksum = Fnv1a::hash(&payload);
        let mut bytes = Vec::with_capacity(HEADER_BYTES + payload.len());
        bytes.extend_from_slice(&header.to_bytes());
        bytes.extend_from_slice(&payload);
        let folder = path.parent().expect("a cache file lives in a metric folder");
        std::fs::create_dir_all(folder).map_err(|error| DataError::io(folder, error))?;
        let temporary = path.with_extension("bin.partial");
        std::fs::write(&temporary, &bytes).map_err(|error| DataError::io(&temporary, error))?;
        std::fs::rename(&temporary, &path).map_err(|error| DataError::io(&path, error))?;
        Ok(TargetMatrix { num_vertices: n, values, outcome: CacheOutcome::Built(reason) })
    }

    fn decode(&self, bytes: &[u8], expected: &Header) -> Result<MatrixValues, RebuildReason> {
        let header = Header::from_bytes(bytes).ok_or(RebuildReason::Format)?;
        if header.version != expected.version || header.scalar_bytes != expected.scalar_bytes {
            return Err(RebuildReason::Format);
        }
        if header.num_vertices != expected.num_vertices {
            return Err(RebuildReason::VertexCount);
        }
        if header.options_hash != expected.options_hash {
            return Err(RebuildReason::Options);
        }
        if header.input_checksum != expected.input_checksum {
            return Err(RebuildReason::Input);
        }
        let n = expected.num_vertices as usize;
        let payload = &bytes[HEADER_BYTES..];
        if payload.len() != n * n * expected.scalar_bytes as usize
            || Fnv1a::hash(payload) != header.payload_checksum
        {
            return Err(RebuildReason::Corrupt);
        }
        Ok(match self.precision {
            CachePrecision::F32 => MatrixValues::F32(
                payload
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                    .collect(),
            ),
            CachePrecision::F64 => MatrixValues::F64(
                payload
                    .chunks_exact(8)
                    .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                    .collect(),
            ),
        })
    }
}

fn encode_payload(values: &MatrixValues) -> Vec<u8> {
    match values {
        MatrixValues::F32(values) => values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        MatrixValues::F64(values) => values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    }
}

/// Checks the size and finiteness of a computed matrix.
fn check_matrix(values: &[f64], n: usize, source: &Path, metric: &str) -> Result<(), DataError> {
    let bad = |message: String| DataError::BadTargetMatrix {
        path: source.into(),
        metric: metric.into(),
        message,
    };
    if values.len() != n * n {
        return Err(bad(format!("{} entries for {n} vertices (expected {})", values.len(), n * n)));
    }
    if let Some(index) = values.iter().position(|value| !value.is_finite()) {
        return Err(bad(format!(
            "entry ({}, {}) is {} (not finite)",
            index / n,
            index % n,
            values[index]
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use limp_losses::{EuclideanMetric, LossError, MetricForward, MetricTape};
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn tetrahedron() -> TriMesh {
        TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    /// A tape for metrics that the cache only evaluates.
    struct NoTape;

    impl MetricTape for NoTape {
        fn vjp(&self, _: &[f64]) -> Result<Vec<[f64; 3]>, LossError> {
            unreachable!("the cache never differentiates")
        }
    }

    /// Euclidean distances scaled by a factor that is part of the fingerprint; counts calls.
    #[derive(Debug)]
    struct Scaled {
        factor: f64,
        calls: AtomicUsize,
    }

    impl Metric for Scaled {
        fn name(&self) -> &'static str {
            "scaled"
        }
        fn fingerprint(&self) -> String {
            format!("factor={}", self.factor)
        }
        fn forward<'a>(
            &'a self,
            positions: &'a [[f64; 3]],
            rows: &SourceRows,
        ) -> Result<MetricForward<'a>, LossError> {
            self.calls.fetch_add(1, Ordering::SeqCst);
            let values = EuclideanMetric.forward(positions, rows)?.distances;
            let scaled = values.iter().map(|value| value * self.factor).collect();
            Ok(MetricForward::new(scaled, Box::new(NoTape)))
        }
    }

    #[test]
    fn cache_hits_until_mesh_or_options_change_and_repairs_corruption() {
        let dir = tempfile::tempdir().unwrap();
        let cache = TargetCache::new(dir.path());
        let metric = Scaled { factor: 2.0, calls: AtomicUsize::new(0) };
        let mut mesh = tetrahedron();
        let source = Path::new("tet.off");

        let first = cache.load_or_compute("tet", source, &mesh, &metric).unwrap();
        assert_eq!(first.outcome, CacheOutcome::Built(RebuildReason::Missing));
        assert!((first.get(0, 1) - 2.0).abs() < 1e-6);
        let second = cache.load_or_compute("tet", source, &mesh, &metric).unwrap();
        assert_eq!(second.outcome, CacheOutcome::Hit);
        assert_eq!(second.values, first.values);
        assert_eq!(metric.calls.load(Ordering::SeqCst), 1);

        mesh.positions[3][2] = 2.0;
        let moved = cache.load_or_compute("tet", source, &mesh, &metric).unwrap();
        assert_eq!(moved.outcome, CacheOutcome::Built(RebuildReason::Input));
        assert!((moved.get(0, 3) - 4.0).abs() < 1e-6);

        let other = Scaled { factor: 3.0, calls: AtomicUsize::new(0) };
        let rescaled = cache.load_or_compute("tet", source, &mesh, &other).unwrap();
        assert_eq!(rescaled.outcome, CacheOutcome::Built(RebuildReason::Options));

        // Flip one payload byte: the checksum catches it and the entry is rebuilt.
        let path = cache.file_path("tet", other.name());
        let mut bytes = std::fs::read(&path).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 0x40;
        std::fs::write(&path, &bytes).unwrap();
        let repaired = cache.load_or_compute("tet", source, &mesh, &other).unwrap();
        assert_eq!(repaired.outcome, CacheOutcome::Built(RebuildReason::Corrupt));
        assert_eq!(repaired.values, rescaled.values);

        std::fs::write(&path, &bytes[..HEADER_BYTES + 3]).unwrap();
        let truncated = cache.load_or_compute("tet", source, &mesh, &other).unwrap();
        assert_eq!(truncated.outcome, CacheOutcome::Built(RebuildReason::Corrupt));

        let f64_cache = TargetCache::new(dir.path()).with_precision(CachePrecision::F64);
        let wide = f64_cache.load_or_compute("tet", source, &mesh, &other).unwrap();
        assert_eq!(wide.outcome, CacheOutcome::Built(RebuildReason::Format));
        assert_eq!(wide.get(0, 3), 6.0);
        assert!(matches!(wide.values, MatrixValues::F64(_)));
    }

    #[derive(Debug)]
    struct Broken;

    impl Metric for Broken {
        fn name(&self) -> &'static str {
            "broken"
        }
        fn fingerprint(&self) -> String {
            String::new()
        }
        fn forward<'a>(
            &'a self,
            positions: &'a [[f64; 3]],
            _: &SourceRows,
        ) -> Result<MetricForward<'a>, LossError> {
            let n = positions.len();
            let mut values = vec![0.0; n * n];
            values[n + 2] = f64::NAN;
            Ok(MetricForward::new(values, Box::new(NoTape)))
        }
    }

    #[test]
    fn non_finite_entries_are_reported_with_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let error = TargetCache::new(dir.path())
            .load_or_compute("tet", Path::new("tet.off"), &tetrahedron(), &Broken)
            .unwrap_err();
        let message = error.to_string();
        assert!(message.contains("(1, 2)") && message.contains("tet.off"), "{message}");
        assert!(!TargetCache::new(dir.path()).file_path("tet", Broken.name()).exists());
    }
}
