//! Forward sensitivities of a run's outputs to a model's parameters (`space-elevator
//! sensitivity`): the run's own segments, schedule and rootfinding, with CVODES carrying
//! s_i = ∂y/∂p_i beside the state ([`SensTrack`]), and each output's derivative from s at
//! the instant that defines it:
//!
//! * `residual_libration_rad`, the libration mode's amplitude A = 2|uᵀ(y − y_e)| at the last
//!   arrival: dA/dp = 2 Re(c̄ dc)/|c|, dc = uᵀ s + the mode's own change (u and y_e move with
//!   p; central differences of the model's mode, a closed form or an eigenproblem, not of a
//!   run);
//! * `max_abs_libration_rad` and the model's extrema (`max_abs_base_displacement_m`, …): the
//!   largest |q| over the output rows, the scheduled events and the roots of q' found on the
//!   solution; at an interior maximum q' = 0, so the maximum's time moving with p changes
//!   nothing to first order and d max|q|/dp = sign(q) (∂q/∂y) s there.
//!
//! Where a parameter moves the last arrival (a climber's speed, time ratio, departure, from
//! and to), the residual is taken at the moved arrival: the state there moves by
//! y'(τ_a) dτ_a/dp besides s (dτ_a/dp by central differences of the closed-form arrival,
//! Eq. 3.37). The models offer no parameter that moves an instant where the integrator
//! restarts (a jump in speed), and events that change the state are refused: their jump
//! conditions are not built yet.

use super::*;
use crate::model::libration::C64;
use crate::solver::{Parameters, SensitivityMethod};

/// One output of a sensitivity run: its value and its derivative with respect to each key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputSensitivity {
    pub name: String,
    pub value: f64,
    /// d value / d key, in the output's unit per the key's unit, in the order of the keys.
    pub derivatives: Vec<f64>,
}

/// The outputs of a run and their derivatives ([`forward_sensitivities`]).
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityRun {
    pub keys: Vec<String>,
    /// The parameters' values (SI).
    pub values: Vec<f64>,
    pub outputs: Vec<OutputSensitivity>,
    pub method: String,
    pub stats: SolverStats,
    pub sensitivity_stats: SensitivityStats,
}

/// The outputs [`forward_sensitivities`] can differentiate.
pub const SENSITIVITY_OUTPUTS: [&str; 2] = ["residual_libration_rad", "max_abs_libration_rad"];

/// Integrates `model` as `run` does, with the forward sensitivities of its state to the
/// parameters `keys` (scenario keys among [`Model::parameter_keys`]), and differentiates
/// the residual libration, the largest |α| and the model's extrema.
pub fn forward_sensitivities(
    model: &mut dyn Model,
    run: &RunParams,
    releases: &[ReleaseSpec],
    keys: &[String],
) -> Result<SensitivityRun, RunError> {
    let params = parameter_indices(model, keys)?;
    if !releases.is_empty() {
        return Err(RunError::refused(
            "sensitivities of runs with releases are not differentiated yet (a release \
             changes the state)"
                .into(),
        ));
    }
    let omega = model.omega();
    let climbers = model.climbers().to_vec();
    let (t_end, schedule) = span(model, run, releases)?;
    let tau_end = t_end * omega;
    let mut options = solver_options(model, run);
    if !matches!(options.method, Method::Bdf | Method::Adams) {
        options.method = Method::Bdf;
    }
    let method = format!(
        "forward (CVODES {:?}, simultaneous corrector)",
        options.method
    );
    let integrator = Integrator::Ode(options);
    let y0 = model.initial_state().to_vec();
    let values = parameter_values(model, &params)?;
    let track = SensTrack::new(
        crate::solver::SensitivityOptions {
            method: SensitivityMethod::Simultaneous,
            error_control: true,
            params: params.clone(),
            ..Default::default()
        },
        vec![vec![0.0; y0.len()]; params.len()],
    );
    let (seg, layout) = {
        let mut system = WithRoots::new(&mut *model, Vec::new());
        let layout = system.layout();
        let seg = integrate_segmented_with(
            &mut system,
            &y0,
            (tau_end, run.output_interval_s * omega),
            (&schedule, &integrator, omega),
            Some(track),
            &mut |_| {},
            &mut |s: &mut WithRoots<'_>, e, tau, y| s.model.on_event(e, tau, y),
        )?;
        (seg, layout)
    };
    let mut outputs = Vec::new();
    let last = last_arrival(&climbers).filter(|la| *la <= tau_end);
    if let Some(r) = residual_sensitivity(model, &seg, last, &params)? {
        outputs.push(r);
    }
    outputs.extend(maxima_sensitivities(model, &seg, layout, params.len()));
    let track = seg.sens.as_ref().expect("the run carried sensitivities");
    Ok(SensitivityRun {
        keys: keys.to_vec(),
        values,
        outputs,
        method,
        stats: seg.stats.clone(),
        sensitivity_stats: track.stats.clone(),
    })
}

