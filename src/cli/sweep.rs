//! `space-elevator sweep`: parameter studies over a grid or a sample, in shards, and the merge
//! of the shards' part files (the library's [`space_elevator::sweep`]).
use super::{emit, Failure};
use space_elevator::sweep::{self, Design, Sampling, Shard, Study, StudyFailure};
use std::path::PathBuf;

#[derive(Debug, Clone, Default, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Scenario file (TOML), any model.
    #[arg(required = true)]
    pub scenario: Option<PathBuf>,
    /// A parameter: `key.path=v1,v2,…` for a grid (repeatable: the cases are the Cartesian
    /// product, the last key varying fastest), or with --sample a range `key.path=lo..hi`
    /// (real, uniform in [lo, hi)) or `key.path=lo..=hi` (integers, uniform in lo..=hi).
    /// Keys as for --set, e.g. climbers[0].time_ratio=0.001,0.1,1.5.
    #[arg(long = "param", value_name = "KEY=V1,V2,…|KEY=LO..HI", required = true)]
    pub params: Vec<String>,
    /// Overrides applied to every case.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Clear a key the scenario file sets, leaving its default (repeatable; before --set).
    #[arg(long = "unset", value_name = "KEY.PATH")]
    pub unset: Vec<String>,
    /// Draw N cases from the --param ranges instead of a grid (Monte Carlo studies).
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    /// Seed of the sample (the same seed, the same cases on every machine).
    #[arg(long, default_value_t = 0, requires = "sample")]
    pub seed: u64,
    /// How the sample is drawn: latin-hypercube (one case in each of N strata of every range)
    /// or random (independent uniform draws).
    #[arg(long, value_enum, default_value_t = SamplingArg::LatinHypercube, requires = "sample")]
    pub sampling: SamplingArg,
    /// Compute only the cases i ≡ k (mod N), k from 0 to N − 1, into a part file for
    /// `sweep merge` (e.g. one shard per Slurm array task).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// A summary column besides the default ones (repeatable): a numeric key of the model's
    /// summary.json, dotted for nested entries, e.g. max_abs_base_displacement_m or
    /// solver.jac_evals.
    #[arg(long = "column", value_name = "KEY")]
    pub columns: Vec<String>,
    /// CSV file for the rows (default sweep.csv, or sweep-part-K-of-N.csv with --shard).
    /// Written only if every case succeeds: when any case fails, nothing is written and the
    /// command exits 1 naming each failed case and its error.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Parallel jobs, 1 to 1024 (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

#[derive(Debug, Clone, clap::Subcommand)]
pub enum SweepCommand {
    /// Merge the part files of a sharded sweep into the CSV an unsharded sweep writes: refused
    /// (exit 2, nothing written) unless every case is present exactly once and all parts come
    /// from the same study.
    Merge {
        /// The part files (written by `sweep --shard k/N`).
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// The merged CSV.
        #[arg(long, required = true)]
        out: PathBuf,
    },
}

#[derive(Debug, Clone, Copy, Default, clap::ValueEnum)]
pub enum SamplingArg {
    #[default]
    LatinHypercube,
    Random,
}

/// Most parallel jobs.
const MAX_SWEEP_JOBS: usize = 1024;

fn input(message: impl std::fmt::Display) -> Failure {
    Failure::input(anyhow::anyhow!("{message}"))
}

/// Refuses an --out that cannot be written (a directory, a device, a missing or read-only
/// folder) before running any case.
fn check_out(out: &std::path::Path) -> Result<(), Failure> {
    super::check_output_file("--out", out)
}

