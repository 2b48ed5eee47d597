//! One run for every model: the duration, the schedule of segment ends (climbers' kinks and
//! arrivals, time-triggered releases), integration in segments with outputs on a fixed grid,
//! root-triggered releases, the output table in SI, releases and their orbits (Ch. 6), the
//! residual libration of Eq. (4.23) and the summary. A model says only what is its own
//! ([`crate::model::Model`]).
//!
//! Arrivals are known in closed form (Eq. 3.37), so each one ends a segment and its state is
//! recorded exactly there; CVODE's rootfinding is kept for events that depend on the state.

use crate::check::{show, show_fixed};
use crate::launch::{orbit_from_state, static_release, Orbit};
use crate::model::registry::AutoSettings;
use crate::model::{Event, Model, CLIMBER_COLUMNS};
use crate::rigid::closed_form::residual;
use crate::scenario::{MethodName, ReleaseSpec, ReleaseTrigger, RunParams};
use crate::solver::{
    solve_dae_observed, solve_observed, DaeJacobian, DaeOptions, DaeRoots, DaeSystem,
    ImplicitOptions, Jacobian, JacobianMode, JacobianStructure, LinearSolverChoice, Method,
    ModelError, NewtonSolver, OdeSystem, RootEvent, Roots, Solution, SolverError, SolverOptions,
    SolverStats, SplitRhs, Tolerance,
};
use crate::solver::{solve_sensitivities, SensitivityOptions, SensitivityStats};
use serde::Serialize;
use std::fmt;
use std::time::Instant;

const DAY_S: f64 = 86_400.0;

/// The most output rows a run may produce (`run.duration_s` / `run.output_interval_s`).
pub const MAX_OUTPUT_ROWS: usize = 1_000_000;
/// The most output values (rows × columns, and rows × states) a run may hold: 400 MB.
pub const MAX_OUTPUT_VALUES: usize = 50_000_000;

/// A run that failed, with the time reached in seconds.
#[derive(Debug, Clone)]
pub struct RunError {
    pub t_s: f64,
    pub source: SolverError,
    /// The run was refused before anything was integrated (its inputs ask for too much).
    pub refused: bool,
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let (true, SolverError::Input(m)) = (self.refused, &self.source) {
            return write!(f, "run refused before integrating: {m}");
        }
        write!(
            f,
            "integration failed at t = {} s ({} days): {} (times inside the solver are τ = Ωt)",
            show_fixed(self.t_s, 1),
            show_fixed(self.t_s / DAY_S, 4),
            self.source
        )
    }
}

impl std::error::Error for RunError {}

impl RunError {
    fn refused(message: String) -> Self {
        Self {
            t_s: 0.0,
            source: SolverError::Input(message),
            refused: true,
        }
    }

    fn failed(t_s: f64, source: SolverError) -> Self {
        Self {
            t_s,
            source,
            refused: false,
        }
    }

    fn model(tau: f64, omega: f64, e: ModelError) -> Self {
        Self::failed(tau / omega, SolverError::Input(e.message))
    }
}

mod rebuilt;
mod roots;
mod segments;
mod sensitivity;
mod summary;
mod table;

pub use rebuilt::*;
pub use roots::*;
pub use segments::*;
pub use sensitivity::*;
pub use summary::*;
pub use table::*;

/// The method `run.method` names for this model (`auto` resolved: the model's own choice,
/// [`auto_settings`], or else [`MethodName::resolve`]).
pub fn resolved_method(model: &mut dyn Model, run: &RunParams) -> MethodName {
    let split = model.split().is_some();
    resolved_method_for(model, split, run)
}

/// [`resolved_method`] for a model that has (`split`) or has not an explicit/implicit split,
/// for a model that knows it without asking itself (its own tolerances).
pub fn resolved_method_for(model: &dyn Model, split: bool, run: &RunParams) -> MethodName {
    if let Some(auto) = auto_settings(model, run) {
        return auto.method;
    }
    let bdf_settings = run.max_order.is_some() || run.stability_limit_detection;
    run.method
        .resolve(split, model.dim(), run.rtol, bdf_settings)
}

