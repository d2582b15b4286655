//! A plotters drawing backend that writes either SVG (our own writer: it supports dash
//! patterns, element groups and the embedded font) or a bitmap (plotters' `BitMapBackend`,
//! with dashes drawn as separate segments).

use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;

use plotters::prelude::BitMapBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontTransform,
};

use crate::font::Metrics;
use crate::svg::{escape, hex, num};

/// Stroke pattern for paths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) enum Dash {
    #[default]
    Solid,
    Dotted,
    Dashed,
}

impl Dash {
    /// On/off lengths in pixels.
    fn pattern(self) -> Option<[f64; 2]> {
        match self {
            Dash::Solid => None,
            Dash::Dotted => Some([2.0, 3.0]),
            Dash::Dashed => Some([8.0, 5.0]),
        }
    }
}

/// State shared between the backend (owned by plotters' drawing area) and the drawing code.
#[derive(Default)]
pub(crate) struct State {
    /// Pattern for subsequent paths.
    pub dash: Dash,
    /// SVG body (empty for bitmaps).
    pub svg: String,
}

pub(crate) type Shared = Rc<RefCell<State>>;

impl State {
    /// Opens an SVG group (`<g class="…">`); nothing for bitmaps.
    pub fn open_group(shared: &Shared, class: &str) {
        let mut st = shared.borrow_mut();
        let _ = writeln!(st.svg, r#"<g class="{}">"#, escape(class));
    }

    pub fn close_group(shared: &Shared) {
        shared.borrow_mut().svg.push_str("</g>\n");
    }

    pub fn set_dash(shared: &Shared, dash: Dash) {
        shared.borrow_mut().dash = dash;
    }
}

pub(crate) enum Target<'a> {
    Svg { metrics: Metrics },
    Bitmap(BitMapBackend<'a>),
}

pub(crate) struct Canvas<'a> {
    target: Target<'a>,
    size: (u32, u32),
    state: Shared,
}

impl<'a> Canvas<'a> {
    pub fn svg(size: (u32, u32), metrics: Metrics, state: Shared) -> Self {
        Canvas {
            target: Target::Svg { metrics },
            size,
            state,
        }
    }

    pub fn bitmap(backend: BitMapBackend<'a>, state: Shared) -> Self {
        let size = backend.get_size();
        Canvas {
            target: Target::Bitmap(backend),
            size,
            state,
        }
    }

    fn write(&self, element: std::fmt::Arguments<'_>) {
        let mut st = self.state.borrow_mut();
        let _ = st.svg.write_fmt(element);
        st.svg.push('\n');
    }
}

/// Error of the bitmap target (the SVG target cannot fail while drawing).
#[derive(Debug)]
pub(crate) struct CanvasError(String);

impl std::fmt::Display for CanvasError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CanvasError {}

type DResult = Result<(), DrawingErrorKind<CanvasError>>;

fn lift<E: std::error::Error + Send + Sync>(r: Result<(), DrawingErrorKind<E>>) -> DResult {
    r.map_err(|e| match e {
        DrawingErrorKind::DrawingError(e) => {
            DrawingErrorKind::DrawingError(CanvasError(e.to_string()))
        }
        DrawingErrorKind::FontError(e) => DrawingErrorKind::FontError(e),
    })
}

