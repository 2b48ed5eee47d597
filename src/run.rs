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
use serde::Serialize;
use std::fmt;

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

/// The output table: named columns (units in the names), one row per output time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Index of column `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// max |v| of column `name` over the rows for which `keep(t_s)` holds (0 with none).
    pub fn max_abs_where(&self, name: &str, keep: impl Fn(f64) -> bool) -> Option<f64> {
        let i = self.index(name)?;
        Some(
            self.rows
                .iter()
                .filter(|r| keep(r[0]))
                .map(|r| r[i].abs())
                .fold(0.0, f64::max),
        )
    }

    /// max |v| of column `name`.
    pub fn max_abs(&self, name: &str) -> Option<f64> {
        self.max_abs_where(name, |_| true)
    }

    /// (min, max) of column `name`.
    pub fn min_max(&self, name: &str) -> Option<(f64, f64)> {
        let v = self.column(name)?;
        Some(
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(*x), hi.max(*x))
                }),
        )
    }

    /// The table as CSV: times as written, every other value in exponent form.
    ///
    /// The header goes through the csv writer (a column name could need quoting); the
    /// values are formatted straight into one buffer, since a formatted `f64` (digits, `.`,
    /// `-`, `e`, `inf`, `NaN`) never needs quoting: the same bytes as writing every value as
    /// a csv field, without an allocation per value and the writer's per-field scan (3 ms
    /// of the 721-row Fig. 4.2 run, now 1; docs/benchmarks.md, "The run's fixed cost").
    pub fn to_csv(&self) -> Vec<u8> {
        use std::fmt::Write as _;
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.columns).expect("in-memory CSV");
        let header = w.into_inner().expect("in-memory CSV");
        // About 20 bytes a value (17 significant digits, sign and exponent).
        let mut text = String::with_capacity(self.rows.len() * (self.columns.len() * 22 + 1));
        for r in &self.rows {
            debug_assert_eq!(r.len(), self.columns.len(), "a row of the table is ragged");
            for (i, v) in r.iter().enumerate() {
                if i > 0 {
                    text.push(',');
                }
                // Writing to a String cannot fail.
                let _ = if i < 2 {
                    write!(text, "{v}")
                } else {
                    write!(text, "{v:e}")
                };
            }
            text.push('\n');
        }
        let mut out = header;
        out.extend_from_slice(text.as_bytes());
        out
    }
}

/// A climber reaching the end of a leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Arrival {
    pub climber: usize,
    pub leg: usize,
    pub t_s: f64,
    pub t_days: f64,
    pub alpha_rad: f64,
    pub alpha_rate_rad_s: f64,
}

/// A payload release and the orbit it starts (thesis §6.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Release {
    pub release: usize,
    pub climber: usize,
    pub trigger: ReleaseTrigger,
    pub t_s: f64,
    pub t_days: f64,
    pub alpha_rad: f64,
    pub alpha_rate_rad_s: f64,
    pub altitude_m: f64,
    /// Speed of the climber along the ribbon at release (m/s).
    pub climber_speed_m_s: f64,
    /// The orbit from the full inertial state (libration, base or ribbon motion, climber speed).
    pub orbit: Orbit,
    /// The orbit of a release at the same altitude from the static ribbon (§6.1).
    pub static_orbit: Orbit,
    /// |v − v_static|: the impulse that would give the static release's orbit (m/s);
    /// Ω W α_res d0 (Eq. 6.3) for a vertical release of a swinging ribbon.
    pub correction_impulse_m_s: f64,
}

