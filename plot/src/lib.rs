//! Figures for gaitlab studies.
//!
//! * [`figure`]: a grid of x–y panels (ground-reaction-force curves, one bifurcation panel per
//!   gait characteristic, phase portraits, ...), each with its own series, axes and legend.
//! * [`heatmap`]: a categorical image on a regular grid (parameter domains, basins of
//!   attraction).
//! * [`animation`]: a stick-figure animation (animated SVG using SMIL, or animated GIF).
//!
//! The output format is chosen by the path's extension: `.svg` or `.png` (and `.gif` for
//! [`animation`]); anything else is [`PlotError::UnsupportedFormat`].
//!
//! All text is laid out and (for PNG/GIF) rasterised with the DejaVu Sans font embedded in
//! this crate (`assets/DejaVuSans.ttf`, licence in `assets/DejaVu-LICENSE.txt`), registered
//! with plotters' `ab_glyph` support, so no system fonts are needed. SVG text is written as
//! `<text>` elements in the `DejaVu Sans` family (a viewer without that font falls back to
//! `sans-serif`); set [`Options::svg_embed_font`] to embed the font itself in the SVG
//! (about 1 MB) so that every viewer renders it with DejaVu Sans.
//!
//! Output is deterministic: the same input gives byte-identical files.
//!
//! Colours follow the thesis convention: [`Color::Blue`] is leg A, [`Color::Red`] is leg B.

mod animation;
mod canvas;
mod figure;
mod font;
mod geom;
mod heatmap;
mod render;
mod svg;

use std::path::{Path, PathBuf};

pub use font::FONT_FAMILY;

/// Width in pixels of one panel of a [`figure`] (with default [`Options`]).
pub const PANEL_WIDTH: u32 = 480;
/// Height in pixels of one panel of a [`figure`] (with default [`Options`]).
pub const PANEL_HEIGHT: u32 = 360;
/// Height in pixels of the band holding a [`figure`]'s title (none if the title is empty).
pub const TITLE_HEIGHT: u32 = 40;
/// Size in pixels of a [`heatmap`] (image plus legend strip).
pub const HEATMAP_SIZE: (u32, u32) = (720, 540);

/// A colour. `Blue` is leg A and `Red` is leg B (thesis convention).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Color {
    Blue,
    Red,
    Black,
    Gray,
    Green,
    Orange,
    Purple,
    Rgb(u8, u8, u8),
}

impl Color {
    /// The colour's red, green and blue components.
    pub fn rgb(self) -> (u8, u8, u8) {
        match self {
            Color::Blue => (0x1f, 0x77, 0xb4),
            Color::Red => (0xd6, 0x27, 0x28),
            Color::Black => (0x00, 0x00, 0x00),
            Color::Gray => (0x7f, 0x7f, 0x7f),
            Color::Green => (0x2c, 0xa0, 0x2c),
            Color::Orange => (0xff, 0x7f, 0x0e),
            Color::Purple => (0x94, 0x67, 0xbd),
            Color::Rgb(r, g, b) => (r, g, b),
        }
    }

    /// The colour as written in SVG files: `#rrggbb`, lower-case hex.
    pub fn hex(self) -> String {
        svg::hex(self.rgb())
    }

    pub(crate) fn plotters(self) -> plotters::style::RGBColor {
        let (r, g, b) = self.rgb();
        plotters::style::RGBColor(r, g, b)
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Style {
    /// A solid line through the points.
    #[default]
    Solid,
    /// A dotted line (SVG: `stroke-dasharray`).
    Dotted,
    /// A dashed line (SVG: `stroke-dasharray`).
    Dashed,
    /// Small filled circles, one per point (scatter).
    Points,
}

/// One data series of a [`Panel`]. Points with a NaN or infinite coordinate are skipped; a
/// line is broken there rather than joined across the gap.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label; series with an empty label get no legend entry.
    pub label: String,
    pub color: Color,
    pub style: Style,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(
        label: impl Into<String>,
        color: Color,
        style: Style,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Series {
            label: label.into(),
            color,
            style,
            points,
        }
    }
}

/// One x–y panel of a [`figure`]. A legend (top right, inside the axes) lists the series
/// with a non-empty label.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// `None`: fit the (finite) data with margins; `Some((lo, hi))` needs finite `lo < hi`.
    pub x_range: Option<(f64, f64)>,
    /// `None`: fit the (finite) data with margins; `Some((lo, hi))` needs finite `lo < hi`.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// An empty panel with the given title and axis labels (ranges fitted to the data).
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }

    /// Adds a series (builder style).
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Fixes the x range (builder style).
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range (builder style).
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// One category of a [`heatmap`]: its legend label and fill colour.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Category {
    pub label: String,
    pub color: Color,
}

impl Category {
    pub fn new(label: impl Into<String>, color: Color) -> Self {
        Category {
            label: label.into(),
            color,
        }
    }
}

/// A point `(x, y)` in data or world coordinates.
pub type Point = (f64, f64);

/// One frame of an [`animation`], in world coordinates (metres).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Frame {
    /// Simulation time, shown as `t = … s` in the frame.
    pub t: f64,
    /// Line segments `(from, to, colour)`.
    pub lines: Vec<(Point, Point, Color)>,
    /// Filled dots `(centre, radius in metres, colour)`.
    pub dots: Vec<(Point, f64, Color)>,
}

