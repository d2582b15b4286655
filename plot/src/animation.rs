//! Stick-figure animations: animated SVG (SMIL) or animated GIF.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use plotters::style::Color as _;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::svg::{escape, hex, num};
use crate::{Color, Format, Frame, Options, PlotError, font, format_of, svg};

/// Width in pixels of an animation; the height follows the scene's aspect ratio.
const WIDTH: u32 = 800;
const MIN_HEIGHT: u32 = 200;
const MAX_HEIGHT: u32 = 800;
const TITLE_BAND: u32 = 36;
/// Fraction of the scene's larger extent added around it.
const MARGIN: f64 = 0.08;
const LINE_WIDTH: f64 = 3.0;
const GROUND: Color = Color::Gray;

/// The fixed world-to-pixel mapping (equal aspect ratio).
struct View {
    x0: f64,
    y1: f64,
    scale: f64,
    top: f64,
    size: (u32, u32),
}

impl View {
    fn fit(frames: &[Frame], has_title: bool) -> View {
        // The ground line y = 0 is always in view.
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64, 0.0_f64);
        let mut add = |x: f64, y: f64, r: f64| {
            x0 = x0.min(x - r);
            x1 = x1.max(x + r);
            y0 = y0.min(y - r);
            y1 = y1.max(y + r);
        };
        for f in frames {
            for &(a, b, _) in &f.lines {
                add(a.0, a.1, 0.0);
                add(b.0, b.1, 0.0);
            }
            for &((x, y), r, _) in &f.dots {
                add(x, y, r.abs());
            }
        }
        if x0 > x1 {
            (x0, x1) = (-0.5, 0.5);
        }
        let span = (x1 - x0).max(y1 - y0).max(1e-3);
        let m = MARGIN * span;
        let (x0, x1, y0, y1) = (x0 - m, x1 + m, y0 - m, y1 + m);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let height =
            (f64::from(WIDTH) * dy / dx).clamp(f64::from(MIN_HEIGHT), f64::from(MAX_HEIGHT));
        let height = height.round();
        let scale = (f64::from(WIDTH) / dx).min(height / dy);
        // Centre the scene in the canvas.
        let cx = (x0 + x1) / 2.0;
        let cy = (y0 + y1) / 2.0;
        let half_w = f64::from(WIDTH) / scale / 2.0;
        let half_h = height / scale / 2.0;
        let top = if has_title {
            f64::from(TITLE_BAND)
        } else {
            0.0
        };
        View {
            x0: cx - half_w,
            y1: cy + half_h,
            scale,
            top,
            size: (WIDTH, height as u32 + top as u32),
        }
    }

    fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            (x - self.x0) * self.scale,
            self.top + (self.y1 - y) * self.scale,
        )
    }

    fn ipx(&self, p: (f64, f64)) -> (i32, i32) {
        let (x, y) = self.px(p);
        (x.round() as i32, y.round() as i32)
    }

    fn dot_radius(&self, r: f64) -> f64 {
        (r.abs() * self.scale).max(1.5)
    }

    /// End points of the ground line, in pixels.
    fn ground(&self) -> ((f64, f64), (f64, f64)) {
        let y = self.top + self.y1 * self.scale;
        ((0.0, y), (f64::from(self.size.0), y))
    }
}

fn check_frames(frames: &[Frame]) -> Result<(), String> {
    if frames.is_empty() {
        return Err("an animation needs at least one frame".into());
    }
    for (i, f) in frames.iter().enumerate() {
        let lines_ok = f
            .lines
            .iter()
            .all(|&(a, b, _)| [a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()));
        let dots_ok = f
            .dots
            .iter()
            .all(|&((x, y), r, _)| [x, y, r].iter().all(|v| v.is_finite()));
        if !lines_ok || !dots_ok {
            return Err(format!(
                "frame {i} (t = {}) has a non-finite coordinate",
                f.t
            ));
        }
    }
    Ok(())
}

fn time_label(t: f64) -> String {
    format!("t = {t:.3} s")
}

pub(crate) fn animation(
    path: &Path,
    title: &str,
    frames: &[Frame],
    fps: f64,
    options: &Options,
) -> Result<(), PlotError> {
    let format = format_of(path, true)?;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(PlotError::invalid(
            path,
            format!("fps must be positive, got {fps}"),
        ));
    }
    check_frames(frames).map_err(|e| PlotError::invalid(path, e))?;
    let view = View::fit(frames, !title.is_empty());
    match format {
        Format::Svg => {
            let out = svg_animation(&view, title, frames, fps, options);
            std::fs::write(path, out).map_err(|e| PlotError::io(path, e))
        }
        Format::Gif => gif_animation(path, &view, title, frames, fps),
        Format::Png => unreachable!("format_of does not allow PNG animations"),
    }
}

