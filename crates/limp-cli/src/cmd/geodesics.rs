//! `limp geodesics`: heat-method geodesic distances of a mesh (all pairs or from chosen
//! sources) written as a float64 `.npy` matrix, one row per source.
//!
//! The rows are computed and written in blocks that fit in the memory the command may use
//! (`--max-memory`, by default what the system has available), so all pairs of a large mesh
//! need only as much disk as the matrix takes; `--symmetric` needs the whole matrix in memory
//! and is refused, naming the sizes, when it does not fit.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use heat_geodesics::{Boundary, HeatError, HeatGeodesicSolver, HeatOptions, Sources, TimeStep};
use limp_mesh::{Policy, TriMesh, ValidationOptions, read_mesh};

use super::checks;

/// Arguments of `limp geodesics`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input mesh (.obj, .ply, .off).
    mesh: PathBuf,
    /// Output matrix (.npy, float64, C order, rows = sources). Distances are ≥ 0, and `inf`
    /// between vertices of different connected components.
    #[arg(short, long)]
    output: PathBuf,
    /// `all`, or a comma-separated list of source vertex indices.
    #[arg(long, default_value = "all")]
    sources: String,
    /// Heat time step t = C·h², h = mean edge length of the triangulation the operators are
    /// built on (the intrinsic Delaunay one unless --plain, as geometry-central and
    /// potpourri3d); the default is 1.
    #[arg(long, value_name = "C", conflicts_with = "t")]
    t_coef: Option<f64>,
    /// Absolute heat time step t (squared length units).
    #[arg(long, value_name = "T")]
    t: Option<f64>,
    /// Plain cotan operators instead of the intrinsic Delaunay (robust) ones.
    #[arg(long)]
    plain: bool,
    /// Symmetrize the all-pairs matrix, (D + Dᵀ)/2. Needs the whole matrix in memory.
    #[arg(long)]
    symmetric: bool,
    /// Boundary condition of the heat step on meshes with boundary: `neumann` (the default,
    /// as for the training targets) or `averaged`, the mean of the Neumann and the zero-
    /// Dirichlet heat (Crane et al. 2013, §3.2.4), more accurate near the boundary. Closed
    /// meshes give the same distances with either.
    #[arg(long, value_enum, default_value_t = BoundaryArg::Neumann)]
    boundary: BoundaryArg,
    /// Make the orientation of the faces consistent first, by flipping faces (the distances
    /// do not depend on the orientation, and the vertices keep their order). Without it, an
    /// inconsistently oriented mesh is refused.
    #[arg(long)]
    reorient: bool,
    /// Memory the command may use, as bytes or with a unit: 512M, 4G, 1.5GiB (K, M, G, T are
    /// powers of 1024). The default is the memory available when it starts: the smallest of
    /// MemAvailable (/proc/meminfo), the cgroup's limit less its usage, and the `ulimit -v` /
    /// `ulimit -d` limits less what the process already maps (and, for `ulimit -v`, 64 MiB of
    /// allocator arena per thread). Rows are computed in blocks that fit; with --symmetric the
    /// whole matrix must fit, else the command stops before the solve.
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    max_memory: Option<u64>,
}

/// `--boundary`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BoundaryArg {
    Neumann,
    Averaged,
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

/// Parses a size in bytes: a number with an optional unit K, M, G or T (powers of 1024, with or
/// without a trailing `iB` or `B`).
fn parse_size(text: &str) -> Result<u64, String> {
    let trimmed = text.trim();
    let split = trimmed.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(trimmed.len());
    let (number, unit) = trimmed.split_at(split);
    let unit = unit.trim().to_ascii_uppercase();
    let scale: u64 = match unit.trim_end_matches("IB").trim_end_matches('B') {
        "" => 1,
        "K" => 1 << 10,
        "M" => 1 << 20,
        "G" => 1 << 30,
        "T" => 1 << 40,
        _ => return Err(format!("`{text}`: unknown unit (use K, M, G or T, e.g. 512M or 4G)")),
    };
    match number.parse::<f64>() {
        Ok(value) if value.is_finite() && value >= 0.0 => Ok((value * scale as f64) as u64),
        _ => Err(format!("`{text}`: expected a size such as 512M, 4G or 1.5GiB")),
    }
}

/// A byte count for messages: `6.22 GB`, `24.0 kB` (powers of 1000).
fn human(bytes: u64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1000.0 && unit + 1 < units.len() {
        value /= 1000.0;
        unit += 1;
    }
    if unit == 0 { format!("{bytes} B") } else { format!("{value:.3} {}", units[unit]) }
}