fn parameter_indices(model: &mut dyn Model, keys: &[String]) -> Result<Vec<usize>, RunError> {
    let known = model.parameter_keys();
    if known.is_empty() || model.parameters().is_none() {
        return Err(RunError::refused(format!(
            "the {} model declares no differentiable parameters yet",
            model.name()
        )));
    }
    if keys.is_empty() {
        return Err(RunError::refused(format!(
            "--param: name at least one parameter; the {} model differentiates {}",
            model.name(),
            known.join(", ")
        )));
    }
    let mut out = Vec::with_capacity(keys.len());
    for k in keys {
        match known.iter().position(|q| q == k) {
            Some(i) if out.contains(&i) => {
                return Err(RunError::refused(format!("--param {k}: given twice")))
            }
            Some(i) => out.push(i),
            None => {
                return Err(RunError::refused(format!(
                    "--param {k}: the {} model differentiates {} (not {k})",
                    model.name(),
                    known.join(", ")
                )))
            }
        }
    }
    Ok(out)
}

fn parameter_values(model: &mut dyn Model, params: &[usize]) -> Result<Vec<f64>, RunError> {
    let p = all_values(model)?;
    Ok(params.iter().map(|&i| p[i]).collect())
}

fn all_values(model: &mut dyn Model) -> Result<Vec<f64>, RunError> {
    let name = model.name();
    let p: &mut dyn Parameters = model
        .parameters()
        .ok_or_else(|| RunError::refused(format!("the {name} model declares no parameters")))?;
    let mut values = vec![0.0; p.param_count()];
    p.param_values(&mut values);
    Ok(values)
}

/// `f(model)` with parameter `i` moved by `d` (SI), the model's own values restored after.
fn with_parameter<R>(
    model: &mut dyn Model,
    i: usize,
    d: f64,
    f: impl FnOnce(&mut dyn Model) -> R,
) -> Result<R, RunError> {
    let own = all_values(model)?;
    let mut p = own.clone();
    p[i] += d;
    let set = |m: &mut dyn Model, p: &[f64]| -> Result<(), RunError> {
        m.parameters()
            .map(|q| q.set_param_values(p))
            .transpose()
            .map_err(|e| RunError::model(0.0, 1.0, e))
            .map(|_| ())
    };
    set(model, &p)?;
    let r = f(model);
    set(model, &own)?;
    Ok(r)
}

/// The step of a central difference in parameter `value` (relative 1e-6, absolute 1e-6 at 0).
fn step(value: f64) -> f64 {
    1e-6 * value.abs().max(1.0)
}

fn residual_sensitivity(
    model: &mut dyn Model,
    seg: &Segmented,
    last: Option<f64>,
    params: &[usize],
) -> Result<Option<OutputSensitivity>, RunError> {
    let track = seg.sens.as_ref().expect("the run carried sensitivities");
    let Some(k) = last.and_then(|la| {
        seg.marks
            .iter()
            .position(|(e, tau, _)| matches!(e, Event::Arrival { .. }) && *tau == la)
    }) else {
        return Ok(None);
    };
    let (y, s) = (&seg.marks[k].2, &track.marks[k]);
    let Some(mode) = model.libration_mode() else {
        return Ok(None);
    };
    let c = mode.coordinate(y);
    let amplitude = 2.0 * c.norm();
    let p = all_values(model)?;
    let tau_a = seg.marks[k].1;
    // The state's rate at the arrival: where a parameter moves the arrival, the state there
    // moves by y' dτ_a/dp besides s.
    let mut rate = vec![0.0; y.len()];
    model
        .rhs(tau_a, y, &mut rate)
        .map_err(|e| RunError::model(tau_a, model.omega(), e))?;
    let mut derivatives = Vec::with_capacity(params.len());
    for (j, &i) in params.iter().enumerate() {
        let h = step(p[i]);
        let mut moved = [C64::new(0.0, 0.0); 2];
        let mut arrival = [tau_a; 2];
        for ((m, a), d) in moved.iter_mut().zip(&mut arrival).zip([h, -h]) {
            let (coordinate, at) = with_parameter(model, i, d, |m| {
                let c = m.libration_mode().map(|q| q.coordinate(y));
                (c, last_arrival(m.climbers()))
            })?;
            *m = coordinate.unwrap_or(c);
            *a = at.unwrap_or(tau_a);
        }
        let shift = (arrival[0] - arrival[1]) / (2.0 * h);
        let moved_state: Vec<f64> = s[j].iter().zip(&rate).map(|(s, r)| s + r * shift).collect();
        let dc = mode.coordinate_of_difference(&moved_state) + (moved[0] - moved[1]) / (2.0 * h);
        derivatives.push(2.0 * (c.conj() * dc).re / c.norm());
    }
    Ok(Some(OutputSensitivity {
        name: "residual_libration_rad".into(),
        value: amplitude,
        derivatives,
    }))
}

