//! `space-elevator run`: integrate a scenario and write its outputs.
use super::{emit, Failure, ScenarioArgs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use space_elevator::output::{rigid_plot_svg, timeseries_csv};
use space_elevator::run::{run_rigid_with_releases, RunResult};
use space_elevator::scenario::Scenario;
use space_elevator::scenario_run::MethodName;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Folder for timeseries.csv, summary.json, manifest.json and plot.svg (created if needed).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Integrator, overriding run.method: bdf, adams, erk-dp (Dormand–Prince, ode45's), erk-default.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Print the summary as JSON on stdout instead of the readable digest.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    Bdf,
    Adams,
    ErkDp,
    ErkDefault,
}

impl From<MethodArg> for MethodName {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Bdf => MethodName::Bdf,
            MethodArg::Adams => MethodName::Adams,
            MethodArg::ErkDp => MethodName::ErkDp,
            MethodArg::ErkDefault => MethodName::ErkDefault,
        }
    }
}

/// Loads, validates and integrates a rigid-model scenario; shared by `run`, `plan` and `sweep`.
pub fn simulate(scenario: &Scenario, show_progress: bool) -> Result<RunResult, Failure> {
    if scenario.model == space_elevator::scenario_run::ModelKind::Elastic {
        return Err(Failure::input(anyhow::anyhow!(
            "`model = \"elastic\"`: sweep and plan --simulate run the rigid model only; use \
             `space-elevator run` (or `bench`) for elastic scenarios"
        )));
    }
    let mut setup = scenario.rigid_setup()?;
    let bar = if show_progress {
        ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% simulated, eta {eta}")
            .expect("static template"),
    );
    let result = run_rigid_with_releases(&mut setup, &scenario.run, &scenario.releases, &mut |f| {
        bar.set_position((f * 1000.0) as u64)
    })
    .map_err(Failure::run)?;
    bar.finish_and_clear();
    Ok(result)
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let mut scenario = args.scenario.load(Vec::new())?;
    if let Some(m) = args.method {
        scenario.run.method = m.into();
    }
    if scenario.model == space_elevator::scenario_run::ModelKind::Elastic {
        return run_elastic_cli(&args, &scenario);
    }
    for w in scenario.rigid_setup()?.warnings {
        eprintln!("warning: {w}");
    }
    let result = simulate(&scenario, true)?;
    for w in result
        .summary
        .warnings
        .iter()
        .filter(|w| !w.starts_with("overstress"))
    {
        eprintln!("warning: {w}");
    }
    write_outputs(&args.out, &scenario, &result)?;
    let summary = serde_json::to_string_pretty(&result.summary).map_err(Failure::run)?;
    if args.json {
        emit(&format!("{summary}\n"))
    } else {
        emit(&digest(&result, &args.out))
    }
}

fn write_outputs(dir: &Path, scenario: &Scenario, result: &RunResult) -> Result<(), Failure> {
    super::create_output_dir(dir)?;
    let title = scenario
        .description
        .clone()
        .unwrap_or_else(|| "rigid ribbon".into());
    let svg =
        rigid_plot_svg(result, &title).map_err(|e| Failure::run(anyhow::anyhow!("plot: {e}")))?;
    let manifest = serde_json::json!({
        "space_elevator_version": env!("CARGO_PKG_VERSION"),
        "sundials_version": space_elevator::sundials::SUNDIALS_VERSION,
        "command_line": std::env::args().collect::<Vec<_>>(),
        "scenario_resolved_toml": scenario.to_toml(),
    });
    let files: [(&str, Vec<u8>); 4] = [
        ("timeseries.csv", timeseries_csv(result)),
        (
            "summary.json",
            serde_json::to_vec_pretty(&result.summary).map_err(Failure::run)?,
        ),
        (
            "manifest.json",
            serde_json::to_vec_pretty(&manifest).map_err(Failure::run)?,
        ),
        ("plot.svg", svg.into_bytes()),
    ];
    for (name, bytes) in files {
        let path = dir.join(name);
        super::write_output(&path, &bytes)?;
    }
    Ok(())
}

