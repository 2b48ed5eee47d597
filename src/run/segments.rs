//! Integration in segments: the schedule's stops, outputs on a fixed grid, the integrator
//! that runs each segment (CVODE, ARKODE or IDA) and the statistics added up.

use super::*;

fn add_sensitivity_stats(total: &mut SensitivityStats, s: &SensitivityStats) {
    total.sens_rhs_evals += s.sens_rhs_evals;
    total.rhs_evals_for_sens += s.rhs_evals_for_sens;
    total.err_test_fails += s.err_test_fails;
    total.lin_setups += s.lin_setups;
    total.nonlin_iters += s.nonlin_iters;
    total.nonlin_conv_fails += s.nonlin_conv_fails;
    total.nonlin_step_fails += s.nonlin_step_fails;
}

pub(super) fn add_stats(total: &mut SolverStats, s: &SolverStats) {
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
    /// Forward sensitivities at the same instants, when asked for ([`SensTrack`]).
    pub sens: Option<SensTrack>,
}

/// Forward sensitivities s_i = ∂y/∂p_i carried through a segmented run (CVODES): from one
/// segment's end to the next one's start, and recorded at every state, mark and root event
/// of [`Segmented`] (same indices). The parameters must not move the schedule's instants and
/// the events must not change the state (both refused where they would).
#[derive(Debug, Clone, Default)]
pub struct SensTrack {
    pub options: SensitivityOptions,
    /// s at the instant reached.
    pub current: Vec<Vec<f64>>,
    pub states: Vec<Vec<Vec<f64>>>,
    pub marks: Vec<Vec<Vec<f64>>>,
    pub events: Vec<Vec<Vec<f64>>>,
    pub stats: SensitivityStats,
    /// s at each state `advance` returned last.
    pending: Vec<Vec<Vec<f64>>>,
}

impl SensTrack {
    /// Sensitivities to the parameters `options.params` of a system of `dim` states, from
    /// `initial` (one vector per parameter) at τ = 0.
    pub fn new(options: SensitivityOptions, initial: Vec<Vec<f64>>) -> Self {
        Self {
            options,
            current: initial,
            ..Self::default()
        }
    }
}

/// The output grid of a run: 0, dt, 2dt, … below τ_end, and τ_end.
pub(super) fn output_grid(tau_end: f64, dt: f64) -> Vec<f64> {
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
    pub(super) fn solve<S: OdeSystem + DaeSystem>(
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

impl Integrator {
    /// One segment with forward sensitivities from the track's current ones (CVODES: the
    /// ODE form with BDF or Adams only).
    pub(super) fn solve_sensitivities<S: OdeSystem>(
        &self,
        system: &mut S,
        t0: f64,
        y0: &[f64],
        times: &[f64],
        track: &SensTrack,
    ) -> Result<Solution, SolverError> {
        let Self::Ode(options) = self else {
            return Err(SolverError::Input(
                "forward sensitivities need CVODES (run.method bdf or adams), not IDA".into(),
            ));
        };
        let sens = SensitivityOptions {
            initial: Some(track.current.clone()),
            ..track.options.clone()
        };
        solve_sensitivities(system, t0, y0, times, options, &sens)
    }
}

/// Times closer than this (relative) are one instant.
pub(super) fn same_instant(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// One output the integrator is asked for: a row of the output grid or a scheduled stop.
#[derive(Debug, Clone, Copy)]
pub(super) enum Output {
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
    let (span, plan) = ((tau_end, dt), (schedule, integrator, omega));
    integrate_segmented_with(system, y0, span, plan, None, progress, on_event)
}

/// [`integrate_segmented`], with forward sensitivities when `sens` is given.
pub fn integrate_segmented_with<S: OdeSystem + DaeSystem>(
    system: &mut S,
    y0: &[f64],
    (tau_end, dt): (f64, f64),
    (schedule, integrator, omega): (&[Stop], &Integrator, f64),
    sens: Option<SensTrack>,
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
        sens,
    };
    // Events at the start act on the initial state.
    for s in schedule.iter().filter(|s| s.tau <= 0.0) {
        at_stop(system, *s, 0.0, &mut y, omega, on_event, &mut out)?;
    }
    out.states.push((0.0, y.clone()));
    if let Some(t) = out.sens.as_mut() {
        t.states.push(t.current.clone());
    }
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
        let pending = out.sens.as_mut().map(|t| std::mem::take(&mut t.pending));
        for (i, ((t, o), state)) in chunk.iter().zip(states).enumerate() {
            if let (Some(track), Some(p)) = (out.sens.as_mut(), &pending) {
                track.current = p[i].clone();
                if matches!(o, Output::Row) {
                    track.states.push(p[i].clone());
                }
            }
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
                    if let Some(track) = out.sens.as_mut() {
                        track.marks.push(track.current.clone());
                    }
                }
            }
        }
        if let Some(tau) = out.stopped {
            // A stopping root: the run ends at its state.
            let y = out.events.last().map(|e| e.y.clone()).unwrap_or(y);
            out.states.push((tau, y));
            if let Some(track) = out.sens.as_mut() {
                let s = track
                    .events
                    .last()
                    .cloned()
                    .unwrap_or(track.current.clone());
                track.states.push(s);
            }
            break;
        }
        t0 = b;
    }
    Ok(out)
}