/// Runs `limp geodesics`.
pub fn run(args: Args) -> Result<()> {
    // === Arguments and the output path, before the (possibly long) solve.
    let sources = parse_sources(&args.sources)?;
    if args.symmetric && sources != Sources::All {
        bail!("--symmetric needs --sources all (it averages the matrix with its transpose)");
    }
    let time_step = match (args.t_coef, args.t) {
        (_, Some(t)) => {
            checks::positive("--t", t)?;
            TimeStep::Absolute(t)
        }
        (c, None) => {
            let c = c.unwrap_or(1.0);
            checks::positive("--t-coef", c)?;
            TimeStep::IntrinsicCoefficient(c)
        }
    };
    checks::output_file("--output", &args.output)?;
    checks::not_an_input(&args.output, [args.mesh.as_path()])?;

    // === The mesh, reoriented on request.
    let mut mesh =
        read_mesh(&args.mesh).with_context(|| format!("reading {}", args.mesh.display()))?;
    if args.reorient {
        let (reoriented, flipped) = reoriented(&mesh)
            .with_context(|| format!("reorienting the faces of {}", args.mesh.display()))?;
        println!("--reorient: flipped {flipped} of {} faces", mesh.num_faces());
        mesh = reoriented;
    }
    let n = mesh.num_vertices();
    if let Sources::Vertices(list) = &sources
        && let Some(source) = list.iter().find(|&&s| s as usize >= n)
    {
        bail!(
            "--sources: source {source} is out of range ({} has {n} vertices)",
            args.mesh.display(),
        );
    }
    let options = HeatOptions {
        time_step,
        robust: !args.plain,
        symmetrize: args.symmetric,
        boundary: match args.boundary {
            BoundaryArg::Neumann => Boundary::Neumann,
            BoundaryArg::Averaged => Boundary::Averaged,
        },
        ..Default::default()
    };
    let start = Instant::now();
    let mut solver =
        HeatGeodesicSolver::new(n, mesh.faces(), options.clone()).map_err(|error| {
            let hint = match error {
                HeatError::InconsistentOrientation { .. } => {
                    "; rerun with --reorient to flip the faces into a consistent orientation"
                }
                _ => "",
            };
            anyhow::anyhow!("{}: {error}{hint}", args.mesh.display())
        })?;

    // === Memory and disk, before the solve.
    let rows = match &sources {
        Sources::All => n,
        Sources::Vertices(list) => list.len(),
    };
    let plan = plan_blocks(n, rows, &options, args.max_memory.or_else(available_memory))?;
    check_free_disk(&args.output, npy_bytes(rows, n))?;

    // === Distances, block by block of rows, written as they come (all or nothing).
    solver.prefactor(mesh.positions()).with_context(|| format!("{}", args.mesh.display()))?;
    let source_list: Vec<u32> = match &sources {
        Sources::All => (0..n as u32).collect(),
        Sources::Vertices(list) => list.clone(),
    };
    let blocks = source_list.chunks(plan.rows_per_block.max(1)).count();
    limp_mesh::write_atomic(&args.output, |file| -> Result<()> {
        write_npy_header(file, rows, n)?;
        if options.symmetrize {
            let distances = solver.solve(&Sources::All)?;
            write_values(file, &distances.values)?;
        } else {
            for block in source_list.chunks(plan.rows_per_block.max(1)) {
                let distances = solver.solve(&Sources::Vertices(block.to_vec()))?;
                write_values(file, &distances.values)?;
            }
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", args.output.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "n = {n}, sources = {rows}, time = {seconds:.3} s, t = {:.6e} ({:?}), robust = {} ({} flips), boundary = {:?}, symmetric = {}, {} in {blocks} block(s), wrote {}",
        solver.time_step().unwrap_or(f64::NAN),
        options.time_step,
        options.robust,
        solver.num_flips(),
        options.boundary,
        options.symmetrize,
        human(npy_bytes(rows, n)),
        args.output.display()
    );
    Ok(())
}

/// The mesh with its faces flipped into a consistent orientation (limp-mesh's repair, with
/// every other defect left to the solver), and the number of faces flipped.
fn reoriented(mesh: &TriMesh) -> Result<(TriMesh, usize)> {
    let mut options = ValidationOptions::strict();
    options.repeated_vertices = Policy::Allow;
    options.zero_area_faces = Policy::Allow;
    options.non_manifold_edges = Policy::Allow;
    options.non_manifold_vertices = Policy::Allow;
    options.unreferenced_vertices = Policy::Allow;
    options.orientation = Policy::Repair;
    let repaired = mesh.repair(&options)?;
    Ok((repaired.mesh, repaired.flipped_faces.len()))
}

/// How the rows are computed: `rows_per_block` rows at a time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct BlockPlan {
    rows_per_block: usize,
}

/// Blocks of at most this many bytes of distances when memory allows more: big enough that a
/// block keeps every worker busy on a mesh of up to 10⁶ vertices, small enough to leave memory
/// to the rest of the machine.
const BLOCK_BYTES: u64 = 256 << 20;

/// Memory the solver uses besides the distances, per vertex: the operators and the two (three
/// with a Dirichlet system) Cholesky factors, generously (their fill is a few tens of entries
/// per vertex on surface meshes), plus the mesh.
const OPERATOR_BYTES_PER_VERTEX: u64 = 4 << 10;

/// The solver's memory besides the distances: operators and factors, plus each worker's panel
/// buffers (two, or four with a Dirichlet system, of `n × 32` values).
fn working_bytes(n: usize, rows: usize, options: &HeatOptions) -> u64 {
    let panel = 8 * n as u64 * options.chunk_columns.min(rows).next_multiple_of(8) as u64;
    let panels_per_worker = if options.boundary == Boundary::Averaged { 4 } else { 2 };
    let workers = rayon::current_num_threads() as u64;
    OPERATOR_BYTES_PER_VERTEX * n as u64 + workers * panels_per_worker * panel
}

/// Plans the blocks of rows under `limit` bytes (none: no limit), or refuses, naming what is
/// needed, what may be used and what to do instead.
fn plan_blocks(
    n: usize,
    rows: usize,
    options: &HeatOptions,
    limit: Option<u64>,
) -> Result<BlockPlan> {
    let row_bytes = 8 * n as u64;
    let working = working_bytes(n, rows, options);
    let limit_text = |limit: u64| {
        format!("{} may be used (--max-memory, by default the memory available)", human(limit))
    };
    if options.symmetrize {
        let needed = row_bytes * rows as u64 + working;
        if let Some(limit) = limit
            && needed > limit
        {
            bail!(
                "--symmetric needs the whole {rows} × {n} matrix in memory: {} of distances \
                 plus about {} for the solver, {}, but {}; drop --symmetric to compute and \
                 write the rows in blocks, compute fewer rows with --sources i,j,k, or raise \
                 --max-memory",
                human(row_bytes * rows as u64),
                human(working),
                human(needed),
                limit_text(limit)
            );
        }
        return Ok(BlockPlan { rows_per_block: rows });
    }
    let free = match limit {
        Some(limit) if limit < working + row_bytes => bail!(
            "the {rows} × {n} distances ({} in all) need at least {} to compute one row at a \
             time (about {} for the solver and {} per row), but {}; raise --max-memory, or use \
             a smaller mesh",
            human(row_bytes * rows as u64),
            human(working + row_bytes),
            human(working),
            human(row_bytes),
            limit_text(limit)
        ),
        Some(limit) => (limit - working).min(BLOCK_BYTES),
        None => BLOCK_BYTES,
    };
    let rows_per_block = ((free / row_bytes) as usize).clamp(1, rows.max(1));
    Ok(BlockPlan { rows_per_block })
}

/// Refuses to start when the folder of `path` has less free space than the file will take
/// (where the system says; a device such as /dev/null is not checked).
fn check_free_disk(path: &Path, bytes: u64) -> Result<()> {
    let Some(free) = free_disk(path) else {
        return Ok(());
    };
    if bytes > free {
        bail!(
            "{}: the matrix takes {} but its folder has {} free; compute fewer rows with \
             --sources i,j,k, or write elsewhere",
            path.display(),
            human(bytes),
            human(free)
        );
    }
    Ok(())
}

/// Free bytes for an unprivileged user on the file system of `path`'s folder.
#[cfg(unix)]
fn free_disk(path: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    if std::fs::metadata(path).is_ok_and(|metadata| !metadata.is_file()) {
        return None;
    }
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let name = std::ffi::CString::new(folder.as_os_str().as_bytes()).ok()?;
    let mut stats = std::mem::MaybeUninit::<libc::statvfs>::uninit();
    // SAFETY: `name` is a NUL-terminated path and `stats` is writable memory of the size
    // statvfs fills; it is read only when the call succeeds.
    let stats = unsafe {
        if libc::statvfs(name.as_ptr(), stats.as_mut_ptr()) != 0 {
            return None;
        }
        stats.assume_init()
    };
    // The field types are u64 on Linux, not on every unix.
    #[allow(clippy::unnecessary_cast)]
    Some(stats.f_bavail as u64 * stats.f_frsize as u64)
}

#[cfg(not(unix))]
fn free_disk(_path: &Path) -> Option<u64> {
    None
}

/// Address space glibc's allocator reserves per thread for its arena (64 MiB on 64-bit
/// systems), which counts against `ulimit -v` before the threads exist or allocate.
const ARENA_RESERVE: u64 = 64 << 20;

/// The memory this process can still allocate, as far as the system says: the smallest of
/// MemAvailable, the cgroup's limit less its working set (usage less inactive file pages, as
/// the kernel reclaims those first), the address-space limit less what is already mapped and
/// an allocator arena per worker thread, and the data limit less the data already mapped.
/// `None` when none of them is known (another OS).
fn available_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let mapped = |key: &str| kilobytes_field(&status, key).unwrap_or(0);
    let arenas = ARENA_RESERVE * (rayon::current_num_threads() as u64 + 1);
    [
        kilobytes_field(&meminfo, "MemAvailable:"),
        cgroup_available(),
        rlimit_available(RlimitKind::AddressSpace, mapped("VmSize:") + arenas),
        rlimit_available(RlimitKind::Data, mapped("VmData:")),
    ]
    .into_iter()
    .flatten()
    .min()
}

