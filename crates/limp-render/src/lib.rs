//! Figures for limp-rs without a GPU, system fonts or font files: a small z-buffered software
//! rasterizer for triangle meshes, per-vertex metric-distortion colours (white → red, as in
//! LIMP's Fig. 3), grids of images with captions, line plots of loss curves, and PNG output.
//!
//! Principal items:
//! - [`Image`]: an RGB8 image with [`Image::encode_png`] / [`Image::save_png`],
//!   [`Image::draw_text`] (an embedded 5 × 7 ASCII bitmap font) and [`Image::with_caption`];
//! - [`render_mesh`] with [`RenderOptions`], [`View`] and [`Frame`]: an orthographic camera
//!   (yaw about the up axis, then pitch), two-sided Lambert + ambient shading (see
//!   [`Lighting`] and [`render_mesh_lit`]), Gouraud interpolation of per-vertex colours, a
//!   z-buffer with exact fixed-point edge functions, and supersampling for anti-aliasing;
//!   [`Frame::fit`] and [`Frame::fit_view`] frame several shapes alike so that a sequence
//!   lines up;
//! - [`distortion_colors`]: per-vertex values to white → red colours;
//! - [`grid`]: a style × pose grid, or an interpolation sequence, of rendered shapes;
//! - [`LinePlot`] of [`Series`]: axes, ticks with numbers, labels, a title and a legend;
//!   [`palette`] gives distinct series colours.
//!
//! Inputs are plain slices (`&[[f64; 3]]` positions, `&[[u32; 3]]` faces); the crate depends
//! on no other crate of the workspace. Output is deterministic: the same input gives the same
//! pixels and the same PNG bytes.
//!
//! # Example
//! ```
//! use limp_render::{distortion_colors, render_mesh, RenderOptions};
//!
//! // A regular octahedron, coloured by a made-up distortion per vertex.
//! let positions = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
//!                  [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
//! let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let colors = distortion_colors(&[0.0, 0.1, 0.2, 0.3, 0.4, 0.5], 0.5);
//! let options = RenderOptions { width: 64, height: 64, ..RenderOptions::default() };
//! let image = render_mesh(&positions, &faces, Some(&colors), &options)?;
//! let captioned = image.with_caption("octahedron");
//! let png = captioned.encode_png()?;
//! assert_eq!(&png[1..4], b"PNG");
//! assert_ne!(image.pixel(32, 32), options.background); // the shape covers the centre
//! # Ok::<(), limp_render::RenderError>(())
//! ```
//!
//! # Why our own rasterizer and plots
//! A search of crates.io found no maintained, dependency-light CPU triangle rasterizer with a
//! z-buffer and per-vertex colours, and a figure renderer of this kind is a few hundred lines.
//! `plotters` draws axis text only through its `ttf` feature (font-kit, which needs system
//! fonts through fontconfig) or its `ab_glyph` feature (which needs a font file we would have
//! to ship); neither works on a bare machine without adding a large dependency or committing
//! a font. So the plots here are drawn on [`Image`] with a 5 × 7 bitmap font defined in the
//! source as a const table (printable ASCII only).
//!
//! # Current state / limitations
//! - Orthographic camera only; no perspective, no shadows, no specular light. Shading is
//!   per vertex (Gouraud), so a light falling off within one large triangle is not resolved.
//! - No clipping planes: the frame decides what is in the picture, and geometry outside it is
//!   cut at the image border.
//! - Single-threaded; a 256 × 256 render of 2 562 vertices with 2 × 2 supersampling takes
//!   about 4 ms of CPU time on the (shared, heavily loaded) development machine, and its PNG
//!   encoding (default `png` compression, chosen for small files in `docs/`) about 7.5 ms;
//!   see `benches/render.rs`. The 512 × 512 sample buffers are allocated afresh for each
//!   render.
//! - [`Frame::fit`] frames the bounding sphere, the same for every view, so flat shapes get
//!   wide margins; [`Frame::fit_view`] (the default when no frame is given) is tight for one
//!   view.
//! - The font covers printable ASCII; other characters are drawn as `?`. Text is not
//!   anti-aliased and comes in integer scales (7, 14, … pixels tall).
//! - Line plots have a linear x axis, a linear or log-10 y axis, no error bands, and the
//!   legend always sits in the top-right corner of the plot area, where it may hide a curve.

#![deny(missing_docs)]

mod color;
mod error;
mod file;
mod font;
mod image;
mod plot;
mod raster;

pub use color::{NAN_COLOR, distortion_colors, palette};
pub use error::RenderError;
pub use font::{ADVANCE, GLYPH_HEIGHT, GLYPH_WIDTH, LINE_HEIGHT, text_size};
pub use image::{Image, grid};
pub use plot::{LinePlot, PlotLayout, Series};
pub use raster::{
    FRAME_FILL, Frame, Lighting, MAX_SUPERSAMPLE, RenderOptions, View, render_mesh, render_mesh_lit,
};