impl Release {
    /// The record of release `index` from the payload's inertial state.
    fn new(
        earth: &crate::earth::Earth,
        (index, spec): (usize, &ReleaseSpec),
        t_s: f64,
        libration: [f64; 2],
        payload: crate::model::PayloadState,
    ) -> Self {
        let (pos, vel) = (payload.position_m, payload.velocity_m_s);
        let orbit = orbit_from_state(earth, pos, vel);
        let rr = (pos[0] * pos[0] + pos[1] * pos[1]).sqrt();
        let altitude = rr - earth.radius_m;
        // The static release moves at Ω r horizontally; compare in the local (radial,
        // horizontal) basis of the actual release point.
        let vr = (vel[0] * pos[0] + vel[1] * pos[1]) / rr;
        let vh = (vel[1] * pos[0] - vel[0] * pos[1]) / rr;
        let dv = (vr.powi(2) + (vh - earth.rotation_rate_rad_s * rr).powi(2)).sqrt();
        Self {
            release: index,
            climber: spec.climber,
            trigger: spec.trigger,
            t_s,
            t_days: t_s / DAY_S,
            alpha_rad: libration[0],
            alpha_rate_rad_s: libration[1],
            altitude_m: altitude,
            climber_speed_m_s: payload.speed_along_ribbon_m_s,
            orbit,
            static_orbit: static_release(earth, altitude),
            correction_impulse_m_s: dv,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClimberSummary {
    pub mass_kg: f64,
    /// M̄e of Eq. (4.20), where the model defines it.
    pub mass_ratio_bar: Option<f64>,
    pub departure_days: f64,
    pub arrival_days: f64,
    /// Duration of the first leg's acceleration (h).
    pub first_ramp_hours: f64,
    pub max_abs_thrust_n: f64,
}

/// `summary.json`: what every model reports, then the model's own entries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub model: &'static str,
    /// The SUNDIALS integrator that ran it (`CVODE BDF`, `ARKODE ARKStep, IMEX`, `IDA`).
    pub method: String,
    /// The same by its `run.method` name (`bdf`, `ARKODE_ARK436L2SA_6_3_4`).
    pub run_method: String,
    pub rtol: f64,
    /// The free-libration frequency about the parked state (per Ω) used by Eq. (4.23), and
    /// how it was found.
    pub libration_frequency: f64,
    pub libration_frequency_source: String,
    /// 2π/(frequency × Ω) in days of 86,400 s.
    pub libration_period_days: f64,
    /// Amplitude (rad of α) and phase after the last arrival: the state there projected on
    /// the model's libration mode ([`crate::model::LibrationMode::project`]).
    pub residual_libration_rad: Option<f64>,
    pub residual_phase_rad: Option<f64>,
    /// Eq. (4.23)'s one-frequency amplitude sqrt(α² + (α'/W)²) from α, α' there.
    pub residual_eq4_23_rad: Option<f64>,
    /// max |α| after the last arrival (the numerical amplitude), from the solution: at the
    /// extrema of α the rootfinding found on α', the output rows and the events, so that it
    /// does not depend on `run.output_interval_s`. None (null) if the run ended before it.
    pub post_arrival_max_abs_libration_rad: Option<f64>,
    /// max |α| over the run, from the solution as above.
    pub max_abs_libration_rad: f64,
    /// max |α| while any climber moves (up to the end of the run if it ends first).
    pub max_abs_libration_in_transit_rad: f64,
    /// The last arrival, where the run reached it (None if it ended or stopped before).
    pub last_arrival_days: Option<f64>,
    pub duration_days: f64,
    pub climbers: Vec<ClimberSummary>,
    pub arrivals: Vec<Arrival>,
    pub releases: Vec<Release>,
    /// The model's state events (rupture, slack, …) in the order they happened.
    pub events: Vec<crate::model::ModelEvent>,
    /// Where a stopping event (a rupture not accepted) ended the run (s); None if it ran on.
    pub stopped_at_s: Option<f64>,
    pub solver: SolverStats,
    pub warnings: Vec<String>,
    /// The model's own entries (see each model's `summary`).
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

impl RunSummary {
    /// A model-specific entry as f64.
    pub fn detail_f64(&self, key: &str) -> Option<f64> {
        self.details.get(key).and_then(serde_json::Value::as_f64)
    }
}

/// Output table and summary of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub table: Table,
    pub summary: RunSummary,
}

fn add_stats(total: &mut SolverStats, s: &SolverStats) {
    total.steps += s.steps;
    total.step_attempts += s.step_attempts;
    total.rhs_evals += s.rhs_evals;
    total.rhs_evals_implicit += s.rhs_evals_implicit;
    total.rhs_evals_jacobian += s.rhs_evals_jacobian;
    total.jac_evals += s.jac_evals;
    total.lin_setups += s.lin_setups;
    total.nonlin_iters += s.nonlin_iters;
    total.nonlin_conv_fails += s.nonlin_conv_fails;
    total.nonlin_step_fails += s.nonlin_step_fails;
    total.err_test_fails += s.err_test_fails;
    total.root_evals += s.root_evals;
    total.stab_lim_order_reductions += s.stab_lim_order_reductions;
    total.last_order = s.last_order;
    total.last_step = s.last_step;
    if total.initial_step == 0.0 {
        total.initial_step = s.initial_step;
    }
    total.current_time = s.current_time;
}

/// A segmented integration: states on the output grid, states at the scheduled events, root
/// events, and the summed solver statistics.
#[derive(Debug, Clone)]
pub struct Segmented {
    /// (τ, y) at t = 0, every output time and the end.
    pub states: Vec<(f64, Vec<f64>)>,
    /// (event, τ, y) at every scheduled event other than a kink, y after `on_event`.
    pub marks: Vec<(Event, f64, Vec<f64>)>,
    pub events: Vec<RootEvent>,
    pub stats: SolverStats,
    /// τ where a stopping root ended the run (its state is the last of `states`).
    pub stopped: Option<f64>,
    /// The extrema found by rootfinding (filled by [`run`]).
    pub peaks: Peaks,
}

/// The output grid of a run: 0, dt, 2dt, … below τ_end, and τ_end.
fn output_grid(tau_end: f64, dt: f64) -> Vec<f64> {
    let mut grid: Vec<f64> = (0..)
        .map(|k| k as f64 * dt)
        .take_while(|&t| t < tau_end * (1.0 - 1e-12))
        .collect();
    grid.push(tau_end);
    grid
}

/// What happens at a scheduled event: `(system, event, τ, y)`, returning whether `y` changed.
pub type EventHook<'a, S> =
    dyn FnMut(&mut S, Event, f64, &mut [f64]) -> Result<bool, ModelError> + 'a;

/// A scheduled instant. At a restart the integrator stops and starts again (the inputs are
/// not smooth there, or the event may change the state); elsewhere the state is only read
/// there (CVODE's interpolant at that output time, within its tolerances).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    pub tau: f64,
    pub event: Event,
    pub restart: bool,
}

/// The integrator of a run's segments.
#[derive(Debug, Clone, PartialEq)]
pub enum Integrator {
    /// CVODE, ERKStep or ARKStep on the ODE form y' = f(τ, y).
    Ode(SolverOptions),
    /// IDA on the residual form F(τ, y, y') = 0 of the same states. Each segment starts from
    /// y' = f(τ, y) of the ODE form (consistent: F = 0 there to roundoff).
    Dae(DaeOptions),
}

impl Integrator {
    /// One segment from (t0, y0) through `times` (after t0), `observer` at each.
    fn solve<S: OdeSystem + DaeSystem>(
        &self,
        system: &mut S,
        t0: f64,
        y0: &[f64],
        times: &[f64],
        observer: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<Solution, SolverError> {
        match self {
            Self::Ode(options) => solve_observed(system, t0, y0, times, options, observer),
            Self::Dae(options) => {
                let mut yp0 = vec![0.0; y0.len()];
                OdeSystem::rhs(system, t0, y0, &mut yp0).map_err(|e| {
                    SolverError::Input(format!(
                        "the model's right-hand side, which gives IDA's initial y', failed at \
                         τ = {}: {}",
                        show(t0),
                        e.message
                    ))
                })?;
                solve_dae_observed(system, t0, y0, &yp0, times, options, observer)
            }
        }
    }
}

/// Times closer than this (relative) are one instant.
fn same_instant(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// One output the integrator is asked for: a row of the output grid or a scheduled stop.
#[derive(Debug, Clone, Copy)]
enum Output {
    Row,
    Stop(Stop),
}

/// Integrates `system` from τ = 0 to `tau_end` in segments between the restarts of
/// `schedule`, with output rows every `dt`; `on_event` sees the state at every stop and may
/// change it at restarts.
#[allow(clippy::too_many_arguments)]
pub fn integrate_segmented<S: OdeSystem + DaeSystem>(
    system: &mut S,
    y0: &[f64],
    tau_end: f64,
    dt: f64,
    schedule: &[Stop],
    integrator: &Integrator,
    omega: f64,
    progress: &mut dyn FnMut(f64),
    on_event: &mut EventHook<'_, S>,
) -> Result<Segmented, RunError> {
    let grid = output_grid(tau_end, dt);
    let inside = |t: f64| t > 0.0 && t <= tau_end;
    let mut ends: Vec<f64> = schedule
        .iter()
        .filter(|s| s.restart && inside(s.tau))
        .map(|s| s.tau)
        .chain([tau_end])
        .collect();
    ends.sort_by(f64::total_cmp);
    ends.dedup_by(|b, a| same_instant(*a, *b));
    // Rows before stops at the same instant: a row holds the state an event acts on.
    let mut outputs: Vec<(f64, Output)> = grid[1..]
        .iter()
        .map(|t| (*t, Output::Row))
        .chain(
            schedule
                .iter()
                .filter(|s| inside(s.tau))
                .map(|s| (s.tau, Output::Stop(*s))),
        )
        .collect();
    outputs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut y = y0.to_vec();
    let mut out = Segmented {
        states: Vec::with_capacity(grid.len()),
        marks: Vec::new(),
        events: Vec::new(),
        stats: SolverStats::default(),
        stopped: None,
        peaks: Peaks::default(),
    };
    // Events at the start act on the initial state.
    for s in schedule.iter().filter(|s| s.tau <= 0.0) {
        at_stop(system, *s, 0.0, &mut y, omega, on_event, &mut out)?;
    }
    out.states.push((0.0, y.clone()));
    let (mut t0, mut next) = (0.0, 0);
    for b in ends {
        let count = outputs[next..]
            .iter()
            .take_while(|(t, _)| *t <= b || same_instant(*t, b))
            .count();
        let chunk = &outputs[next..next + count];
        next += count;
        let states = advance(
            system,
            (t0, b),
            &y,
            chunk,
            tau_end,
            integrator,
            omega,
            progress,
            &mut out,
        )?;
        for ((t, o), state) in chunk.iter().zip(states) {
            match o {
                Output::Row => out.states.push((*t, state)),
                Output::Stop(s) if s.restart => {
                    y = state;
                    at_stop(system, *s, *t, &mut y, omega, on_event, &mut out)?;
                }
                Output::Stop(s) => {
                    let mut seen = state;
                    if on_event(system, s.event, *t, &mut seen)
                        .map_err(|m| RunError::model(*t, omega, m))?
                    {
                        return Err(RunError::model(
                            *t,
                            omega,
                            ModelError::fatal(format!(
                                "the model changed the state at {:?}, which is not a restart",
                                s.event
                            )),
                        ));
                    }
                    out.marks.push((s.event, *t, seen));
                }
            }
        }
        if let Some(tau) = out.stopped {
            // A stopping root: the run ends at its state.
            let y = out.events.last().map(|e| e.y.clone()).unwrap_or(y);
            out.states.push((tau, y));
            break;
        }
        t0 = b;
    }
    Ok(out)
}

/// A restart's event: the model may change `y`; non-kink events are recorded.
fn at_stop<S: OdeSystem>(
    system: &mut S,
    s: Stop,
    tau: f64,
    y: &mut [f64],
    omega: f64,
    on_event: &mut EventHook<'_, S>,
    out: &mut Segmented,
) -> Result<(), RunError> {
    on_event(system, s.event, tau, y).map_err(|m| RunError::model(tau, omega, m))?;
    if s.event != Event::Kink {
        out.marks.push((s.event, tau, y.to_vec()));
    }
    Ok(())
}

/// One segment from (t0, y) to b: the state at each of `chunk`'s times (those at t0 itself are
/// `y`).
#[allow(clippy::too_many_arguments)]
fn advance<S: OdeSystem + DaeSystem>(
    system: &mut S,
    (t0, b): (f64, f64),
    y: &[f64],
    chunk: &[(f64, Output)],
    tau_end: f64,
    integrator: &Integrator,
    omega: f64,
    progress: &mut dyn FnMut(f64),
    out: &mut Segmented,
) -> Result<Vec<Vec<f64>>, RunError> {
    let mut times: Vec<f64> = chunk
        .iter()
        .map(|(t, _)| *t)
        .filter(|t| !same_instant(*t, t0))
        .collect();
    times.dedup_by(|b, a| same_instant(*a, *b));
    let sol = if times.is_empty() || same_instant(b, t0) {
        None
    } else {
        let sol = integrator
            .solve(system, t0, y, &times, &mut |t, _| progress(t / tau_end))
            .map_err(|source| {
                RunError::failed(source.time_reached().unwrap_or(t0) / omega, source)
            })?;
        add_stats(&mut out.stats, &sol.stats);
        out.events.extend(sol.events.iter().cloned());
        if sol.stopped_at_root {
            out.stopped = sol.events.last().map(|e| e.t);
        } else if sol.y.len() != times.len() {
            return Err(RunError::failed(
                t0 / omega,
                SolverError::Input(format!(
                    "the integrator returned {} of {} states for the segment ending at τ = {}",
                    sol.y.len(),
                    times.len(),
                    show(b)
                )),
            ));
        }
        Some(sol)
    };
    // The states of the outputs reached (all, unless a stopping root ended the segment).
    let mut j = 0;
    let mut states = Vec::with_capacity(chunk.len());
    for (t, _) in chunk {
        match &sol {
            Some(sol) if !same_instant(*t, t0) => {
                while j < sol.t.len() && !same_instant(sol.t[j], *t) && sol.t[j] < *t {
                    j += 1;
                }
                if j >= sol.t.len() {
                    break;
                }
                states.push(sol.y[j].clone());
            }
            _ => states.push(y.to_vec()),
        }
    }
    Ok(states)
}

/// State-triggered release events, found by rootfinding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RootSpec {
    /// α = 0: the ribbon is vertical.
    Vertical,
    /// The climber reaches an altitude (m).
    Altitude { climber: usize, altitude_m: f64 },
}

/// Root-function index → release index (state-triggered releases, in scenario order).
fn release_roots(releases: &[ReleaseSpec]) -> Vec<(usize, RootSpec)> {
    releases
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r.trigger {
            ReleaseTrigger::Vertical => Some((i, RootSpec::Vertical)),
            ReleaseTrigger::Altitude => Some((
                i,
                RootSpec::Altitude {
                    climber: r.climber,
                    altitude_m: r.altitude_m.unwrap_or(0.0),
                },
            )),
            ReleaseTrigger::Time => None,
        })
        .collect()
}

/// A model with the root functions of its releases, then the model's own (state events),
/// then the libration rate α' (its roots are the extrema of α, found on the integrator's
/// solution: [`Extrema`](crate::model::Extrema)): the system the integrators see, in its ODE form and (where the
/// model has one) its residual form. The model's root count is read once, here.
struct WithRoots<'a> {
    model: &'a mut dyn Model,
    roots: Vec<RootSpec>,
    /// Number of the model's own root functions, read when the run started.
    events: usize,
    /// Number of the model's quantities whose extrema are root functions ([`Extrema`](crate::model::Extrema)).
    extrema: usize,
    /// Number of the bounds of the model's range of validity ([`Model::validity_margins`]),
    /// read when the run started: stopping roots, last.
    validity: usize,
    radius_m: f64,
    /// The structure of the model's residual form's iteration matrix.
    dae_structure: JacobianStructure,
}

