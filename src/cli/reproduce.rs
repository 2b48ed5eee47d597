//! `space-elevator reproduce`: every thesis figure and table the tool covers, in one folder.
use super::Failure;
use space_elevator::reproduce::{check_out_dir, parse_parts, run_parts, write_report, Existing};
use std::path::PathBuf;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct ReproduceArgs {
    /// Folder for the figures (SVG), report.md and report.json, written as one set. It must be
    /// absent or empty, unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Regenerate only these parts (comma-separated): ch2, ch4, ch5, ch6, bench.
    #[arg(long, value_delimiter = ',', value_name = "PART,…")]
    pub only: Vec<String>,
    /// Replace an existing, non-empty --out folder whole.
    #[arg(long)]
    pub force: bool,
    /// Also write each figure as PNG beside its SVG.
    #[arg(long)]
    pub png: bool,
    /// Threads for independent items (default: the available cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

pub fn run(args: ReproduceArgs) -> Result<(), Failure> {
    let parts =
        parse_parts(&args.only).map_err(|e| Failure::input(anyhow::anyhow!("--only: {e}")))?;
    if args.jobs == Some(0) {
        return Err(Failure::input(anyhow::anyhow!(
            "--jobs must be ≥ 1 (threads), found 0"
        )));
    }
    let existing = if args.force {
        Existing::Replace
    } else {
        Existing::Refuse
    };
    let write_failure = |e: space_elevator::reproduce::WriteError| {
        if e.usage {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    };
    // The folder is checked before anything is computed.
    check_replaceable_folder(&args.out)?;
    check_out_dir(&args.out, existing).map_err(write_failure)?;
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let started = std::time::Instant::now();
    super::note(format_args!(
        "reproduce: parts {} on {threads} thread(s)",
        parts.join(", ")
    ));
    let report = run_parts(&parts, threads, &|line| {
        super::note(format_args!("  {line}"))
    })
    .map_err(Failure::run)?;
    let files = write_report(&args.out, &report, existing, args.png).map_err(write_failure)?;
    let (agree, differ) =
        report
            .items
            .iter()
            .flat_map(|i| &i.quantities)
            .fold((0, 0), |(a, d), q| match q.agrees {
                Some(true) => (a + 1, d),
                Some(false) => (a, d + 1),
                None => (a, d),
            });
    super::note(format_args!(
        "reproduce: {} items, {agree} quantities agree with the thesis, {differ} do not (see the notes), in {:.1} s",
        report.items.len(),
        started.elapsed().as_secs_f64()
    ));
    super::emit(&format!(
        "wrote {} files to {}: {}\n",
        files.len(),
        args.out.display(),
        files.join(", ")
    ))
}

/// The report replaces its folder whole (a folder beside it, then a rename): refused before
/// computing when --out is the current folder or one that contains it (`--out . --force`),
/// the root, or a folder whose parent does not take a new entry.
fn check_replaceable_folder(out: &std::path::Path) -> Result<(), Failure> {
    let refuse = |why: String| {
        Failure::input(anyhow::anyhow!(
            "--out {}: {why}; choose a folder inside the current one, e.g. --out report",
            out.display()
        ))
    };
    let resolved = std::fs::canonicalize(out).ok();
    let cwd = std::env::current_dir()
        .ok()
        .and_then(|d| std::fs::canonicalize(d).ok());
    if let (Some(dir), Some(cwd)) = (&resolved, &cwd) {
        if cwd.starts_with(dir) {
            return Err(refuse(format!(
                "is the current folder or contains it ({}), which cannot be replaced whole",
                dir.display()
            )));
        }
    }
    let name = out.file_name().filter(|n| *n != ".." && *n != ".");
    if name.is_none() || resolved.as_ref().is_some_and(|d| d.parent().is_none()) {
        return Err(refuse("names no folder that can be replaced whole".into()));
    }
    // The new folder is made beside it: its parent must take a new entry.
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    super::check_output_folder("--out", parent)
}