/// A restart's event: the model may change `y`; non-kink events are recorded.
pub(super) fn at_stop<S: OdeSystem>(
    system: &mut S,
    s: Stop,
    tau: f64,
    y: &mut [f64],
    omega: f64,
    on_event: &mut EventHook<'_, S>,
    out: &mut Segmented,
) -> Result<(), RunError> {
    let changed = on_event(system, s.event, tau, y).map_err(|m| RunError::model(tau, omega, m))?;
    if changed && out.sens.is_some() {
        return Err(RunError::refused(format!(
            "the model changes the state at {:?} (τ = {}): sensitivities through such an \
             event are not differentiated yet",
            s.event,
            show(tau)
        )));
    }
    if s.event != Event::Kink {
        out.marks.push((s.event, tau, y.to_vec()));
        if let Some(track) = out.sens.as_mut() {
            track.marks.push(track.current.clone());
        }
    }
    Ok(())
}

/// One segment from (t0, y) to b: the state at each of `chunk`'s times (those at t0 itself are
/// `y`).
#[allow(clippy::too_many_arguments)]
pub(super) fn advance<S: OdeSystem + DaeSystem>(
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
        let solved = match out.sens.as_ref() {
            Some(track) => integrator.solve_sensitivities(system, t0, y, &times, track),
            None => integrator.solve(system, t0, y, &times, &mut |t, _| progress(t / tau_end)),
        };
        let sol = solved.map_err(|source| {
            RunError::failed(source.time_reached().unwrap_or(t0) / omega, source)
        })?;
        add_stats(&mut out.stats, &sol.stats);
        out.events.extend(sol.events.iter().cloned());
        if let (Some(track), Some(s)) = (out.sens.as_mut(), sol.sensitivities.as_ref()) {
            track.events.extend(s.at_events.iter().cloned());
            add_sensitivity_stats(&mut track.stats, &s.stats);
        }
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
    let mut pending = Vec::new();
    let track = out.sens.as_mut();
    let at = |j: usize| {
        sol.as_ref()
            .and_then(|s| s.sensitivities.as_ref())
            .map(|s| s.at_outputs[j].clone())
    };
    let current = track.as_ref().map(|t| t.current.clone());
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
                pending.extend(at(j));
            }
            _ => {
                states.push(y.to_vec());
                pending.extend(current.clone());
            }
        }
    }
    if let Some(track) = track {
        track.pending = pending;
    }
    Ok(states)
}

/// The default length of a run (s): the last arrival plus 10 days, or 30 days without
/// climbers.
pub fn default_duration_s(climbers: &[crate::climber::Climber], omega: f64) -> f64 {
    match last_arrival(climbers) {
        Some(a) => a / omega + 10.0 * DAY_S,
        None => 30.0 * DAY_S,
    }
}

pub(super) fn last_arrival(climbers: &[crate::climber::Climber]) -> Option<f64> {
    climbers.iter().map(|c| c.final_arrival()).reduce(f64::max)
}

/// The scheduled stops of a run up to τ_end: every climber's kinks and arrivals, and the
/// time-triggered releases. A leg with ramps (T_R > 0, Eq. 3.36) has a continuous
/// acceleration, so its kinks need no restart and its arrival is read, not stopped at: the
/// run's restarts do not grow with the number of such climbers. Constant-speed legs (T_R = 0)
/// start and stop with a jump in speed, and restart the integrator there; so does every
/// release (its event may change the state). Equal kink times are merged.
pub(super) fn schedule(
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
pub(super) fn check_size(duration_s: f64, run: &RunParams, width: usize) -> Result<(), RunError> {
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