/// Rendering options for the `*_with` variants; the plain functions use `Options::default()`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Options {
    /// Embed DejaVu Sans in SVG output (an `@font-face` data URI, about 1 MB) so that every
    /// viewer renders the text with it. Default `false`: SVG text names the `DejaVu Sans`
    /// family, falling back to `sans-serif`. No effect on PNG/GIF.
    pub svg_embed_font: bool,
    /// Size in pixels of one [`figure`] panel; default `(PANEL_WIDTH, PANEL_HEIGHT)`.
    pub panel_size: (u32, u32),
}

impl Default for Options {
    fn default() -> Self {
        Options {
            svg_embed_font: false,
            panel_size: (PANEL_WIDTH, PANEL_HEIGHT),
        }
    }
}

/// Errors of this crate; each names the output file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{}: unsupported output format (expected {expected})", path.display())]
    UnsupportedFormat {
        path: PathBuf,
        expected: &'static str,
    },
    #[error("{}: invalid plot input: {reason}", path.display())]
    InvalidInput { path: PathBuf, reason: String },
    #[error("{}: drawing failed: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl PlotError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            PlotError::UnsupportedFormat { path, .. }
            | PlotError::InvalidInput { path, .. }
            | PlotError::Draw { path, .. }
            | PlotError::Io { path, .. } => path,
        }
    }

    pub(crate) fn invalid(path: &Path, reason: impl Into<String>) -> Self {
        PlotError::InvalidInput {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }

    pub(crate) fn draw(path: &Path, err: impl std::fmt::Display) -> Self {
        PlotError::Draw {
            path: path.to_path_buf(),
            message: err.to_string(),
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        PlotError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Output formats, from the path's extension (case-insensitive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Svg,
    Png,
    Gif,
}

pub(crate) fn format_of(path: &Path, allow_gif: bool) -> Result<Format, PlotError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") if !allow_gif => Ok(Format::Png),
        Some("gif") if allow_gif => Ok(Format::Gif),
        _ => Err(PlotError::UnsupportedFormat {
            path: path.to_path_buf(),
            expected: if allow_gif {
                ".svg or .gif"
            } else {
                ".svg or .png"
            },
        }),
    }
}

/// The pixel size of a [`figure`] of `n_panels` panels on `cols` columns;
/// `cols` larger than `n_panels` is reduced to `n_panels`.
pub fn figure_size(n_panels: usize, cols: usize, has_title: bool, options: &Options) -> (u32, u32) {
    let cols = cols.min(n_panels).max(1);
    let rows = n_panels.div_ceil(cols).max(1);
    let (pw, ph) = options.panel_size;
    let title = if has_title { TITLE_HEIGHT } else { 0 };
    (pw * cols as u32, ph * rows as u32 + title)
}

/// A figure of panels on a grid with `cols` columns (row-major), each panel
/// [`PANEL_WIDTH`]×[`PANEL_HEIGHT`] pixels, under a band with `title` (omitted if empty).
/// See [`figure_size`].
pub fn figure(path: &Path, title: &str, panels: &[Panel], cols: usize) -> Result<(), PlotError> {
    figure_with(path, title, panels, cols, &Options::default())
}

/// [`figure`] with explicit [`Options`].
pub fn figure_with(
    path: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    options: &Options,
) -> Result<(), PlotError> {
    figure::figure(path, title, panels, cols, options)
}

/// A categorical heat map on a regular grid (parameter domains, basins of attraction).
///
/// `xs` and `ys` are the (strictly increasing) cell centres; `cells[iy * xs.len() + ix]` is a
/// category index into `legend`, or `None` for an empty (white) cell. The image is
/// [`HEATMAP_SIZE`] pixels, with the legend in a strip on the right. In SVG each non-empty
/// cell is one `<rect>` filled with its category's colour, inside `<g class="cells">`.
#[allow(clippy::too_many_arguments)]
pub fn heatmap(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    cells: &[Option<usize>],
    legend: &[Category],
) -> Result<(), PlotError> {
    heatmap_with(
        path,
        title,
        x_label,
        y_label,
        xs,
        ys,
        cells,
        legend,
        &Options::default(),
    )
}

/// [`heatmap`] with explicit [`Options`].
#[allow(clippy::too_many_arguments)]
pub fn heatmap_with(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    cells: &[Option<usize>],
    legend: &[Category],
    options: &Options,
) -> Result<(), PlotError> {
    heatmap::heatmap(
        path, title, x_label, y_label, xs, ys, cells, legend, options,
    )
}

/// A stick-figure animation at `fps` frames per second, looping forever.
///
/// Each frame is a set of line segments and filled dots in world coordinates (metres). The
/// view is fixed: it fits all frames (and the ground line y = 0, which is drawn) with an
/// equal aspect ratio. `.svg` gives an animated SVG (one `<g class="frame">` per frame, shown
/// in turn by SMIL `<animate>` elements, which browsers play; viewers without SMIL show the
/// first frame); `.gif` gives an animated GIF.
pub fn animation(path: &Path, title: &str, frames: &[Frame], fps: f64) -> Result<(), PlotError> {
    animation_with(path, title, frames, fps, &Options::default())
}

/// [`animation`] with explicit [`Options`] (`panel_size` is not used).
pub fn animation_with(
    path: &Path,
    title: &str,
    frames: &[Frame],
    fps: f64,
    options: &Options,
) -> Result<(), PlotError> {
    animation::animation(path, title, frames, fps, options)
}