/// The value of a `Key:  123 kB` line of a /proc file, in bytes.
fn kilobytes_field(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|line| line.starts_with(key))?;
    let kilobytes: u64 = line[key.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kilobytes * 1024)
}

/// A cgroup memory limit of at least this is no limit (cgroup v1 writes 2⁶³ rounded down).
const UNLIMITED_CGROUP: u64 = 1 << 60;

/// The cgroup's memory limit less its working set, for cgroup v2 (`memory.max`) or v1
/// (`memory.limit_in_bytes`), looked up under the process's cgroup path and at the root of the
/// mount (where a container sees its own cgroup).
fn cgroup_available() -> Option<u64> {
    let membership = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let read = |path: String| std::fs::read_to_string(path).ok();
    let number = |text: Option<String>| text.and_then(|t| t.trim().parse::<u64>().ok());
    let inactive = |stat: Option<String>, key: &str| {
        stat.and_then(|s| {
            s.lines().find_map(|line| line.strip_prefix(key)?.trim().parse::<u64>().ok())
        })
    };
    for line in membership.lines() {
        let mut fields = line.splitn(3, ':').skip(1);
        let (Some(controllers), Some(path)) = (fields.next(), fields.next()) else {
            continue;
        };
        let (mount, limit_file, usage_file, inactive_key) = match controllers {
            "" => ("/sys/fs/cgroup", "memory.max", "memory.current", "inactive_file "),
            c if c.split(',').any(|c| c == "memory") => (
                "/sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
                "total_inactive_file ",
            ),
            _ => continue,
        };
        for folder in [format!("{mount}{path}"), mount.to_string()] {
            let Some(limit) = number(read(format!("{folder}/{limit_file}"))) else {
                continue;
            };
            if limit >= UNLIMITED_CGROUP {
                break;
            }
            let usage = number(read(format!("{folder}/{usage_file}"))).unwrap_or(0);
            let reclaimable =
                inactive(read(format!("{folder}/memory.stat")), inactive_key).unwrap_or(0);
            return Some(limit.saturating_sub(usage.saturating_sub(reclaimable)));
        }
    }
    None
}