/// Number of root functions a run adds after the model's own for the libration: α', whose
/// roots are the extrema of α (the model's [`Extrema`](crate::model::Extrema) rates follow it).
const EXTREMUM_ROOTS: usize = 1;

impl<'a> WithRoots<'a> {
    fn new(model: &'a mut dyn Model, roots: Vec<RootSpec>) -> Self {
        let dae_structure = model
            .residual_form()
            .map_or(JacobianStructure::Dense, |d| d.jacobian_structure());
        Self {
            radius_m: model.earth().radius_m,
            events: model.event_roots().map_or(0, |e| e.event_root_count()),
            extrema: model.extrema().map_or(0, |e| e.extremum_keys().len()),
            validity: model.validity_count(),
            model,
            roots,
            dae_structure,
        }
    }

    /// The model's residual form (IDA only runs models that have one: [`check_method_fits`]).
    fn dae(&mut self) -> Result<&mut dyn DaeSystem, ModelError> {
        let name = self.model.name();
        self.model.residual_form().ok_or_else(|| {
            ModelError::fatal(format!("the {name} model has no residual form for IDA"))
        })
    }

    fn count(&self) -> usize {
        self.roots.len() + self.events + EXTREMUM_ROOTS + self.extrema + self.validity
    }

    /// The root layout: releases, the model's state events, then the extremum roots.
    fn layout(&self) -> RootLayout {
        RootLayout {
            releases: self.roots.len(),
            events: self.events,
            extrema: self.extrema,
            validity: self.validity,
        }
    }

