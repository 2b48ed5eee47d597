//! The output folder: its check before anything is computed, the report's files and their
//! writing as one set.

use super::Report;
use crate::output::Figure;
use std::path::Path;

/// How [`write_report`] treats an existing output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse a non-empty folder.
    Refuse,
    /// Replace it whole.
    Replace,
}

/// Why the output folder was not written: the user's path (`usage`) or a failure.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct WriteError {
    pub usage: bool,
    pub message: String,
}

/// The files every report folder holds ([`report_files`]): a folder without them is not a
/// previous report, and `--force` does not replace it.
pub const REPORT_MARKERS: [&str; 2] = ["report.md", "report.json"];

/// Checks that `dir` may be written (absent, an empty folder, or with [`Existing::Replace`]
/// a folder holding a previous report, [`REPORT_MARKERS`]) before anything is computed.
pub fn check_out_dir(dir: &Path, existing: Existing) -> Result<(), WriteError> {
    let usage = |m: String| WriteError {
        usage: true,
        message: m,
    };
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(usage(format!("--out {}: {e}", dir.display()))),
        Ok(m) if m.file_type().is_symlink() => Err(usage(format!(
            "--out {} is a symbolic link{}: the report replaces its folder whole, which would \
             replace the link, not the folder it points to; give the folder's own path",
            dir.display(),
            std::fs::canonicalize(dir).map_or(" to nothing".to_string(), |t| format!(
                " to {}",
                t.display()
            ))
        ))),
        Ok(m) if !m.is_dir() => Err(usage(format!(
            "--out {} exists and is not a folder (the outputs are a set of files in a folder)",
            dir.display()
        ))),
        Ok(_) => {
            let empty = std::fs::read_dir(dir)
                .map_err(|e| usage(format!("--out {}: {e}", dir.display())))?
                .next()
                .is_none();
            let previous_report = REPORT_MARKERS.iter().all(|f| dir.join(f).is_file());
            if empty || (existing == Existing::Replace && previous_report) {
                Ok(())
            } else if existing == Existing::Replace {
                Err(usage(format!(
                    "--out {} holds no previous report (no {}): --force replaces only a folder \
                     a report was written into, or an empty one; choose a new folder",
                    dir.display(),
                    REPORT_MARKERS.join(" and ")
                )))
            } else {
                Err(usage(format!(
                    "--out {} is a folder that is not empty; choose a new folder or pass --force to replace it whole",
                    dir.display()
                )))
            }
        }
    }
}

/// The files of a report: each figure as SVG (and PNG when `png`), report.md and report.json.
/// The figures are drawn on the available cores (rasterising is the slow part).
pub fn report_files(report: &Report, png: bool) -> Result<Vec<(String, Vec<u8>)>, String> {
    let plots: Vec<&(String, Figure)> = report.items.iter().flat_map(|i| &i.plots).collect();
    let draw = |(stem, fig): &(String, Figure)| -> Result<Vec<(String, Vec<u8>)>, String> {
        let svg = fig.to_svg()?;
        let mut out = Vec::new();
        if png {
            out.push((format!("{stem}.png"), crate::output::svg_to_png(&svg)?));
        }
        out.insert(0, (format!("{stem}.svg"), svg.into_bytes()));
        Ok(out)
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = plots.len().div_ceil(threads).max(1);
    let drawn: Vec<Result<Vec<_>, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = plots
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(|p| draw(p)).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| {
                h.join()
                    .unwrap_or_else(|_| vec![Err("a plot panicked".into())])
            })
            .collect()
    });
    let mut files = Vec::new();
    for d in drawn {
        files.extend(d?);
    }
    files.push(("report.md".into(), report.to_markdown().into_bytes()));
    let json = serde_json::to_vec_pretty(report).map_err(|e| e.to_string())?;
    files.push(("report.json".into(), json));
    Ok(files)
}

/// Writes the report's files into `dir` as one set ([`crate::output::write_folder`]: under the
/// folder's lock, into a temporary folder beside `dir` that is then renamed into place; an
/// existing `dir`, when allowed, is moved aside first and removed after; without
/// [`Existing::Replace`] the rename itself refuses a folder that is not empty). A failure or
/// a signal leaves any previous `dir` as it was.
pub fn write_report(
    dir: &Path,
    report: &Report,
    existing: Existing,
    png: bool,
) -> Result<Vec<String>, WriteError> {
    check_out_dir(dir, existing)?;
    let failed = |m: String| WriteError {
        usage: false,
        message: m,
    };
    let files = report_files(report, png).map_err(|e| failed(format!("plot: {e}")))?;
    let set: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    crate::output::write_folder(dir, &set, existing == Existing::Replace).map_err(|e| {
        WriteError {
            usage: crate::output::is_usage_error(&e),
            message: format!("cannot write {} (nothing was replaced): {e}", dir.display()),
        }
    })?;
    Ok(files.into_iter().map(|(n, _)| n).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_empty_folder_is_refused_unless_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("o");
        assert!(check_out_dir(&out, Existing::Refuse).is_ok());
        std::fs::create_dir(&out).unwrap();
        assert!(check_out_dir(&out, Existing::Refuse).is_ok());
        std::fs::write(out.join("a"), "x").unwrap();
        let e = check_out_dir(&out, Existing::Refuse).unwrap_err();
        assert!(e.usage && e.message.contains("--force"), "{e}");
        let e = check_out_dir(&out, Existing::Replace).unwrap_err();
        assert!(e.usage && e.message.contains("no previous report"), "{e}");
        for f in REPORT_MARKERS {
            std::fs::write(out.join(f), "x").unwrap();
        }
        assert!(check_out_dir(&out, Existing::Replace).is_ok());
        let e = check_out_dir(&out.join("a"), Existing::Replace).unwrap_err();
        assert!(e.usage && e.message.contains("not a folder"), "{e}");
    }
}
