//! Output files: written whole or not at all (temporary file in the same folder, then rename),
//! SI units in every column and key name.

mod svg;

use crate::model::PanelSpec;
use crate::run::Table;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

/// The signals a write phase defers: SIGINT (Ctrl-C) and SIGTERM.
const DEFERRED_SIGNALS: [i32; 2] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

/// The process's signal state once [`catch_signals`] has run: the last signal caught, whether
/// one now ends the process at once (no write phase open), and the open write phases.
struct Signals {
    caught: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    exit_at_once: std::sync::Arc<std::sync::atomic::AtomicBool>,
    writers: std::sync::Mutex<usize>,
}

static SIGNALS: std::sync::OnceLock<Signals> = std::sync::OnceLock::new();

/// Catches SIGINT and SIGTERM for the rest of the process (the command line calls this; a
/// library caller such as the Python package keeps its own handling). Outside a write phase
/// the signal ends the process at once with exit code 128 + its number (130, 143): nothing
/// temporary exists then. During one (writing an output set or folder) it is only recorded:
/// the writer removes its temporaries, leaves the previous set as it was (or, when the
/// renames had begun, finishes the new one) and returns an error of kind
/// [`std::io::ErrorKind::Interrupted`]; the caller then exits with [`interrupted`]'s code.
pub fn catch_signals() -> std::io::Result<()> {
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    use std::sync::Arc;
    let mut first = false;
    let signals = SIGNALS.get_or_init(|| {
        first = true;
        Signals {
            caught: Arc::new(AtomicUsize::new(0)),
            exit_at_once: Arc::new(AtomicBool::new(true)),
            writers: std::sync::Mutex::new(0),
        }
    });
    if first {
        for sig in DEFERRED_SIGNALS {
            signal_hook::flag::register_usize(sig, signals.caught.clone(), sig as usize)?;
            signal_hook::flag::register_conditional_shutdown(
                sig,
                128 + sig,
                signals.exit_at_once.clone(),
            )?;
        }
    }
    Ok(())
}

/// The exit code (128 + the signal's number: 130 for SIGINT, 143 for SIGTERM) and name of a
/// signal caught during a write phase, if one was.
pub fn interrupted() -> Option<(u8, &'static str)> {
    let sig = SIGNALS
        .get()?
        .caught
        .load(std::sync::atomic::Ordering::SeqCst);
    match i32::try_from(sig).ok()? {
        signal_hook::consts::SIGINT => Some((130, "SIGINT")),
        signal_hook::consts::SIGTERM => Some((143, "SIGTERM")),
        _ => None,
    }
}

/// An `Interrupted` error when a signal was caught ([`catch_signals`]).
fn check_interrupted() -> std::io::Result<()> {
    match interrupted() {
        Some((_, name)) => Err(std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            format!("interrupted by {name}"),
        )),
        None => Ok(()),
    }
}

/// A write phase: while one is open, SIGINT and SIGTERM are recorded instead of ending the
/// process ([`catch_signals`]); phases nest (a folder's set within the folder's write).
struct WritePhase(());

impl WritePhase {
    fn enter() -> Self {
        if let Some(s) = SIGNALS.get() {
            let mut n = s.writers.lock().unwrap_or_else(|e| e.into_inner());
            *n += 1;
            s.exit_at_once
                .store(false, std::sync::atomic::Ordering::SeqCst);
        }
        Self(())
    }
}

impl Drop for WritePhase {
    fn drop(&mut self) {
        if let Some(s) = SIGNALS.get() {
            let mut n = s.writers.lock().unwrap_or_else(|e| e.into_inner());
            *n = n.saturating_sub(1);
            if *n == 0 {
                s.exit_at_once
                    .store(true, std::sync::atomic::Ordering::SeqCst);
            }
        }
    }
}

/// How long a writer waits for another process's lock on the same output folder before it
/// gives up naming the holder (a write phase takes seconds at most).
const LOCK_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// An advisory lock (`flock`) on the lock file beside an output folder, `.NAME.lock`, held
/// for one write: two processes writing into one folder write one after the other. The file
/// holds the holder's process id and command line; it is removed on release (a lock taken
/// on a file that was removed meanwhile is taken again on the new one).
#[derive(Debug)]
struct FolderLock {
    path: std::path::PathBuf,
    _file: std::fs::File,
}

