//! Figures without a plotting stack: an RGB canvas, a built-in 5×7 bitmap font, colour
//! maps (viridis, a blue–white–red diverging map) with colour bars, axes with ticks, bar
//! charts with ranges and points, an orthographic z-buffered view of a triangle mesh,
//! orthogonal mid-slice panels with label contours, and PNG output through
//! `vt-atomic-file`.
//!
//! Everything is deterministic (no clocks, no threads, no randomness): the same inputs
//! give the same pixels. Coordinates are pixels with (0, 0) at the top-left corner, x to
//! the right, y down.

pub mod barchart;
pub mod canvas;
pub mod colorbar;
pub mod colormap;
pub mod font;
pub mod mesh_view;
pub mod png_file;
pub mod slices;
pub mod ticks;

pub use barchart::{render_bar_chart, Bar, BarChart, Series};
pub use canvas::{stack_horizontally, stack_vertically, upscale, RgbImage, BLACK, WHITE};
pub use colorbar::{draw_colour_bar, ColourBar};
pub use colormap::{Colormap, ColourScale};
pub use font::{draw_text, text_width, GLYPH_HEIGHT, GLYPH_WIDTH};
pub use mesh_view::{render_mesh, MeshView, View};
pub use png_file::{encode_png, write_png};
pub use slices::{auto_window, preview_image, render_preview, shade, window_grey, with_legend};
pub use ticks::{format_tick, nice_ticks};

use std::path::PathBuf;

/// Errors of figure making; each names the parameter or file at fault.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("parameter {name} = {value}: expected {expected}")]
    Parameter { name: &'static str, value: String, expected: &'static str },
    #[error("{0}")]
    Grid(String),
    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },
}
