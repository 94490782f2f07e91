//! The figures of an evaluation: interpolation sequences coloured by per-vertex metric
//! distortion (white → red, as in the paper's Fig. 3), a style × pose grid of decoded swaps
//! (Fig. 1), and the loss curves of the run; PNGs plus PLY files with per-vertex colours for
//! MeshLab or Blender.

use crate::EvalError;
use crate::metrics::{EvalData, interpolated_target, vertex_distortion};
use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources};
use limp_data::align::{Reflections, align};
use limp_model::ShapeCodec;
use limp_render::{Frame, Image, LinePlot, RenderOptions, Series, View};
use limp_train::StepLog;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Options of the figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureOptions {
    /// Decodings per interpolation sequence (α from 0 to 1, endpoints included).
    pub steps: usize,
    /// Distortion drawn fully red (relative: 0.1 = 10 % of the mean target distance).
    pub distortion_max: f64,
    /// Side of one rendered cell, pixels.
    pub cell: u32,
    /// The camera.
    pub view: View,
    /// Most styles and poses in the grid.
    pub grid_max: usize,
    /// The heat method for decodings (`None`, the default: the targets', `EvalData::heat`).
    pub heat: Option<HeatOptions>,
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            steps: 7,
            distortion_max: 0.1,
            cell: 160,
            view: View::default(),
            grid_max: 5,
            heat: None,
        }
    }
}

const WHITE: [u8; 3] = [255, 255, 255];
const GREY: [u8; 3] = [190, 190, 190];

fn render_error(e: limp_render::RenderError) -> EvalError {
    EvalError::Data { message: format!("rendering: {e}") }
}

fn mesh_error(e: limp_mesh::MeshError) -> EvalError {
    EvalError::Data { message: e.to_string() }
}

fn create_dir(dir: &Path) -> Result<(), EvalError> {
    std::fs::create_dir_all(dir).map_err(|source| EvalError::Io { path: dir.into(), source })
}

/// One decoding of an interpolation sequence, aligned for viewing.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceFrame {
    /// α.
    pub alpha: f64,
    /// The decoding, rigidly aligned to the blend of the (aligned) endpoints.
    pub positions: Vec<[f64; 3]>,
    /// Per-vertex distortion against the interpolated target (empty when the decoding's
    /// geodesics failed).
    pub distortion: Vec<f64>,
}

/// Decodes `steps` points of the latent segment between shapes `i` and `j` with their
/// per-vertex distortion; each frame is aligned to `(1 − α) X_i + α X_j'` where `X_j'` is
/// `X_j` aligned to `X_i`, so the sequence reads left to right without jumps.
pub fn interpolation_sequence(
    model: &mut dyn ShapeCodec,
    data: &EvalData,
    (i, j): (usize, usize),
    steps: usize,
    heat: &HeatOptions,
) -> Result<Vec<SequenceFrame>, EvalError> {
    let n = data.num_vertices();
    let (a, b) = (&data.shapes[i], &data.shapes[j]);
    let codes = model.encode_shapes(&[&a.positions, &b.positions])?;
    let split = model.latent_split();
    let alphas: Vec<f64> = (0..steps).map(|k| k as f64 / (steps.max(2) - 1) as f64).collect();
    let interpolated: Vec<Vec<f32>> =
        alphas.iter().map(|&alpha| split.lerp(&codes[0], &codes[1], alpha)).collect();
    let decodings = model.decode_codes(&interpolated)?;
    let b_aligned = align(&b.positions, &a.positions, Reflections::Allow).apply_all(&b.positions);
    let mut solver = HeatGeodesicSolver::new(n, &data.faces, heat.clone())
        .map_err(|e| EvalError::Data { message: format!("the shared faces: {e}") })?;
    let mut frames = Vec::with_capacity(steps);
    for (&alpha, decoding) in alphas.iter().zip(decodings) {
        let blend: Vec<[f64; 3]> = a
            .positions
            .iter()
            .zip(&b_aligned)
            .map(|(p, q)| [0, 1, 2].map(|c| (1.0 - alpha) * p[c] + alpha * q[c]))
            .collect();
        let positions = align(&decoding, &blend, Reflections::Allow).apply_all(&decoding);
        let distortion = match solver.distances(&decoding, &Sources::All) {
            Ok(d) => vertex_distortion(
                &d.values,
                &interpolated_target(&a.geodesic, &b.geodesic, alpha),
                n,
            ),
            Err(_) => Vec::new(),
        };
        frames.push(SequenceFrame { alpha, positions, distortion });
    }
    Ok(frames)
}

