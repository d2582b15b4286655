//! Rendering a drawing closure to an SVG or PNG file.

use std::cell::RefCell;
use std::rc::Rc;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};

use crate::canvas::{Canvas, Shared, State};
use crate::{Format, Options, PlotError, font, svg};

pub(crate) type Area<'a> = DrawingArea<Canvas<'a>, Shift>;
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Draws with `draw` on a canvas of `size` pixels and writes the file (SVG or PNG).
pub(crate) fn render(
    path: &std::path::Path,
    format: Format,
    size: (u32, u32),
    title: &str,
    options: &Options,
    draw: impl FnOnce(&Area<'_>, &Shared) -> DrawResult,
) -> Result<(), PlotError> {
    let metrics = font::ensure_registered().map_err(|e| PlotError::draw(path, e))?;
    let state: Shared = Rc::new(RefCell::new(State::default()));
    match format {
        Format::Svg => {
            let root = Canvas::svg(size, metrics, state.clone()).into_drawing_area();
            draw(&root, &state).map_err(|e| PlotError::draw(path, e))?;
            root.present().map_err(|e| PlotError::draw(path, e))?;
            drop(root);
            let mut out = String::new();
            svg::header(&mut out, size, title, options.svg_embed_font);
            out.push_str(&state.borrow().svg);
            svg::footer(&mut out);
            std::fs::write(path, out).map_err(|e| PlotError::io(path, e))
        }
        Format::Png => {
            // Surface I/O problems (missing directory, permissions) as such, before drawing.
            std::fs::File::create(path).map_err(|e| PlotError::io(path, e))?;
            let backend = BitMapBackend::new(path, size);
            let root = Canvas::bitmap(backend, state.clone()).into_drawing_area();
            draw(&root, &state).map_err(|e| PlotError::draw(path, e))?;
            root.present().map_err(|e| PlotError::draw(path, e))?;
            Ok(())
        }
        Format::Gif => unreachable!("GIF output is written by the animation module"),
    }
}