/// `fill="…"` / `stroke="…"` plus an opacity attribute when not opaque.
fn paint(attr: &str, c: BackendColor) -> String {
    let mut s = format!(r#"{attr}="{}""#, hex(c.rgb));
    if c.alpha < 1.0 {
        let _ = write!(s, r#" {attr}-opacity="{}""#, num(c.alpha, 3));
    }
    s
}

fn points_attr(points: &[BackendCoord]) -> String {
    let mut s = String::with_capacity(points.len() * 8);
    for (i, (x, y)) in points.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{x},{y}");
    }
    s
}

/// Splits a pixel polyline into the "on" pieces of a dash pattern.
pub(crate) fn dash_segments(
    points: &[BackendCoord],
    [on, off]: [f64; 2],
) -> Vec<Vec<BackendCoord>> {
    let mut out = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let period = on + off;
    let mut phase = 0.0_f64; // distance into the current period
    let to_px = |p: &(f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let flush = |current: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<BackendCoord>>| {
        if current.len() >= 2 {
            let mut seg: Vec<BackendCoord> = current.iter().map(to_px).collect();
            seg.dedup();
            if seg.len() == 1 {
                seg.push(seg[0]);
            }
            out.push(seg);
        }
        current.clear();
    };
    for w in points.windows(2) {
        let (a, b) = (
            (f64::from(w[0].0), f64::from(w[0].1)),
            (f64::from(w[1].0), f64::from(w[1].1)),
        );
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if len == 0.0 {
            continue;
        }
        let at = |s: f64| (a.0 + (b.0 - a.0) * s / len, a.1 + (b.1 - a.1) * s / len);
        let mut s = 0.0;
        while s < len {
            if phase < on {
                if current.is_empty() {
                    current.push(at(s));
                }
                let step = (on - phase).min(len - s);
                s += step;
                phase += step;
                current.push(at(s));
                if phase >= on {
                    flush(&mut current, &mut out);
                }
            } else {
                let step = (period - phase).min(len - s);
                s += step;
                phase += step;
            }
            if phase >= period {
                phase = 0.0;
            }
        }
    }
    flush(&mut current, &mut out);
    out
}

impl DrawingBackend for Canvas<'_> {
    type ErrorType = CanvasError;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> DResult {
        match &mut self.target {
            Target::Svg { .. } => Ok(()),
            Target::Bitmap(b) => lift(b.ensure_prepared()),
        }
    }

    fn present(&mut self) -> DResult {
        match &mut self.target {
            Target::Svg { .. } => Ok(()),
            Target::Bitmap(b) => lift(b.present()),
        }
    }

    fn draw_pixel(&mut self, (x, y): BackendCoord, color: BackendColor) -> DResult {
        match &mut self.target {
            Target::Bitmap(b) => lift(b.draw_pixel((x, y), color)),
            Target::Svg { .. } => {
                if color.alpha > 0.0 {
                    self.write(format_args!(
                        r#"<rect x="{x}" y="{y}" width="1" height="1" {}/>"#,
                        paint("fill", color)
                    ));
                }
                Ok(())
            }
        }
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> DResult {
        let dash = self.state.borrow().dash;
        match &mut self.target {
            Target::Bitmap(b) => match dash.pattern() {
                None => lift(b.draw_line(from, to, style)),
                Some(p) => {
                    for seg in dash_segments(&[from, to], p) {
                        lift(b.draw_path(seg, style))?;
                    }
                    Ok(())
                }
            },
            Target::Svg { .. } => {
                let c = style.color();
                if c.alpha > 0.0 {
                    self.write(format_args!(
                        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {} stroke-width="{}"{}/>"#,
                        from.0,
                        from.1,
                        to.0,
                        to.1,
                        paint("stroke", c),
                        style.stroke_width(),
                        dash_attr(dash, style.stroke_width()),
                    ));
                }
                Ok(())
            }
        }
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> DResult {
        match &mut self.target {
            Target::Bitmap(b) => lift(b.draw_rect(upper_left, bottom_right, style, fill)),
            Target::Svg { .. } => {
                let c = style.color();
                if c.alpha == 0.0 {
                    return Ok(());
                }
                let (x0, x1) = (
                    upper_left.0.min(bottom_right.0),
                    upper_left.0.max(bottom_right.0),
                );
                let (y0, y1) = (
                    upper_left.1.min(bottom_right.1),
                    upper_left.1.max(bottom_right.1),
                );
                let (w, h) = (x1 - x0, y1 - y0);
                if fill {
                    self.write(format_args!(
                        r#"<rect x="{x0}" y="{y0}" width="{w}" height="{h}" {} shape-rendering="crispEdges"/>"#,
                        paint("fill", c)
                    ));
                } else {
                    self.write(format_args!(
                        r#"<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" {} stroke-width="{}"/>"#,
                        paint("stroke", c),
                        style.stroke_width()
                    ));
                }
                Ok(())
            }
        }
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> DResult {
        let dash = self.state.borrow().dash;
        let points: Vec<BackendCoord> = path.into_iter().collect();
        match &mut self.target {
            Target::Bitmap(b) => match dash.pattern() {
                None => lift(b.draw_path(points, style)),
                Some(p) => {
                    for seg in dash_segments(&points, p) {
                        lift(b.draw_path(seg, style))?;
                    }
                    Ok(())
                }
            },
            Target::Svg { .. } => {
                let c = style.color();
                if c.alpha == 0.0 || points.is_empty() {
                    return Ok(());
                }
                self.write(format_args!(
                    r#"<polyline fill="none" {} stroke-width="{}" stroke-linejoin="round"{} points="{}"/>"#,
                    paint("stroke", c),
                    style.stroke_width(),
                    dash_attr(dash, style.stroke_width()),
                    points_attr(&points)
                ));
                Ok(())
            }
        }
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> DResult {
        match &mut self.target {
            Target::Bitmap(b) => lift(b.draw_circle(center, radius, style, fill)),
            Target::Svg { .. } => {
                let c = style.color();
                if c.alpha == 0.0 {
                    return Ok(());
                }
                let (x, y) = center;
                if fill {
                    self.write(format_args!(
                        r#"<circle cx="{x}" cy="{y}" r="{radius}" {}/>"#,
                        paint("fill", c)
                    ));
                } else {
                    self.write(format_args!(
                        r#"<circle cx="{x}" cy="{y}" r="{radius}" fill="none" {} stroke-width="{}"/>"#,
                        paint("stroke", c),
                        style.stroke_width()
                    ));
                }
                Ok(())
            }
        }
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> DResult {
        match &mut self.target {
            Target::Bitmap(b) => lift(b.fill_polygon(vert, style)),
            Target::Svg { .. } => {
                let c = style.color();
                let points: Vec<BackendCoord> = vert.into_iter().collect();
                if c.alpha > 0.0 && !points.is_empty() {
                    self.write(format_args!(
                        r#"<polygon {} points="{}"/>"#,
                        paint("fill", c),
                        points_attr(&points)
                    ));
                }
                Ok(())
            }
        }
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> DResult {
        let metrics = match &mut self.target {
            Target::Bitmap(b) => return lift(b.draw_text(text, style, pos)),
            Target::Svg { metrics } => *metrics,
        };
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        // Place the baseline where plotters' ab_glyph rasteriser puts it: the layout box is
        // `size / 1.24` high and the baseline lies `size / 2` below the box's top.
        let size = style.size();
        let layout = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let height = f64::from((layout.1).1 - (layout.0).1);
        let top = match style.anchor().v_pos {
            VPos::Top => 0.0,
            VPos::Center => -(height / 2.0).trunc(),
            VPos::Bottom => -height,
        };
        let baseline = top + size / 2.0;
        let anchor = match style.anchor().h_pos {
            HPos::Left => "start",
            HPos::Center => "middle",
            HPos::Right => "end",
        };
        let (x, y) = pos;
        let rotate = match style.transform() {
            FontTransform::None => None,
            FontTransform::Rotate90 => Some(90),
            FontTransform::Rotate180 => Some(180),
            FontTransform::Rotate270 => Some(270),
        };
        let transform = rotate
            .map(|deg| format!(r#" transform="rotate({deg} {x} {y})""#))
            .unwrap_or_default();
        self.write(format_args!(
            r#"<text x="{x}" y="{}" font-size="{}" text-anchor="{anchor}" {}{transform}>{}</text>"#,
            num(f64::from(y) + baseline, 2),
            num(size * metrics.em_per_size, 2),
            paint("fill", color),
            escape(text)
        ));
        Ok(())
    }
}

fn dash_attr(dash: Dash, width: u32) -> String {
    match dash.pattern() {
        None => String::new(),
        Some([on, off]) => {
            // Scale with the stroke so thick dotted lines still read as dotted.
            let w = f64::from(width.max(1)) / 2.0;
            format!(
                r#" stroke-dasharray="{},{}""#,
                num(on * w.max(1.0), 2),
                num(off * w.max(1.0), 2)
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dash_segments_follow_the_pattern() {
        let segs = dash_segments(&[(0, 0), (20, 0)], [2.0, 3.0]);
        let starts: Vec<i32> = segs.iter().map(|s| s[0].0).collect();
        assert_eq!(starts, vec![0, 5, 10, 15]);
        assert!(segs.iter().all(|s| s.last().unwrap().0 - s[0].0 == 2));
        // The pattern continues across vertices.
        let segs = dash_segments(&[(0, 0), (6, 0), (6, 10)], [8.0, 5.0]);
        assert_eq!(segs[0], vec![(0, 0), (6, 0), (6, 2)]);
        assert_eq!(segs[1][0], (6, 7));
    }
}
