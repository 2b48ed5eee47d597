//! Command-line definitions and dispatch (feature `cli`): [`main`] is the binary's, and the
//! Python package (python/) parses with [`Cli::try_from_argv`] and runs [`run`] under
//! [`capture`]. The rest of the library never depends on clap, anyhow or indicatif.
mod bench;
mod bubble;
mod design;
mod launch;
mod modes;
mod reproduce;
mod rigid_tools;
mod run;
mod selftest;
mod sensitivity;
mod sweep;

use clap::{Parser, Subcommand};
use space_elevator::scenario::{Override, Scenario, ScenarioError};
use std::path::PathBuf;

/// Space-elevator dynamics on SUNDIALS (after the thesis "Dynamics of a Space Elevator").
///
/// Scenario files are TOML with SI units in their key names (see scenarios/ and the README's
/// "Scenario schema"); any key can be overridden with --set key.path=value.
///
/// Exit codes: 0 success, 1 a run failed, 2 bad input or usage.
#[derive(Debug, Parser)]
#[command(
    name = "space-elevator",
    version = concat!(env!("CARGO_PKG_VERSION"), " (SUNDIALS ", env!("SPACE_ELEVATOR_SUNDIALS_VERSION"), ")"),
    about,
    long_about
)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

impl Cli {
    /// Parses `argv` (the program's name first) into an error instead of exiting, also for
    /// `--help` and `--version`: clap's `Parser::try_parse_from`, for callers without clap in
    /// their dependencies (the Python package).
    pub fn try_from_argv<I, T>(argv: I) -> Result<Self, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        Self::try_parse_from(argv)
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Design properties of Chapter 2: self-balanced length, taper, masses, climber limit,
    /// energy and cost (the default command: with no arguments it prints the thesis baseline).
    Design(Box<design::DesignArgs>),
    /// Integrate a scenario on its model (`model` key: the rigid ribbon with mobile base of
    /// Chs. 3–4, the elastic ribbon of Ch. 5, the finite element, the tethered pendulum) and
    /// write timeseries.csv, summary.json, manifest.json and plot.svg.
    Run(Box<run::RunArgs>),
    /// Libration frequency W, M̄e, Eq. (4.10)'s coefficients and the eigenvalues of the
    /// linearised climber–ribbon system (Ch. 4.1).
    Stability(Box<rigid_tools::StabilityArgs>),
    /// Climbing procedures of §4.3: cancel a residual libration with one climber, or phase
    /// several climbers so that they leave none; write them as runnable scenarios.
    #[command(subcommand)]
    Plan(rigid_tools::PlanKind),
    /// Run a scenario (any model) over a grid of parameter values or a random or Latin-hypercube
    /// sample, in parallel, one summary row per case; in shards (--shard k/N) merged by
    /// `sweep merge` (docs/sweeps.md).
    Sweep(Box<sweep::SweepArgs>),
    /// Derivatives of a run's outputs (residual libration, maxima) with respect to the
    /// model's parameters, by CVODES's forward sensitivities through the run; a table, or
    /// JSON with the elasticities (docs/sensitivity.md).
    Sensitivity(Box<sensitivity::SensitivityArgs>),
    /// Orbits of payloads released from the ribbon (Ch. 6): free orbits by altitude, the
    /// parabolic and lowest useful release, circularisation costs, the effect of libration.
    Launch(Box<launch::LaunchArgs>),
    /// Modes of the scenario's model: the elastic ribbon's longitudinal and lateral frequencies
    /// and shapes (Ch. 5), its linearised model with and without gyroscopic coupling and their
    /// convergence; the finite element's modes about its equilibrium.
    Modes(Box<modes::ModesArgs>),
    /// The wind bubble of the elastic ribbon (§5.5.4): steady lateral displacement of the
    /// aerodynamic mode against wind speed (Fig. 5.4).
    Bubble(Box<bubble::BubbleArgs>),
    /// Work–precision benchmark: each integrator at several tolerances, errors against a
    /// tight reference, wall times and counts; writes bench.csv, bench.json and an SVG plot.
    Bench(Box<bench::BenchArgs>),
    /// Every thesis figure and table the tool covers (Chs. 2, 4, 5, 6) and the work–precision
    /// diagram, regenerated into one folder: SVG figures, report.md and report.json.
    Reproduce(Box<reproduce::ReproduceArgs>),
    /// Check the linked SUNDIALS against its own example outputs (cvRoberts_dns,
    /// ark_analytic_nonlin, cvAdvDiff_bnd): values to every printed digit, exact counters.
    Selftest,
}