    /// The release roots, then the model's own (state events; they never stop an IDA run:
    /// [`Roots::root_stops`] is the ODE form's), then α'; the same for both forms.
    fn values(&mut self, tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        for (k, r) in self.roots.iter().enumerate() {
            g[k] = match *r {
                RootSpec::Vertical => self.model.libration(y)[0],
                RootSpec::Altitude {
                    climber,
                    altitude_m,
                } => {
                    let p = self.model.payload_state(climber, tau, y).position_m;
                    // km, so that the root function is of order one.
                    let g = ((p[0] * p[0] + p[1] * p[1]).sqrt() - self.radius_m - altitude_m) / 1e3;
                    // The distance from Earth's centre is rounded to about 1 nm (an ulp of
                    // 6,400 km): a slow climber (low in its first ramp) stays at exactly the
                    // root's altitude for longer than SUNDIALS's root tolerance, whose check
                    // after the root then fails ("Root found at and very near t"). An exact
                    // zero counts as just above: the root is where the altitude is first
                    // reached (within that rounding) and no value is ever exactly zero.
                    if g == 0.0 {
                        f64::MIN_POSITIVE
                    } else {
                        g
                    }
                }
            };
        }
        let (nr, ne) = (self.roots.len(), self.events);
        if ne > 0 {
            let name = self.model.name();
            let events = self.model.event_roots().ok_or_else(|| {
                ModelError::fatal(format!(
                    "the {name} model no longer has the {ne} state-event root functions it had \
                     when the run started"
                ))
            })?;
            let now = events.event_root_count();
            if now != ne {
                return Err(ModelError::fatal(format!(
                    "the {name} model's event_root_count() is {now}, but it was {ne} when the \
                     run started (sizes must not change during a run)"
                )));
            }
            events.event_root_values(tau, y, &mut g[nr..nr + ne])?;
        }
        g[nr + ne] = self.model.libration(y)[1];
        let (nx, first) = (self.extrema, nr + ne + EXTREMUM_ROOTS);
        if nx > 0 {
            let name = self.model.name();
            let extrema = self.model.extrema().ok_or_else(|| {
                ModelError::fatal(format!(
                    "the {name} model no longer has the extrema it had when the run started"
                ))
            })?;
            let now = extrema.extremum_keys().len();
            if now != nx {
                return Err(ModelError::fatal(format!(
                    "the {name} model has {now} extremum quantities, but it had {nx} when the \
                     run started"
                )));
            }
            extrema.extremum_rates(tau, y, &mut g[first..first + nx]);
        }
        let (nv, first) = (self.validity, first + nx);
        if nv > 0 {
            let now = self.model.validity_count();
            if now != nv {
                return Err(ModelError::fatal(format!(
                    "the {} model's validity_count() is {now}, but it was {nv} when the run \
                     started (sizes must not change during a run)",
                    self.model.name()
                )));
            }
            self.model.validity_margins(y, &mut g[first..first + nv]);
        }
        Ok(())
    }
}

