//! The one figure routine: charts of series drawn as SVG (svg.rs), rasterised to PNG by
//! resvg.

use super::svg;
use crate::model::PanelSpec;
use crate::run::Table;
use plotters::prelude::*;

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-300 {
        let pad = if hi.abs() > 0.0 { 0.1 * hi.abs() } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// One named series of a [`Chart`]: its points (non-finite ones are skipped) and how it is
/// drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Markers at the points as well as the line.
    pub markers: bool,
}

impl Series {
    /// A line through `points`.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            markers: false,
        }
    }

    /// A line with a marker at each point.
    pub fn marked(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            markers: true,
            ..Self::line(name, points)
        }
    }
}

/// One panel of a figure: caption, axis labels (with units), series; either axis may be
/// logarithmic (drawn as log10 of the values, non-positive values skipped, ticks labelled 1eN).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chart {
    pub caption: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

impl Chart {
    pub fn new(caption: &str, x_label: &str, y_label: &str, series: Vec<Series>) -> Self {
        Self {
            caption: caption.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            ..Self::default()
        }
    }

    /// The same chart with logarithmic axes (x, y).
    pub fn log(self, log_x: bool, log_y: bool) -> Self {
        Self {
            log_x,
            log_y,
            ..self
        }
    }
}

/// A figure: a title and panels stacked top to bottom, in pixels (width, height).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub charts: Vec<Chart>,
    pub size: (u32, u32),
}

impl Figure {
    /// A figure whose height grows with its panels (900 px wide, 330 px a panel, 500 at least).
    pub fn new(title: &str, charts: Vec<Chart>) -> Self {
        let height = (60 + 330 * charts.len() as u32).max(500);
        Self {
            title: title.into(),
            charts,
            size: (900, height),
        }
    }

    /// The figure as SVG (the document plotters' `SVGBackend` writes, faster: svg.rs).
    pub fn to_svg(&self) -> Result<String, String> {
        // Room for a three-panel figure of a few thousand points without regrowing.
        let mut svg = String::with_capacity(128 * 1024);
        {
            let root = svg::SvgWriter::new(&mut svg, self.size).into_drawing_area();
            draw_figure(root, self)?;
        }
        Ok(svg)
    }

    /// The figure as PNG: its SVG rasterised ([`svg_to_png`]), the same pixels' size.
    pub fn to_png(&self) -> Result<Vec<u8>, String> {
        svg_to_png(&self.to_svg()?)
    }
}

/// The system's fonts, loaded once, with the generic `sans-serif` family of the SVG plots
/// set to DejaVu Sans (Debian's fonts-dejavu-core) or else the first family found. Without
/// any font the PNG has its lines and no text.
fn font_database() -> std::sync::Arc<resvg::usvg::fontdb::Database> {
    static FONTS: std::sync::OnceLock<std::sync::Arc<resvg::usvg::fontdb::Database>> =
        std::sync::OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = resvg::usvg::fontdb::Database::new();
            db.load_system_fonts();
            let family = db
                .faces()
                .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
                .min_by_key(|name| match name.as_str() {
                    "DejaVu Sans" => 0,
                    n if n.contains("Sans") && !n.contains("Mono") => 1,
                    _ => 2,
                });
            if let Some(family) = family {
                db.set_sans_serif_family(family);
            }
            std::sync::Arc::new(db)
        })
        .clone()
}

