//! Integration tests: render real files and inspect them.

use std::path::PathBuf;

use gaitlab_plot::{
    Category, Color, Frame, Options, PANEL_HEIGHT, PANEL_WIDTH, Panel, PlotError, Series, Style,
    TITLE_HEIGHT, animation, figure, figure_size, figure_with, heatmap,
};

/// A fresh output directory per test (under cargo's target tmp dir).
fn out_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("gaitlab-plot")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn grf_panels() -> Vec<Panel> {
    let t: Vec<f64> = (0..=200).map(|i| f64::from(i) / 200.0).collect();
    let leg_a: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, (std::f64::consts::PI * t).sin() * 1.2))
        .collect();
    let leg_b: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, (std::f64::consts::PI * t).sin().powi(2)))
        .collect();
    let body: Vec<(f64, f64)> = t.iter().map(|&t| (t, 1.0 - 0.3 * t)).collect();
    let scatter: Vec<(f64, f64)> = (0..60)
        .map(|i| {
            let s = f64::from(i) / 60.0;
            (0.1 + s * 0.2, if i % 2 == 0 { s } else { -s })
        })
        .collect();
    vec![
        Panel::new("Vertical GRF", "time [s]", "force [mg]")
            .with_series(Series::new("leg A", Color::Blue, Style::Solid, leg_a))
            .with_series(Series::new("leg B", Color::Red, Style::Dotted, leg_b)),
        Panel::new("Body weight", "time [s]", "fraction").with_series(Series::new(
            "weight",
            Color::Black,
            Style::Dashed,
            body,
        )),
        Panel::new("Step length", "slope [rad]", "length [m]").with_series(Series::new(
            "branch",
            Color::Green,
            Style::Points,
            scatter,
        )),
        Panel::new("Step period", "slope [rad]", "period [s]"),
        Panel::new("Fixed range", "x", "y")
            .with_series(Series::new(
                "",
                Color::Purple,
                Style::Solid,
                vec![(-5.0, -5.0), (5.0, 5.0)],
            ))
            .with_x_range(-1.0, 1.0)
            .with_y_range(-1.0, 1.0),
        Panel::new("Orange", "x", "y").with_series(Series::new(
            "custom",
            Color::Rgb(0x12, 0x34, 0x56),
            Style::Solid,
            vec![(0.0, 1e6), (1.0, 2e6)],
        )),
    ]
}

/// Reads width and height from a PNG's IHDR after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

/// Decodes a PNG fully and returns its size and RGB(A) pixels.
fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<u8>, png::ColorType) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf, info.color_type)
}

/// All elements `<name .../>` of an SVG as strings.
fn elements<'a>(svg: &'a str, name: &str) -> Vec<&'a str> {
    let open = format!("<{name} ");
    svg.match_indices(&open)
        .map(|(i, _)| {
            let end = svg[i..].find('>').unwrap();
            &svg[i..=i + end]
        })
        .collect()
}

fn attr<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = element.find(&key)? + key.len();
    let len = element[start..].find('"')?;
    Some(&element[start..start + len])
}

