//! A folder written as one commit: a set of files into an existing folder, or a whole
//! folder that takes another's place, each under the folder's lock.

use super::atomic::{folder_and_name, write_set_atomic};
use super::signals::{check_interrupted, WritePhase};
use std::io::Write;
use std::path::Path;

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
/// Only a manifest that names the version of this tool that wrote it counts, and only plain
/// names of regular files of the kinds the tool writes (`.csv`, `.svg`, `.json`, `.png`) are
/// ever removed. Returns the names removed.
///
/// A signal ([`catch_signals`](super::catch_signals)) before the renames leaves the previous
/// set as it was and nothing temporary; from the first rename on, the commit is finished.
pub fn write_folder_set(
    dir: &Path,
    files: &[(&str, &[u8])],
    manifest: Option<&str>,
) -> std::io::Result<Vec<String>> {
    let _phase = WritePhase::enter();
    let _lock = FolderLock::acquire(dir, true)?;
    // Only a manifest this tool wrote (it names the version that wrote it) lists anything.
    let listed = |bytes: &[u8]| -> Vec<String> {
        serde_json::from_slice::<serde_json::Value>(bytes)
            .ok()
            .filter(|v| {
                v.get("space_elevator_version")
                    .is_some_and(|v| v.is_string())
            })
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
    // Plain names of the kinds of file the tool writes (tables, figures, JSON): a manifest
    // that lists anything else (a user's notes) removes nothing of it.
    let plain = |n: &str| {
        !n.is_empty()
            && !n.starts_with('.')
            && !n.contains('/')
            && !n.contains('\0')
            && [".csv", ".svg", ".json", ".png"]
                .iter()
                .any(|e| n.ends_with(e))
    };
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
/// A failure or a signal ([`catch_signals`](super::catch_signals)) before the renames leaves
/// `dir` as it was and nothing temporary; from the first rename on, the replacement is
/// finished.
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::ErrorKind;

    /// A folder's set: the files the previous manifest lists and the new set does not write
    /// are removed with the commit (plain names of regular files only); the lock file is
    /// gone afterwards.
    #[test]
    fn a_folder_set_removes_what_the_previous_manifest_listed_only() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("d");
        std::fs::create_dir(&d).unwrap();
        let manifest = |names: &[&str]| {
            serde_json::to_vec(
                &serde_json::json!({ "files": names, "space_elevator_version": "0" }),
            )
            .unwrap()
        };
        let first = manifest(&["a.csv", "b.csv", "m.json", "../x", ".hidden", "notes.txt"]);
        let set: [(&str, &[u8]); 3] = [("a.csv", b"1"), ("b.csv", b"2"), ("m.json", &first)];
        assert!(write_folder_set(&d, &set, Some("m.json"))
            .unwrap()
            .is_empty());
        std::fs::write(d.join(".hidden"), "h").unwrap();
        std::fs::write(dir.path().join("x"), "outside").unwrap();
        std::fs::write(d.join("mine.txt"), "user").unwrap();
        // A name of a kind the tool never writes stays, though its manifest lists it.
        std::fs::write(d.join("notes.txt"), "user").unwrap();
        let second = manifest(&["a.csv", "m.json"]);
        let set: [(&str, &[u8]); 2] = [("a.csv", b"3"), ("m.json", &second)];
        let removed = write_folder_set(&d, &set, Some("m.json")).unwrap();
        assert_eq!(removed, ["b.csv"]);
        let mut left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [".hidden", "a.csv", "m.json", "mine.txt", "notes.txt"]
        );
        // A manifest this tool did not write lists nothing.
        std::fs::write(d.join("c.csv"), "user").unwrap();
        let foreign = serde_json::to_vec(&serde_json::json!({ "files": ["c.csv"] })).unwrap();
        std::fs::write(d.join("m.json"), &foreign).unwrap();
        let set: [(&str, &[u8]); 2] = [("a.csv", b"4"), ("m.json", &second)];
        assert!(write_folder_set(&d, &set, Some("m.json"))
            .unwrap()
            .is_empty());
        assert!(d.join("c.csv").exists());
        std::fs::remove_file(d.join("c.csv")).unwrap();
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
}
