//! Signals during writes: SIGINT and SIGTERM end the process at once outside a write phase
//! and are deferred within one.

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
pub(super) fn check_interrupted() -> std::io::Result<()> {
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
pub(super) struct WritePhase(());

impl WritePhase {
    pub(super) fn enter() -> Self {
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