/// Which resource limit.
#[derive(Debug, Clone, Copy)]
enum RlimitKind {
    /// `ulimit -v`.
    AddressSpace,
    /// `ulimit -d`.
    Data,
}

/// The soft limit less `used` bytes, when there is a limit.
#[cfg(unix)]
fn rlimit_available(kind: RlimitKind, used: u64) -> Option<u64> {
    let resource = match kind {
        RlimitKind::AddressSpace => libc::RLIMIT_AS,
        RlimitKind::Data => libc::RLIMIT_DATA,
    };
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes one `rlimit` into the memory it is given, which is ours.
    if unsafe { libc::getrlimit(resource, &mut limit) } != 0
        || limit.rlim_cur == libc::RLIM_INFINITY
    {
        return None;
    }
    // `rlim_t` is u64 on Linux, not on every unix.
    #[allow(clippy::unnecessary_cast)]
    let soft = limit.rlim_cur as u64;
    Some(soft.saturating_sub(used))
}

#[cfg(not(unix))]
fn rlimit_available(_kind: RlimitKind, _used: u64) -> Option<u64> {
    None
}

/// The NumPy `.npy` header (format 1.0, `<f8`, C order) of a `rows × columns` matrix, padded
/// so that the data starts at a multiple of 64 bytes.
fn npy_header(rows: usize, columns: usize) -> String {
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {columns}), }}");
    // Magic (6) + version (2) + header length (2) + header, padded with spaces and ended by a
    // newline.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    header
}

