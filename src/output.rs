//! Output files: written whole or not at all (temporary file in the same folder, then rename),
//! SI units in every column and key name.

use crate::model::PanelSpec;
use crate::run::Table;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file next to it, flushed and synced, then
/// renamed over `path`. A failure leaves any previous file untouched.
///
/// Only regular files are ever replaced: if `path` exists and is a directory, a device (e.g.
/// `/dev/null`), a fifo or a socket, nothing is written and the error has kind
/// [`std::io::ErrorKind::InvalidInput`] (the caller's path was wrong, not the run). A symbolic
/// link to a regular file is followed: the file it points to is replaced and the link kept; a
/// link to anything else, or to nothing, is refused the same way.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_set_atomic(&[(path, bytes)])
}

/// Writes a set of files as a set: each is written to a temporary file beside its target,
/// flushed and synced, and only when every one is written whole are they renamed into place.
/// A failure (a full disk, a target that is not a regular file, as [`write_atomic`] refuses)
/// leaves every previous file untouched and no temporary file behind.
pub fn write_set_atomic(files: &[(&Path, &[u8])]) -> std::io::Result<()> {
    let mut written: Vec<(std::path::PathBuf, std::path::PathBuf)> = Vec::new();
    let result = (|| {
        let targets = files
            .iter()
            .map(|(p, _)| regular_target(p))
            .collect::<std::io::Result<Vec<_>>>()?;
        for (target, (_, bytes)) in targets.into_iter().zip(files) {
            let dir = target
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let name = target
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("output");
            let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
            written.push((tmp.clone(), target.clone()));
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()?;
        }
        for (tmp, target) in &written {
            std::fs::rename(tmp, target)?;
        }
        Ok(())
    })();
    if result.is_err() {
        for (tmp, _) in &written {
            let _ = std::fs::remove_file(tmp);
        }
    }
    result
}

/// Whether `write_atomic(path, …)` would accept `path` (the same refusal, kind
/// `InvalidInput`), to check an output path before a long computation.
pub fn check_replaceable(path: &Path) -> std::io::Result<()> {
    regular_target(path).map(|_| ())
}

/// The file `write_atomic` may replace for `path`: `path` itself when it is absent or a
/// regular file, the target of a symbolic link to a regular file; anything else is refused.
fn regular_target(path: &Path) -> std::io::Result<std::path::PathBuf> {
    let refuse = |what: &str| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} is {what}, not a regular file; refusing to replace it (choose a file path)",
                path.display()
            ),
        )
    };
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(path.to_path_buf()),
        Err(e) => return Err(e),
    };
    let (meta, target) = if meta.file_type().is_symlink() {
        match std::fs::canonicalize(path) {
            Ok(t) => (std::fs::metadata(&t)?, t),
            Err(_) => return Err(refuse("a symbolic link to a missing file")),
        }
    } else {
        (meta, path.to_path_buf())
    };
    let ft = meta.file_type();
    if ft.is_file() {
        return Ok(target);
    }
    use std::os::unix::fs::FileTypeExt;
    Err(refuse(if ft.is_dir() {
        "a directory"
    } else if ft.is_char_device() || ft.is_block_device() {
        "a device"
    } else if ft.is_fifo() {
        "a fifo"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }))
}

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

    /// The figure as SVG.
    pub fn to_svg(&self) -> Result<String, String> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, self.size).into_drawing_area();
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
    use std::io::ErrorKind;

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

    #[test]
    fn write_atomic_replaces_regular_files_and_follows_links_to_them() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.txt");
        write_atomic(&file, b"one").unwrap();
        write_atomic(&file, b"two").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"two");
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink(&file, &link).unwrap();
        write_atomic(&link, b"three").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&file).unwrap(), b"three");
    }

    #[test]
    fn write_atomic_refuses_non_regular_files() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let dangling = dir.path().join("dangling");
        std::os::unix::fs::symlink(dir.path().join("missing"), &dangling).unwrap();
        let to_dir = dir.path().join("to_dir");
        std::os::unix::fs::symlink(&sub, &to_dir).unwrap();
        for (path, what) in [
            (sub.as_path(), "a directory"),
            (dangling.as_path(), "missing file"),
            (to_dir.as_path(), "a directory"),
            (Path::new("/dev/null"), "a device"),
        ] {
            let e = write_atomic(path, b"x").unwrap_err();
            assert_eq!(e.kind(), ErrorKind::InvalidInput, "{e}");
            let m = e.to_string();
            assert!(
                m.contains(&path.display().to_string()) && m.contains(what),
                "{m}"
            );
        }
        assert!(sub.is_dir());
        use std::os::unix::fs::FileTypeExt;
        let null = std::fs::metadata("/dev/null").unwrap();
        assert!(null.file_type().is_char_device());
        // Nothing was left behind next to the refused paths.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }
}
