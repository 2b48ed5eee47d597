//! Runs of the rigid model: integration in segments between the climbers' breakpoints (where
//! their acceleration jumps), outputs on a fixed time grid in SI, the closed form of Ch. 4
//! beside the numbers, and a summary.
//!
//! Arrivals are known in closed form (Eq. 3.37), so each one ends a segment and its state is
//! recorded exactly there; CVODE's rootfinding is kept for events that depend on the state.

use crate::launch::{orbit_from_state, rigid_point_state, static_release, Orbit};
use crate::rigid::closed_form::{residual, wind_coefficient, ConstantSpeedTransit, Stability};
use crate::scenario::RigidSetup;
use crate::scenario_run::{ReleaseSpec, ReleaseTrigger, RunParams};
use crate::solver::{
    solve_observed, OdeSystem, RootEvent, SolverError, SolverOptions, SolverStats,
};
use serde::Serialize;
use std::fmt;

const DAY_S: f64 = 86_400.0;

/// A run that failed, with the time reached in seconds.
#[derive(Debug, Clone)]
pub struct RunError {
    pub t_s: f64,
    pub source: SolverError,
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "integration failed at t = {:.1} s ({:.4} days): {} (times inside the solver are τ = Ωt)",
            self.t_s,
            self.t_s / DAY_S,
            self.source
        )
    }
}

impl std::error::Error for RunError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// One output row in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub t_s: f64,
    pub alpha_rad: f64,
    pub alpha_rate_rad_s: f64,
    pub base_displacement_m: f64,
    pub base_velocity_m_s: f64,
    /// Per climber: position along the ribbon (m), altitude (m), speed (m/s), thrust (N).
    pub climbers: Vec<[f64; 4]>,
    /// The closed-form libration of Eq. (4.24) (single-climber, single-leg runs).
    pub alpha_closed_form_rad: Option<f64>,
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
    /// Inertial speed along the ribbon of the climber at release (m/s).
    pub climber_speed_m_s: f64,
    /// The orbit from the full inertial state (libration, base motion, climber speed).
    pub orbit: Orbit,
    /// The orbit of a release at the same altitude from the static ribbon (§6.1).
    pub static_orbit: Orbit,
    /// |v − v_static|: the impulse that would give the static release's orbit (m/s);
    /// Ω W α_res d0 (Eq. 6.3) for a vertical release of a swinging ribbon.
    pub correction_impulse_m_s: f64,
}

/// Root-function index → release index (state-triggered releases, in scenario order).
pub fn release_root_indices(releases: &[ReleaseSpec]) -> Vec<usize> {
    releases
        .iter()
        .enumerate()
        .filter(|(_, r)| r.trigger != ReleaseTrigger::Time)
        .map(|(i, _)| i)
        .collect()
}

impl Release {
    /// The release record for a payload at inertial position `pos` and velocity `vel` (m, m/s,
    /// planar, origin at the Earth's centre), with libration [α, α̇] at release.
    pub fn from_state(
        earth: &crate::earth::Earth,
        (index, spec): (usize, &ReleaseSpec),
        t_s: f64,
        libration: [f64; 2],
        pos: [f64; 2],
        vel: [f64; 2],
        climber_speed_m_s: f64,
    ) -> Self {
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
            climber_speed_m_s,
            orbit,
            static_orbit: static_release(earth, altitude),
            correction_impulse_m_s: dv,
        }
    }
}