/// Where each kind of root function sits among a run's root functions.
#[derive(Debug, Clone, Copy)]
struct RootLayout {
    releases: usize,
    events: usize,
    extrema: usize,
    validity: usize,
}

impl RootLayout {
    /// Index of the first validity root (they are last).
    fn first_validity(&self) -> usize {
        self.releases + self.events + EXTREMUM_ROOTS + self.extrema
    }
}

/// The extrema a run's rootfinding found: (τ, α) at every root of α', and the largest
/// magnitude of each of the model's [`Extrema`](crate::model::Extrema) quantities (over its roots, the output rows
/// and the scheduled events), by summary key.
#[derive(Debug, Clone, Default)]
pub struct Peaks {
    pub alpha: Vec<(f64, f64)>,
    pub maxima: Vec<(&'static str, f64)>,
}

/// The extrema of a segmented run ([`Peaks`]), and the root events that only found extrema
/// removed from `seg.events` (the releases and state events stay, as before).
fn peaks(model: &mut dyn Model, seg: &mut Segmented, layout: RootLayout) -> Peaks {
    let first = layout.releases + layout.events;
    let mut out = Peaks::default();
    for ev in &seg.events {
        if ev.fired.get(first).is_some_and(|f| *f != 0) {
            out.alpha.push((ev.t, model.libration(&ev.y)[0]));
        }
    }
    if let Some(extrema) = model.extrema().filter(|_| layout.extrema > 0) {
        let keys = extrema.extremum_keys();
        let mut max = vec![0.0f64; keys.len()];
        let mut q = vec![0.0; keys.len()];
        let states = seg.states.iter().map(|(t, y)| (*t, y));
        let marks = seg.marks.iter().map(|(_, t, y)| (*t, y));
        let roots = seg
            .events
            .iter()
            .filter(|e| e.fired[first + EXTREMUM_ROOTS..].iter().any(|f| *f != 0))
            .map(|e| (e.t, &e.y));
        for (tau, y) in states.chain(marks).chain(roots) {
            extrema.extremum_values(tau, y, &mut q);
            for (m, v) in max.iter_mut().zip(&q) {
                *m = m.max(v.abs());
            }
        }
        extrema.record_maxima(&max);
        out.maxima = keys.iter().copied().zip(max).collect();
    }
    seg.events
        .retain(|e| e.fired.iter().take(first).any(|f| *f != 0));
    out
}

/// max |α| over the instants τ for which `keep(τ)` holds: at the extrema of α that the
/// rootfinding found on the solution (`peaks`), at every output row (the run's ends among
/// them) and at every scheduled event, so that it does not depend on the output interval.
/// None where no instant is kept.
fn max_abs_alpha(
    model: &dyn Model,
    seg: &Segmented,
    peaks: &[(f64, f64)],
    keep: impl Fn(f64) -> bool,
) -> Option<f64> {
    let rows = seg.states.iter().map(|(t, y)| (*t, model.libration(y)[0]));
    let marks = seg
        .marks
        .iter()
        .map(|(_, t, y)| (*t, model.libration(y)[0]));
    rows.chain(marks)
        .chain(peaks.iter().copied())
        .filter(|(t, _)| keep(*t))
        .map(|(_, a)| a.abs())
        .reduce(f64::max)
}

impl DaeSystem for WithRoots<'_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), ModelError> {
        self.dae()?.residual(t, y, yp, r)
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn DaeJacobian> {
        self.model
            .residual_form()
            .and_then(|d| d.analytic_jacobian())
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.dae_structure
    }
    fn roots(&mut self) -> Option<&mut dyn DaeRoots> {
        Some(self)
    }
}

impl DaeRoots for WithRoots<'_> {
    fn dae_root_count(&self) -> usize {
        self.count()
    }
    fn dae_root_values(
        &mut self,
        tau: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ModelError> {
        self.values(tau, y, g)
    }
}

// Every capability of the model passes through: the wrapper only adds root functions.
impl OdeSystem for WithRoots<'_> {
    fn dim(&self) -> usize {
        self.model.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.model.rhs(t, y, ydot)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.model.jacobian_structure()
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        self.model.analytic_jacobian()
    }
    fn split(&mut self) -> Option<&mut dyn SplitRhs> {
        self.model.split()
    }
    fn newton_solver(&mut self) -> Option<&mut dyn NewtonSolver> {
        self.model.newton_solver()
    }
    fn roots(&mut self) -> Option<&mut dyn Roots> {
        Some(self)
    }
}

