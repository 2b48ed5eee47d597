//! Files written whole or not at all: a temporary file beside each target, synced, then
//! renamed; a set renamed only when every file of it is synced.

use super::signals::{check_interrupted, WritePhase};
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
/// A signal caught meanwhile ([`catch_signals`](super::catch_signals)) stops it between its
/// steps.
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::ErrorKind;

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