/// `auto`'s model-specific settings: the model's own rule in the registry
/// ([`ModelPolicy::auto_settings`](crate::model::registry::ModelPolicy::auto_settings); None:
/// the generic rule, or a method other than `auto`).
fn auto_settings(model: &dyn Model, run: &RunParams) -> Option<AutoSettings> {
    if run.method != MethodName::Auto {
        return None;
    }
    crate::model::registry::by_name(model.name())?.auto_settings(model, run)
}

/// Whether `method` fits `model` (IMEX needs a split, IDA a residual form).
pub fn method_fits(method: MethodName, model: &mut dyn Model) -> bool {
    let split = model.split().is_some();
    method.fits(split, model.residual_form().is_some())
}

/// Refuses a method that does not fit the model (IMEX without a split, IDA without a
/// residual form), naming `run.method` and the methods that fit.
pub fn check_method_fits(model: &mut dyn Model, run: &RunParams) -> Result<(), RunError> {
    if method_fits(run.method, model) {
        if run.method == MethodName::Ida && run.implicit_options() != ImplicitOptions::default() {
            // IDA keeps its own Newton settings: the keys would be ignored.
            return Err(RunError::refused(
                "the run.newton_* and run.implicit_* keys apply to CVODE (bdf, adams) and the \
                 ARKODE DIRK and IMEX tables, not to run.method = \"ida\" (IDA keeps its own \
                 Newton settings)"
                    .to_string(),
            ));
        }
        let setup_keys = run.newton_setup_frequency.is_some()
            || run.newton_jacobian_frequency.is_some()
            || run.newton_delta_gamma_max.is_some();
        if setup_keys && uses_own_newton_solver(model, run) {
            // The model's solver rebuilds its Jacobian and factors for every Newton system.
            return Err(RunError::refused(format!(
                "run.newton_setup_frequency, run.newton_jacobian_frequency and \
                 run.newton_delta_gamma_max apply to SUNDIALS's linear solvers; the {} model \
                 solves its Newton systems itself and sets them up for every one (set \
                 run.linear_solver = \"sundials\" to use those keys)",
                model.name()
            )));
        }
        return Ok(());
    }
    let fitting: Vec<&str> = MethodName::all()
        .into_iter()
        .filter(|m| method_fits(*m, model))
        .map(|m| m.name())
        .collect();
    Err(RunError::refused(format!(
        "run.method = \"{}\" {}; the {} model has none. Methods that fit: {}",
        run.method.name(),
        run.method.needs(),
        model.name(),
        fitting.join(", ")
    )))
}

/// Whether the run's Newton systems go to the model's own solver
/// ([`OdeSystem::newton_solver`]): `run.linear_solver = "auto"`, the analytic Jacobian and
/// a method that takes it (CVODE, ARKStep's DIRK tables).
pub fn uses_own_newton_solver(model: &mut dyn Model, run: &RunParams) -> bool {
    let method = resolved_method(model, run);
    model.newton_solver().is_some()
        && model.analytic_jacobian().is_some()
        && run.linear_solver == LinearSolverChoice::Auto
        && run.jacobian == JacobianMode::Analytic
        && matches!(
            method.method(),
            Method::Bdf | Method::Adams | Method::Dirk(_)
        )
        && method != MethodName::Ida
}

/// The integrator of a run: IDA on the residual form for `run.method = "ida"`, otherwise the
/// ODE method of [`solver_options`].
pub fn integrator(model: &mut dyn Model, run: &RunParams) -> Integrator {
    let options = solver_options(model, run);
    match resolved_method(model, run) {
        MethodName::Ida => Integrator::Dae(DaeOptions::from_ode(&options)),
        _ => Integrator::Ode(options),
    }
}