/// The closed-form prediction of Eqs. (4.22)–(4.24) for a single constant-speed climber.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedFormSummary {
    pub residual_libration_rad: f64,
    pub residual_phase_rad: f64,
    /// τ_f = (D_f − D_i)/V_c, the transit with instantaneous ramps (days).
    pub transit_days: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClimberSummary {
    pub mass_kg: f64,
    /// M̄e of Eq. (4.20).
    pub mass_ratio_bar: f64,
    pub departure_days: f64,
    pub arrival_days: f64,
    /// Duration of the first leg's acceleration (h).
    pub first_ramp_hours: f64,
    pub max_abs_thrust_n: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub model: &'static str,
    pub method: String,
    pub rtol: f64,
    /// W, Eq. (4.16), and the libration period (days of 86,400 s).
    pub libration_frequency_w: f64,
    pub libration_period_days: f64,
    /// Eq. (4.10) and the eigenvalues of the linearised system for the heaviest climber
    /// (800 kg when there is none).
    pub stability: Stability,
    /// Eq. (4.42) for a constant wind: the peak 2 k b_eff v_w² of α(τ) = k b_eff v_w² (1 − cos Wτ).
    pub wind_closed_form_peak_rad: Option<f64>,
    /// Amplitude and phase after the last arrival from the state there, Eq. (4.23).
    pub residual_libration_rad: Option<f64>,
    pub residual_phase_rad: Option<f64>,
    /// max |α| over the output rows after the last arrival (the numerical amplitude).
    pub post_arrival_max_abs_libration_rad: Option<f64>,
    pub max_abs_libration_rad: f64,
    /// max |α| while any climber moves.
    pub max_abs_libration_in_transit_rad: f64,
    pub max_abs_base_displacement_m: f64,
    pub last_arrival_days: Option<f64>,
    pub duration_days: f64,
    pub closed_form: Option<ClosedFormSummary>,
    pub climbers: Vec<ClimberSummary>,
    pub arrivals: Vec<Arrival>,
    pub releases: Vec<Release>,
    pub solver: SolverStats,
    pub warnings: Vec<String>,
}

/// Rows and summary of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub rows: Vec<Row>,
    pub summary: RunSummary,
}