impl Roots for WithRoots<'_> {
    fn root_count(&self) -> usize {
        self.count()
    }
    fn root_stops(&mut self, k: usize) -> bool {
        let (nr, ne) = (self.roots.len(), self.events);
        if k >= self.layout().first_validity() {
            // A bound of the range of validity crossed: the run stops there.
            return true;
        }
        (nr..nr + ne).contains(&k)
            && self
                .model
                .event_roots()
                .is_some_and(|e| e.event_root_stops(k - nr))
    }
    fn root_values(&mut self, tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        self.values(tau, y, g)
    }
}

/// The default length of a run (s): the last arrival plus 10 days, or 30 days without
/// climbers.
pub fn default_duration_s(climbers: &[crate::climber::Climber], omega: f64) -> f64 {
    match last_arrival(climbers) {
        Some(a) => a / omega + 10.0 * DAY_S,
        None => 30.0 * DAY_S,
    }
}

fn last_arrival(climbers: &[crate::climber::Climber]) -> Option<f64> {
    climbers.iter().map(|c| c.final_arrival()).reduce(f64::max)
}

/// The scheduled stops of a run up to τ_end: every climber's kinks and arrivals, and the
/// time-triggered releases. A leg with ramps (T_R > 0, Eq. 3.36) has a continuous
/// acceleration, so its kinks need no restart and its arrival is read, not stopped at: the
/// run's restarts do not grow with the number of such climbers. Constant-speed legs (T_R = 0)
/// start and stop with a jump in speed, and restart the integrator there; so does every
/// release (its event may change the state). Equal kink times are merged.
fn schedule(
    climbers: &[crate::climber::Climber],
    releases: &[ReleaseSpec],
    omega: f64,
    tau_end: f64,
) -> Vec<Stop> {
    let mut s: Vec<Stop> = Vec::new();
    for (ci, c) in climbers.iter().enumerate() {
        for (li, leg) in c.legs.iter().enumerate() {
            let b = leg.breakpoints();
            let jump = leg.time_ratio == 0.0;
            if jump {
                s.push(Stop {
                    tau: b[0],
                    event: Event::Kink,
                    restart: true,
                });
            }
            s.push(Stop {
                tau: b[3],
                event: Event::Arrival {
                    climber: ci,
                    leg: li,
                },
                restart: jump,
            });
        }
    }
    for (index, r) in releases.iter().enumerate() {
        if r.trigger == ReleaseTrigger::Time {
            s.push(Stop {
                tau: r.time_s.unwrap_or(0.0) * omega,
                event: Event::Release { index },
                restart: true,
            });
        }
    }
    s.retain(|x| x.tau <= tau_end);
    s.sort_by(|a, b| a.tau.total_cmp(&b.tau));
    s.dedup_by(|b, a| b.event == Event::Kink && a.event == Event::Kink && a.tau == b.tau);
    s
}

/// Refuses runs whose outputs would not fit in memory (before anything is integrated).
fn check_size(duration_s: f64, run: &RunParams, width: usize) -> Result<(), RunError> {
    let rows = duration_s / run.output_interval_s;
    if rows > MAX_OUTPUT_ROWS as f64 || rows * width as f64 > MAX_OUTPUT_VALUES as f64 {
        return Err(RunError::refused(format!(
            "run.duration_s / run.output_interval_s = {} s / {} s gives {} output rows of {width} \
             values; the limit is {MAX_OUTPUT_ROWS} rows and {MAX_OUTPUT_VALUES} values: raise \
             run.output_interval_s or shorten run.duration_s",
            show(duration_s),
            show(run.output_interval_s),
            crate::check::show_sig(rows.ceil(), 6)
        )));
    }
    Ok(())
}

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
    let climbers = model.climbers().to_vec();
    let t_end = run
        .duration_s
        .unwrap_or_else(|| default_duration_s(&climbers, omega));
    let width = 2 + model.columns().len() + 4 * climbers.len() + model.dim();
    check_size(t_end, run, width)?;
    let tau_end = t_end * omega;
    let schedule = schedule(&climbers, releases, omega, tau_end);
    let roots = release_roots(releases);
    let integrator = integrator(model, run);
    let y0 = model.initial_state().to_vec();
    let (mut seg, layout) = {
        let mut system = WithRoots::new(&mut *model, roots.iter().map(|r| r.1).collect());
        let layout = system.layout();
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
        (seg, layout)
    };
    let left = leave_validity(model, &mut seg, layout, omega);
    seg.peaks = peaks(model, &mut seg, layout);
    let mut result = finish(model, run, releases, &roots, seg, t_end, companion)?;
    result.summary.events.extend(left);
    Ok(result)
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

/// The output table of a segmented integration: t_s, t_days, the model's columns, the
/// climbers', and the companion's libration.
fn table(
    model: &mut dyn Model,
    seg: &Segmented,
    companion: Option<&RunResult>,
    (interval_s, t_end): (f64, f64),
) -> Result<Table, RunError> {
    let omega = model.omega();
    let nc = model.climbers().len();
    let mut columns = vec!["t_s".to_string(), "t_days".to_string()];
    columns.extend(model.columns());
    let own = columns.len() - 2;
    for k in 0..nc {
        columns.extend(CLIMBER_COLUMNS.iter().map(|c| format!("climber{k}_{c}")));
    }
    let other = companion.map(|c| {
        let alpha = c.table.column("alpha_rad").unwrap_or_default();
        (format!("alpha_{}_rad", c.summary.model), alpha)
    });
    if let Some((name, _)) = &other {
        columns.push(name.clone());
    }
    let mut climbers = vec![[0.0; 4]; nc];
    let mut rows = Vec::with_capacity(seg.states.len());
    for (i, (tau, y)) in seg.states.iter().enumerate() {
        let mut row = vec![0.0; columns.len()];
        row[0] = output_time_s(*tau, omega, interval_s, t_end);
        row[1] = row[0] / DAY_S;
        let err = |e| RunError::model(*tau, omega, e);
        model
            .write_row(*tau, y, &mut row[2..2 + own])
            .map_err(err)?;
        if nc > 0 {
            model.climber_outputs(*tau, y, &mut climbers).map_err(err)?;
        }
        for (k, c) in climbers.iter().enumerate() {
            row[2 + own + 4 * k..2 + own + 4 * k + 4].copy_from_slice(c);
        }
        if let Some((_, alpha)) = &other {
            *row.last_mut().expect("companion column") = alpha.get(i).copied().unwrap_or(f64::NAN);
        }
        rows.push(row);
    }
    Ok(Table { columns, rows })
}

