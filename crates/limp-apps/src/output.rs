//! Writing what the applications make: meshes (OBJ, PLY, OFF; PLY with per-vertex colours) and
//! PNG previews of rows of shapes rendered in one shared frame.

use std::path::Path;

use limp_data::align::{Reflections, RigidMotion, align};
use limp_mesh::TriMesh;
use limp_render::{Frame, Image, RenderOptions, View, grid, render_mesh};

use crate::error::AppError;

/// Writes a shape with `faces` to `path` (format by extension), all or nothing (a failed write
/// leaves an existing file as it was). Colours, when given, are written as PLY vertex colours;
/// they need a `.ply` path.
pub fn write_shape(
    path: &Path,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    colors: Option<&[[u8; 3]]>,
) -> Result<(), AppError> {
    let mesh = TriMesh::new(positions.to_vec(), faces.to_vec());
    match colors {
        Some(colors) => {
            if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply")) {
                return Err(AppError::Invalid {
                    what: "output",
                    reason: format!("{}: vertex colours need a .ply file", path.display()),
                });
            }
            limp_mesh::write_ply_with_colors(path, &mesh, colors)?;
        }
        None => limp_mesh::write_mesh(path, &mesh)?,
    }
    Ok(())
}

/// One shape of a preview.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Its positions.
    pub positions: &'a [[f64; 3]],
    /// Per-vertex colours (the light grey base colour without).
    pub colors: Option<Vec<[u8; 3]>>,
    /// Its caption (ASCII).
    pub caption: String,
}

/// How previews are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewOptions {
    /// Side of each panel in pixels.
    pub size: u32,
    /// Panels per row.
    pub columns: usize,
    /// The data's up axis (0, 1, 2 = x, y, z), drawn up on screen.
    pub up_axis: usize,
}

impl Default for PreviewOptions {
    fn default() -> Self {
        Self { size: 200, columns: 6, up_axis: 1 }
    }
}

/// Renders the panels in one frame (fitted to all of them, so a sequence lines up), captions
/// each, and lays them out in rows of `options.columns`, under a title.
pub fn preview(
    panels: &[Panel<'_>],
    faces: &[[u32; 3]],
    title: &str,
    options: &PreviewOptions,
) -> Result<Image, AppError> {
    let meshes: Vec<(&Panel<'_>, &[[u32; 3]])> = panels.iter().map(|p| (p, faces)).collect();
    preview_meshes(&meshes, title, options)
}

/// [`preview`] of panels with faces of their own (e.g. a completion and the partial scan it
/// covers), still in one shared frame.
pub fn preview_meshes(
    panels: &[(&Panel<'_>, &[[u32; 3]])],
    title: &str,
    options: &PreviewOptions,
) -> Result<Image, AppError> {
    let shapes: Vec<&[[f64; 3]]> = panels.iter().map(|(p, _)| p.positions).collect();
    let view = View { up_axis: options.up_axis, ..View::default() };
    let render = RenderOptions {
        width: options.size,
        height: options.size,
        view,
        frame: Some(Frame::fit(&shapes)),
        ..RenderOptions::default()
    };
    let mut images = Vec::with_capacity(panels.len());
    for (panel, faces) in panels {
        let image = render_mesh(panel.positions, faces, panel.colors.as_deref(), &render)?;
        images.push(image.with_caption(&panel.caption));
    }
    let sheet = grid(&images, options.columns.max(1), 4, render.background);
    Ok(sheet.with_caption(title))
}

/// Saves a preview as PNG, all or nothing (see [`Image::save_png`]).
pub fn save_png(image: &Image, path: &Path) -> Result<(), AppError> {
    Ok(image.save_png(path)?)
}

/// The proper rigid motion that best moves `shape` onto `reference` (vertex i ↔ i), for viewing
/// a decoding in the frame of the data: LIMP's losses compare distance matrices, so a decoder's
/// output frame is arbitrary.
pub fn viewing_motion(shape: &[[f64; 3]], reference: &[[f64; 3]]) -> RigidMotion {
    align(shape, reference, Reflections::Forbid)
}

/// `shape` moved by [`viewing_motion`] onto `reference`.
pub fn aligned_for_viewing(shape: &[[f64; 3]], reference: &[[f64; 3]]) -> Vec<[f64; 3]> {
    viewing_motion(shape, reference).apply_all(shape)
}