impl FolderLock {
    /// Locks the folder `dir` (which need not exist; its parent does), waiting up to
    /// [`LOCK_WAIT`]; then an error of kind `WouldBlock` naming the holder.
    ///
    /// With `inside`, a parent folder where the lock file cannot be made (not writable: `--out
    /// .` in a home folder) puts it in the folder itself, as `.space-elevator.lock`.
    fn acquire(dir: &Path, inside: bool) -> std::io::Result<Self> {
        use std::os::unix::fs::MetadataExt;
        let mut path = lock_path(dir)?;
        let started = std::time::Instant::now();
        loop {
            if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.file_type().is_file()) {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!(
                        "{} (the lock file of --out {}) is not a regular file; remove it",
                        path.display(),
                        dir.display()
                    ),
                ));
            }
            let opened = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path);
            let mut file = match opened {
                Ok(f) => f,
                Err(e)
                    if inside
                        && matches!(
                            e.kind(),
                            std::io::ErrorKind::PermissionDenied
                                | std::io::ErrorKind::ReadOnlyFilesystem
                        )
                        && dir.is_dir()
                        && path.parent() != Some(dir) =>
                {
                    path = dir.join(".space-elevator.lock");
                    continue;
                }
                Err(e) => return Err(e),
            };
            match file.try_lock() {
                Ok(()) => {
                    let same = match (file.metadata(), std::fs::symlink_metadata(&path)) {
                        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
                        _ => false,
                    };
                    if !same {
                        continue;
                    }
                    let holder = format!(
                        "process {} ({})\n",
                        std::process::id(),
                        std::env::args().collect::<Vec<_>>().join(" ")
                    );
                    file.set_len(0)?;
                    file.write_all(holder.as_bytes())?;
                    return Ok(Self { path, _file: file });
                }
                Err(std::fs::TryLockError::WouldBlock) => {
                    check_interrupted()?;
                    if started.elapsed() >= LOCK_WAIT {
                        let holder = std::fs::read_to_string(&path).unwrap_or_default();
                        let holder = holder.trim();
                        return Err(std::io::Error::new(
                            std::io::ErrorKind::WouldBlock,
                            format!(
                                "--out {} is being written by {} (lock {}); waited {} s: \
                                 write into another folder or wait until it has finished",
                                dir.display(),
                                if holder.is_empty() {
                                    "another process"
                                } else {
                                    holder
                                },
                                path.display(),
                                LOCK_WAIT.as_secs()
                            ),
                        ));
                    }
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(e),
            }
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still locked: whoever opened it meanwhile finds it gone once locked.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The lock file of the folder `dir`: `.NAME.lock` beside it, after the folder's real path
/// (or its parent's, when it does not exist yet), so that two paths to one folder share it.
fn lock_path(dir: &Path) -> std::io::Result<std::path::PathBuf> {
    let real = match std::fs::canonicalize(dir) {
        Ok(p) => p,
        Err(_) => {
            let (parent, name) = folder_and_name(dir, "output");
            std::fs::canonicalize(parent)?.join(name)
        }
    };
    match (real.parent(), real.file_name().and_then(|n| n.to_str())) {
        (Some(parent), Some(name)) => Ok(parent.join(format!(".{name}.lock"))),
        _ => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "--out {} has no parent folder for its lock file (choose a folder below /)",
                dir.display()
            ),
        )),
    }
}

/// Whether an error of [`write_folder_set`] or [`write_folder`] is the caller's path or a
/// busy folder (exit 2) rather than a failure to write.
pub fn is_usage_error(e: &std::io::Error) -> bool {
    use std::io::ErrorKind::*;
    matches!(
        e.kind(),
        InvalidInput | DirectoryNotEmpty | NotADirectory | WouldBlock
    )
}