/// Solver options of a model for a run's settings (absolute tolerances from the model).
pub fn solver_options(model: &mut dyn Model, run: &RunParams) -> SolverOptions {
    let omega = model.omega();
    let method = resolved_method(model, run).method();
    let auto = auto_settings(model, run);
    SolverOptions {
        method,
        rtol: run.rtol,
        atol: Tolerance::PerComponent(model.absolute_tolerances(run)),
        max_steps: run.max_steps,
        max_order: run.max_order.or(auto.as_ref().and_then(|a| a.max_order)),
        initial_step: None,
        max_step: run.max_step_s.map(|s| s * omega),
        stability_limit_detection: run.stability_limit_detection,
        jacobian: run.jacobian,
        implicit: auto
            .map_or_else(|| run.implicit_options(), |a| a.implicit)
            .for_method(method),
        linear_solver: run.linear_solver,
    }
}

/// Where a run's wall time went ([`Runner::timing`]), in seconds. What is not in either (the
/// run's end: its range-of-validity check, peaks, output table, residual libration, releases'
/// orbits and summary) is the rest of the run's wall time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunTiming {
    /// Everything before the integrator starts: building the model (none when the runner was
    /// given one), the companion's whole run (when it runs), the method check, the solver
    /// options and tolerances, the schedule and the initial state (s).
    pub setup_s: f64,
    /// The integration: every segment with its output states, scheduled events and roots (s).
    pub integrate_s: f64,
}

/// The clock of a timed run: when it started and where its times go.
struct Clock<'a> {
    start: Instant,
    timing: &'a mut RunTiming,
}

/// Integrates `model` over the run `run` with the payload releases `releases`, and, when
/// `compare` and the model has one, its companion model beside it; `progress(fraction)` is
/// called as output rows come.
pub fn run(
    model: &mut dyn Model,
    run: &RunParams,
    releases: &[ReleaseSpec],
    compare: bool,
    progress: &mut dyn FnMut(f64),
) -> Result<RunResult, RunError> {
    run_clocked(model, run, releases, compare, progress, None)
}

/// [`run`], its set-up and integration timed on `clock` when given.
fn run_clocked(
    model: &mut dyn Model,
    run: &RunParams,
    releases: &[ReleaseSpec],
    compare: bool,
    progress: &mut dyn FnMut(f64),
    clock: Option<Clock<'_>>,
) -> Result<RunResult, RunError> {
    check_method_fits(model, run)?;
    let companion = match model.companion().filter(|_| compare) {
        Some(mut c) => {
            // The companion runs with the same settings, or `auto` where the method does
            // not fit it (IMEX on the rigid model).
            let mut own = run.clone();
            if !method_fits(own.method, c.as_mut()) {
                own.method = MethodName::Auto;
            }
            Some(self::run(c.as_mut(), &own, &[], false, &mut |_| {})?)
        }
        None => None,
    };
    let omega = model.omega();
    let (t_end, schedule) = span(model, run, releases)?;
    let tau_end = t_end * omega;
    let roots = release_roots(releases);
    let integrator = integrator(model, run);
    let y0 = model.initial_state().to_vec();
    let (mut seg, layout) = {
        let mut system = WithRoots::new(&mut *model, roots.iter().map(|r| r.1).collect());
        let layout = system.layout();
        let started = Instant::now();
        let seg = integrate_segmented(
            &mut system,
            &y0,
            tau_end,
            run.output_interval_s * omega,
            &schedule,
            &integrator,
            omega,
            progress,
            &mut |s: &mut WithRoots<'_>, e, tau, y| s.model.on_event(e, tau, y),
        )?;
        if let Some(c) = clock {
            c.timing.setup_s = started.duration_since(c.start).as_secs_f64();
            c.timing.integrate_s = started.elapsed().as_secs_f64();
        }
        (seg, layout)
    };
    let left = leave_validity(model, &mut seg, layout, omega);
    seg.peaks = peaks(model, &mut seg, layout);
    let mut result = finish(model, run, releases, &roots, seg, t_end, companion)?;
    result.summary.events.extend(left);
    Ok(result)
}