pub fn run(args: SweepArgs) -> Result<(), Failure> {
    if let Some(SweepCommand::Merge { parts, out }) = &args.command {
        return merge(parts, out);
    }
    let path = args.scenario.clone().expect("clap requires the scenario");
    let sample = args.sample.map(|n| {
        let sampling = match args.sampling {
            SamplingArg::LatinHypercube => Sampling::LatinHypercube,
            SamplingArg::Random => Sampling::Random,
        };
        (sampling, n, args.seed)
    });
    let design = Design::parse(&args.params, sample).map_err(input)?;
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(input)?;
    if let Some(jobs) = args.jobs {
        if !(1..=MAX_SWEEP_JOBS).contains(&jobs) {
            return Err(input(format!(
                "--jobs must be ≥ 1 and at most {MAX_SWEEP_JOBS}, found {jobs}"
            )));
        }
    }
    let out = args.out.clone().unwrap_or_else(|| match shard {
        Some(s) => PathBuf::from(format!("sweep-part-{}-of-{}.csv", s.index, s.count)),
        None => PathBuf::from("sweep.csv"),
    });
    let origin = path.display().to_string();
    let text =
        space_elevator::scenario::without_keys(&read_scenario(&path)?, &origin, &args.unset)?;
    // After the scenario is read: an --out that is the scenario file is refused too.
    space_elevator::scenario::record_input(&path);
    check_out(&out)?;
    let study = Study {
        scenario_text: text,
        origin,
        set: args.set.clone(),
        design,
        columns: args.columns.clone(),
    };
    study.check_columns().map_err(input)?;
    let total = study.design.len();
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // Every case is validated (and its model built) before any is run.
    let rows = study.run(shard, jobs).map_err(|f| match f {
        StudyFailure::Scenario(e) => e.into(),
        StudyFailure::Column(m) => input(m),
        StudyFailure::Runs { failed, total } => Failure::run(anyhow::anyhow!(
            "{} of {total} case(s) failed, so {} was not written:\n{}",
            failed.len(),
            out.display(),
            sweep::named(&failed)
        )),
    })?;
    let header = study.header();
    let fingerprint = study.fingerprint();
    let bytes = study.csv(&rows, shard);
    super::write_output(&out, &bytes)?;
    let mut table = header.join("  ") + "\n";
    for (i, values, row) in &rows {
        let mut rec = vec![i.to_string()];
        rec.extend(values.iter().cloned());
        rec.extend(row.iter().map(|v| format!("{v:e}")));
        table.push_str(&rec.join("  "));
        table.push('\n');
    }
    table.push_str(&match shard {
        Some(s) => format!(
            "wrote {} ({} of {total} cases: shard {}/{}, grid {fingerprint})\n",
            out.display(),
            rows.len(),
            s.index,
            s.count
        ),
        None => format!("wrote {} ({} cases)\n", out.display(), rows.len()),
    });
    emit(&table)
}

fn read_scenario(path: &std::path::Path) -> Result<String, Failure> {
    use std::io::Read;
    let limit = space_elevator::scenario::MAX_SCENARIO_BYTES;
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_string(&mut text))
        .map_err(|e| input(format!("cannot read scenario {}: {e}", path.display())))?;
    if text.len() as u64 > limit {
        return Err(input(format!(
            "cannot read scenario {}: larger than the limit of {} MiB for scenario files",
            path.display(),
            limit >> 20
        )));
    }
    Ok(text)
}

/// The file behind `path` (links followed) as (device, inode), if it exists.
fn file_id(path: &std::path::Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Reads a part file up to [`sweep::MAX_PART_BYTES`] (+1 to tell a larger one).
fn read_part(path: &std::path::Path) -> Result<(String, Vec<u8>), Failure> {
    use std::io::Read;
    let name = path.display().to_string();
    let cannot = |e: std::io::Error| input(format!("sweep merge: cannot read {name}: {e}"));
    let mut file = std::fs::File::open(path).map_err(cannot)?;
    // The first line first: a file that is not a part is refused before the rest is read.
    let mut bytes = Vec::new();
    (&mut file)
        .take(sweep::PART_HEAD_BYTES as u64)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    sweep::check_part_head(&name, &bytes).map_err(input)?;
    file.take(sweep::MAX_PART_BYTES + 1 - bytes.len() as u64)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    Ok((name, bytes))
}

fn merge(parts: &[PathBuf], out: &std::path::Path) -> Result<(), Failure> {
    check_out(out)?;
    // The merged file must not replace one of its inputs (the same file under another name or
    // through a link included).
    if let Some(id) = file_id(out) {
        if let Some(p) = parts.iter().find(|p| file_id(p) == Some(id)) {
            return Err(input(format!(
                "sweep merge: --out {} is the part file {}: write the merge to a new file",
                out.display(),
                p.display()
            )));
        }
    }
    let read = parts
        .iter()
        .map(|p| read_part(p))
        .collect::<Result<Vec<_>, _>>()?;
    let bytes = sweep::merge(&read).map_err(input)?;
    super::write_output(out, &bytes)?;
    let rows = bytes
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        .saturating_sub(1);
    emit(&format!(
        "wrote {} ({rows} cases from {} part(s))\n",
        out.display(),
        parts.len()
    ))
}