/// Writes the set `files` (name, bytes) into the existing folder `dir` as one commit, under
/// the folder's lock: every file whole beside its target first ([`write_set_atomic`]), then
/// renamed into place, and the files the folder's previous manifest listed that this set
/// does not write removed. `manifest` names the set's file (one of `files`, JSON) whose
/// `"files"` array lists the set's names; the previous one is read before it is replaced
/// (without a manifest nothing is removed).
/// Only plain names of regular files are ever removed. Returns the names removed.
///
/// A signal ([`catch_signals`]) before the renames leaves the previous set as it was and
/// nothing temporary; from the first rename on, the commit is finished.
pub fn write_folder_set(
    dir: &Path,
    files: &[(&str, &[u8])],
    manifest: Option<&str>,
) -> std::io::Result<Vec<String>> {
    let _phase = WritePhase::enter();
    let _lock = FolderLock::acquire(dir, true)?;
    let listed = |bytes: &[u8]| -> Vec<String> {
        serde_json::from_slice::<serde_json::Value>(bytes)
            .ok()
            .and_then(|v| {
                v.get("files")?
                    .as_array()?
                    .iter()
                    .map(|n| n.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    };
    // A manifest is a few kB: anything else there (not a regular file, over 16 MB) lists
    // nothing.
    let previous = manifest
        .map(|m| dir.join(m))
        .filter(|p| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_file() && m.len() <= 16 << 20))
        .and_then(|p| std::fs::read(p).ok())
        .map(|b| listed(&b))
        .unwrap_or_default();
    let paths: Vec<std::path::PathBuf> = files.iter().map(|(n, _)| dir.join(n)).collect();
    let set: Vec<(&Path, &[u8])> = paths
        .iter()
        .zip(files)
        .map(|(p, (_, b))| (p.as_path(), *b))
        .collect();
    write_set_atomic(&set)?;
    let plain =
        |n: &str| !n.is_empty() && !n.starts_with('.') && !n.contains('/') && !n.contains('\0');
    let mut removed = Vec::new();
    for stale in previous
        .iter()
        .filter(|n| plain(n) && !files.iter().any(|(f, _)| f == n))
    {
        let path = dir.join(stale);
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_file())
            && std::fs::remove_file(&path).is_ok()
        {
            removed.push(stale.clone());
        }
    }
    Ok(removed)
}

/// Writes `files` (name, bytes) as the whole content of the folder `dir`, under the folder's
/// lock: into a hidden temporary folder beside it, which then takes `dir`'s place. Without
/// `replace`, `dir` must be absent or empty, checked by the rename itself (a folder that is
/// not empty by then is refused, kind `DirectoryNotEmpty`, and left as it was); with it, an
/// existing `dir` is moved aside, the new one renamed into place and the old one removed.
/// A failure or a signal ([`catch_signals`]) before the renames leaves `dir` as it was and
/// nothing temporary; from the first rename on, the replacement is finished.
pub fn write_folder(dir: &Path, files: &[(&str, &[u8])], replace: bool) -> std::io::Result<()> {
    let _phase = WritePhase::enter();
    let (parent, name) = folder_and_name(dir, "output");
    std::fs::create_dir_all(parent)?;
    let _lock = FolderLock::acquire(dir, false)?;
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    // Removes the temporary folder on an error and on a panic alike.
    struct Cleanup<'a>(&'a Path);
    impl Drop for Cleanup<'_> {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(self.0);
        }
    }
    let _cleanup = Cleanup(&tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir(&tmp)?;
    let paths: Vec<std::path::PathBuf> = files.iter().map(|(n, _)| tmp.join(n)).collect();
    let set: Vec<(&Path, &[u8])> = paths
        .iter()
        .zip(files)
        .map(|(p, (_, b))| (p.as_path(), *b))
        .collect();
    write_set_atomic(&set)?;
    check_interrupted()?;
    let not_empty = |e: std::io::Error| {
        if matches!(
            e.kind(),
            std::io::ErrorKind::DirectoryNotEmpty | std::io::ErrorKind::AlreadyExists
        ) {
            std::io::Error::new(
                std::io::ErrorKind::DirectoryNotEmpty,
                format!(
                    "--out {} is a folder that is not empty; choose a new folder or pass --force to replace it whole",
                    dir.display()
                ),
            )
        } else {
            e
        }
    };
    let is_dir = std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir());
    if replace && is_dir {
        std::fs::rename(dir, &old)?;
        if let Err(e) = std::fs::rename(&tmp, dir) {
            let _ = std::fs::rename(&old, dir);
            return Err(e);
        }
        // The new folder is in place; the old one goes (a failure here leaves it hidden
        // beside, never in the way).
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    } else {
        // rename(2) replaces an empty folder and refuses one that is not: the emptiness
        // check and the rename are one step.
        std::fs::rename(&tmp, dir).map_err(not_empty)
    }
}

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
///
/// The files are written and synced concurrently, one thread each (the last on the calling
/// thread; a set of more than [`CONCURRENT_SYNCS`] files in at most that many groups): each temporary
/// file still gets its own `fsync` (data and inode) before any rename, as when they were
/// synced one after the other, so a crash after a rename finds that file whole; only the
/// device's waits overlap (what that gains and costs: docs/benchmarks.md, "The run's fixed
/// cost"). The renames start only after every write and sync has returned, and none if any
/// failed. Where a thread cannot be started its files are written on the calling thread.
pub fn write_set_atomic(files: &[(&Path, &[u8])]) -> std::io::Result<()> {
    let _phase = WritePhase::enter();
    check_interrupted()?;
    let targets = files
        .iter()
        .map(|(p, _)| regular_target(p))
        .collect::<std::io::Result<Vec<_>>>()?;
    let temps: Vec<std::path::PathBuf> = targets
        .iter()
        .enumerate()
        .map(|(k, target)| temporary_path(target, k))
        .collect();
    let jobs: Vec<(&Path, &[u8])> = temps
        .iter()
        .zip(files)
        .map(|(tmp, (_, bytes))| (tmp.as_path(), *bytes))
        .collect();
    // Removes the temporary files on an error and on a panic (unwinding) alike.
    struct Cleanup<'a> {
        temps: &'a [std::path::PathBuf],
        armed: bool,
    }
    impl Drop for Cleanup<'_> {
        fn drop(&mut self) {
            if self.armed {
                for tmp in self.temps {
                    let _ = std::fs::remove_file(tmp);
                }
            }
        }
    }
    let mut cleanup = Cleanup {
        temps: &temps,
        armed: true,
    };
    // A signal caught while the files were written stops the set before its first rename.
    let result = write_synced_concurrently(&jobs)
        .and_then(|()| check_interrupted())
        .and_then(|()| {
            targets
                .iter()
                .zip(&temps)
                .try_for_each(|(target, tmp)| std::fs::rename(tmp, target))
        });
    cleanup.armed = result.is_err();
    result
}