/// q(y) and its derivative along each s_j: (∂q/∂y) s_j by a central difference of `q` along
/// s_j (exact for the linear outputs; second order for the others).
fn along(q: &mut dyn FnMut(&[f64]) -> f64, y: &[f64], s: &[Vec<f64>]) -> (f64, Vec<f64>) {
    let value = q(y);
    let d = s
        .iter()
        .map(|sj| {
            let size = sj.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            if size == 0.0 {
                return 0.0;
            }
            let e = 1e-7 * scale / size;
            let plus: Vec<f64> = y.iter().zip(sj).map(|(a, b)| a + e * b).collect();
            let minus: Vec<f64> = y.iter().zip(sj).map(|(a, b)| a - e * b).collect();
            (q(&plus) - q(&minus)) / (2.0 * e)
        })
        .collect();
    (value, d)
}

/// An instant a maximum may be at: τ, y, s, and whether it may hold the libration's and the
/// other extrema's maximum.
type Candidate<'a> = (f64, &'a [f64], &'a [Vec<f64>], bool, bool);

/// The largest |q| of the libration and of each of the model's extrema, with derivatives.
fn maxima_sensitivities(
    model: &mut dyn Model,
    seg: &Segmented,
    layout: RootLayout,
    n: usize,
) -> Vec<OutputSensitivity> {
    let track = seg.sens.as_ref().expect("the run carried sensitivities");
    let first = layout.releases + layout.events;
    // Every instant a maximum may be at: rows, scheduled events, roots of the extrema.
    let mut instants: Vec<Candidate<'_>> = Vec::new();
    for ((t, y), s) in seg.states.iter().zip(&track.states) {
        instants.push((*t, y, s, true, true));
    }
    for ((_, t, y), s) in seg.marks.iter().zip(&track.marks) {
        instants.push((*t, y, s, true, true));
    }
    for (e, s) in seg.events.iter().zip(&track.events) {
        let alpha = e.fired.get(first).is_some_and(|f| *f != 0);
        let other = e.fired.iter().skip(first + EXTREMUM_ROOTS).any(|f| *f != 0);
        instants.push((e.t, &e.y, s, alpha, other));
    }
    let best = |q: &mut dyn FnMut(f64, &[f64]) -> f64, which: usize| {
        let mut top: Option<(f64, Vec<f64>)> = None;
        for &(t, y, s, alpha, other) in &instants {
            if !(if which == 0 { alpha } else { other }) {
                continue;
            }
            let (v, d) = along(&mut |y: &[f64]| q(t, y), y, s);
            if top.as_ref().is_none_or(|(m, _)| v.abs() > m.abs()) {
                top = Some((v, d));
            }
        }
        top.map(|(v, d)| {
            let sign = if v < 0.0 { -1.0 } else { 1.0 };
            (v.abs(), d.iter().map(|x| sign * x).collect::<Vec<f64>>())
        })
    };
    let mut out = Vec::new();
    if let Some((value, derivatives)) = best(&mut |_, y| model.libration(y)[0], 0) {
        out.push(OutputSensitivity {
            name: "max_abs_libration_rad".into(),
            value,
            derivatives,
        });
    }
    let keys: Vec<&'static str> = model
        .extrema()
        .map(|e| e.extremum_keys().to_vec())
        .unwrap_or_default();
    for (k, key) in keys.iter().enumerate() {
        if key.starts_with("min_") {
            continue;
        }
        let mut q = vec![0.0; keys.len()];
        let mut value_of = |t: f64, y: &[f64]| {
            if let Some(e) = model.extrema() {
                e.extremum_values(t, y, &mut q);
            }
            q[k]
        };
        if let Some((value, derivatives)) = best(&mut value_of, 1) {
            out.push(OutputSensitivity {
                name: (*key).to_string(),
                value,
                derivatives,
            });
        }
    }
    debug_assert!(out.iter().all(|o| o.derivatives.len() == n));
    out
}
