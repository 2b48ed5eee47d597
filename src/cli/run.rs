//! `space-elevator run`: integrate a scenario and write its outputs.
use super::{emit, Failure, ScenarioArgs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use space_elevator::check::{show, show_fixed};
use space_elevator::model::{Model, PanelSpec};
use space_elevator::output::run_plot_svg;
use space_elevator::run::{RunResult, RunSummary, Runner, ScenarioRunError};
use space_elevator::scenario::MethodName;
use space_elevator::scenario::Scenario;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Folder for timeseries.csv, summary.json, manifest.json and plot.svg (created if needed).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Integrator, overriding run.method: auto, bdf, adams, ida (IDA on the residual form;
    /// elastic model), erk-dp (Dormand–Prince, ode45's),
    /// erk-default, an ARKODE DIRK table or IMEX pair by ARKODE's name
    /// (e.g. ARKODE_ESDIRK547L2SA2_7_4_5, ARKODE_ARK436L2SA_6_3_4).
    #[arg(long)]
    pub method: Option<MethodName>,
    /// Print the summary as JSON on stdout instead of the readable digest.
    #[arg(long)]
    pub json: bool,
}

/// A progress reporter: a bar on a terminal; elsewhere a line on stderr at most every 10 s
/// of wall time (so that long runs in logs say how far they are and short ones say nothing).
pub struct Progress {
    bar: ProgressBar,
    quiet: bool,
    started: std::time::Instant,
    last_line: std::time::Instant,
}

impl Progress {
    pub fn new(show: bool) -> Self {
        use std::io::IsTerminal;
        let bar = if show && std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {percent:>3}% simulated, eta {eta}")
                .expect("static template"),
        );
        let now = std::time::Instant::now();
        Self {
            quiet: !show || std::io::stderr().is_terminal(),
            bar,
            started: now,
            last_line: now,
        }
    }

    pub fn update(&mut self, fraction: f64) {
        self.bar.set_position((fraction * 1000.0) as u64);
        if !self.quiet && self.last_line.elapsed().as_secs_f64() >= 10.0 {
            self.last_line = std::time::Instant::now();
            super::note(format_args!(
                "progress: {:.1} % simulated after {:.0} s",
                100.0 * fraction,
                self.started.elapsed().as_secs_f64()
            ));
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Builds and integrates a scenario's model (with its companion, if any); shared by `run`,
/// `plan` and `sweep`.
pub fn simulate(scenario: &Scenario, show_progress: bool) -> Result<RunResult, Failure> {
    let result = simulate_model(None, scenario, show_progress)?;
    match stop_failure(&result.summary) {
        Some(f) => Err(f),
        None => Ok(result),
    }
}

/// The failure of a run a stopping event (a rupture not accepted) ended early.
fn stop_failure(s: &RunSummary) -> Option<Failure> {
    s.stopped_at_s?;
    let why = s
        .events
        .iter()
        .rev()
        .find(|e| e.stopped_run)
        .map_or("a stopping event".to_string(), |e| e.message.clone());
    Some(Failure::run(anyhow::anyhow!(
        "the run stopped early: {why}"
    )))
}

/// Runs a scenario through [`Runner`] (its model built here unless given), with the
/// progress bar.
fn simulate_model(
    model: Option<&mut dyn Model>,
    scenario: &Scenario,
    show_progress: bool,
) -> Result<RunResult, Failure> {
    let mut progress = Progress::new(show_progress);
    let mut update = |f| progress.update(f);
    let mut runner = Runner::new(scenario).progress(&mut update);
    if let Some(m) = model {
        runner = runner.model(m);
    }
    let result = runner.run().map_err(|e| match e {
        ScenarioRunError::Scenario(e) => Failure::input(e),
        ScenarioRunError::Run(e) => match e.source {
            space_elevator::solver::SolverError::Input(_) if e.t_s == 0.0 => Failure::input(e),
            _ => Failure::run(e),
        },
    })?;
    progress.finish();
    Ok(result)
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    // `--method` wins over the file and `--set`: the file's keys that do not apply to it (its
    // max_order for an ARKODE method, say) are cleared with a warning; the --set keys are
    // validated against it (a clash on the command line is bad input).
    let (scenario, cleared) = args.scenario.load_for_method(Vec::new(), args.method)?;
    for w in &cleared {
        super::note(format_args!("warning: {w}"));
    }
    let mut model = space_elevator::model::build(&scenario)?;
    for w in model.warnings() {
        super::note(format_args!("warning: {w}"));
    }
    // A method that does not fit the model is refused before the output folder is made (a
    // refused run leaves nothing behind); the folder is checked before anything is integrated.
    space_elevator::run::check_method_fits(model.as_mut(), &scenario.run)
        .map_err(Failure::input)?;
    super::check_output_folder("--out", &args.out)?;
    super::create_output_dir(&args.out)?;
    let result = simulate_model(Some(model.as_mut()), &scenario, true)?;
    for w in result
        .summary
        .warnings
        .iter()
        .filter(|w| !model.warnings().contains(w))
    {
        super::note(format_args!("warning: {w}"));
    }
    let panels = model.plot_panels();
    let extra = model.extra_files();
    let summary = write_outputs(&args.out, &scenario, &result, &panels, &extra)?;
    if args.json {
        emit(&format!("{}\n", String::from_utf8_lossy(&summary)))
    } else {
        let names: Vec<&str> = extra.iter().map(|(n, _)| n.as_str()).collect();
        emit(&digest(&result, &args.out, &names))
    }?;
    // The outputs up to a stop are written; the run still failed.
    match stop_failure(&result.summary) {
        Some(f) => Err(f),
        None => Ok(()),
    }
}

/// Writes timeseries.csv, summary.json, manifest.json (which lists the set's files) and
/// plot.svg, and the model's extra files, as one set; returns the summary's JSON.
fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    result: &RunResult,
    panels: &[PanelSpec],
    extra: &[(String, Vec<u8>)],
) -> Result<Vec<u8>, Failure> {
    let title = scenario
        .description
        .clone()
        .unwrap_or_else(|| format!("{} ribbon", result.summary.model));
    let svg = run_plot_svg(&result.table, panels, &title)
        .map_err(|e| Failure::run(anyhow::anyhow!("plot: {e}")))?;
    let names: Vec<&str> = [
        "timeseries.csv",
        "summary.json",
        "manifest.json",
        "plot.svg",
    ]
    .into_iter()
    .chain(extra.iter().map(|(n, _)| n.as_str()))
    .collect();
    let manifest = serde_json::json!({
        "files": names,
        "space_elevator_version": env!("CARGO_PKG_VERSION"),
        "sundials_version": space_elevator::sundials::SUNDIALS_VERSION,
        "command_line": std::env::args().collect::<Vec<_>>(),
        "scenario_resolved_toml": scenario.to_toml(),
    });
    let summary = serde_json::to_vec_pretty(&result.summary).map_err(Failure::run)?;
    let manifest = serde_json::to_vec_pretty(&manifest).map_err(Failure::run)?;
    let csv = result.table.to_csv();
    let mut bytes: Vec<&[u8]> = vec![&csv, &summary, &manifest, svg.as_bytes()];
    bytes.extend(extra.iter().map(|(_, b)| b.as_slice()));
    let files: Vec<(&str, &[u8])> = names.iter().copied().zip(bytes).collect();
    // One commit under the folder's lock: the files of an earlier set that this one does not
    // write (its manifest lists them) go with it. A target the user named badly (a folder or
    // device where a file goes) or a folder another process holds is bad input; anything
    // else (a full disk) is a run that failed.
    let removed = space_elevator::output::write_folder_set(dir, &files, Some("manifest.json"))
        .map_err(|e| {
            let usage = space_elevator::output::is_usage_error(&e);
            let e = anyhow::Error::new(e).context(format!(
                "cannot write the outputs to {} (nothing was replaced)",
                dir.display()
            ));
            if usage {
                Failure::input(e)
            } else {
                Failure::run(e)
            }
        })?;
    if !removed.is_empty() {
        super::note(format_args!(
            "removed {} of an earlier run from {} (not in this set)",
            removed.join(", "),
            dir.display()
        ));
    }
    Ok(summary)
}

fn mrad(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{:.4} mrad", v * 1e3))
}

/// The model's own lines of the digest (its registry entry's) and where the run stopped.
fn model_lines(s: &RunSummary) -> String {
    let mut out = space_elevator::model::registry::by_name(s.model)
        .map(|m| m.digest_lines(s))
        .unwrap_or_default();
    if let Some(t) = s.stopped_at_s {
        out.push_str(&format!(
            "  the run STOPPED at t = {} s ({} days), before its end at {} days\n",
            show_fixed(t, 1),
            show_fixed(t / 86_400.0, 4),
            show_fixed(s.duration_days, 4)
        ));
    }
    out
}

fn digest(result: &RunResult, dir: &Path, extra: &[&str]) -> String {
    let s = &result.summary;
    let mut out = format!(
        "{} ribbon, {} rtol {:e}: W = {} (libration period {} days)\n",
        s.model,
        s.run_method,
        s.rtol,
        show_fixed(s.libration_frequency, 4),
        show_fixed(s.libration_period_days, 3)
    );
    // Figures after the last arrival only where the run reached it.
    let after_arrival = |v: Option<f64>| match s.last_arrival_days {
        Some(_) => mrad(v),
        None => "no arrival".to_string(),
    };
    out.push_str(&format!(
        "  residual libration (lowest mode at the last arrival) {}   numerical amplitude after arrival {}\n",
        after_arrival(s.residual_libration_rad),
        after_arrival(s.post_arrival_max_abs_libration_rad)
    ));
    if s.last_arrival_days.is_some() {
        out.push_str(&format!(
            "  Eq. 4.23 from α, α' at the last arrival {}\n",
            mrad(s.residual_eq4_23_rad)
        ));
    }
    out.push_str(&model_lines(s));
    let in_transit = if s.max_abs_libration_in_transit_rad.is_nan() {
        "no climber moves".to_string()
    } else {
        format!("in transit {:.4}", s.max_abs_libration_in_transit_rad * 1e3)
    };
    out.push_str(&format!(
        "  max |alpha| {:.4} mrad ({in_transit})\n",
        s.max_abs_libration_rad * 1e3,
    ));
    for (k, c) in s.climbers.iter().enumerate() {
        let ratio = c
            .mass_ratio_bar
            .map_or(String::new(), |m| format!(", M̄e = {}", show_fixed(m, 5)));
        let end_days = s.stopped_at_s.map_or(s.duration_days, |t| t / 86_400.0);
        let reached = if c.arrival_days > end_days {
            " (not reached: the run ended first)"
        } else {
            ""
        };
        out.push_str(&format!(
            "  climber {k}: {} kg{ratio}, departs {} d, arrives {} d{reached}, ramp {} h, max thrust {} N\n",
            show(c.mass_kg),
            show_fixed(c.departure_days, 3),
            show_fixed(c.arrival_days, 3),
            show_fixed(c.first_ramp_hours, 1),
            show_fixed(c.max_abs_thrust_n, 1)
        ));
    }
    for r in &s.releases {
        out.push_str(&format!(
            "  release {} ({} trigger, climber {}): t = {} d, altitude {} km, α = {:.3e} rad → a = {} km, e = {:.3e}, perigee {} km ({}); static ribbon: a = {} km, e = {:.3e}; correction {} m/s\n",
            r.release, format!("{:?}", r.trigger).to_lowercase(), r.climber, show_fixed(r.t_days, 3), show_fixed(r.altitude_m / 1e3, 1), r.alpha_rad,
            show_fixed(r.orbit.semi_major_axis_m / 1e3, 1), r.orbit.eccentricity, show_fixed(r.orbit.perigee_altitude_m / 1e3, 1), format!("{:?}", r.orbit.kind).to_lowercase(),
            show_fixed(r.static_orbit.semi_major_axis_m / 1e3, 1), r.static_orbit.eccentricity, show_fixed(r.correction_impulse_m_s, 3)
        ));
    }
    // The first events (a ribbon that chatters slack–taut records many; all are in
    // summary.json).
    const SHOWN: usize = 10;
    for e in s.events.iter().take(SHOWN) {
        out.push_str(&format!("  event {}: {}\n", e.kind, e.message));
    }
    if s.events.len() > SHOWN {
        out.push_str(&format!(
            "  … and {} more events (summary.json)\n",
            s.events.len() - SHOWN
        ));
    }
    let st = &s.solver;
    out.push_str(&format!(
        "  solver: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} setups, {} error-test and {} convergence failures\n",
        st.steps, st.rhs_evals, st.rhs_evals_jacobian, st.jac_evals, st.lin_setups, st.err_test_fails, st.nonlin_conv_fails
    ));
    let files: Vec<String> = [
        "timeseries.csv",
        "summary.json",
        "manifest.json",
        "plot.svg",
    ]
    .iter()
    .chain(extra)
    .map(|n| format!("{}/{n}", dir.display()))
    .collect();
    out.push_str(&format!("  wrote {}\n", files.join(", ")));
    out
}