fn add_stats(total: &mut SolverStats, s: &SolverStats) {
    total.steps += s.steps;
    total.step_attempts += s.step_attempts;
    total.rhs_evals += s.rhs_evals;
    total.rhs_evals_jacobian += s.rhs_evals_jacobian;
    total.jac_evals += s.jac_evals;
    total.lin_setups += s.lin_setups;
    total.nonlin_iters += s.nonlin_iters;
    total.nonlin_conv_fails += s.nonlin_conv_fails;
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

/// A segmented integration: states on the output grid, states at tagged segment ends,
/// root events, and the summed solver statistics.
#[derive(Debug, Clone)]
pub struct Segmented {
    /// (τ, y) at t = 0, every output time and the end.
    pub states: Vec<(f64, Vec<f64>)>,
    /// (tag, τ, y) at every segment end that carried a tag.
    pub marks: Vec<(usize, f64, Vec<f64>)>,
    pub events: Vec<RootEvent>,
    pub stats: SolverStats,
}

/// Integrates `system` from τ = 0 to `tau_end`, restarting the solver at each break (where
/// prescribed inputs are not smooth), with outputs every `dt`. Breaks are (τ, tag).
#[allow(clippy::too_many_arguments)]
pub fn integrate_segmented(
    system: &mut dyn OdeSystem,
    y0: &[f64],
    tau_end: f64,
    dt: f64,
    breaks: &[(f64, Option<usize>)],
    options: &SolverOptions,
    omega: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<Segmented, RunError> {
    let mut grid: Vec<f64> = (0..)
        .map(|k| k as f64 * dt)
        .take_while(|&t| t < tau_end * (1.0 - 1e-12))
        .collect();
    grid.push(tau_end);
    let mut ends: Vec<(f64, Option<usize>)> = breaks
        .iter()
        .copied()
        .filter(|(t, _)| *t > 0.0 && *t <= tau_end)
        .collect();
    ends.sort_by(|a, b| a.0.total_cmp(&b.0));
    ends.push((tau_end, None));
    let mut out = Segmented {
        states: vec![(0.0, y0.to_vec())],
        marks: Vec::new(),
        events: Vec::new(),
        stats: SolverStats::default(),
    };
    for (t, tag) in breaks {
        if *t <= 0.0 {
            if let Some(tag) = tag {
                out.marks.push((*tag, 0.0, y0.to_vec()));
            }
        }
    }
    let mut y = y0.to_vec();
    let mut t0 = 0.0;
    let mut gi = 1;
    for (b, tag) in ends {
        if b > t0 {
            let mut times: Vec<f64> = Vec::new();
            while gi < grid.len() && grid[gi] < b * (1.0 - 1e-14) {
                times.push(grid[gi]);
                gi += 1;
            }
            times.push(b);
            let sol = solve_observed(system, t0, &y, &times, options, &mut |t, _| {
                progress(t / tau_end)
            })
            .map_err(|source| RunError {
                t_s: source.time_reached().unwrap_or(t0) / omega,
                source,
            })?;
            add_stats(&mut out.stats, &sol.stats);
            out.events.extend(sol.events.iter().cloned());
            let n = sol.t.len();
            for k in 0..n - 1 {
                out.states.push((sol.t[k], sol.y[k].clone()));
            }
            y = sol.y[n - 1].clone();
            if gi < grid.len() && (grid[gi] - b).abs() <= 1e-12 * b.max(1.0) {
                out.states.push((b, y.clone()));
                gi += 1;
            } else if b == tau_end {
                out.states.push((b, y.clone()));
            }
            t0 = b;
        }
        if let Some(tag) = tag {
            out.marks.push((tag, b, y.clone()));
        }
    }
    Ok(out)
}

/// What happens at a segment end.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mark {
    None,
    Arrival(usize, usize),
    Release(usize),
}

/// Integrates the rigid model of `setup`; `progress(fraction)` is called as output rows come.
pub fn run_rigid(
    setup: &mut RigidSetup,
    run: &RunParams,
    progress: &mut dyn FnMut(f64),
) -> Result<RunResult, RunError> {
    run_rigid_with_releases(setup, run, &[], progress)
}

/// As [`run_rigid`], with payload releases (thesis §6.2). `releases` are the scenario's; the
/// model's root functions must be those [`crate::scenario::Scenario::rigid_setup`] built.
pub fn run_rigid_with_releases(
    setup: &mut RigidSetup,
    run: &RunParams,
    releases: &[ReleaseSpec],
    progress: &mut dyn FnMut(f64),
) -> Result<RunResult, RunError> {
    let model = &mut setup.model;
    let omega = model.omega;
    let (h, l0) = (model.h, model.l0);
    let fixed = model.base.fixed;
    let last_arrival = model
        .climbers
        .iter()
        .map(|c| c.final_arrival())
        .fold(None, |m: Option<f64>, a| Some(m.map_or(a, |m| m.max(a))));
    let t_end = run.duration_s.unwrap_or_else(|| match last_arrival {
        Some(a) => a / omega + 10.0 * DAY_S,
        None => 30.0 * DAY_S,
    });
    let tau_end = t_end * omega;
    let dt = run.output_interval_s * omega;
    // Breakpoints: where some climber's acceleration or speed jumps.
    let mut breaks: Vec<(f64, Mark)> = Vec::new();
    for (ci, c) in model.climbers.iter().enumerate() {
        for (li, leg) in c.legs.iter().enumerate() {
            let b = leg.breakpoints();
            for (k, &t) in b.iter().enumerate() {
                breaks.push((
                    t,
                    if k == 3 {
                        Mark::Arrival(ci, li)
                    } else {
                        Mark::None
                    },
                ));
            }
        }
    }
    for (i, r) in releases.iter().enumerate() {
        if r.trigger == ReleaseTrigger::Time {
            breaks.push((r.time_s.unwrap_or(0.0) * omega, Mark::Release(i)));
        }
    }
    breaks.retain(|(t, _)| *t <= tau_end);
    // Root index → release index, in the order the setup built the root functions.
    let root_release = release_root_indices(releases);
    let mut released: Vec<Option<(f64, Vec<f64>)>> = vec![None; releases.len()];
    // Breaks at t ≤ 0 (a release at the start) are recorded at t = 0 by integrate_segmented.
    let options = run.solver_options(omega, h, fixed);

    let single = (model.climbers.len() == 1 && model.climbers[0].legs.len() == 1)
        .then(|| model.climbers[0].legs[0]);
    let w = model.libration_frequency();
    let closed = single.map(|leg| {
        // Free oscillation until departure, then Eq. (4.24).
        let (a0, a0p) = (setup.y0[0], setup.y0[1]);
        let (s, c) = (w * leg.start).sin_cos();
        let transit = ConstantSpeedTransit {
            w,
            mass_ratio_bar: model.mass_ratio_bar(model.climbers[0].mass_kg),
            speed: if leg.to >= leg.from {
                leg.cruise_speed
            } else {
                -leg.cruise_speed
            },
            from: leg.from,
            alpha0: a0 * c + a0p / w * s,
            alpha0_prime: -a0 * w * s + a0p * c,
        };
        (leg, transit, a0, a0p)
    });

    let tags: Vec<Mark> = breaks.iter().map(|(_, m)| *m).collect();
    let tagged: Vec<(f64, Option<usize>)> = breaks
        .iter()
        .enumerate()
        .map(|(i, (t, m))| (*t, (*m != Mark::None).then_some(i)))
        .collect();
    let seg = integrate_segmented(
        model, &setup.y0, tau_end, dt, &tagged, &options, omega, progress,
    )?;
    let stats = seg.stats;
    let states = seg.states;
    let mut arrivals_raw: Vec<(usize, usize, f64, Vec<f64>)> = Vec::new();
    for (tag, b, y) in seg.marks {
        match tags[tag] {
            Mark::Arrival(ci, li) => arrivals_raw.push((ci, li, b, y)),
            Mark::Release(i) => {
                if released[i].is_none() {
                    released[i] = Some((b, y));
                }
            }
            Mark::None => {}
        }
    }
    for ev in &seg.events {
        for (k, &f) in ev.fired.iter().enumerate() {
            let i = root_release[k];
            let after = releases[i].time_s.unwrap_or(0.0) * omega;
            if f != 0 && released[i].is_none() && ev.t >= after {
                released[i] = Some((ev.t, ev.y.clone()));
            }
        }
    }

    // Rows in SI.
    let nc = model.climbers.len();
    let mut thrust = vec![0.0; nc];
    let mut rows = Vec::with_capacity(states.len());
    for (tau, s) in &states {
        model.thrust_n(*tau, s, &mut thrust);
        let mut cl = Vec::with_capacity(nc);
        for k in 0..nc {
            let [de, dep, _] = model.climber_kinematics(k);
            cl.push([
                de * l0,
                model.altitude_m(de, s),
                dep * l0 * omega,
                thrust[k],
            ]);
        }
        let (db, dbp) = if fixed {
            (0.0, 0.0)
        } else {
            (s[2] * h, s[3] * h * omega)
        };
        rows.push(Row {
            t_s: tau / omega,
            alpha_rad: s[0],
            alpha_rate_rad_s: s[1] * omega,
            base_displacement_m: db,
            base_velocity_m_s: dbp,
            climbers: cl,
            alpha_closed_form_rad: closed.as_ref().map(|(leg, tr, a0, a0p)| {
                if *tau < leg.start {
                    a0 * (w * tau).cos() + a0p / w * (w * tau).sin()
                } else {
                    tr.alpha(leg.to, tau - leg.start)
                }
            }),
        });
    }

    let arrivals: Vec<Arrival> = arrivals_raw
        .iter()
        .map(|(ci, li, tau, s)| Arrival {
            climber: *ci,
            leg: *li,
            t_s: tau / omega,
            t_days: tau / omega / DAY_S,
            alpha_rad: s[0],
            alpha_rate_rad_s: s[1] * omega,
        })
        .collect();
    let last = arrivals_raw
        .iter()
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .filter(|a| Some(a.2) == last_arrival);
    let (res, phase) = match last {
        Some((_, _, _, s)) => {
            let (a, p) = residual(s[0], s[1], w);
            (Some(a), Some(p))
        }
        None => (None, None),
    };
    let first_departure = model
        .climbers
        .iter()
        .map(|c| c.departure())
        .fold(f64::INFINITY, f64::min);
    let in_transit = |t: f64| last_arrival.is_some_and(|la| t >= first_departure && t <= la);
    let max_abs = |f: &dyn Fn(&Row) -> bool| {
        rows.iter()
            .filter(|r| f(r))
            .map(|r| r.alpha_rad.abs())
            .fold(0.0f64, f64::max)
    };
    let post = last_arrival.map(|la| max_abs(&|r: &Row| r.t_s * omega > la));
    let climbers = model
        .climbers
        .iter()
        .enumerate()
        .map(|(k, c)| ClimberSummary {
            mass_kg: c.mass_kg,
            mass_ratio_bar: model.mass_ratio_bar(c.mass_kg),
            departure_days: c.departure() / omega / DAY_S,
            arrival_days: c.final_arrival() / omega / DAY_S,
            first_ramp_hours: c.legs[0].ramp_time() / omega / 3600.0,
            max_abs_thrust_n: rows
                .iter()
                .map(|r| r.climbers[k][3].abs())
                .fold(0.0, f64::max),
        })
        .collect();
    let mut warnings = setup.warnings.clone();
    let earth = model.ribbon.earth;
    let mut release_records = Vec::new();
    for (i, r) in releases.iter().enumerate() {
        let Some((tau, s)) = &released[i] else {
            warnings.push(format!(
                "releases[{i}] ({:?}) did not happen before the run ended at {:.3} days",
                r.trigger,
                t_end / DAY_S
            ));
            continue;
        };
        model.set_time(*tau);
        let [xi, xip, _] = model.climber_kinematics(r.climber);
        let (pos, vel) = rigid_point_state(model, s, xi, xip);
        release_records.push(Release::from_state(
            &earth,
            (i, r),
            tau / omega,
            [s[0], s[1] * omega],
            pos,
            vel,
            xip * l0 * omega,
        ));
    }
    if let Some(la) = last_arrival {
        if la > tau_end {
            warnings.push(format!(
                "the run ends at {:.3} days, before the last arrival at {:.3} days: no residual \
                 libration is reported (raise run.duration_s)",
                t_end / DAY_S,
                la / omega / DAY_S
            ));
        }
    }
    let summary = RunSummary {
        model: "rigid",
        method: format!("{:?}", run.method),
        rtol: run.rtol,
        libration_frequency_w: w,
        libration_period_days: model.libration_period_days(),
        stability: model.stability(
            model
                .climbers
                .iter()
                .map(|c| c.mass_kg)
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
                .unwrap_or(800.0),
        ),
        wind_closed_form_peak_rad: model.aero_params().and_then(|a| {
            a.wind_eastward_m_s.map(|v| {
                2.0 * wind_coefficient(
                    model,
                    a.drag_coefficient,
                    a.sea_level_density_kg_m3,
                    a.scale_height_m,
                ) * a.effective_width_m
                    * v
                    * v
            })
        }),
        residual_libration_rad: res,
        residual_phase_rad: phase,
        post_arrival_max_abs_libration_rad: post,
        max_abs_libration_rad: max_abs(&|_| true),
        max_abs_libration_in_transit_rad: max_abs(&|r: &Row| in_transit(r.t_s * omega)),
        max_abs_base_displacement_m: rows
            .iter()
            .map(|r| r.base_displacement_m.abs())
            .fold(0.0, f64::max),
        last_arrival_days: last_arrival.map(|a| a / omega / DAY_S),
        duration_days: t_end / DAY_S,
        closed_form: closed.as_ref().map(|(leg, tr, _, _)| {
            let (a, p) = tr.residual(leg.to);
            ClosedFormSummary {
                residual_libration_rad: a,
                residual_phase_rad: p,
                transit_days: tr.transit_time(leg.to) / omega / DAY_S,
            }
        }),
        climbers,
        arrivals,
        releases: release_records,
        solver: stats,
        warnings,
    };
    Ok(RunResult { rows, summary })
}