fn digest(result: &RunResult, dir: &Path) -> String {
    let s = &result.summary;
    let mrad = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.4} mrad", v * 1e3));
    let mut out = format!(
        "rigid ribbon, {} rtol {:e}: W = {:.4} (libration period {:.3} days)\n",
        s.method, s.rtol, s.libration_frequency_w, s.libration_period_days
    );
    out.push_str(&format!(
        "  residual libration (Eq. 4.23 at the last arrival) {}   numerical amplitude after arrival {}\n",
        mrad(s.residual_libration_rad),
        mrad(s.post_arrival_max_abs_libration_rad)
    ));
    if let Some(p) = s.wind_closed_form_peak_rad {
        out.push_str(&format!(
            "  wind closed form (Eq. 4.42): peak {:.4} mrad, numerical peak {:.4} mrad\n",
            p * 1e3,
            s.max_abs_libration_rad * 1e3
        ));
    }
    if let Some(cf) = &s.closed_form {
        out.push_str(&format!(
            "  closed form (Eq. 4.24, constant speed): residual {:.4} mrad, transit {:.2} days\n",
            cf.residual_libration_rad * 1e3,
            cf.transit_days
        ));
    }
    out.push_str(&format!(
        "  max |alpha| {:.4} mrad (in transit {:.4}), max |base displacement| {:.3} m\n",
        s.max_abs_libration_rad * 1e3,
        s.max_abs_libration_in_transit_rad * 1e3,
        s.max_abs_base_displacement_m
    ));
    for (k, c) in s.climbers.iter().enumerate() {
        out.push_str(&format!(
            "  climber {k}: {} kg, M̄e = {:.5}, departs {:.3} d, arrives {:.3} d, ramp {:.1} h, max thrust {:.1} N\n",
            c.mass_kg, c.mass_ratio_bar, c.departure_days, c.arrival_days, c.first_ramp_hours, c.max_abs_thrust_n
        ));
    }
    for r in &s.releases {
        out.push_str(&format!(
            "  release {} ({:?}, climber {}): t = {:.3} d, altitude {:.1} km, α = {:.3e} rad → a = {:.1} km, e = {:.3e}, perigee {:.1} km ({:?}); static ribbon: a = {:.1} km, e = {:.3e}; correction {:.3} m/s\n",
            r.release, r.trigger, r.climber, r.t_days, r.altitude_m / 1e3, r.alpha_rad,
            r.orbit.semi_major_axis_m / 1e3, r.orbit.eccentricity, r.orbit.perigee_altitude_m / 1e3, r.orbit.kind,
            r.static_orbit.semi_major_axis_m / 1e3, r.static_orbit.eccentricity, r.correction_impulse_m_s
        ));
    }
    let st = &s.solver;
    out.push_str(&format!(
        "  solver: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} setups, {} error-test and {} convergence failures\n",
        st.steps, st.rhs_evals, st.rhs_evals_jacobian, st.jac_evals, st.lin_setups, st.err_test_fails, st.nonlin_conv_fails
    ));
    out.push_str(&format!(
        "  wrote {0}/timeseries.csv, {0}/summary.json, {0}/manifest.json, {0}/plot.svg\n",
        dir.display()
    ));
    out
}

fn run_elastic_cli(args: &RunArgs, scenario: &Scenario) -> Result<(), Failure> {
    use space_elevator::elastic::run::run_elastic;
    use space_elevator::output::{elastic_csv, elastic_plot_svg};
    let mut setup = scenario.elastic_setup()?;
    for w in &setup.warnings {
        eprintln!("warning: {w}");
    }
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% simulated, eta {eta}")
            .expect("static template"),
    );
    let alts = scenario.elastic.output_altitudes_m.clone();
    let (rows, summary) = run_elastic(&mut setup, &scenario.run, &alts, &mut |f| {
        bar.set_position((f * 1000.0) as u64)
    })
    .map_err(Failure::run)?;
    bar.finish_and_clear();
    let (na, nb, aero) = (
        summary.longitudinal_modes,
        summary.lateral_modes,
        summary.aerodynamic_mode,
    );
    super::create_output_dir(&args.out)?;
    let title = scenario
        .description
        .clone()
        .unwrap_or_else(|| "elastic ribbon".into());
    let svg = elastic_plot_svg(&rows, na, nb, &title)
        .map_err(|e| Failure::run(anyhow::anyhow!("plot: {e}")))?;
    let manifest = serde_json::json!({
        "space_elevator_version": env!("CARGO_PKG_VERSION"),
        "sundials_version": space_elevator::sundials::SUNDIALS_VERSION,
        "command_line": std::env::args().collect::<Vec<_>>(),
        "scenario_resolved_toml": scenario.to_toml(),
    });
    let json = serde_json::to_vec_pretty(&summary).map_err(Failure::run)?;
    let files: [(&str, Vec<u8>); 4] = [
        ("timeseries.csv", elastic_csv(&rows, na, nb, aero, &alts)),
        ("summary.json", json.clone()),
        (
            "manifest.json",
            serde_json::to_vec_pretty(&manifest).map_err(Failure::run)?,
        ),
        ("plot.svg", svg.into_bytes()),
    ];
    for (name, bytes) in files {
        let path = args.out.join(name);
        super::write_output(&path, &bytes)?;
    }
    if args.json {
        return emit(&format!("{}\n", String::from_utf8_lossy(&json)));
    }
    let mrad = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.4} mrad", v * 1e3));
    let st = &summary.solver;
    let text = format!(
        "elastic ribbon, N = {na}, M = {nb}{}, {} basis, ζ = {}: Ω̄a = {:.3}, pendulum mode {:.4} (period {:.3} days)\n  \
         residual libration {} (rigid model, W = {:.4}: {})\n  \
         max |alpha| {:.4} mrad, max |Ā_k| {:?}, max |B_k| {:?}\n  \
         base tension {:.1}–{:.1} N, max |tip extension| {:.3} m\n  \
         solver: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} setups, {} error-test and {} convergence failures\n  \
         wrote {}/timeseries.csv, summary.json, manifest.json, plot.svg\n",
        if aero { " + V_a" } else { "" },
        summary.basis,
        summary.damping_ratio,
        summary.axial_frequency_ratio,
        summary.pendulum_frequency,
        summary.libration_period_days,
        mrad(summary.residual_libration_rad),
        summary.rigid_libration_frequency_w,
        mrad(summary.rigid_residual_libration_rad),
        summary.max_abs_libration_rad * 1e3,
        summary.max_abs_a_bar.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>(),
        summary.max_abs_b.iter().take(5).map(|v| format!("{v:.2e}")).collect::<Vec<_>>(),
        summary.min_tension_base_n,
        summary.max_tension_base_n,
        summary.max_abs_tip_extension_m,
        st.steps, st.rhs_evals, st.rhs_evals_jacobian, st.jac_evals, st.lin_setups, st.err_test_fails, st.nonlin_conv_fails,
        args.out.display()
    );
    emit(&text)
}
