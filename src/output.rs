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

/// A plot panel: caption, y label and named series.
type Panel<'a> = (&'a str, &'a str, Vec<(String, Vec<f64>)>);

/// The panels a model asks for ([`PanelSpec`]), drawn from its output table against days, as
/// SVG. Series whose column the table lacks are left out.
pub fn run_plot_svg(table: &Table, panels: &[PanelSpec], title: &str) -> Result<String, String> {
    let days = table.column("t_days").unwrap_or_default();
    let drawn: Vec<Panel> = panels
        .iter()
        .map(|p| {
            let series = p
                .series
                .iter()
                .filter_map(|(label, column, scale)| {
                    let v = table.column(column)?;
                    Some((label.clone(), v.iter().map(|x| x * scale).collect()))
                })
                .collect();
            (p.caption.as_str(), p.y_label.as_str(), series)
        })
        .collect();
    draw_panels(title, &days, &drawn)
}

/// Stacked panels of named series against days, as SVG (non-finite values are skipped).
fn draw_panels(title: &str, days: &[f64], panels: &[Panel]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 1000)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| e.to_string())?;
        let areas = root.split_evenly((panels.len(), 1));
        let (d0, d1) = (
            days.first().copied().unwrap_or(0.0),
            days.last().copied().unwrap_or(1.0),
        );
        let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        for (area, (caption, ylabel, lines)) in areas.iter().zip(panels) {
            let (lo, hi) = range(
                lines
                    .iter()
                    .flat_map(|(_, v)| v.iter().copied())
                    .filter(|v| v.is_finite())
                    .chain([0.0]),
            );
            let span = hi - lo;
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(80)
                .caption(*caption, ("sans-serif", 16))
                .build_cartesian_2d(d0..d1, lo..hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t (days)")
                .y_desc(*ylabel)
                .y_label_formatter(&|v| {
                    if v.abs() < 1e-9 * span {
                        "0".to_string()
                    } else if v.abs() >= 1e-2 {
                        format!("{v:.3}")
                    } else {
                        format!("{v:.2e}")
                    }
                })
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, (name, v)) in lines.iter().enumerate() {
                let c = colors[i % colors.len()];
                chart
                    .draw_series(LineSeries::new(
                        days.iter()
                            .zip(v)
                            .filter(|(_, y)| y.is_finite())
                            .map(|(d, y)| (*d, *y)),
                        c,
                    ))
                    .map_err(|e| e.to_string())?
                    .label(name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            }
            if !lines.is_empty() {
                chart
                    .configure_series_labels()
                    .border_style(BLACK)
                    .draw()
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::ErrorKind;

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
