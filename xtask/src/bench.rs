//! `cargo xtask bench`: runs every criterion bench of the workspace in release mode and prints
//! one table of medians (the table `docs/PERFORMANCE.md` quotes), with the machine it ran on.

use anyhow::{Context, Result, bail};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Options of `cargo xtask bench`.
#[derive(Debug, Default)]
pub struct BenchArgs {
    /// Short warm-up and measurement (about 1 s + 3 s per benchmark instead of criterion's 3 + 5).
    pub quick: bool,
    /// Only benchmarks whose id contains this string (passed to criterion as its filter).
    pub filter: Option<String>,
    /// Only the bench targets of this package.
    pub package: Option<String>,
}

impl BenchArgs {
    /// Parses the arguments that follow `bench`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut out = Self::default();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            match a.as_str() {
                "--quick" => out.quick = true,
                "--filter" => {
                    out.filter = Some(it.next().context("--filter needs a value")?.clone())
                }
                "-p" | "--package" => {
                    out.package = Some(it.next().context("--package needs a value")?.clone())
                }
                other => {
                    bail!("unknown bench option `{other}` (known: --quick, --filter S, -p PKG)")
                }
            }
        }
        Ok(out)
    }
}

/// One bench target of the workspace.
#[derive(Debug)]
struct BenchTarget {
    package: String,
    name: String,
}

/// One row of the results table.
#[derive(Debug)]
pub struct Row {
    /// Criterion's full id, e.g. `heat_geodesics/all_pairs_forward/2562`.
    pub id: String,
    /// Median time per iteration, seconds.
    pub median: f64,
    /// Fastest sample, seconds per iteration.
    pub min: f64,
    /// Slowest sample, seconds per iteration.
    pub max: f64,
}

/// Runs the benches and prints the table.
pub fn run(root: &Path, args: &BenchArgs) -> Result<()> {
    let targets = bench_targets(root)?;
    let selected: Vec<&BenchTarget> =
        targets.iter().filter(|t| args.package.as_ref().is_none_or(|p| &t.package == p)).collect();
    if selected.is_empty() {
        bail!("no bench targets found (package filter: {:?})", args.package);
    }
    let started = std::time::SystemTime::now();
    for t in &selected {
        eprintln!("xtask bench: {} / {}", t.package, t.name);
        let mut cmd = Command::new(cargo());
        cmd.current_dir(root).args(["bench", "--package", &t.package, "--bench", &t.name, "--"]);
        if args.quick {
            cmd.args(["--warm-up-time", "1", "--measurement-time", "3"]);
        }
        if let Some(f) = &args.filter {
            cmd.arg(f);
        }
        let status = cmd.status().context("running cargo bench")?;
        if !status.success() {
            bail!("cargo bench failed for {} / {}", t.package, t.name);
        }
    }
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let rows = collect(&target_dir.join("criterion"), Some(started))?;
    print!("{}", render(&rows, &machine_description()));
    Ok(())
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn bench_targets(root: &Path) -> Result<Vec<BenchTarget>> {
    let out = Command::new(cargo())
        .current_dir(root)
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .output()
        .context("running cargo metadata")?;
    if !out.status.success() {
        bail!("cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    let meta: Value = serde_json::from_slice(&out.stdout)?;
    let mut targets = Vec::new();
    for pkg in meta["packages"].as_array().context("metadata without packages")? {
        let package = pkg["name"].as_str().unwrap_or_default().to_string();
        for t in pkg["targets"].as_array().into_iter().flatten() {
            let is_bench = t["kind"].as_array().is_some_and(|k| k.iter().any(|k| k == "bench"));
            if is_bench {
                targets.push(BenchTarget {
                    package: package.clone(),
                    name: t["name"].as_str().unwrap_or_default().to_string(),
                });
            }
        }
    }
    targets.sort_by(|a, b| (&a.package, &a.name).cmp(&(&b.package, &b.name)));
    Ok(targets)
}

/// Reads criterion's results under `dir` (those written after `since`, when given).
pub fn collect(dir: &Path, since: Option<std::time::SystemTime>) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for bench_json in find_files(dir, "benchmark.json")? {
        let new_dir = bench_json.parent().unwrap();
        if new_dir.file_name().is_none_or(|n| n != "new") {
            continue;
        }
        if let Some(since) = since {
            let modified = fs::metadata(&bench_json)?.modified()?;
            if modified < since {
                continue;
            }
        }
        let bench: Value = serde_json::from_str(&fs::read_to_string(&bench_json)?)?;
        let estimates: Value =
            serde_json::from_str(&fs::read_to_string(new_dir.join("estimates.json"))?)?;
        let sample: Value =
            serde_json::from_str(&fs::read_to_string(new_dir.join("sample.json"))?)?;
        let median_ns = estimates["median"]["point_estimate"].as_f64().context("no median")?;
        let per_iter: Vec<f64> = sample["iters"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(sample["times"].as_array().into_iter().flatten())
            .filter_map(|(i, t)| Some(t.as_f64()? / i.as_f64()?))
            .collect();
        let min = per_iter.iter().copied().fold(f64::INFINITY, f64::min);
        let max = per_iter.iter().copied().fold(0.0, f64::max);
        rows.push(Row {
            id: bench["full_id"].as_str().unwrap_or_default().to_string(),
            median: median_ns * 1e-9,
            min: min * 1e-9,
            max: max * 1e-9,
        });
    }
    rows.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(rows)
}

fn find_files(dir: &Path, name: &str) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    if !dir.is_dir() {
        return Ok(out);
    }
    for entry in fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            out.extend(find_files(&path, name)?);
        } else if path.file_name().is_some_and(|n| n == name) {
            out.push(path);
        }
    }
    Ok(out)
}