/// The folder `target` is in (`.` for a bare name) and its file name (`fallback` when it has
/// none in UTF-8): where and under what name a hidden temporary beside it goes.
pub(crate) fn folder_and_name<'a>(target: &'a Path, fallback: &'a str) -> (&'a Path, &'a str) {
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(fallback);
    (dir, name)
}

/// The temporary file beside `target` for the `k`-th file of a set: hidden, named after the
/// target, the process and `k` (so two targets of one set never share one).
fn temporary_path(target: &Path, k: usize) -> std::path::PathBuf {
    let (dir, name) = folder_and_name(target, "output");
    dir.join(format!(".{name}.tmp-{}-{k}", std::process::id()))
}

/// Creates `path`, writes `bytes` and syncs the file (data and metadata) to the device.
/// A signal caught meanwhile ([`catch_signals`]) stops it between its steps.
fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    check_interrupted()?;
    let mut f = std::fs::File::create(path)?;
    // In pieces, so that a signal stops a large file soon.
    for piece in bytes.chunks(8 << 20) {
        f.write_all(piece)?;
        check_interrupted()?;
    }
    f.sync_all()
}

/// At most this many files of a set are synced at once (a run's set has 4 or 9; `reproduce`
/// writes dozens, which then go in this many groups, each synced one after the other).
const CONCURRENT_SYNCS: usize = 8;