/// A run's length t_end (s; checked against the output limits) and its schedule of stops.
fn span(
    model: &dyn Model,
    run: &RunParams,
    releases: &[ReleaseSpec],
) -> Result<(f64, Vec<Stop>), RunError> {
    let omega = model.omega();
    let climbers = model.climbers();
    let t_end = run
        .duration_s
        .unwrap_or_else(|| default_duration_s(climbers, omega));
    let width = 2 + model.columns().len() + 4 * climbers.len() + model.dim();
    check_size(t_end, run, width)?;
    Ok((t_end, schedule(climbers, releases, omega, t_end * omega)))
}

/// The run's stop where it leaves the model's range of validity ([`Model::validity`]): the
/// first output state outside it ends the run there (the states, scheduled events and root
/// events after it are dropped, as at a stopping root), and its record, which stops the run.
fn leave_validity(
    model: &dyn Model,
    seg: &mut Segmented,
    layout: RootLayout,
    omega: f64,
) -> Option<crate::model::ModelEvent> {
    // A validity root that stopped the integration where the bound was crossed; else (IDA,
    // whose roots never stop, or a state reset past a bound at an event) the first output
    // row outside the range.
    let first = layout.first_validity();
    let crossed = seg.events.iter().find_map(|e| {
        let k = (0..layout.validity).find(|&k| e.fired.get(first + k).is_some_and(|f| *f != 0))?;
        Some((e.t, model.validity_message(k, &e.y)))
    });
    let (tau, why) = match crossed {
        Some(c) => c,
        None => {
            let (i, why) = seg
                .states
                .iter()
                .enumerate()
                .find_map(|(i, (_, y))| model.validity(y).map(|w| (i, w)))?;
            (seg.states[i].0, why)
        }
    };
    seg.states.retain(|(t, _)| *t <= tau);
    seg.marks.retain(|(_, t, _)| *t <= tau);
    seg.events.retain(|e| e.t <= tau);
    seg.stopped = Some(tau);
    let t_s = tau / omega;
    Some(crate::model::ModelEvent {
        kind: "validity".into(),
        t_s,
        t_days: t_s / DAY_S,
        element: None,
        altitude_m: None,
        stress_pa: None,
        message: format!(
            "{why}, at t = {} s ({} days)",
            show_fixed(t_s, 1),
            show_fixed(t_s / DAY_S, 4)
        ),
        stopped_run: true,
    })
}

/// Why a scenario could not be run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioRunError {
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error(transparent)]
    Run(#[from] RunError),
}

/// The one entry that builds and runs a scenario, for every command (`run`, `plan`, `sweep`,
/// `bench`, `reproduce`) and the Python package: by default the scenario's own model with its
/// releases and its companion, no progress report.
///
/// ```no_run
/// # fn f(s: &space_elevator::scenario::Scenario) -> Result<(), space_elevator::run::ScenarioRunError> {
/// let result = space_elevator::run::Runner::new(s).companion(false).run()?;
/// println!("{}", result.table.rows.len());
/// # Ok(()) }
/// ```
pub struct Runner<'a> {
    scenario: &'a crate::scenario::Scenario,
    model: Option<&'a mut dyn Model>,
    companion: bool,
    releases: bool,
    progress: Option<&'a mut dyn FnMut(f64)>,
    timing: Option<&'a mut RunTiming>,
}

impl std::fmt::Debug for Runner<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("model", &self.scenario.model)
            .field("prebuilt", &self.model.is_some())
            .field("companion", &self.companion)
            .field("releases", &self.releases)
            .field("timed", &self.timing.is_some())
            .finish_non_exhaustive()
    }
}

impl<'a> Runner<'a> {
    /// A run of `scenario` as it stands.
    pub fn new(scenario: &'a crate::scenario::Scenario) -> Self {
        Self {
            scenario,
            model: None,
            companion: true,
            releases: true,
            progress: None,
            timing: None,
        }
    }