/// Rasterises an SVG (as the plots here write it) to PNG on a white background, with the
/// pure-Rust resvg.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    use resvg::{tiny_skia, usvg};
    let fontdb = font_database();
    let options = usvg::Options {
        font_family: "sans-serif".into(),
        fontdb,
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| format!("SVG: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| "the figure has no area".to_string())?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| format!("PNG: {e}"))
}

/// The panels a model asks for ([`PanelSpec`]), drawn from its output table against days, as
/// SVG. Series whose column the table lacks are left out.
pub fn run_plot_svg(table: &Table, panels: &[PanelSpec], title: &str) -> Result<String, String> {
    let days = table.column("t_days").unwrap_or_default();
    let charts = panels
        .iter()
        .map(|p| {
            let series = p
                .series
                .iter()
                .filter_map(|(label, column, scale)| {
                    let v = table.column(column)?;
                    Some(Series::line(
                        label.clone(),
                        days.iter().zip(&v).map(|(d, x)| (*d, x * scale)).collect(),
                    ))
                })
                .collect();
            Chart::new(&p.caption, "t (days)", &p.y_label, series)
        })
        .collect();
    Figure {
        title: title.into(),
        charts,
        size: (900, 1000),
    }
    .to_svg()
}

/// A chart's points as drawn: log10 on logarithmic axes, only finite (and, on a log axis,
/// positive) values.
fn drawn_points(chart: &Chart, series: &Series) -> Vec<(f64, f64)> {
    let axis = |v: f64, log: bool| {
        if log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    };
    series
        .points
        .iter()
        .filter_map(|&(x, y)| Some((axis(x, chart.log_x)?, axis(y, chart.log_y)?)))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

/// A tick label: `1eN` on a log axis, otherwise a short fixed or scientific form.
fn tick_label(v: f64, log: bool, span: f64) -> String {
    if log {
        let p = 10f64.powf(v);
        return if (v - v.round()).abs() < 1e-9 {
            format!("1e{}", v.round())
        } else {
            format!("{p:.1e}")
        };
    }
    if v.abs() < 1e-9 * span {
        "0".to_string()
    } else if v.abs() >= 1e6 || v.abs() < 1e-2 {
        format!("{v:.2e}")
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        let t = format!("{v:.3}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Draws a figure on any plotters backend (SVG or bitmap): the one drawing routine.
fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    figure: &Figure,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(&figure.title, ("sans-serif", 20))
        .map_err(|e| e.to_string())?;
    let areas = root.split_evenly((figure.charts.len().max(1), 1));
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (area, chart) in areas.iter().zip(&figure.charts) {
        let lines: Vec<Vec<(f64, f64)>> = chart
            .series
            .iter()
            .map(|s| drawn_points(chart, s))
            .collect();
        let xs = || lines.iter().flatten().map(|p| p.0);
        let (x0, x1) = if chart.log_x {
            range(xs())
        } else {
            let (lo, hi) = range(xs());
            // A time axis starts where the data starts (no padding on x).
            let (a, b) = (
                xs().fold(f64::INFINITY, f64::min),
                xs().fold(f64::NEG_INFINITY, f64::max),
            );
            if a.is_finite() && b > a {
                (a, b)
            } else {
                (lo, hi)
            }
        };
        let ys = lines.iter().flatten().map(|p| p.1);
        let (y0, y1) = if chart.log_y {
            range(ys)
        } else {
            range(ys.chain([0.0]))
        };
        let (xspan, yspan) = (x1 - x0, y1 - y0);
        let mut c = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .caption(&chart.caption, ("sans-serif", 16))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc(&chart.x_label)
            .y_desc(&chart.y_label)
            .x_label_formatter(&|v| tick_label(*v, chart.log_x, xspan))
            .y_label_formatter(&|v| tick_label(*v, chart.log_y, yspan))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (series, points)) in chart.series.iter().zip(&lines).enumerate() {
            let col = colors[i % colors.len()];
            c.draw_series(LineSeries::new(points.iter().copied(), col))
                .map_err(|e| e.to_string())?
                .label(series.name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
            if series.markers {
                c.draw_series(points.iter().map(|p| Circle::new(*p, 3, col.filled())))
                    .map_err(|e| e.to_string())?;
            }
        }
        if !chart.series.is_empty() {
            c.configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .draw()
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Polylines through more than two points: the series (grid lines and legend samples
    /// have two).
    fn series_drawn(svg: &str) -> Vec<usize> {
        svg.split("<polyline")
            .skip(1)
            .filter_map(|p| {
                let pts = p.split("points=\"").nth(1)?.split('"').next()?;
                Some(pts.split_whitespace().count())
            })
            .filter(|&n| n > 2)
            .collect()
    }

    #[test]
    fn figures_draw_each_series_once_and_log_axes_skip_non_positive_values() {
        let pts: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, (k as f64 - 2.0))).collect();
        let fig = Figure::new(
            "t",
            vec![
                Chart::new(
                    "a",
                    "x",
                    "y",
                    vec![
                        Series::line("one", pts.clone()),
                        Series::marked("two", pts.clone()),
                    ],
                ),
                Chart::new("b", "x", "y", vec![Series::line("three", pts.clone())]).log(true, true),
            ],
        );
        let svg = fig.to_svg().unwrap();
        // Linear: all 10 points; log–log: x = 0 and y ≤ 0 dropped (k = 3…9).
        assert_eq!(series_drawn(&svg), vec![10, 10, 7]);
        assert_eq!(svg.matches("<circle").count(), 10);
        for name in ["one", "two", "three"] {
            assert!(
                svg.contains(&format!(">\n{name}\n</text>")),
                "legend {name}"
            );
        }
        let png = fig.to_png().unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(
            u32::from_be_bytes(png[16..20].try_into().unwrap()),
            fig.size.0
        );
        assert_eq!(
            u32::from_be_bytes(png[20..24].try_into().unwrap()),
            fig.size.1
        );
    }

    /// Draws every primitive the backend has (rotated, bold and italic text, markup in text,
    /// filled and open shapes, transparent colours, pixels), for the SVG comparison.
    fn primitives<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>) {
        use plotters::style::FontTransform;
        root.fill(&WHITE).unwrap();
        let style = |t: FontTransform| {
            ("sans-serif", 14)
                .into_font()
                .transform(t)
                .color(&RED.mix(0.5))
        };
        for (k, t) in [
            FontTransform::None,
            FontTransform::Rotate90,
            FontTransform::Rotate180,
            FontTransform::Rotate270,
        ]
        .into_iter()
        .enumerate()
        {
            let y = 20 + 30 * k as i32;
            root.draw(&Text::new("a < b & \"c\" 'd' > e", (10, y), style(t)))
                .unwrap();
        }
        let bold = ("serif", 12).into_font().style(FontStyle::Bold);
        let italic = ("monospace", 11.5).into_font().style(FontStyle::Italic);
        root.draw(&Text::new("bold", (200, 20), bold)).unwrap();
        root.draw(&Text::new("italic", (200, 40), italic)).unwrap();
        let anchored = ("sans-serif", 10).into_font().color(&BLUE).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Right,
                plotters::style::text_anchor::VPos::Bottom,
            ),
        );
        root.draw(&Text::new("right", (300, 60), anchored)).unwrap();
        root.draw(&Rectangle::new([(5, 5), (50, 40)], GREEN.filled()))
            .unwrap();
        root.draw(&Rectangle::new([(5, 5), (50, 40)], BLACK.stroke_width(2)))
            .unwrap();
        root.draw(&Circle::new((100, 100), 7, MAGENTA.filled()))
            .unwrap();
        root.draw(&Circle::new((120, 100), 4, CYAN.stroke_width(3)))
            .unwrap();
        root.draw(&Polygon::new(
            vec![(1, 1), (30, 2), (15, 40)],
            BLUE.mix(0.25),
        ))
        .unwrap();
        root.draw(&PathElement::new(vec![(0, 0), (9, 9), (-3, 4)], RED))
            .unwrap();
        root.draw(&Pixel::new((3, 4), BLACK)).unwrap();
        root.draw(&Pixel::new((5, 4), TRANSPARENT)).unwrap();
        root.draw(&PathElement::new(vec![(0, 0), (1, 1)], TRANSPARENT))
            .unwrap();
        root.present().unwrap();
    }

    /// The SVG writer (svg.rs) writes the document plotters' own `SVGBackend` writes, byte
    /// for byte: the run's figures with lines, markers, log axes and markup in the labels,
    /// and every other primitive.
    #[test]
    fn svg_matches_plotters_svg() {
        let reference = |fig: &Figure| {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, fig.size).into_drawing_area();
                draw_figure(root, fig).unwrap();
            }
            svg
        };
        let pts: Vec<(f64, f64)> = (0..700)
            .map(|k| (k as f64 / 24.0, (k as f64 * 0.05).sin() * 3e-4))
            .collect();
        let figures = [
            Figure::new(
                "Fig. <4.2> & \"friends\"",
                vec![
                    Chart::new(
                        "(a) speed",
                        "t (days)",
                        "v (km/h)",
                        vec![Series::line("v's", pts.clone())],
                    ),
                    Chart::new(
                        "(b)",
                        "t",
                        "α (mrad)",
                        vec![
                            Series::line("one", pts.clone()),
                            Series::marked("two", pts[..40].to_vec()),
                        ],
                    ),
                    Chart::new("(c) empty", "x", "y", vec![]),
                ],
            ),
            Figure::new(
                "log",
                vec![Chart::new(
                    "log–log",
                    "rtol",
                    "error",
                    vec![Series::marked(
                        "bdf",
                        vec![(1e-4, 3e-3), (1e-6, 2e-5), (1e-8, 0.0), (1e-10, 1e-9)],
                    )],
                )
                .log(true, true)],
            ),
        ];
        for fig in &figures {
            let ours = fig.to_svg().unwrap();
            assert_eq!(ours, reference(fig), "figure {}", fig.title);
        }
        let mut theirs = String::new();
        primitives(SVGBackend::with_string(&mut theirs, (400, 300)).into_drawing_area());
        let mut ours = String::new();
        primitives(svg::SvgWriter::new(&mut ours, (400, 300)).into_drawing_area());
        assert!(ours.contains("rotate(270, ") && ours.contains("font-style=\"italic\""));
        assert_eq!(ours, theirs);
        // A document not presented is closed when the backend is dropped, as plotters' is.
        let mut theirs = String::new();
        drop(SVGBackend::with_string(&mut theirs, (10, 10)));
        let mut ours = String::new();
        drop(svg::SvgWriter::new(&mut ours, (10, 10)));
        assert_eq!(ours, theirs);
    }
}
