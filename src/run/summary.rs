//! What a run reports: arrivals, releases and their orbits, the model's state events, the
//! residual libration and the summary.

use super::*;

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
    pub(super) fn new(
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

/// The state at each release: scheduled ones from the marks, the others from the first root
/// at or after their `time_s`.
pub(super) fn release_states(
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
pub(super) fn libration_si(model: &dyn Model, y: &[f64]) -> [f64; 2] {
    let [a, ap] = model.libration(y);
    [a, ap * model.omega()]
}

/// The arrival records, and the libration [α, α'] at the last arrival (if the run reached it).
pub(super) fn arrivals(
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
pub(super) fn release_records(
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
            // Say what gated it: the trigger, and the earliest time the scenario allows.
            let gate = match (r.trigger, r.time_s) {
                (ReleaseTrigger::Time, _) => String::new(),
                (_, Some(t)) if t > 0.0 => format!(
                    " (its trigger counts only from releases[{i}].time_s = {} s = {} days)",
                    show(t),
                    show_fixed(t / DAY_S, 3)
                ),
                _ => String::new(),
            };
            warnings.push(format!(
                "releases[{i}] ({} trigger) did not happen before the run ended at {} days{gate}",
                format!("{:?}", r.trigger).to_lowercase(),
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
pub(super) fn model_events(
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

pub(super) fn climber_summaries(model: &dyn Model, table: &Table) -> Vec<ClimberSummary> {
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
pub(super) fn details(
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
pub(super) fn finish(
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
    // The amplitude after arrival is a maximum over what follows: less than a libration
    // period of it is a lower bound.
    let period = 2.0 * std::f64::consts::PI / w;
    if let Some(la) = arrived.filter(|la| end - la < period && post_arrival.is_some()) {
        warnings.push(format!(
            "the run ends {} days after the last arrival, less than one libration period ({} \
             days): the numerical amplitude after arrival is a lower bound (raise \
             run.duration_s); the residual libration is the mode's amplitude at the arrival",
            show_fixed((end - la) / omega / DAY_S, 3),
            show_fixed(period / omega / DAY_S, 3)
        ));
    }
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