    /// Runs `model`, already built from the scenario (its warnings read, its method
    /// checked), instead of building one.
    pub fn model(mut self, model: &'a mut dyn Model) -> Self {
        self.model = Some(model);
        self
    }

    /// Whether the model's companion (if it has one) runs beside it (default on).
    pub fn companion(mut self, on: bool) -> Self {
        self.companion = on;
        self
    }

    /// Whether the scenario's payload releases happen (default on).
    pub fn releases(mut self, on: bool) -> Self {
        self.releases = on;
        self
    }

    /// Calls `progress(fraction)` as output rows come.
    pub fn progress(mut self, progress: &'a mut dyn FnMut(f64)) -> Self {
        self.progress = Some(progress);
        self
    }

    /// Times the run into `timing` ([`RunTiming`]: its set-up from this runner's
    /// [`run`](Self::run) call, its integration), written when the integration ends (left as
    /// it was when the run fails before).
    pub fn timing(mut self, timing: &'a mut RunTiming) -> Self {
        self.timing = Some(timing);
        self
    }

    /// Builds the model (unless given) and integrates it.
    pub fn run(self) -> Result<RunResult, ScenarioRunError> {
        let start = Instant::now();
        let s = self.scenario;
        let mut built;
        let model: &mut dyn Model = match self.model {
            Some(m) => m,
            None => {
                built = crate::model::build(s)?;
                built.as_mut()
            }
        };
        let releases: &[ReleaseSpec] = if self.releases { &s.releases } else { &[] };
        let mut quiet = |_: f64| {};
        let progress = self.progress.unwrap_or(&mut quiet);
        let clock = self.timing.map(|timing| Clock { start, timing });
        Ok(run_clocked(
            model,
            &s.run,
            releases,
            self.companion,
            progress,
            clock,
        )?)
    }
}

/// [`Runner`] with its defaults and `progress`: the library's one-call equivalent of
/// `space-elevator run`.
pub fn run_scenario(
    scenario: &crate::scenario::Scenario,
    progress: &mut dyn FnMut(f64),
) -> Result<RunResult, ScenarioRunError> {
    Runner::new(scenario).progress(progress).run()
}

#[cfg(test)]
mod tests {
    use super::Table;

    /// `Table::to_csv` writes what writing every value as a csv field writes (the code it
    /// replaced), for any f64: random bit patterns (subnormal, huge, NaN payloads), ±0, ±inf,
    /// and a header that needs quoting.
    #[test]
    fn csv_is_the_csv_writers_bytes_for_every_value() {
        let reference = |t: &Table| {
            let mut w = csv::Writer::from_writer(Vec::new());
            w.write_record(&t.columns).unwrap();
            for r in &t.rows {
                w.write_record(r.iter().enumerate().map(|(i, v)| {
                    if i < 2 {
                        format!("{v}")
                    } else {
                        format!("{v:e}")
                    }
                }))
                .unwrap();
            }
            w.into_inner().unwrap()
        };
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            f64::from_bits(state)
        };
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-310,
            5e-324,
        ];
        let mut rows: Vec<Vec<f64>> = (0..2_000)
            .map(|_| (0..5).map(|_| next()).collect())
            .collect();
        rows.push(special[..5].to_vec());
        rows.push(special[2..].to_vec());
        rows.push(vec![
            3600.0,
            1.0 / 24.0,
            7.811643777294478e3,
            -2.3876630423901206e-4,
            1e22,
        ]);
        let table = Table {
            columns: ["t_s", "t_days", "a, \"quoted\"", "b", "c"]
                .map(String::from)
                .to_vec(),
            rows,
        };
        assert_eq!(table.to_csv(), reference(&table));
        let empty = Table {
            columns: table.columns.clone(),
            rows: Vec::new(),
        };
        assert_eq!(empty.to_csv(), reference(&empty));
    }
}