/// The `space-elevator` binary: parse, call, map errors to an exit code (0 ok, 1 run failed,
/// 2 bad input or usage, 130/143 interrupted by SIGINT/SIGTERM) and print them once on stderr.
pub fn main() -> std::process::ExitCode {
    // SIGINT/SIGTERM end the process at once (exit 130/143), except in a write phase, which
    // then stops before its renames, removes its temporaries and returns here.
    if let Err(e) = space_elevator::output::catch_signals() {
        note(format_args!(
            "warning: SIGINT and SIGTERM are not caught: {e}"
        ));
    }
    let args = match Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return clap_exit(&e),
    };
    let result = run(args);
    if let Err(failure) = &result {
        note(format_args!("error: {}", describe(&failure.error)));
    }
    if let Some((code, name)) = space_elevator::output::interrupted() {
        if result.is_ok() {
            note(format_args!(
                "interrupted by {name} after the outputs were written whole"
            ));
        }
        return std::process::ExitCode::from(code);
    }
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(failure) => std::process::ExitCode::from(failure.exit_code()),
    }
}

/// Prints clap's message (help and version on stdout, usage errors on stderr) and returns its
/// exit code (0 for help and version, 2 for usage); a stdout that cannot be written makes it
/// exit 1 with the reason, as every command does (`--help >/dev/full` exited 0).
fn clap_exit(e: &clap::Error) -> std::process::ExitCode {
    use std::io::Write;
    let printed = e.print().and_then(|()| std::io::stdout().flush());
    match printed {
        Ok(()) => std::process::ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
        // A usage error whose message cannot reach stderr is still a usage error.
        Err(_) if e.use_stderr() => std::process::ExitCode::from(2),
        Err(io) => {
            note(format_args!("error: cannot write to stdout: {io}"));
            std::process::ExitCode::from(1)
        }
    }
}

/// Whether a failure is the user's input (exit 2) or a run that failed (exit 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    Input,
    Run,
}

#[derive(Debug)]
pub struct Failure {
    pub kind: FailureKind,
    pub error: anyhow::Error,
}

impl Failure {
    pub fn exit_code(&self) -> u8 {
        match self.kind {
            FailureKind::Input => 2,
            FailureKind::Run => 1,
        }
    }

    pub fn input(error: impl Into<anyhow::Error>) -> Self {
        Self {
            kind: FailureKind::Input,
            error: error.into(),
        }
    }

    pub fn run(error: impl Into<anyhow::Error>) -> Self {
        Self {
            kind: FailureKind::Run,
            error: error.into(),
        }
    }
}

/// An error and its causes on one line, each cause printed once: a cause whose text the
/// message already contains (an error whose Display includes its source, such as
/// `run::RunError`) is not repeated.
pub fn describe(error: &anyhow::Error) -> String {
    let mut text = error.to_string();
    for cause in error.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

/// A flag's range check (`space_elevator::check`) as an input failure (exit 2):
/// "--flag must be in [lo, hi] (unit), found v".
pub fn check_flag(result: Result<(), space_elevator::check::KeyError>) -> Result<(), Failure> {
    result.map_err(|(flag, message)| Failure::input(anyhow::anyhow!("{flag} {message}")))
}

/// Every value of a list flag in [lo, hi] (`check::within`), as an input failure (exit 2).
pub fn check_all(flag: &str, values: &[f64], lo: f64, hi: f64, unit: &str) -> Result<(), Failure> {
    values
        .iter()
        .try_for_each(|&v| check_flag(space_elevator::check::within(flag, v, lo, hi, unit)))
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::input(e)
    }
}