/// Formats seconds with a unit that keeps three significant digits.
pub fn format_seconds(s: f64) -> String {
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else if s >= 1e-6 {
        format!("{:.3} µs", s * 1e6)
    } else {
        format!("{:.1} ns", s * 1e9)
    }
}

/// The results as a Markdown table, headed by the machine.
pub fn render(rows: &[Row], machine: &str) -> String {
    let mut out = format!("machine: {machine}\n\n");
    out.push_str("| operation | n | median | min – max |\n|---|---|---|---|\n");
    for r in rows {
        // Criterion ids are `group/function/parameter`; the parameter is the size when numeric.
        let (op, n) = match r.id.rsplit_once('/') {
            Some((op, n)) if n.chars().all(|c| c.is_ascii_digit()) => (op, n),
            _ => (r.id.as_str(), "–"),
        };
        out.push_str(&format!(
            "| {op} | {n} | {} | {} – {} |\n",
            format_seconds(r.median),
            format_seconds(r.min),
            format_seconds(r.max)
        ));
    }
    out
}

/// CPU model, core count and memory of this machine, from /proc.
pub fn machine_description() -> String {
    let cpuinfo = fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpuinfo
        .lines()
        .find_map(|l| {
            l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, m)| m.trim())
        })
        .unwrap_or("unknown CPU")
        .to_string();
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let meminfo = fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let mem_gib = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|r| r.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map(|kb| kb / (1024.0 * 1024.0));
    match mem_gib {
        Some(g) => format!("{model}, {cores} cores, {g:.0} GiB"),
        None => format!("{model}, {cores} cores"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_result(dir: &Path, id: &str, median_ns: f64, iters: &[f64], times: &[f64]) {
        let new = dir.join(id.replace('/', "_")).join("new");
        fs::create_dir_all(&new).unwrap();
        fs::write(new.join("benchmark.json"), format!("{{\"full_id\":\"{id}\"}}")).unwrap();
        fs::write(
            new.join("estimates.json"),
            format!("{{\"median\":{{\"point_estimate\":{median_ns}}}}}"),
        )
        .unwrap();
        let sample = serde_json::json!({ "iters": iters, "times": times });
        fs::write(new.join("sample.json"), sample.to_string()).unwrap();
    }

    #[test]
    fn collects_medians_and_per_iteration_extremes() {
        let dir = std::env::temp_dir().join(format!("limp-bench-{}", std::process::id()));
        write_result(&dir, "geodesics/forward/2562", 1.5e8, &[1.0, 2.0, 4.0], &[2e8, 2e8, 12e8]);
        write_result(&dir, "io/read_ply", 2.0e6, &[10.0, 20.0], &[3e7, 4e7]);
        let rows = collect(&dir, None).unwrap();
        fs::remove_dir_all(&dir).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].id, "geodesics/forward/2562");
        assert!((rows[0].median - 0.15).abs() < 1e-12);
        assert!((rows[0].min - 0.1).abs() < 1e-12, "min per iteration is 2e8/2 ns");
        assert!((rows[0].max - 0.3).abs() < 1e-12, "max per iteration is 12e8/4 ns");
        let table = render(&rows, "test machine");
        assert!(
            table.contains("| geodesics/forward | 2562 | 150.000 ms | 100.000 ms – 300.000 ms |"),
            "{table}"
        );
        assert!(table.contains("| io/read_ply | – | 2.000 ms |"), "{table}");
    }

    #[test]
    fn formats_units() {
        assert_eq!(format_seconds(2.5), "2.500 s");
        assert_eq!(format_seconds(0.0125), "12.500 ms");
        assert_eq!(format_seconds(3.2e-6), "3.200 µs");
        assert_eq!(format_seconds(4.0e-8), "40.0 ns");
    }
}