/// Size of the `.npy` file of a `rows × columns` f64 matrix.
fn npy_bytes(rows: usize, columns: usize) -> u64 {
    (10 + npy_header(rows, columns).len()) as u64 + 8 * rows as u64 * columns as u64
}

/// Writes the magic, version, header length and header of a `rows × columns` f64 matrix.
fn write_npy_header(writer: &mut impl Write, rows: usize, columns: usize) -> std::io::Result<()> {
    let header = npy_header(rows, columns);
    writer.write_all(b"\x93NUMPY\x01\x00")?;
    writer.write_all(&(header.len() as u16).to_le_bytes())?;
    writer.write_all(header.as_bytes())
}

/// Writes values as little-endian f64, through a small buffer (no copy of the whole matrix).
fn write_values(writer: &mut impl Write, values: &[f64]) -> std::io::Result<()> {
    let mut bytes = [0u8; 8 * 4096];
    for chunk in values.chunks(4096) {
        for (target, value) in bytes.chunks_exact_mut(8).zip(chunk) {
            target.copy_from_slice(&value.to_le_bytes());
        }
        writer.write_all(&bytes[..8 * chunk.len()])?;
    }
    Ok(())
}

/// Writes a row-major `rows × columns` f64 matrix as NumPy `.npy` (format 1.0, `<f8`, C order),
/// all or nothing (a failed write leaves an existing file as it was).
#[cfg(test)]
fn write_npy(path: &Path, rows: usize, columns: usize, values: &[f64]) -> Result<()> {
    assert_eq!(values.len(), rows * columns, "write_npy: rows × columns values");
    limp_mesh::write_atomic(path, |file| -> Result<()> {
        write_npy_header(file, rows, columns)?;
        Ok(write_values(file, values)?)
    })
    .with_context(|| format!("writing {}", path.display()))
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
        // More values than one buffer of `write_values`, and an infinite one.
        let mut values: Vec<f64> = (0..3 * 5000).map(|i| i as f64 * 0.5 - 3.25).collect();
        values[4321] = f64::INFINITY;
        write_npy(&path, 3, 5000, &values).unwrap();
        let bytes = fs::read(&path).unwrap();
        let length = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + length) % 64, 0);
        assert_eq!(bytes[10 + length - 1], b'\n');
        assert_eq!(bytes.len() as u64, npy_bytes(3, 5000));
        assert_eq!(read_npy(&path).unwrap(), (3, 5000, values));
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn sources_parse() {
        assert_eq!(parse_sources("all").unwrap(), Sources::All);
        assert_eq!(parse_sources("3, 1,4").unwrap(), Sources::Vertices(vec![3, 1, 4]));
        assert!(parse_sources("1,x").is_err());
    }

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_size("1000"), Ok(1000));
        assert_eq!(parse_size("4K"), Ok(4096));
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_size("2 gb"), Ok(2 << 30));
        assert!(parse_size("12Q").unwrap_err().contains("unknown unit"));
        assert!(parse_size("lots").is_err());
        assert!(parse_size("").is_err());
    }

    #[test]
    fn blocks_fit_the_limit_and_symmetric_needs_the_whole_matrix() {
        let options = HeatOptions::default();
        let (n, rows) = (27_894, 27_894);
        let working = working_bytes(n, rows, &options);
        // No limit: blocks of at most BLOCK_BYTES.
        let plan = plan_blocks(n, rows, &options, None).unwrap();
        assert_eq!(plan.rows_per_block as u64, BLOCK_BYTES / (8 * n as u64));
        // A limit of the solver and ten rows: ten rows per block.
        let limit = working + 10 * 8 * n as u64;
        assert_eq!(plan_blocks(n, rows, &options, Some(limit)).unwrap().rows_per_block, 10);
        let error = plan_blocks(n, rows, &options, Some(working)).unwrap_err().to_string();
        assert!(error.contains("--max-memory"), "{error}");
        let symmetric = HeatOptions { symmetrize: true, ..Default::default() };
        let error = plan_blocks(n, rows, &symmetric, Some(4 << 30)).unwrap_err().to_string();
        assert!(error.contains("6.225 GB of distances") && error.contains("--sources"), "{error}");
        // A small mesh takes one block.
        assert_eq!(plan_blocks(1001, 1001, &options, None).unwrap().rows_per_block, 1001);
    }

    #[test]
    fn available_memory_is_known_on_linux() {
        if cfg!(target_os = "linux") {
            let available = available_memory().expect("MemAvailable is read");
            assert!(available > 0);
        }
    }
}