pub fn run(cli: Cli) -> Result<(), Failure> {
    space_elevator::scenario::forget_inputs();
    match cli.command {
        Some(Command::Design(args)) => design::run(*args),
        Some(Command::Selftest) => selftest::run(),
        Some(Command::Run(args)) => run::run(*args),
        Some(Command::Stability(args)) => rigid_tools::stability(*args),
        Some(Command::Plan(kind)) => rigid_tools::plan(kind),
        Some(Command::Sweep(args)) => sweep::run(*args),
        Some(Command::Launch(args)) => launch::run(*args),
        Some(Command::Modes(args)) => modes::run(*args),
        Some(Command::Sensitivity(args)) => sensitivity::run(*args),
        Some(Command::Bubble(args)) => bubble::run(*args),
        Some(Command::Bench(args)) => bench::run(*args),
        Some(Command::Reproduce(args)) => reproduce::run(*args),
        None => design::run(design::DesignArgs::default()),
    }
}

/// Scenario options shared by every command that takes one.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML). Without one the built-in defaults are used (the thesis baseline
    /// design with the sidereal Earth rate).
    pub scenario: Option<PathBuf>,
    /// Override a scenario key, e.g. --set ribbon.length_m=1.2e8 (repeatable; applied last).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Clear a key the scenario file sets, leaving its default, e.g. --unset run.max_order
    /// (repeatable; applied before --set).
    #[arg(long = "unset", value_name = "KEY.PATH")]
    pub unset: Vec<String>,
}

impl ScenarioArgs {
    /// As [`load`](Self::load), with a command-line method: it goes in run.method and the
    /// file's keys that do not apply to it are cleared, each named in a warning (returned).
    pub fn load_for_method(
        &self,
        flag_overrides: Vec<Override>,
        method: Option<space_elevator::scenario::MethodName>,
    ) -> Result<(Scenario, Vec<String>), Failure> {
        let mut overrides = flag_overrides;
        for s in &self.set {
            overrides.push(Override::parse(s)?);
        }
        let edits = space_elevator::scenario::Edits {
            unset: self.unset.clone(),
            overrides,
            method,
        };
        Ok(Scenario::load_edited(self.scenario.as_deref(), &edits)?)
    }

    /// Loads the scenario with `flag_overrides` (from unit-converting flags) applied first and
    /// the explicit --set overrides last.
    pub fn load(&self, flag_overrides: Vec<Override>) -> Result<Scenario, Failure> {
        self.load_with(flag_overrides, Vec::new())
    }

    /// As [`load`](Self::load), with `last` applied after the `--set` overrides (a flag that
    /// wins over `--set`, such as `run --method`), all before the scenario is validated.
    pub fn load_with(
        &self,
        flag_overrides: Vec<Override>,
        last: Vec<Override>,
    ) -> Result<Scenario, Failure> {
        let mut overrides = flag_overrides;
        for s in &self.set {
            overrides.push(Override::parse(s)?);
        }
        overrides.extend(last);
        let edits = space_elevator::scenario::Edits {
            unset: self.unset.clone(),
            overrides,
            method: None,
        };
        Ok(Scenario::load_edited(self.scenario.as_deref(), &edits)?.0)
    }
}

thread_local! {
    /// Set by [`capture`]: what [`emit`] writes on this thread is kept here instead.
    static CAPTURED: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with what [`emit`] writes on this thread returned instead of printed: the Python
/// package (python/) calls the commands this way.
pub fn capture<T>(f: impl FnOnce() -> T) -> (T, String) {
    let previous = CAPTURED.with(|c| c.replace(Some(String::new())));
    let value = f();
    let text = CAPTURED.with(|c| c.replace(previous)).unwrap_or_default();
    (value, text)
}

/// Writes a line on stderr: every warning, progress line and error of every command goes
/// through here. A stderr that cannot be written (closed, full: `2>/dev/full`) is ignored,
/// so it never changes what a command does, writes or exits with (`eprintln!` panics there).
pub fn note(line: impl std::fmt::Display) {
    use std::io::Write;
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}").and_then(|()| err.flush());
}

/// Writes results to stdout. A closed pipe (`space-elevator … | head`) ends the program quietly
/// with success, as for any Unix filter, instead of a panic.
pub fn emit(text: &str) -> Result<(), Failure> {
    use std::io::Write;
    if CAPTURED.with(|c| c.borrow_mut().as_mut().map(|s| s.push_str(text)).is_some()) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(Failure::run(
            anyhow::Error::new(e).context("cannot write to stdout"),
        )),
    }
}