#[test]
fn figure_svg_has_text_colours_and_dash_patterns() {
    let dir = out_dir("figure_svg");
    let path = dir.join("grf.svg");
    figure(&path, "Walking study", &grf_panels(), 3).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();

    assert!(svg.starts_with("<?xml"));
    assert!(svg.trim_end().ends_with("</svg>"));
    let (w, h) = figure_size(6, 3, true, &Options::default());
    assert!(
        svg.contains(&format!(r#"width="{w}" height="{h}""#)),
        "size"
    );
    // Text is real SVG text in the embedded font family.
    assert!(svg.contains(r#"font-family="DejaVu Sans, sans-serif""#));
    for text in [
        ">Walking study</text>",
        ">Vertical GRF</text>",
        ">time [s]</text>",
        ">force [mg]</text>",
        ">leg A</text>",
        ">leg B</text>",
        ">weight</text>",
        ">branch</text>",
        ">slope [rad]</text>",
    ] {
        assert!(svg.contains(text), "missing {text}");
    }
    // Tick labels: consistent decimals and scientific notation for big numbers.
    assert!(svg.contains(">0.5</text>") || svg.contains(">0.4</text>"));
    assert!(svg.contains("e6</text>"), "scientific tick labels");
    // The y-axis label is rotated.
    let ylabel = elements(&svg, "text")
        .into_iter()
        .find(|t| svg[svg.find(t).unwrap()..].starts_with(&format!("{t}force [mg]")))
        .unwrap();
    assert!(attr(ylabel, "transform").unwrap().starts_with("rotate(270"));

    let polylines = elements(&svg, "polyline");
    let stroke = |c: Color| {
        polylines
            .iter()
            .filter(|p| attr(p, "stroke") == Some(c.hex().as_str()))
            .copied()
            .collect::<Vec<_>>()
    };
    assert_eq!(Color::Blue.hex(), "#1f77b4");
    assert_eq!(Color::Red.hex(), "#d62728");
    // Leg A: solid; one data line plus its legend sample.
    let blue = stroke(Color::Blue);
    assert_eq!(blue.len(), 2, "{blue:?}");
    assert!(blue.iter().all(|p| attr(p, "stroke-dasharray").is_none()));
    // Leg B: dotted, in data and legend.
    let red = stroke(Color::Red);
    assert_eq!(red.len(), 2, "{red:?}");
    let dotted = attr(red[0], "stroke-dasharray").expect("dotted series has a dash pattern");
    assert!(
        red.iter()
            .all(|p| attr(p, "stroke-dasharray") == Some(dotted))
    );
    // Dashed differs from dotted.
    let dashed = attr(
        stroke(Color::Black)
            .iter()
            .find(|p| p.contains("dasharray"))
            .unwrap(),
        "stroke-dasharray",
    )
    .unwrap();
    assert_ne!(dotted, dashed);
    // Points are filled circles: 60 data points + 1 legend marker.
    let green = elements(&svg, "circle")
        .into_iter()
        .filter(|c| attr(c, "fill") == Some(Color::Green.hex().as_str()))
        .count();
    assert_eq!(green, 61);
    // Custom RGB colour.
    assert!(svg.contains(r##"stroke="#123456""##));
    // Six panels.
    assert_eq!(svg.matches(r#"<g class="panel">"#).count(), 6);
}

#[test]
fn figure_png_has_the_grid_size_and_text_pixels() {
    let dir = out_dir("figure_png");
    let path = dir.join("grf.png");
    figure(&path, "Walking study", &grf_panels(), 3).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // 6 panels on 3 columns: 2 rows of 3.
    let expected = (3 * PANEL_WIDTH, 2 * PANEL_HEIGHT + TITLE_HEIGHT);
    assert_eq!(png_size(&bytes), expected);
    let (w, h, pixels, color_type) = decode_png(&path);
    assert_eq!((w, h), expected);
    assert_eq!(color_type, png::ColorType::Rgb);
    // The title band holds dark, anti-aliased text pixels (so the font rendered).
    let band = &pixels[..(w * TITLE_HEIGHT * 3) as usize];
    let dark = band.chunks(3).filter(|p| p.iter().all(|&c| c < 80)).count();
    let grey = band
        .chunks(3)
        .filter(|p| p.iter().all(|&c| (80..200).contains(&c)))
        .count();
    assert!(dark > 100, "title text pixels: {dark}");
    assert!(grey > 20, "anti-aliased edges: {grey}");
    // Leg A's blue appears.
    let blue = Color::Blue.rgb();
    assert!(pixels.chunks(3).any(|p| (p[0], p[1], p[2]) == blue));

    // Fewer panels than columns: the grid shrinks to the panels.
    let path = dir.join("two.png");
    figure(&path, "Two", &grf_panels()[..2], 3).unwrap();
    let two = (2 * PANEL_WIDTH, PANEL_HEIGHT + TITLE_HEIGHT);
    assert_eq!(figure_size(2, 3, true, &Options::default()), two);
    assert_eq!(png_size(&std::fs::read(&path).unwrap()), two);

    // Without a title there is no title band.
    let path = dir.join("untitled.png");
    figure(&path, "", &grf_panels()[..2], 1).unwrap();
    assert_eq!(
        png_size(&std::fs::read(&path).unwrap()),
        (PANEL_WIDTH, 2 * PANEL_HEIGHT)
    );
}

#[test]
fn output_is_byte_identical_across_runs() {
    let dir = out_dir("deterministic");
    for ext in ["svg", "png"] {
        let a = dir.join(format!("a.{ext}"));
        let b = dir.join(format!("b.{ext}"));
        figure(&a, "Run", &grf_panels(), 2).unwrap();
        figure(&b, "Run", &grf_panels(), 2).unwrap();
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "{ext}"
        );

        let (xs, ys, cells, legend) = basin();
        let a = dir.join(format!("ha.{ext}"));
        let b = dir.join(format!("hb.{ext}"));
        heatmap(&a, "Basin", "x", "y", &xs, &ys, &cells, &legend).unwrap();
        heatmap(&b, "Basin", "x", "y", &xs, &ys, &cells, &legend).unwrap();
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "heatmap {ext}"
        );
    }
    for ext in ["svg", "gif"] {
        let a = dir.join(format!("anim_a.{ext}"));
        let b = dir.join(format!("anim_b.{ext}"));
        animation(&a, "Walker", &walker_frames(5), 10.0).unwrap();
        animation(&b, "Walker", &walker_frames(5), 10.0).unwrap();
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "animation {ext}"
        );
    }
}

#[test]
fn nan_points_are_skipped_and_break_the_line() {
    let dir = out_dir("nan");
    let points = vec![
        (0.0, 0.0),
        (1.0, 1.0),
        (f64::NAN, 5.0),
        (2.0, f64::INFINITY),
        (3.0, 0.5),
        (4.0, 1.5),
    ];
    let panel = Panel::new("gaps", "x", "y")
        .with_series(Series::new("a", Color::Blue, Style::Solid, points.clone()))
        .with_series(Series::new("b", Color::Red, Style::Points, points));
    let path = dir.join("nan.svg");
    figure(&path, "", std::slice::from_ref(&panel), 1).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(!svg.to_lowercase().contains("nan"));
    assert!(!svg.contains("inf"));
    let blue: Vec<_> = elements(&svg, "polyline")
        .into_iter()
        .filter(|p| attr(p, "stroke") == Some(Color::Blue.hex().as_str()))
        .collect();
    // Two pieces of data line (broken at the gap) plus the legend sample.
    assert_eq!(blue.len(), 3, "{blue:?}");
    let red = elements(&svg, "circle")
        .into_iter()
        .filter(|c| attr(c, "fill") == Some(Color::Red.hex().as_str()))
        .count();
    assert_eq!(red, 4 + 1, "finite points plus legend marker");
    // The fitted y range ignores the infinite point: ticks stay small.
    assert!(svg.contains(">1.5</text>") || svg.contains(">1.4</text>"));
    figure(&dir.join("nan.png"), "", &[panel], 1).unwrap();
}

#[test]
fn empty_panel_renders_axes() {
    let dir = out_dir("empty");
    let panel = Panel::new("nothing yet", "x label", "y label");
    let path = dir.join("empty.svg");
    figure(&path, "Empty", std::slice::from_ref(&panel), 1).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains(">nothing yet</text>"));
    assert!(svg.contains(">x label</text>"));
    assert!(svg.contains(">y label</text>"));
    // Default range (0, 1) with tick labels, axis lines and the frame.
    assert!(svg.contains(">0.0</text>") && svg.contains(">1.0</text>"));
    assert!(!elements(&svg, "line").is_empty() || !elements(&svg, "polyline").is_empty());
    assert!(
        !svg.contains(r#"<g class="legend">"#),
        "no legend without labels"
    );
    let png = dir.join("empty.png");
    figure(&png, "", &[panel], 1).unwrap();
    assert_eq!(
        png_size(&std::fs::read(&png).unwrap()),
        (PANEL_WIDTH, PANEL_HEIGHT)
    );
}

#[test]
fn bad_inputs_are_errors_naming_the_file() {
    let dir = out_dir("errors");
    let panels = grf_panels();

    let path = dir.join("figure.pdf");
    let err = figure(&path, "t", &panels, 2).unwrap_err();
    assert!(
        matches!(err, PlotError::UnsupportedFormat { .. }),
        "{err:?}"
    );
    assert_eq!(err.path(), path);
    let msg = err.to_string();
    assert!(msg.contains("figure.pdf") && msg.contains(".svg"), "{msg}");
    assert!(!path.exists());

    let no_ext = dir.join("figure");
    assert!(matches!(
        figure(&no_ext, "t", &panels, 2),
        Err(PlotError::UnsupportedFormat { .. })
    ));
    // GIF is only for animations, PNG only for figures and heat maps.
    let err = figure(&dir.join("f.gif"), "t", &panels, 2).unwrap_err();
    assert!(err.to_string().contains("f.gif"));
    let err = animation(&dir.join("a.png"), "t", &walker_frames(2), 10.0).unwrap_err();
    assert!(matches!(err, PlotError::UnsupportedFormat { .. }));
    assert!(err.to_string().contains("a.png"));

    let err = figure(&dir.join("zero.svg"), "t", &panels, 0).unwrap_err();
    assert!(matches!(err, PlotError::InvalidInput { .. }));
    assert!(err.to_string().contains("zero.svg"));
    let bad = vec![Panel::new("p", "x", "y").with_x_range(1.0, 0.0)];
    let err = figure(&dir.join("range.svg"), "t", &bad, 1).unwrap_err();
    assert!(err.to_string().contains("range.svg") && err.to_string().contains("x_range"));

    let missing = dir.join("no/such/dir/f.svg");
    let err = figure(&missing, "t", &panels, 2).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("f.svg"));
    let err = figure(&dir.join("no/such/dir/f.png"), "t", &panels, 2).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");

    let (xs, ys, cells, legend) = basin();
    let err = heatmap(
        &dir.join("h.svg"),
        "",
        "",
        "",
        &xs,
        &ys,
        &cells[1..],
        &legend,
    )
    .unwrap_err();
    assert!(matches!(err, PlotError::InvalidInput { .. }));
    assert!(err.to_string().contains("h.svg"));
    let mut bad_cells = cells.clone();
    bad_cells[0] = Some(7);
    let err = heatmap(
        &dir.join("h.svg"),
        "",
        "",
        "",
        &xs,
        &ys,
        &bad_cells,
        &legend,
    )
    .unwrap_err();
    assert!(err.to_string().contains("cells[0] = 7"), "{err}");
    let err = heatmap(
        &dir.join("h.svg"),
        "",
        "",
        "",
        &[1.0, 0.0, 2.0],
        &ys,
        &cells,
        &legend,
    )
    .unwrap_err();
    assert!(err.to_string().contains("strictly increasing"), "{err}");

    let err = animation(&dir.join("a.svg"), "t", &[], 10.0).unwrap_err();
    assert!(matches!(err, PlotError::InvalidInput { .. }));
    let err = animation(&dir.join("a.svg"), "t", &walker_frames(2), 0.0).unwrap_err();
    assert!(err.to_string().contains("fps"));
}

/// A 3×2 grid (xs: 3 columns, ys: 2 rows) with two categories and one empty cell.
fn basin() -> (Vec<f64>, Vec<f64>, Vec<Option<usize>>, Vec<Category>) {
    let xs = vec![0.0, 0.5, 1.0];
    let ys = vec![-1.0, 1.0];
    let cells = vec![Some(0), Some(0), Some(1), Some(1), None, Some(0)];
    let legend = vec![
        Category::new("period-1 gait", Color::Blue),
        Category::new("falls", Color::Rgb(0xee, 0xcc, 0x22)),
    ];
    (xs, ys, cells, legend)
}

#[test]
fn heatmap_draws_one_rect_per_cell() {
    let dir = out_dir("heatmap");
    let (xs, ys, cells, legend) = basin();
    let path = dir.join("basin.svg");
    heatmap(
        &path,
        "Basin of attraction",
        "θ₀ [rad]",
        "θ̇₀ [rad/s]",
        &xs,
        &ys,
        &cells,
        &legend,
    )
    .unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    for text in [
        ">Basin of attraction</text>",
        ">θ₀ [rad]</text>",
        ">θ̇₀ [rad/s]</text>",
        ">period-1 gait</text>",
        ">falls</text>",
    ] {
        assert!(svg.contains(text), "missing {text}");
    }
    let start = svg.find(r#"<g class="cells">"#).expect("cells group");
    let end = start + svg[start..].find("</g>").unwrap();
    let group = &svg[start..end];
    let rects = elements(group, "rect");
    assert_eq!(rects.len(), 5, "one rect per non-empty cell");
    let fills: Vec<&str> = rects.iter().map(|r| attr(r, "fill").unwrap()).collect();
    let blue = Color::Blue.hex();
    assert_eq!(fills.iter().filter(|f| **f == blue).count(), 3);
    assert_eq!(fills.iter().filter(|f| **f == "#eecc22").count(), 2);
    // Cells tile the plot: equal widths and heights, and the empty cell (ix 1, iy 1 = top
    // middle) leaves a gap exactly where it belongs.
    let geom = |r: &str, a: &str| attr(r, a).unwrap().parse::<i32>().unwrap();
    let widths: Vec<i32> = rects.iter().map(|r| geom(r, "width")).collect();
    assert!(
        widths.iter().max().unwrap() - widths.iter().min().unwrap() <= 1,
        "{widths:?}"
    );
    let top_row_y = rects.iter().map(|r| geom(r, "y")).min().unwrap();
    let top_row: Vec<i32> = rects
        .iter()
        .filter(|r| geom(r, "y") == top_row_y)
        .map(|r| geom(r, "x"))
        .collect();
    assert_eq!(top_row.len(), 2, "top row has two filled cells");
    assert!(
        top_row[1] - top_row[0] > widths[0] + 1,
        "gap for the empty cell"
    );
    // Legend swatches are outside the cells group.
    assert!(svg[end..].contains(&format!(r#"fill="{blue}""#)));

    let png = dir.join("basin.png");
    heatmap(&png, "Basin", "x", "y", &xs, &ys, &cells, &legend).unwrap();
    let (w, h, pixels, _) = decode_png(&png);
    assert_eq!((w, h), gaitlab_plot::HEATMAP_SIZE);
    let yellow = pixels
        .chunks(3)
        .filter(|p| (p[0], p[1], p[2]) == (0xee, 0xcc, 0x22))
        .count();
    assert!(yellow > 1000, "category colour fills cells: {yellow}");
}

/// A compass-gait-like stick figure: hip moving right, two legs swinging.
fn walker_frames(n: usize) -> Vec<Frame> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.1;
            let hip = (0.3 * t, 1.0);
            let phi = (t * 4.0).sin() * 0.3;
            let foot_a = (hip.0 + phi.sin(), hip.1 - phi.cos());
            let foot_b = (hip.0 - phi.sin(), hip.1 - phi.cos());
            Frame {
                t,
                lines: vec![(hip, foot_a, Color::Blue), (hip, foot_b, Color::Red)],
                dots: vec![(hip, 0.05, Color::Black)],
            }
        })
        .collect()
}

#[test]
fn animation_svg_has_one_group_per_frame_and_timing() {
    let dir = out_dir("animation_svg");
    let path = dir.join("walker.svg");
    let frames = walker_frames(12);
    animation(&path, "Compass gait", &frames, 24.0).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains(">Compass gait</text>"));
    assert_eq!(svg.matches(r#"<g class="frame""#).count(), 12);
    for k in 0..12 {
        assert!(svg.contains(&format!(r#"id="frame-{k}""#)));
    }
    let animates = elements(&svg, "animate");
    assert_eq!(animates.len(), 12);
    // 12 frames at 24 fps: a 0.5 s loop, each frame shown for 1/12 of it.
    assert!(animates.iter().all(|a| attr(a, "dur") == Some("0.5s")));
    assert!(
        animates
            .iter()
            .all(|a| attr(a, "repeatCount") == Some("indefinite"))
    );
    assert_eq!(attr(animates[0], "keyTimes"), Some("0;0.083333"));
    assert_eq!(attr(animates[3], "keyTimes"), Some("0;0.25;0.333333"));
    assert_eq!(attr(animates[3], "values"), Some("hidden;visible;hidden"));
    // Only the first frame is visible without SMIL.
    assert_eq!(svg.matches(r#"visibility="visible""#).count(), 1);
    // Legs in the thesis colours, the ground line, time labels.
    assert_eq!(
        svg.matches(&format!(r#"stroke="{}""#, Color::Blue.hex()))
            .count(),
        12
    );
    assert_eq!(
        svg.matches(&format!(r#"stroke="{}""#, Color::Red.hex()))
            .count(),
        12
    );
    assert!(svg.contains(r#"class="ground""#));
    assert!(svg.contains(">t = 0.500 s</text>"));
    // Fixed view with equal aspect ratio: a leg (length 1 m) has the same pixel length in
    // every frame, whatever its direction.
    let lines: Vec<_> = elements(&svg, "line")
        .into_iter()
        .filter(|l| attr(l, "stroke") == Some(Color::Blue.hex().as_str()))
        .collect();
    let len = |l: &str| {
        let v = |a| attr(l, a).unwrap().parse::<f64>().unwrap();
        ((v("x2") - v("x1")).powi(2) + (v("y2") - v("y1")).powi(2)).sqrt()
    };
    let lens: Vec<f64> = lines.iter().map(|l| len(l)).collect();
    assert!(lens.iter().all(|l| (l - lens[0]).abs() < 0.05), "{lens:?}");

    // A single frame is a still picture.
    let still = dir.join("still.svg");
    animation(&still, "", &frames[..1], 24.0).unwrap();
    let svg = std::fs::read_to_string(&still).unwrap();
    assert_eq!(svg.matches(r#"<g class="frame""#).count(), 1);
    assert!(elements(&svg, "animate").is_empty());
}

#[test]
fn animation_gif_decodes_with_all_frames() {
    let dir = out_dir("animation_gif");
    let path = dir.join("walker.gif");
    animation(&path, "Compass gait", &walker_frames(7), 20.0).unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&path).unwrap())
        .unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    assert_eq!(w, 800);
    assert!(h >= 200);
    let mut count = 0;
    let mut reddish = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        count += 1;
        assert_eq!(frame.delay, 5, "20 fps = 5 cs per frame");
        reddish += frame
            .buffer
            .chunks(4)
            .filter(|p| p[0] > 150 && p[1] < 90 && p[2] < 90)
            .count();
    }
    assert_eq!(count, 7);
    assert!(reddish > 100, "leg B drawn in red: {reddish}");
}

#[test]
fn svg_font_can_be_embedded() {
    let dir = out_dir("embed");
    let path = dir.join("embedded.svg");
    let options = Options {
        svg_embed_font: true,
        ..Options::default()
    };
    figure_with(&path, "Embedded", &grf_panels()[..1], 1, &options).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains("@font-face{font-family:\"DejaVu Sans\""));
    assert!(
        svg.contains("url(data:font/ttf;base64,AAEAAA"),
        "TrueType data URI"
    );
    assert!(svg.len() > 1_000_000);
    let plain = dir.join("plain.svg");
    figure(&plain, "Embedded", &grf_panels()[..1], 1).unwrap();
    assert!(
        !std::fs::read_to_string(&plain)
            .unwrap()
            .contains("@font-face")
    );
}