/// t (s) of an output at τ: k × `interval_s` on the output grid (an integer counter: τ/Ω
/// of τ = k Δτ gave 53999.99999999999 s for the 15th hour), `t_end` at the end, τ/Ω at any
/// other instant (a stopping root).
fn output_time_s(tau: f64, omega: f64, interval_s: f64, t_end: f64) -> f64 {
    let t = tau / omega;
    let k = (t / interval_s).round();
    if same_instant(k * interval_s, t) {
        k * interval_s
    } else if same_instant(t, t_end) {
        t_end
    } else {
        t
    }
}

/// The state at each release: scheduled ones from the marks, the others from the first root
/// at or after their `time_s`.
fn release_states(
    releases: &[ReleaseSpec],
    roots: &[(usize, RootSpec)],
    seg: &Segmented,
    omega: f64,
) -> Vec<Option<(f64, Vec<f64>)>> {
    let mut released: Vec<Option<(f64, Vec<f64>)>> = vec![None; releases.len()];
    for (e, tau, y) in &seg.marks {
        if let Event::Release { index } = e {
            released[*index].get_or_insert_with(|| (*tau, y.clone()));
        }
    }
    for ev in &seg.events {
        // The model's own roots follow the releases'.
        for (k, &f) in ev.fired.iter().enumerate().take(roots.len()) {
            let i = roots[k].0;
            let after = releases[i].time_s.unwrap_or(0.0) * omega;
            if f != 0 && released[i].is_none() && ev.t >= after {
                released[i] = Some((ev.t, ev.y.clone()));
            }
        }
    }
    released
}

/// [α (rad), α̇ (rad/s)] of a state.
fn libration_si(model: &dyn Model, y: &[f64]) -> [f64; 2] {
    let [a, ap] = model.libration(y);
    [a, ap * model.omega()]
}

/// The arrival records, and the libration [α, α'] at the last arrival (if the run reached it).
fn arrivals(
    model: &dyn Model,
    seg: &Segmented,
    last: Option<f64>,
) -> (Vec<Arrival>, Option<[f64; 2]>) {
    let omega = model.omega();
    let mut out = Vec::new();
    let mut last_state = None;
    for (e, tau, y) in &seg.marks {
        if let Event::Arrival { climber, leg } = *e {
            let [alpha_rad, alpha_rate_rad_s] = libration_si(model, y);
            out.push(Arrival {
                climber,
                leg,
                t_s: tau / omega,
                t_days: tau / omega / DAY_S,
                alpha_rad,
                alpha_rate_rad_s,
            });
            if Some(*tau) == last {
                last_state = Some(model.libration(y));
            }
        }
    }
    (out, last_state)
}

/// The release records with their orbits; a warning for each release that did not happen.
fn release_records(
    model: &mut dyn Model,
    releases: &[ReleaseSpec],
    roots: &[(usize, RootSpec)],
    seg: &Segmented,
    t_end: f64,
    warnings: &mut Vec<String>,
) -> Vec<Release> {
    let (omega, earth) = (model.omega(), model.earth());
    let mut records = Vec::new();
    for (i, state) in release_states(releases, roots, seg, omega)
        .iter()
        .enumerate()
    {
        let r = &releases[i];
        let Some((tau, y)) = state else {
            warnings.push(format!(
                "releases[{i}] ({:?}) did not happen before the run ended at {} days",
                r.trigger,
                show_fixed(t_end / DAY_S, 3)
            ));
            continue;
        };
        let payload = model.payload_state(r.climber, *tau, y);
        let libration = libration_si(model, y);
        records.push(Release::new(
            &earth,
            (i, r),
            tau / omega,
            libration,
            payload,
        ));
    }
    records
}

/// The records of the model's own root events (those after the `release_roots` releases').
/// At most [`MAX_MODEL_EVENTS`] are kept (a ribbon chattering slack–taut fires thousands),
/// with a warning saying how many were left out.
fn model_events(
    model: &mut dyn Model,
    release_roots: usize,
    seg: &Segmented,
    warnings: &mut Vec<String>,
) -> Vec<crate::model::ModelEvent> {
    let mut out = Vec::new();
    let mut left_out = 0usize;
    let Some(roots) = model.event_roots() else {
        return out;
    };
    let count = roots.event_root_count();
    for ev in &seg.events {
        let fired = ev.fired.iter().enumerate().skip(release_roots).take(count);
        for (k, &f) in fired {
            if f == 0 {
                continue;
            }
            let stops = roots.event_root_stops(k - release_roots);
            if out.len() >= MAX_MODEL_EVENTS && !stops {
                left_out += 1;
                continue;
            }
            out.extend(roots.event_record(k - release_roots, f, ev.t, &ev.y));
        }
    }
    if left_out > 0 {
        warnings.push(format!(
            "{left_out} further state events after the first {MAX_MODEL_EVENTS} were not recorded"
        ));
    }
    out
}

/// The most state events of a model a run records.
pub const MAX_MODEL_EVENTS: usize = 1000;