/// Writes an output file whole or not at all, naming the path in the error: exit 2 when the
/// path is not a regular file (a directory, a device such as /dev/null, a fifo: the user chose
/// it, and it is never replaced), exit 1 when writing fails.
pub fn write_output(path: &std::path::Path, bytes: &[u8]) -> Result<(), Failure> {
    not_an_input("the output", path)?;
    space_elevator::output::write_atomic(path, bytes).map_err(|e| {
        if e.kind() == std::io::ErrorKind::InvalidInput {
            Failure::input(anyhow::Error::new(e))
        } else {
            Failure::run(anyhow::Error::new(e).context(format!("cannot write {}", path.display())))
        }
    })
}

/// Refuses (exit 2) an output path that is a file this process read as input, compared by
/// device and inode (so a link or another spelling of it is caught too): "--out X.toml is the
/// scenario file X.toml".
pub fn not_an_input(flag: &str, path: &std::path::Path) -> Result<(), Failure> {
    match space_elevator::scenario::input_read_at(path) {
        Some(input) => Err(Failure::input(anyhow::anyhow!(
            "{flag} {} is the scenario file {}: writing it would destroy an input; choose \
             another path",
            path.display(),
            input.display()
        ))),
        None => Ok(()),
    }
}

/// Creates an output folder, naming it in the error (exit 2: the user chose the path).
pub fn create_output_dir(dir: &std::path::Path) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::input(anyhow::anyhow!(
            "--out {} exists and is not a folder (the outputs are a set of files in a folder)",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::input(anyhow::Error::new(e).context(format!("cannot create {}", dir.display())))
    })
}

/// Checks, before anything is computed, that an output file can be written at `path`: not a
/// directory or device (as [`write_output`] refuses), in a folder that exists and takes a
/// new file. Bad input (exit 2) naming `flag` otherwise.
pub fn check_output_file(flag: &str, path: &std::path::Path) -> Result<(), Failure> {
    not_an_input(flag, path)?;
    space_elevator::output::check_replaceable(path)
        .map_err(|e| Failure::input(anyhow::anyhow!("{flag}: {e}")))?;
    let folder = folder_of(path);
    match std::fs::metadata(folder) {
        Ok(m) if m.is_dir() => writable_folder(flag, path, folder),
        Ok(_) => Err(Failure::input(anyhow::anyhow!(
            "{flag} {}: {} is not a folder",
            path.display(),
            folder.display()
        ))),
        Err(e) => Err(Failure::input(anyhow::anyhow!(
            "{flag} {}: its folder {} cannot be used ({e}); create it first",
            path.display(),
            folder.display()
        ))),
    }
}

/// Checks, before anything is computed, that an output folder can be made or written at
/// `dir`: an existing folder (a link to one included) that takes a new file, or an absent one
/// whose nearest existing ancestor is such a folder. Bad input (exit 2) naming `flag`.
pub fn check_output_folder(flag: &str, dir: &std::path::Path) -> Result<(), Failure> {
    let mut probe = dir;
    loop {
        match std::fs::metadata(probe) {
            Ok(m) if m.is_dir() => return writable_folder(flag, dir, probe),
            Ok(_) => {
                return Err(Failure::input(anyhow::anyhow!(
                    "{flag} {}: {} exists and is not a folder (the outputs are a set of files \
                     in a folder)",
                    dir.display(),
                    probe.display()
                )))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && folder_of(probe) != probe => {
                probe = folder_of(probe);
            }
            Err(e) => {
                return Err(Failure::input(anyhow::anyhow!(
                    "{flag} {}: {} cannot be used ({e})",
                    dir.display(),
                    probe.display()
                )))
            }
        }
    }
}

/// The folder a path is in (`.` for a bare name; `/` for `/`).
fn folder_of(path: &std::path::Path) -> &std::path::Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new(if path.has_root() {
            "/"
        } else {
            "."
        }))
}

/// Whether a new file can be created in `folder` (read-only folders and file systems, and
/// folders of another user, refuse it): a hidden probe file is created and removed.
fn writable_folder(
    flag: &str,
    target: &std::path::Path,
    folder: &std::path::Path,
) -> Result<(), Failure> {
    let probe = folder.join(format!(".space-elevator-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(Failure::input(anyhow::anyhow!(
            "{flag} {}: cannot write in the folder {} ({e})",
            target.display(),
            folder.display()
        ))),
    }
}