fn render(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    colors: Option<&[[u8; 3]]>,
    frame: Frame,
    options: &FigureOptions,
) -> Result<Image, EvalError> {
    let render_options = RenderOptions {
        width: options.cell,
        height: options.cell,
        view: options.view,
        frame: Some(frame),
        ..RenderOptions::default()
    };
    limp_render::render_mesh(positions, faces, colors, &render_options).map_err(render_error)
}

/// Writes an interpolation sequence as one PNG strip (inputs in grey at both ends, decodings
/// coloured by distortion) and one coloured PLY per decoding, under `out`. Returns the PNG.
pub fn write_interpolation_figure(
    model: &mut dyn ShapeCodec,
    data: &EvalData,
    pair: (usize, usize),
    out: &Path,
    options: &FigureOptions,
) -> Result<PathBuf, EvalError> {
    let (i, j) = pair;
    let frames = interpolation_sequence(
        model,
        data,
        pair,
        options.steps,
        options.heat.as_ref().unwrap_or(&data.heat),
    )?;
    let name = format!("interpolation-{}-{}", data.shapes[i].name, data.shapes[j].name);
    let ply_dir = out.join(&name);
    create_dir(&ply_dir)?;
    let first = &data.shapes[i].positions;
    let last = align(&data.shapes[j].positions, first, Reflections::Allow)
        .apply_all(&data.shapes[j].positions);
    let mut all: Vec<&[[f64; 3]]> = frames.iter().map(|f| f.positions.as_slice()).collect();
    all.push(first);
    all.push(&last);
    let frame = Frame::fit_view(&all, &options.view, options.cell, options.cell);
    let mut cells =
        vec![render(first, &data.faces, None, frame, options)?.with_caption(&data.shapes[i].name)];
    for (k, f) in frames.iter().enumerate() {
        let colors = (!f.distortion.is_empty())
            .then(|| limp_render::distortion_colors(&f.distortion, options.distortion_max));
        let mean = f.distortion.iter().sum::<f64>() / f.distortion.len().max(1) as f64;
        let caption = format!("a={:.2} err {:.1}%", f.alpha, 100.0 * mean);
        cells.push(
            render(&f.positions, &data.faces, colors.as_deref(), frame, options)?
                .with_caption(&caption),
        );
        let mesh = limp_mesh::TriMesh::new(f.positions.clone(), data.faces.clone());
        let path = ply_dir.join(format!("frame-{k:02}.ply"));
        match &colors {
            Some(c) => limp_mesh::write_ply_with_colors(&path, &mesh, c),
            None => limp_mesh::write_mesh(&path, &mesh),
        }
        .map_err(mesh_error)?;
    }
    cells
        .push(render(&last, &data.faces, None, frame, options)?.with_caption(&data.shapes[j].name));
    let strip = limp_render::grid(&cells, cells.len(), 4, WHITE).with_caption(&format!(
        "latent interpolation {} -> {}; white = 0, red >= {:.0}% geodesic distortion",
        data.shapes[i].name,
        data.shapes[j].name,
        100.0 * options.distortion_max
    ));
    let path = out.join(format!("{name}.png"));
    strip.save_png(&path).map_err(render_error)?;
    Ok(path)
}

/// The first label of each kind in data order, at most `max`.
fn labels(data: &EvalData, max: usize, of: impl Fn(usize) -> String) -> Vec<(String, usize)> {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for k in 0..data.shapes.len() {
        let label = of(k);
        if !seen.iter().any(|(l, _)| *l == label) && seen.len() < max {
            seen.push((label, k));
        }
    }
    seen
}

