//! Runs of the elastic model, with the rigid model's libration for the same transit.
use super::modes::{generalized_eigen, TensionFactor};
use crate::rigid::closed_form::residual;
use crate::run::{integrate_segmented, run_rigid, Release, RunError};
use crate::scenario::ElasticSetup;
use crate::scenario_run::ReleaseTrigger;
use crate::scenario_run::RunParams;
use crate::solver::SolverStats;
use serde::Serialize;

const DAY_S: f64 = 86_400.0;

/// One output row in SI (modal coordinates dimensionless).
#[derive(Debug, Clone, PartialEq)]
pub struct ElasticRow {
    pub t_s: f64,
    pub alpha_rad: f64,
    pub alpha_rate_rad_s: f64,
    /// A_k, B_k, C.
    pub q: Vec<f64>,
    /// Ā_k = A_k − A_k,eq.
    pub a_bar: Vec<f64>,
    /// U(1) L0 − ε0 L0: tip extension beyond the nominal stretch (m).
    pub tip_extension_m: f64,
    /// V L0 at each output altitude (m).
    pub lateral_m: Vec<f64>,
    pub tension_base_n: f64,
    pub tension_geo_n: f64,
    /// Per climber: material position (m), altitude (m), speed (m/s), thrust (N).
    pub climbers: Vec<[f64; 4]>,
    /// The rigid (fixed-base) model's libration at the same time.
    pub alpha_rigid_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElasticSummary {
    pub model: &'static str,
    pub longitudinal_modes: usize,
    pub lateral_modes: usize,
    pub aerodynamic_mode: bool,
    pub basis: String,
    pub damping_ratio: f64,
    /// Ω̄a, Eq. (5.34).
    pub axial_frequency_ratio: f64,
    /// The zeroth lateral (pendulum) mode of this model's modal problem (5.43).
    pub pendulum_frequency: f64,
    pub libration_period_days: f64,
    /// Eq. (4.23) with the pendulum frequency, at the last arrival.
    pub residual_libration_rad: Option<f64>,
    pub post_arrival_max_abs_libration_rad: Option<f64>,
    pub max_abs_libration_rad: f64,
    pub max_abs_a_bar: Vec<f64>,
    pub max_abs_b: Vec<f64>,
    pub max_abs_c: Option<f64>,
    pub nominal_strain: f64,
    pub max_tension_base_n: f64,
    pub min_tension_base_n: f64,
    pub max_abs_tip_extension_m: f64,
    pub last_arrival_days: Option<f64>,
    /// The rigid fixed-base model of the same scenario.
    pub rigid_libration_frequency_w: f64,
    pub rigid_residual_libration_rad: Option<f64>,
    /// Payload releases with the orbits they start, from the elastic ribbon's local state.
    pub releases: Vec<Release>,
    pub solver: SolverStats,
    pub warnings: Vec<String>,
}

/// Integrates the elastic model of `setup` and the rigid model beside it.
pub fn run_elastic(
    setup: &mut ElasticSetup,
    run: &RunParams,
    altitudes_m: &[f64],
    progress: &mut dyn FnMut(f64),
) -> Result<(Vec<ElasticRow>, ElasticSummary), RunError> {
    run_elastic_with(setup, run, altitudes_m, true, progress)
}

/// As [`run_elastic`]; without `compare_rigid` the rigid model is not run (its columns are NaN
/// and the duration must be given), as the benchmarks need.
pub fn run_elastic_with(
    setup: &mut ElasticSetup,
    run: &RunParams,
    altitudes_m: &[f64],
    compare_rigid: bool,
    progress: &mut dyn FnMut(f64),
) -> Result<(Vec<ElasticRow>, ElasticSummary), RunError> {
    let rigid = if compare_rigid {
        Some(run_rigid(&mut setup.rigid, run, &mut |_| {})?)
    } else {
        None
    };
    let model = &mut setup.model;
    let omega = model.omega;
    let l0 = model.l0;
    let n = model.n;
    let last_arrival = model
        .climbers
        .iter()
        .map(|c| c.final_arrival())
        .fold(None, |m: Option<f64>, a| {
            Some(m.map_or(a, |m: f64| m.max(a)))
        });
    let t_end = match &rigid {
        Some(r) => r.summary.duration_days * DAY_S,
        None => run
            .duration_s
            .unwrap_or_else(|| last_arrival.map_or(30.0 * DAY_S, |a| a / omega + 10.0 * DAY_S)),
    };
    let tau_end = t_end * omega;
    let mut breaks: Vec<(f64, Option<usize>)> = Vec::new();
    for c in &model.climbers {
        for leg in &c.legs {
            for t in leg.breakpoints() {
                breaks.push((t, None));
            }
        }
    }
    if let Some(la) = last_arrival {
        breaks.push((la, Some(0)));
    }
    // Time-triggered releases end segments, tagged 1 + their index.
    let releases = setup.releases.clone();
    for (i, r) in releases.iter().enumerate() {
        if r.trigger == ReleaseTrigger::Time {
            breaks.push((r.time_s.unwrap_or(0.0) * omega, Some(1 + i)));
        }
    }
    let root_release = crate::run::release_root_indices(&releases);
    let options = run.elastic_solver_options(omega, n);
    let seg = integrate_segmented(
        model,
        &setup.y0,
        tau_end,
        run.output_interval_s * omega,
        &breaks,
        &options,
        omega,
        progress,
    )?;
    let (mb, kb) = model.lateral_matrices(TensionFactor::Exact);
    let pendulum = generalized_eigen(&mb, &kb)
        .and_then(|m| m.frequencies.first().copied())
        .unwrap_or(f64::NAN);
    let eq = model.equilibrium();
    let geo = model.ribbon.geosynchronous_radius_m - model.ribbon.earth.radius_m;
    let xi_geo = (geo / (l0 * (1.0 + model.eps0))).min(1.0);
    let nc = model.climbers.len();
    let mut thrust = vec![0.0; nc];
    let mut rows = Vec::with_capacity(seg.states.len());
    for (k, (tau, y)) in seg.states.iter().enumerate() {
        let q = &y[..n];
        model.set_time(*tau);
        if nc > 0 {
            model.thrust_n(*tau, y, &mut thrust).map_err(|e| RunError {
                t_s: tau / omega,
                source: crate::solver::SolverError::Input(e.message),
            })?;
        }
        let climbers = (0..nc)
            .map(|c| {
                let [xi, xr, _] = model.climber_kinematics(c);
                let [u, _, us, _] = model.field_at(xi, q);
                [
                    xi * l0,
                    (xi + u) * l0,
                    xr * (1.0 + us) * l0 * omega,
                    thrust[c],
                ]
            })
            .collect();
        let [u1, ..] = model.field_at(1.0, q);
        rows.push(ElasticRow {
            t_s: tau / omega,
            alpha_rad: q[0],
            alpha_rate_rad_s: y[n] * omega,
            q: q[1..].to_vec(),
            a_bar: (1..=model.modes.longitudinal)
                .map(|i| q[i] - eq[i])
                .collect(),
            tip_extension_m: (u1 - model.eps0) * l0,
            lateral_m: altitudes_m
                .iter()
                .map(|a| model.field_at((a / (l0 * (1.0 + model.eps0))).min(1.0), q)[1] * l0)
                .collect(),
            tension_base_n: model.tension_n(0.0, q),
            tension_geo_n: model.tension_n(xi_geo, q),
            climbers,
            alpha_rigid_rad: rigid
                .as_ref()
                .and_then(|r| r.rows.get(k))
                .map_or(f64::NAN, |r| r.alpha_rad),
        });
    }
    let arrival_state = seg
        .marks
        .iter()
        .find(|(tag, ..)| *tag == 0)
        .map(|(_, _, y)| y.clone());
    let mut released: Vec<Option<(f64, Vec<f64>)>> = vec![None; releases.len()];
    for (tag, tau, y) in &seg.marks {
        if *tag >= 1 && released[tag - 1].is_none() {
            released[tag - 1] = Some((*tau, y.clone()));
        }
    }
    for ev in &seg.events {
        for (k, &f) in ev.fired.iter().enumerate() {
            let i = root_release[k];
            if f != 0 && released[i].is_none() && ev.t >= releases[i].time_s.unwrap_or(0.0) * omega
            {
                released[i] = Some((ev.t, ev.y.clone()));
            }
        }
    }
    let mut warnings = setup.warnings.clone();
    let mut release_records = Vec::new();
    let earth = model.ribbon.earth;
    for (i, r) in releases.iter().enumerate() {
        let Some((tau, y)) = &released[i] else {
            warnings.push(format!(
                "releases[{i}] ({:?}) did not happen before the run ended",
                r.trigger
            ));
            continue;
        };
        model.set_time(*tau);
        let (pos, vel) = model.climber_inertial_state(r.climber, y);
        let [xi, xr, _] = model.climber_kinematics(r.climber);
        let [_, _, us, _] = model.field_at(xi, &y[..n]);
        release_records.push(Release::from_state(
            &earth,
            (i, r),
            tau / omega,
            [y[0], y[n] * omega],
            pos,
            vel,
            xr * (1.0 + us) * l0 * omega,
        ));
    }
    let res = arrival_state.map(|y| residual(y[0], y[n], pendulum));
    let na = model.modes.longitudinal;
    let nb = model.modes.lateral;
    let col_max =
        |f: &dyn Fn(&ElasticRow) -> f64| rows.iter().map(f).fold(0.0f64, |a, v| a.max(v.abs()));
    let summary = ElasticSummary {
        model: "elastic",
        longitudinal_modes: na,
        lateral_modes: nb,
        aerodynamic_mode: model.modes.aerodynamic,
        basis: format!("{:?}", model.modes.basis).to_lowercase(),
        damping_ratio: setup.damping_ratio,
        axial_frequency_ratio: model.omega_a2.sqrt(),
        pendulum_frequency: pendulum,
        libration_period_days: 2.0 * std::f64::consts::PI / (pendulum * omega) / DAY_S,
        residual_libration_rad: res.map(|r| r.0),
        post_arrival_max_abs_libration_rad: last_arrival.map(|la| {
            rows.iter()
                .filter(|r| r.t_s * omega > la)
                .map(|r| r.alpha_rad.abs())
                .fold(0.0, f64::max)
        }),
        max_abs_libration_rad: col_max(&|r| r.alpha_rad),
        max_abs_a_bar: (0..na).map(|k| col_max(&|r| r.a_bar[k])).collect(),
        max_abs_b: (0..nb).map(|k| col_max(&|r| r.q[na + k])).collect(),
        max_abs_c: model.modes.aerodynamic.then(|| col_max(&|r| r.q[na + nb])),
        nominal_strain: model.eps0,
        max_tension_base_n: rows
            .iter()
            .map(|r| r.tension_base_n)
            .fold(f64::NEG_INFINITY, f64::max),
        min_tension_base_n: rows
            .iter()
            .map(|r| r.tension_base_n)
            .fold(f64::INFINITY, f64::min),
        max_abs_tip_extension_m: col_max(&|r| r.tip_extension_m),
        last_arrival_days: last_arrival.map(|a| a / omega / DAY_S),
        rigid_libration_frequency_w: rigid
            .as_ref()
            .map_or(f64::NAN, |r| r.summary.libration_frequency_w),
        rigid_residual_libration_rad: rigid
            .as_ref()
            .and_then(|r| r.summary.residual_libration_rad),
        releases: release_records,
        solver: seg.stats,
        warnings,
    };
    Ok((rows, summary))
}