fn climber_summaries(model: &dyn Model, table: &Table) -> Vec<ClimberSummary> {
    let omega = model.omega();
    model
        .climbers()
        .iter()
        .enumerate()
        .map(|(k, c)| ClimberSummary {
            mass_kg: c.mass_kg,
            mass_ratio_bar: model.climber_mass_ratio(k),
            departure_days: c.departure() / omega / DAY_S,
            arrival_days: c.final_arrival() / omega / DAY_S,
            first_ramp_hours: c.legs[0].ramp_time() / omega / 3600.0,
            max_abs_thrust_n: table
                .max_abs(&format!("climber{k}_thrust_n"))
                .unwrap_or(0.0),
        })
        .collect()
}

/// The model's summary entries, and the companion's libration frequency and residual.
fn details(
    model: &mut dyn Model,
    table: &Table,
    companion: Option<&RunResult>,
) -> serde_json::Map<String, serde_json::Value> {
    let mut details = model.summary(table);
    if let Some(c) = companion {
        let name = c.summary.model;
        details.insert(
            format!("{name}_libration_frequency"),
            c.summary.libration_frequency.into(),
        );
        details.insert(
            format!("{name}_residual_libration_rad"),
            c.summary.residual_libration_rad.into(),
        );
    }
    details
}

/// Arrivals, releases, the residual libration and the summary.
fn finish(
    model: &mut dyn Model,
    run: &RunParams,
    releases: &[ReleaseSpec],
    roots: &[(usize, RootSpec)],
    mut seg: Segmented,
    t_end: f64,
    companion: Option<RunResult>,
) -> Result<RunResult, RunError> {
    let omega = model.omega();
    let table = table(
        model,
        &seg,
        companion.as_ref(),
        (run.output_interval_s, t_end),
    )?;
    let climbers = model.climbers().to_vec();
    let last = last_arrival(&climbers);
    let (arrivals, last_state) = arrivals(model, &seg, last);
    // The residual: the last arrival's state projected on the model's libration mode (its
    // amplitude and phase), beside Eq. (4.23)'s one-frequency value in (α, α').
    let last_y = last.and_then(|la| {
        seg.marks
            .iter()
            .find(|(e, tau, _)| matches!(e, Event::Arrival { .. }) && *tau == la)
            .map(|(_, _, y)| y.clone())
    });
    let mode = last_y.as_ref().and_then(|_| model.libration_mode());
    let (w, source) = match &mode {
        Some(m) => (m.frequency, m.source.clone()),
        None => model.libration_frequency(),
    };
    let eq4_23 = last_state.map(|[a, ap]| residual(a, ap, w));
    let res = match (&mode, &last_y) {
        (Some(m), Some(y)) => Some(m.project(y)),
        _ => eq4_23,
    };
    let mut warnings = model.warnings().to_vec();
    if let Some(la) = last.filter(|la| *la > t_end * omega) {
        warnings.push(format!(
            "the run ends at {} days, before the last arrival at {} days: no residual \
             libration is reported (raise run.duration_s)",
            show_fixed(t_end / DAY_S, 3),
            show_fixed(la / omega / DAY_S, 3)
        ));
    }
    let releases = release_records(model, releases, roots, &seg, t_end, &mut warnings);
    let events = model_events(model, roots.len(), &seg, &mut warnings);
    let first_departure = climbers
        .iter()
        .map(|c| c.departure())
        .fold(f64::INFINITY, f64::min);
    // The arrival and the figures after it only where the run reached it.
    let end = seg.stopped.unwrap_or(t_end * omega);
    let arrived = last.filter(|la| *la <= end);
    let transit_end = last.map(|la| la.min(end));
    let in_transit = |tau: f64| transit_end.is_some_and(|e| tau >= first_departure && tau <= e);
    let alpha_max = |keep: &dyn Fn(f64) -> bool| max_abs_alpha(model, &seg, &seg.peaks.alpha, keep);
    let post_arrival = arrived.and_then(|la| alpha_max(&|tau| tau >= la));
    let max_abs_libration = alpha_max(&|_| true).unwrap_or(f64::NAN);
    let in_transit_max = alpha_max(&in_transit).unwrap_or(f64::NAN);
    let maxima = std::mem::take(&mut seg.peaks.maxima);
    let summary = RunSummary {
        model: model.name(),
        method: resolved_method(model, run).integrator().to_string(),
        run_method: resolved_method(model, run).name().to_string(),
        rtol: run.rtol,
        libration_frequency: w,
        libration_frequency_source: source,
        libration_period_days: 2.0 * std::f64::consts::PI / (w * omega) / DAY_S,
        residual_libration_rad: res.map(|r| r.0),
        residual_phase_rad: res.map(|r| r.1),
        residual_eq4_23_rad: eq4_23.map(|r| r.0),
        post_arrival_max_abs_libration_rad: post_arrival,
        max_abs_libration_rad: max_abs_libration,
        max_abs_libration_in_transit_rad: in_transit_max,
        last_arrival_days: arrived.map(|a| a / omega / DAY_S),
        duration_days: t_end / DAY_S,
        climbers: climber_summaries(model, &table),
        arrivals,
        releases,
        events,
        stopped_at_s: seg.stopped.map(|tau| tau / omega),
        solver: seg.stats,
        warnings,
        details: details(model, &table, companion.as_ref()),
    };
    let mut summary = summary;
    for (key, value) in maxima {
        summary.details.insert(key.into(), value.into());
    }
    Ok(RunResult { table, summary })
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
}

impl std::fmt::Debug for Runner<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("model", &self.scenario.model)
            .field("prebuilt", &self.model.is_some())
            .field("companion", &self.companion)
            .field("releases", &self.releases)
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

    /// Builds the model (unless given) and integrates it.
    pub fn run(self) -> Result<RunResult, ScenarioRunError> {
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
        Ok(run(model, &s.run, releases, self.companion, progress)?)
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