/// Writes the style × pose grid: row s, column p shows `dec(z_int(style s) | z_ext(pose p))`,
/// the codes taken from the first shape of each style and of each pose. Returns the PNG.
pub fn write_style_pose_grid(
    model: &mut dyn ShapeCodec,
    data: &EvalData,
    out: &Path,
    options: &FigureOptions,
) -> Result<PathBuf, EvalError> {
    let styles = labels(data, options.grid_max, |k| data.shapes[k].style.clone());
    let poses = labels(data, options.grid_max, |k| data.shapes[k].pose.clone());
    let inputs: Vec<&[[f64; 3]]> = data.shapes.iter().map(|s| s.positions.as_slice()).collect();
    let codes = model.encode_shapes(&inputs)?;
    let split = model.latent_split();
    let swapped: Vec<Vec<f32>> = styles
        .iter()
        .flat_map(|&(_, s)| poses.iter().map(move |&(_, p)| (s, p)))
        .map(|(s, p)| split.swap(&codes[s], &codes[p]))
        .collect();
    let decodings = model.decode_codes(&swapped)?;
    // Each decoding aligned to its style's shape, so rows share an orientation.
    let aligned: Vec<Vec<[f64; 3]>> = decodings
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let reference = &data.shapes[styles[k / poses.len()].1].positions;
            align(d, reference, Reflections::Allow).apply_all(d)
        })
        .collect();
    let all: Vec<&[[f64; 3]]> = aligned.iter().map(Vec::as_slice).collect();
    let frame = Frame::fit_view(&all, &options.view, options.cell, options.cell);
    let mut cells = Vec::with_capacity(aligned.len());
    for (k, d) in aligned.iter().enumerate() {
        let (style, pose) = (&styles[k / poses.len()].0, &poses[k % poses.len()].0);
        cells.push(
            render(d, &data.faces, None, frame, options)?
                .with_caption(&format!("style {style} pose {pose}")),
        );
    }
    let image = limp_render::grid(&cells, poses.len(), 4, WHITE)
        .with_caption("decoded (z_int of a shape of each style | z_ext of a shape of each pose)");
    let path = out.join("style-pose-grid.png");
    image.save_png(&path).map_err(render_error)?;
    Ok(path)
}

/// Writes the loss curves of a run: every term's unweighted value per step (a moving average
/// over `window` steps), log scale. Returns the PNG.
pub fn write_loss_curves(
    logs: &[StepLog],
    out: &Path,
    window: usize,
) -> Result<PathBuf, EvalError> {
    let mut curves: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for log in logs {
        for term in &log.terms {
            if term.evaluated > 0 && term.value.is_finite() {
                curves.entry(term.name.clone()).or_default().push((log.step as f64, term.value));
            }
        }
        if log.kl.is_finite() {
            curves.entry("kl".into()).or_default().push((log.step as f64, log.kl));
        }
    }
    let series: Vec<Series> = curves
        .into_iter()
        .enumerate()
        .map(|(k, (name, points))| Series {
            name,
            points: moving_average(&points, window.max(1)),
            color: limp_render::palette(k),
        })
        .collect();
    let plot = LinePlot {
        title: format!("loss terms (unweighted, moving average over {window} steps)"),
        x_label: "step".into(),
        y_label: "value".into(),
        log_y: true,
        series,
    };
    let path = out.join("loss-curves.png");
    plot.render(720, 420).map_err(render_error)?.save_png(&path).map_err(render_error)?;
    Ok(path)
}

/// Trailing moving average of the y values (the first points average what exists so far).
pub fn moving_average(points: &[(f64, f64)], window: usize) -> Vec<(f64, f64)> {
    let mut sum = 0.0;
    let mut out = Vec::with_capacity(points.len());
    for (k, &(x, y)) in points.iter().enumerate() {
        sum += y;
        if k >= window {
            sum -= points[k - window].1;
        }
        out.push((x, sum / (k + 1).min(window) as f64));
    }
    out
}

/// Writes the grey input shapes next to each other, for reference (the data as it is).
pub fn write_inputs(
    data: &EvalData,
    out: &Path,
    options: &FigureOptions,
) -> Result<PathBuf, EvalError> {
    let all: Vec<&[[f64; 3]]> = data.shapes.iter().map(|s| s.positions.as_slice()).collect();
    let frame = Frame::fit_view(&all, &options.view, options.cell, options.cell);
    let mut cells = Vec::new();
    for shape in &data.shapes {
        let color = if shape.test { [160, 180, 220] } else { GREY };
        let render_options = RenderOptions {
            width: options.cell,
            height: options.cell,
            view: options.view,
            frame: Some(frame),
            base_color: color,
            ..RenderOptions::default()
        };
        cells.push(
            limp_render::render_mesh(&shape.positions, &data.faces, None, &render_options)
                .map_err(render_error)?
                .with_caption(&shape.name),
        );
    }
    let columns = labels(data, usize::MAX, |k| data.shapes[k].pose.clone()).len().max(1);
    let image =
        limp_render::grid(&cells, columns, 4, WHITE).with_caption("the data (test shapes in blue)");
    let path = out.join("data.png");
    image.save_png(&path).map_err(render_error)?;
    Ok(path)
}