fn svg_animation(
    view: &View,
    title: &str,
    frames: &[Frame],
    fps: f64,
    options: &Options,
) -> String {
    let (w, h) = view.size;
    let mut out = String::new();
    svg::header(&mut out, view.size, title, options.svg_embed_font);
    let _ = writeln!(
        out,
        r##"<rect x="0" y="0" width="{w}" height="{h}" fill="#ffffff"/>"##
    );
    if !title.is_empty() {
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="20" text-anchor="middle" fill="#000000">{}</text>"##,
            w / 2,
            TITLE_BAND / 2 + 7,
            escape(title)
        );
    }
    let ((gx0, gy), (gx1, _)) = view.ground();
    let _ = writeln!(
        out,
        r#"<line class="ground" x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="2"/>"#,
        num(gx0, 2),
        num(gy, 2),
        num(gx1, 2),
        num(gy, 2),
        GROUND.hex()
    );
    let n = frames.len();
    let dur = n as f64 / fps;
    for (k, frame) in frames.iter().enumerate() {
        let visible = if k == 0 { "visible" } else { "hidden" };
        let _ = writeln!(
            out,
            r#"<g class="frame" id="frame-{k}" visibility="{visible}">"#
        );
        if n > 1 {
            // Discrete animation over the whole loop: visible during [k/n, (k+1)/n).
            let (values, times) = if k == 0 {
                (
                    "visible;hidden".to_string(),
                    format!("0;{}", num(1.0 / n as f64, 6)),
                )
            } else {
                (
                    "hidden;visible;hidden".to_string(),
                    format!(
                        "0;{};{}",
                        num(k as f64 / n as f64, 6),
                        num((k + 1) as f64 / n as f64, 6)
                    ),
                )
            };
            let _ = writeln!(
                out,
                r#"<animate attributeName="visibility" calcMode="discrete" values="{values}" keyTimes="{times}" dur="{}s" begin="0s" repeatCount="indefinite"/>"#,
                num(dur, 6)
            );
        }
        for &(a, b, color) in &frame.lines {
            let (a, b) = (view.px(a), view.px(b));
            let _ = writeln!(
                out,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}" stroke-linecap="round"/>"#,
                num(a.0, 2),
                num(a.1, 2),
                num(b.0, 2),
                num(b.1, 2),
                color.hex(),
                num(LINE_WIDTH, 2)
            );
        }
        for &(c, r, color) in &frame.dots {
            let c = view.px(c);
            let _ = writeln!(
                out,
                r#"<circle cx="{}" cy="{}" r="{}" fill="{}"/>"#,
                num(c.0, 2),
                num(c.1, 2),
                num(view.dot_radius(r), 2),
                color.hex()
            );
        }
        let _ = writeln!(
            out,
            r#"<text x="10" y="{}" font-size="14" fill="{}">{}</text>"#,
            num(view.top + 20.0, 2),
            hex((0, 0, 0)),
            escape(&time_label(frame.t))
        );
        out.push_str("</g>\n");
    }
    svg::footer(&mut out);
    out
}

fn gif_animation(
    path: &Path,
    view: &View,
    title: &str,
    frames: &[Frame],
    fps: f64,
) -> Result<(), PlotError> {
    font::ensure_registered().map_err(|e| PlotError::draw(path, e))?;
    let delay_ms = (1000.0 / fps).round().clamp(10.0, 655_350.0) as u32;
    // Surface I/O problems (missing directory, permissions) as such.
    std::fs::File::create(path).map_err(|e| PlotError::io(path, e))?;
    let backend =
        BitMapBackend::gif(path, view.size, delay_ms).map_err(|e| PlotError::draw(path, e))?;
    let root = backend.into_drawing_area();
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let center = Pos::new(HPos::Center, VPos::Center);
        let ((_, gy), _) = view.ground();
        let gy = gy.round() as i32;
        for frame in frames {
            root.fill(&WHITE)?;
            if !title.is_empty() {
                root.draw(&Text::new(
                    title.to_string(),
                    (view.size.0 as i32 / 2, TITLE_BAND as i32 / 2),
                    font::text(20.0).pos(center),
                ))?;
            }
            root.draw(&PathElement::new(
                vec![(0, gy), (view.size.0 as i32, gy)],
                GROUND.plotters().stroke_width(2),
            ))?;
            for &(a, b, color) in &frame.lines {
                root.draw(&PathElement::new(
                    vec![view.ipx(a), view.ipx(b)],
                    color.plotters().stroke_width(LINE_WIDTH as u32),
                ))?;
            }
            for &(c, r, color) in &frame.dots {
                root.draw(&Circle::new(
                    view.ipx(c),
                    view.dot_radius(r).round() as u32,
                    color.plotters().filled(),
                ))?;
            }
            root.draw(&Text::new(
                time_label(frame.t),
                (10, view.top as i32 + 8),
                font::text(16.0).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            root.present()?;
        }
        Ok(())
    };
    draw().map_err(|e| PlotError::draw(path, e))
}
