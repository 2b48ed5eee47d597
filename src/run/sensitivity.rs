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

use super::rebuilt::Rebuilt;
use super::*;
use crate::model::libration::C64;
use crate::scenario::Scenario;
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

/// Where the derivatives ∂f/∂p come from.
enum Source {
    /// The model's own parameters (indices of its [`Parameters`]), exact.
    Own(Vec<usize>),
    /// Models rebuilt from the scenario with each key moved ([`Rebuilt`]).
    Rebuilt(Box<Rebuilt>),
}

/// Integrates the scenario's `model` as `run` does, with the forward sensitivities of its
/// state to the scenario keys `keys`, and differentiates the residual libration, the largest
/// |α| and the model's extrema. Keys the model differentiates itself
/// ([`Model::parameter_keys`]) have its exact ∂f/∂p; any other numeric key of the scenario
/// is differentiated through models rebuilt with it moved ([`Rebuilt`]).
pub fn forward_sensitivities(
    model: &mut dyn Model,
    scenario: &Scenario,
    keys: &[String],
) -> Result<SensitivityRun, RunError> {
    let (run, releases) = (&scenario.run, &scenario.releases);
    if !releases.is_empty() {
        return Err(RunError::refused(
            "sensitivities of runs with releases are not differentiated yet (a release \
             changes the state)"
                .into(),
        ));
    }
    let own =
        model.parameters().is_some() && keys.iter().all(|k| model.parameter_keys().contains(k));
    let mut source = if own || keys.is_empty() {
        Source::Own(parameter_indices(model, keys)?)
    } else {
        check_keys(keys)?;
        Source::Rebuilt(Box::new(Rebuilt::new(scenario, keys)?))
    };
    let omega = model.omega();
    let climbers = model.climbers().to_vec();
    let (t_end, schedule) = span(model, run, releases)?;
    let tau_end = t_end * omega;
    let mut options = solver_options(model, run);
    if !matches!(options.method, Method::Bdf | Method::Adams) {
        options.method = Method::Bdf;
    }
    let y0 = model.initial_state().to_vec();
    let (params, values, initial, how) = match &source {
        Source::Own(p) => (
            p.clone(),
            parameter_values(model, p)?,
            vec![vec![0.0; y0.len()]; p.len()],
            "the model's exact ∂f/∂p",
        ),
        Source::Rebuilt(r) => (
            (0..keys.len()).collect(),
            r.values.clone(),
            r.initial(y0.len())?,
            "∂f/∂p by central differences of models rebuilt with each key moved by 1e-4",
        ),
    };
    let method = format!(
        "forward (CVODES {:?}, simultaneous corrector; {how})",
        options.method
    );
    let integrator = Integrator::Ode(options);
    let track = SensTrack::new(
        crate::solver::SensitivityOptions {
            method: SensitivityMethod::Simultaneous,
            error_control: true,
            params: params.clone(),
            ..Default::default()
        },
        initial,
    );
    let (seg, layout) = {
        let mut system = WithRoots::new(&mut *model, Vec::new());
        if let Source::Rebuilt(r) = &mut source {
            system.parameters = Some(r.as_mut());
        }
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
    if let Some(r) = residual_sensitivity(model, &mut source, &seg, last)? {
        outputs.push(r);
    }
    outputs.extend(maxima_sensitivities(model, &mut source, &seg, layout)?);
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

/// Keys named once each.
fn check_keys(keys: &[String]) -> Result<(), RunError> {
    for (i, k) in keys.iter().enumerate() {
        if keys[..i].contains(k) {
            return Err(RunError::refused(format!("--param {k}: given twice")));
        }
    }
    Ok(())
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

/// The mode's coordinate of `y` and the last arrival in the model with parameter `j` moved
/// by `sign` · h, and h.
fn perturbed(
    model: &mut dyn Model,
    source: &mut Source,
    j: usize,
    sign: f64,
    y: &[f64],
) -> Result<(Option<C64>, Option<f64>, f64), RunError> {
    let look = |m: &mut dyn Model| {
        let c = m.libration_mode().map(|q| q.coordinate(y));
        (c, last_arrival(m.climbers()))
    };
    match source {
        Source::Own(params) => {
            let i = params[j];
            let h = step(all_values(model)?[i]);
            let (c, a) = with_parameter(model, i, sign * h, look)?;
            Ok((c, a, h))
        }
        Source::Rebuilt(r) => {
            let h = r.steps[j];
            let (c, a) = look(r.pairs[j][usize::from(sign < 0.0)].as_mut());
            Ok((c, a, h))
        }
    }
}

fn residual_sensitivity(
    model: &mut dyn Model,
    source: &mut Source,
    seg: &Segmented,
    last: Option<f64>,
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
    let tau_a = seg.marks[k].1;
    // The state's rate at the arrival: where a parameter moves the arrival, the state there
    // moves by y' dτ_a/dp besides s.
    let mut rate = vec![0.0; y.len()];
    model
        .rhs(tau_a, y, &mut rate)
        .map_err(|e| RunError::model(tau_a, model.omega(), e))?;
    let mut derivatives = Vec::with_capacity(s.len());
    for (j, sj) in s.iter().enumerate() {
        let (cp, ap, h) = perturbed(model, source, j, 1.0, y)?;
        let (cm, am, _) = perturbed(model, source, j, -1.0, y)?;
        let moved = [cp.unwrap_or(c), cm.unwrap_or(c)];
        let shift = (ap.unwrap_or(tau_a) - am.unwrap_or(tau_a)) / (2.0 * h);
        let moved_state: Vec<f64> = sj.iter().zip(&rate).map(|(s, r)| s + r * shift).collect();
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

/// Output `k` of the model at (τ, y): 0 the libration α, then the model's extrema.
fn output_of(model: &mut dyn Model, k: usize, tau: f64, y: &[f64]) -> f64 {
    if k == 0 {
        return model.libration(y)[0];
    }
    let mut q = vec![0.0; model.extrema().map_or(0, |e| e.extremum_keys().len())];
    if let Some(e) = model.extrema() {
        e.extremum_values(tau, y, &mut q);
    }
    q[k - 1]
}

/// ∂q/∂p_j at fixed (τ, y): where the output itself depends on the parameter (a finite
/// element's stress is E ε; its tip extension is taken from an equilibrium that moves).
fn direct(
    model: &mut dyn Model,
    source: &mut Source,
    j: usize,
    k: usize,
    tau: f64,
    y: &[f64],
) -> Result<f64, RunError> {
    let (plus, minus, h) = match source {
        Source::Own(params) => {
            let i = params[j];
            let h = step(all_values(model)?[i]);
            let plus = with_parameter(model, i, h, |m| output_of(m, k, tau, y))?;
            let minus = with_parameter(model, i, -h, |m| output_of(m, k, tau, y))?;
            (plus, minus, h)
        }
        Source::Rebuilt(r) => {
            let [a, b] = &mut r.pairs[j];
            (
                output_of(a.as_mut(), k, tau, y),
                output_of(b.as_mut(), k, tau, y),
                r.steps[j],
            )
        }
    };
    Ok((plus - minus) / (2.0 * h))
}

/// The largest |q| of the libration and of each of the model's extrema, with derivatives:
/// sign(q) ((∂q/∂y) s + ∂q/∂p) where the largest is.
fn maxima_sensitivities(
    model: &mut dyn Model,
    source: &mut Source,
    seg: &Segmented,
    layout: RootLayout,
) -> Result<Vec<OutputSensitivity>, RunError> {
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
    let keys: Vec<&'static str> = model
        .extrema()
        .map(|e| e.extremum_keys().to_vec())
        .unwrap_or_default();
    let names = std::iter::once("max_abs_libration_rad").chain(keys.iter().copied());
    let mut out = Vec::new();
    for (k, name) in names.enumerate() {
        if name.starts_with("min_") {
            continue;
        }
        let mut top: Option<(f64, usize)> = None;
        for (n, &(t, y, _, alpha, other)) in instants.iter().enumerate() {
            if !(if k == 0 { alpha } else { other }) {
                continue;
            }
            let v = output_of(model, k, t, y);
            if top.is_none_or(|(m, _)| v.abs() > m.abs()) {
                top = Some((v, n));
            }
        }
        let Some((v, n)) = top else { continue };
        let (t, y, s, ..) = instants[n];
        let (_, along_s) = along(&mut |y: &[f64]| output_of(model, k, t, y), y, s);
        let sign = if v < 0.0 { -1.0 } else { 1.0 };
        let mut derivatives = Vec::with_capacity(s.len());
        for (j, d) in along_s.iter().enumerate() {
            derivatives.push(sign * (d + direct(model, source, j, k, t, y)?));
        }
        out.push(OutputSensitivity {
            name: name.to_string(),
            value: v.abs(),
            derivatives,
        });
    }
    Ok(out)
}
