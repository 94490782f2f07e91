//! `limp geodesics`: heat-method geodesic distances of a mesh (all pairs or from chosen
//! sources) written as a float64 `.npy` matrix, one row per source.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources, TimeStep};
use limp_mesh::read_mesh;

use super::checks;

/// Arguments of `limp geodesics`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input mesh (.obj, .ply, .off).
    mesh: PathBuf,
    /// Output matrix (.npy, float64, C order, rows = sources).
    #[arg(short, long)]
    output: PathBuf,
    /// `all`, or a comma-separated list of source vertex indices.
    #[arg(long, default_value = "all")]
    sources: String,
    /// Heat time step t = C·h² (h = mean edge length); the default is 1.
    #[arg(long, value_name = "C", conflicts_with = "t")]
    t_coef: Option<f64>,
    /// Absolute heat time step t (squared length units).
    #[arg(long, value_name = "T")]
    t: Option<f64>,
    /// Plain cotan operators instead of the intrinsic Delaunay (robust) ones.
    #[arg(long)]
    plain: bool,
    /// Symmetrize the all-pairs matrix, (D + Dᵀ)/2.
    #[arg(long)]
    symmetric: bool,
}

/// Parses `all` or `i,j,k`.
fn parse_sources(text: &str) -> Result<Sources> {
    if text.trim() == "all" {
        return Ok(Sources::All);
    }
    let list = text
        .split(',')
        .map(|s| {
            s.trim().parse::<u32>().with_context(|| format!("--sources: bad source index `{s}`"))
        })
        .collect::<Result<Vec<_>>>()?;
    if list.is_empty() {
        bail!("--sources needs `all` or at least one index");
    }
    Ok(Sources::Vertices(list))
}

/// Runs `limp geodesics`.
pub fn run(args: Args) -> Result<()> {
    // === Arguments and the output path, before the (possibly long) solve.
    let sources = parse_sources(&args.sources)?;
    let time_step = match (args.t_coef, args.t) {
        (_, Some(t)) => {
            checks::positive("--t", t)?;
            TimeStep::Absolute(t)
        }
        (c, None) => {
            let c = c.unwrap_or(1.0);
            checks::positive("--t-coef", c)?;
            TimeStep::Coefficient(c)
        }
    };
    checks::output_file("--output", &args.output)?;
    checks::not_an_input(&args.output, [args.mesh.as_path()])?;

    let mesh = read_mesh(&args.mesh).with_context(|| format!("reading {}", args.mesh.display()))?;
    if let Sources::Vertices(list) = &sources
        && let Some(source) = list.iter().find(|&&s| s as usize >= mesh.num_vertices())
    {
        bail!(
            "--sources: source {source} is out of range ({} has {} vertices)",
            args.mesh.display(),
            mesh.num_vertices()
        );
    }
    let options = HeatOptions {
        time_step,
        robust: !args.plain,
        symmetrize: args.symmetric,
        ..Default::default()
    };
    let start = Instant::now();
    let mut solver = HeatGeodesicSolver::new(mesh.num_vertices(), mesh.faces(), options.clone())?;
    let distances = solver.distances(mesh.positions(), &sources)?;
    let seconds = start.elapsed().as_secs_f64();
    write_npy(&args.output, distances.sources.len(), distances.num_vertices, &distances.values)?;
    println!(
        "n = {}, sources = {}, time = {:.3} s, t = {:.6e} ({:?}), robust = {} ({} flips), symmetric = {}, wrote {}",
        distances.num_vertices,
        distances.sources.len(),
        seconds,
        solver.time_step().unwrap_or(f64::NAN),
        options.time_step,
        options.robust,
        solver.num_flips(),
        options.symmetrize,
        args.output.display()
    );
    Ok(())
}

/// Writes a row-major `rows × columns` f64 matrix as NumPy `.npy` (format 1.0, `<f8`, C order),
/// all or nothing (a failed write leaves an existing file as it was).
pub fn write_npy(path: &Path, rows: usize, columns: usize, values: &[f64]) -> Result<()> {
    assert_eq!(values.len(), rows * columns, "write_npy: rows × columns values");
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {columns}), }}");
    // Magic (6) + version (2) + header length (2) + header, padded with spaces and ended by a
    // newline so that the data starts at a multiple of 64 bytes.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + 8 * values.len());
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    checks::write_file(path, &bytes)
}

/// Reads back a matrix written by [`write_npy`]: `(rows, columns, values)`.
#[cfg(test)]
fn read_npy(path: &Path) -> Result<(usize, usize, Vec<f64>)> {
    let bytes = std::fs::read(path)?;
    anyhow::ensure!(bytes.starts_with(b"\x93NUMPY\x01\x00"), "not an .npy 1.0 file");
    let length = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + length])?;
    anyhow::ensure!(header.contains("'descr': '<f8'") && header.contains("'fortran_order': False"));
    let shape =
        header.split("'shape': (").nth(1).and_then(|s| s.split(')').next()).context("shape")?;
    let dims: Vec<usize> = shape
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse())
        .collect::<Result<_, _>>()?;
    let data = &bytes[10 + length..];
    let values = data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    Ok((dims[0], dims[1], values))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn npy_round_trips_with_an_aligned_header() {
        let path = std::env::temp_dir().join(format!("limp-npy-{}.npy", std::process::id()));
        let values: Vec<f64> = (0..15).map(|i| i as f64 * 0.5 - 3.25).collect();
        write_npy(&path, 3, 5, &values).unwrap();
        let bytes = fs::read(&path).unwrap();
        let length = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + length) % 64, 0);
        assert_eq!(bytes[10 + length - 1], b'\n');
        assert_eq!(read_npy(&path).unwrap(), (3, 5, values));
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn sources_parse() {
        assert_eq!(parse_sources("all").unwrap(), Sources::All);
        assert_eq!(parse_sources("3, 1,4").unwrap(), Sources::Vertices(vec![3, 1, 4]));
        assert!(parse_sources("1,x").is_err());
    }
}
