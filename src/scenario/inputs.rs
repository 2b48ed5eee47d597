//! Reading scenario files: the size limit, and the record of the inputs read in this process,
//! which an output must not replace.

use super::ScenarioError;
use std::path::Path;

/// Largest scenario file read (bytes): 16 MiB, a thousand times the largest scenario shipped.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// The files [`read_text`] has read in this process: (device, inode, path as given). An output
/// that is one of them would destroy an input, and the command-line writers refuse it.
static INPUTS_READ: std::sync::Mutex<Vec<(u64, u64, std::path::PathBuf)>> =
    std::sync::Mutex::new(Vec::new());

/// The (device, inode) of a regular file at `path`, if it is one (links followed).
pub fn file_identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| (m.dev(), m.ino()))
}

/// The input file read by [`read_text`] that `path` is (the same device and inode, through any
/// link or other spelling), as it was named when read; `None` if `path` is none of them.
pub fn input_read_at(path: &Path) -> Option<std::path::PathBuf> {
    let id = file_identity(path)?;
    INPUTS_READ
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(dev, ino, _)| (*dev, *ino) == id)
        .map(|(_, _, p)| p.clone())
}

/// Records `path` (a regular file) among the inputs an output must not replace: what
/// [`read_text`] does for every file it reads, for a reader of its own.
pub fn record_input(path: &Path) {
    if let Some((dev, ino)) = file_identity(path) {
        INPUTS_READ
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((dev, ino, path.to_path_buf()));
    }
}

/// Forgets the inputs [`read_text`] recorded: a new command in the same process (the Python
/// package runs several) starts with none.
pub fn forget_inputs() {
    INPUTS_READ
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clear();
}

/// Reads a scenario file's text, at most [`MAX_SCENARIO_BYTES`], and records it among the
/// inputs an output must not replace ([`input_read_at`]).
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    record_input(path);
    {
        use std::io::Read;
        let io = |source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        };
        // At most MAX_SCENARIO_BYTES (+1 to tell a larger input): `/dev/zero` or a mistyped
        // path to a data file must not exhaust memory. Pipes such as /dev/stdin still work.
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_string(&mut text))
            .map_err(io)?;
        if text.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(io(std::io::Error::other(format!(
                "larger than the limit of {} MiB for scenario files",
                MAX_SCENARIO_BYTES >> 20
            ))));
        }
        Ok(text)
    }
}