/// [`write_synced`] for every job, concurrently (in at most [`CONCURRENT_SYNCS`] groups of
/// consecutive jobs); the first error (in the jobs' order) once all have returned.
fn write_synced_concurrently(jobs: &[(&Path, &[u8])]) -> std::io::Result<()> {
    let in_turn = |group: &[(&Path, &[u8])]| -> std::io::Result<()> {
        group
            .iter()
            .try_for_each(|&(path, bytes)| write_synced(path, bytes))
    };
    let per_group = jobs.len().div_ceil(CONCURRENT_SYNCS).max(1);
    let groups: Vec<&[(&Path, &[u8])]> = jobs.chunks(per_group).collect();
    let Some((last, others)) = groups.split_last() else {
        return Ok(());
    };
    std::thread::scope(|scope| {
        let started: Vec<_> = others
            .iter()
            .map(|&group| {
                std::thread::Builder::new()
                    .name("write-output".into())
                    .spawn_scoped(scope, move || in_turn(group))
                    .map_err(|_| group)
            })
            .collect();
        let last = in_turn(last);
        let mut results: Vec<std::io::Result<()>> = started
            .into_iter()
            .map(|group| match group {
                Ok(handle) => handle.join().unwrap_or_else(|_| {
                    Err(std::io::Error::other(
                        "the thread writing an output file panicked",
                    ))
                }),
                // No thread: written here, after the others.
                Err(group) => in_turn(group),
            })
            .collect();
        results.push(last);
        results.into_iter().collect()
    })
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

    /// A set with one file that cannot be written (its folder is missing) replaces nothing
    /// and leaves no temporary file behind, whichever thread the failure was on; a set that
    /// can be written is written whole, temporaries gone.
    #[test]
    fn write_set_is_all_or_nothing() {
        let dir = tempfile::tempdir().unwrap();
        // More files than CONCURRENT_SYNCS: the threads then sync groups of two.
        let names: Vec<std::path::PathBuf> = (0..10)
            .map(|k| dir.path().join(format!("f{k}.txt")))
            .collect();
        for p in &names {
            std::fs::write(p, b"old").unwrap();
        }
        let missing = dir.path().join("missing").join("x.txt");
        let bytes = vec![7u8; 200_000];
        for bad in [0, 3, 7, 10] {
            let mut set: Vec<(&Path, &[u8])> =
                names.iter().map(|p| (p.as_path(), &bytes[..])).collect();
            set.insert(bad, (missing.as_path(), b"x"));
            let e = write_set_atomic(&set).unwrap_err();
            assert_eq!(e.kind(), ErrorKind::NotFound, "{e}");
            for p in &names {
                assert_eq!(std::fs::read(p).unwrap(), b"old", "{}", p.display());
            }
            assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 10);
        }
        // A target that is a folder is refused before anything is written.
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let set = [(names[0].as_path(), &b"new"[..]), (sub.as_path(), b"new")];
        let e = write_set_atomic(&set).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidInput, "{e}");
        assert_eq!(std::fs::read(&names[0]).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 11);
        let set: Vec<(&Path, &[u8])> = names.iter().map(|p| (p.as_path(), &bytes[..])).collect();
        write_set_atomic(&set).unwrap();
        for p in &names {
            assert_eq!(std::fs::read(p).unwrap(), bytes);
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 11);
        write_set_atomic(&[]).unwrap();
    }

    /// A folder's set: the files the previous manifest lists and the new set does not write
    /// are removed with the commit (plain names of regular files only); the lock file is
    /// gone afterwards.
    #[test]
    fn a_folder_set_removes_what_the_previous_manifest_listed_only() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("d");
        std::fs::create_dir(&d).unwrap();
        let manifest =
            |names: &[&str]| serde_json::to_vec(&serde_json::json!({ "files": names })).unwrap();
        let first = manifest(&["a.csv", "b.csv", "m.json", "../x", ".hidden"]);
        let set: [(&str, &[u8]); 3] = [("a.csv", b"1"), ("b.csv", b"2"), ("m.json", &first)];
        assert!(write_folder_set(&d, &set, Some("m.json"))
            .unwrap()
            .is_empty());
        std::fs::write(d.join(".hidden"), "h").unwrap();
        std::fs::write(dir.path().join("x"), "outside").unwrap();
        std::fs::write(d.join("mine.txt"), "user").unwrap();
        let second = manifest(&["a.csv", "m.json"]);
        let set: [(&str, &[u8]); 2] = [("a.csv", b"3"), ("m.json", &second)];
        let removed = write_folder_set(&d, &set, Some("m.json")).unwrap();
        assert_eq!(removed, ["b.csv"]);
        let mut left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, [".hidden", "a.csv", "m.json", "mine.txt"]);
        assert!(dir.path().join("x").exists());
        let mut beside: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        beside.sort();
        assert_eq!(beside, ["d", "x"], "no lock file left");
    }

    /// A whole folder: written into an absent or empty one; one that is not empty is refused
    /// (kind DirectoryNotEmpty, a usage error) and kept unless replaced; nothing beside it.
    #[test]
    fn a_whole_folder_refuses_a_folder_that_is_not_empty_unless_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("o");
        write_folder(&d, &[("a", b"1")], false).unwrap();
        let e = write_folder(&d, &[("b", b"2")], false).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::DirectoryNotEmpty, "{e}");
        assert!(
            is_usage_error(&e) && e.to_string().contains("--force"),
            "{e}"
        );
        assert_eq!(std::fs::read(d.join("a")).unwrap(), b"1");
        write_folder(&d, &[("b", b"2")], true).unwrap();
        assert!(!d.join("a").exists() && d.join("b").exists());
        let empty = dir.path().join("e");
        std::fs::create_dir(&empty).unwrap();
        write_folder(&empty, &[("c", b"3")], false).unwrap();
        assert_eq!(std::fs::read(empty.join("c")).unwrap(), b"3");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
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
