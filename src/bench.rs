//! Work–precision benchmarks: a scenario run with each integrator at several tolerances, its
//! error measured against a reference solution, wall time and the solvers' counts side by side.
//!
//! Times are measured here and only here (tests assert on counts and errors).
//!
//! The model is built once per design (the scenario as given) and every run, the reference's
//! and each cell's, integrates its own copy of it: the cells differ only in the integrator's
//! settings (`Variant::configure`), which no model's construction reads. A cell's wall time
//! is its copy of the model, its run and the sampling of its outputs; the one construction is
//! reported apart ([`BenchReport::model_setup_s`]).

use crate::model::{registry, Model};
use crate::run::{RunError, RunTiming, ScenarioRunError};
use crate::scenario::{MethodName, ModelKind};
use crate::scenario::{Scenario, ScenarioError};
use crate::solver::{JacobianMode, SolverStats};
use serde::Serialize;
use std::time::Instant;

/// The integrator variants compared: every [`MethodName`] (ARKODE's DIRK tables and IMEX
/// pairs among them) and BDF's variants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(into = "String")]
pub enum Variant {
    /// A method by its scenario name, with the model's exact Jacobian.
    Method(MethodName),
    /// CVODE BDF with difference-quotient Jacobians.
    BdfDq,
    /// CVODE BDF, max order 2, stability-limit detection (for undamped oscillatory modes).
    Bdf2Sld,
    /// IDA, max order 2 (BDF2 is A-stable; orders 3–5 are not, near the imaginary axis).
    Ida2,
    /// CVODE BDF, max order 2 (A-stable: the finite-element ribbon's choice, whose undamped
    /// element-scale modes sit on the imaginary axis where orders 3–5 are unstable).
    Bdf2,
}

impl From<Variant> for String {
    fn from(v: Variant) -> String {
        v.name().to_string()
    }
}

impl Variant {
    pub const BDF: Variant = Variant::Method(MethodName::Bdf);
    pub const ADAMS: Variant = Variant::Method(MethodName::Adams);

    /// Every variant (`auto` excluded: it is one of the others).
    pub fn all() -> Vec<Variant> {
        let mut v = vec![Self::BDF, Self::BdfDq, Self::Bdf2Sld, Self::Bdf2];
        for m in MethodName::all() {
            match m {
                MethodName::Auto | MethodName::Bdf => {}
                MethodName::Ida => v.extend([Variant::Method(m), Self::Ida2]),
                _ => v.push(Variant::Method(m)),
            }
        }
        v
    }

    pub fn name(self) -> &'static str {
        match self {
            Variant::Method(m) => m.name(),
            Variant::BdfDq => "bdf-dq",
            Variant::Bdf2Sld => "bdf2-sld",
            Variant::Ida2 => "ida2",
            Variant::Bdf2 => "bdf2",
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "bdf-dq" => Some(Variant::BdfDq),
            "bdf2-sld" => Some(Variant::Bdf2Sld),
            "ida2" => Some(Variant::Ida2),
            "bdf2" => Some(Variant::Bdf2),
            _ => MethodName::parse(name).map(Variant::Method),
        }
    }

    pub fn is_explicit(self) -> bool {
        matches!(self, Variant::Method(m) if m.is_explicit())
    }

    /// The scenario method the variant runs.
    pub fn method(self) -> MethodName {
        match self {
            Variant::Method(m) => m,
            Variant::BdfDq | Variant::Bdf2Sld | Variant::Bdf2 => MethodName::Bdf,
            Variant::Ida2 => MethodName::Ida,
        }
    }

    /// Whether the variant fits a model with (or without) a split and a residual form.
    pub fn fits(self, has_split: bool, has_residual_form: bool) -> bool {
        self.method().fits(has_split, has_residual_form)
    }

    /// The scenario with this integrator and tolerance; absolute tolerances scale with rtol.
    /// Only `run`'s integrator settings change (tolerances, method, Jacobian, order, step
    /// limit, Newton and stage settings): the model built from `base` is the model of each.
    pub fn configure(self, base: &Scenario, rtol: f64) -> Scenario {
        let mut s = base.clone();
        let r = &mut s.run;
        let factor = rtol / r.rtol;
        r.rtol = rtol;
        r.atol_alpha_rad *= factor;
        r.atol_alpha_rate_rad_s *= factor;
        r.atol_base_m *= factor;
        r.atol_base_velocity_m_s *= factor;
        r.atol_modal *= factor;
        r.atol_elastic_m = r.atol_elastic_m.map(|a| a * factor);
        r.atol_elastic_velocity_m_s = r.atol_elastic_velocity_m_s.map(|a| a * factor);
        r.jacobian = JacobianMode::Analytic;
        r.max_order = None;
        r.stability_limit_detection = false;
        r.max_steps = r.max_steps.max(1_000_000);
        if self.is_explicit() || self.method() == MethodName::Ida {
            // The scenario's Newton settings do not apply to an explicit method, nor to IDA.
            r.newton_conv_coef = None;
            r.newton_max_iters = None;
            r.newton_setup_frequency = None;
            r.newton_jacobian_frequency = None;
            r.newton_delta_gamma_max = None;
        }
        if !matches!(
            self,
            Variant::Method(MethodName::Dirk(_) | MethodName::Imex(_))
        ) {
            // ARKODE's stage settings do not apply to CVODE or IDA.
            r.implicit_predictor = None;
            r.implicit_deduce_rhs = None;
            r.implicit_linear = None;
            r.implicit_interpolant = None;
        }
        r.method = match self {
            Variant::Method(m) => m,
            Variant::BdfDq => {
                r.jacobian = JacobianMode::DifferenceQuotient;
                MethodName::Bdf
            }
            Variant::Bdf2Sld => {
                r.max_order = Some(2);
                r.stability_limit_detection = true;
                MethodName::Bdf
            }
            Variant::Ida2 => {
                r.max_order = Some(2);
                MethodName::Ida
            }
            Variant::Bdf2 => {
                r.max_order = Some(2);
                MethodName::Bdf
            }
        };
        s
    }

    /// The reference solution's integrator and its independent check for a model: the
    /// model's own pair ([`registry::ModelPolicy::bench_reference_pair`]).
    pub fn reference_pair(model: ModelKind) -> (Variant, Variant) {
        registry::entry(model).bench_reference_pair()
    }
}

/// Output-time samples of one run.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub t_s: Vec<f64>,
    pub alpha_rad: Vec<f64>,
    /// The model's own outputs compared by `error_modal`
    /// ([`registry::ModelPolicy::bench_outputs`]), one row per output time.
    pub modal: Vec<Vec<f64>>,
    pub stats: SolverStats,
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("{0}")]
    Run(#[from] RunError),
    /// The model failed at its initial state while its Jacobian's cost was timed.
    #[error("timing the Jacobian's cost at the initial state: {0}")]
    JacobianCost(String),
}

/// Integrates a scenario (any model, without its companion) and samples it.
pub fn trajectory(s: &Scenario) -> Result<Trajectory, BenchError> {
    let mut model = crate::model::build(s)?;
    trajectory_of(s, model.as_mut(), &mut RunTiming::default())
}

/// [`trajectory`] on `model`, built from `s` (or a copy of it, unrun); the run's set-up and
/// integration times go to `timing`.
pub fn trajectory_of(
    s: &Scenario,
    model: &mut dyn Model,
    timing: &mut RunTiming,
) -> Result<Trajectory, BenchError> {
    let r = crate::run::Runner::new(s)
        .model(model)
        .companion(false)
        .releases(false)
        .timing(timing)
        .run()
        .map_err(|e| match e {
            ScenarioRunError::Scenario(e) => BenchError::Scenario(e),
            ScenarioRunError::Run(e) => BenchError::Run(e),
        })?;
    let t = &r.table;
    let modal = registry::entry(s.model).bench_outputs(t);
    Ok(Trajectory {
        t_s: t.column("t_s").unwrap_or_default(),
        alpha_rad: t.column("alpha_rad").unwrap_or_default(),
        modal,
        stats: r.summary.solver,
    })
}

/// (max |Δα| over the output times, max |Δq| over times and modal coordinates).
pub fn errors(run: &Trajectory, reference: &Trajectory) -> (f64, f64) {
    let ea = run
        .alpha_rad
        .iter()
        .zip(&reference.alpha_rad)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let eq = run
        .modal
        .iter()
        .zip(&reference.modal)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    (ea, eq)
}

/// One cell of the benchmark table.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    pub method: &'static str,
    pub rtol: f64,
    pub error_alpha_rad: f64,
    /// None (and no `error_modal` column) for a model without modal outputs (the rigid one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_modal: Option<f64>,
    /// The cell's wall time, median of the repeats: its copy of the model, its run (set-up,
    /// integration, summary) and the sampling of its outputs.
    pub wall_median_s: f64,
    pub wall_min_s: f64,
    pub wall_max_s: f64,
    /// The part of the median run's wall time before the integrator starts: the copy of the
    /// model and the run's set-up (for an even number of repeats, the mean of the two middle
    /// runs', as the median wall time is).
    pub setup_s: f64,
    /// The part of the median run's wall time in the integrator, as `setup_s`:
    /// `setup_s + integrate_s ≤ wall_median_s`.
    pub integrate_s: f64,
    pub steps: u64,
    pub rhs_evals: u64,
    pub rhs_evals_jacobian: u64,
    pub jac_evals: u64,
    pub lin_setups: u64,
    pub err_test_fails: u64,
    pub nonlin_conv_fails: u64,
    /// RHS evaluations plus Jacobians weighted by their measured cost in RHS evaluations.
    pub rhs_equivalent_work: f64,
    /// `rhs_equivalent_work / steps` (None for a run of no step).
    pub rhs_equiv_per_step: Option<f64>,
}

/// A whole benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub model: ModelKind,
    /// The reference's integrator and its check's ([`Variant::reference_pair`]).
    pub reference_method: &'static str,
    pub reference_check_method: &'static str,
    pub reference_rtol: f64,
    /// Building the model from the scenario, once per design (s): in no cell's wall time.
    pub model_setup_s: f64,
    /// max |Δα| between the reference and its check: the reference's own accuracy.
    pub reference_check_alpha_rad: f64,
    /// The same for the modal coordinates (the finite-element ribbon's positions, m); None
    /// for a model without modal outputs (the rigid one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_check_modal: Option<f64>,
    /// Cost of one exact Jacobian in right-hand sides (timed at the initial state).
    pub jacobian_cost_rhs: f64,
    pub rows: Vec<BenchRow>,
    /// For each explicit method and each BDF tolerance: (rtol, explicit wall / BDF wall at
    /// BDF's error, interpolated on the explicit method's work–precision curve).
    pub ratios: Vec<(String, f64, Option<f64>)>,
    /// "Best implicit over best explicit" per tolerance ([`best_implicit_over_explicit`]).
    pub headline: Vec<Headline>,
}

/// The headline of one tolerance: for each implicit run at `rtol`, the cheapest explicit run
/// (any tolerance) at least as accurate in every output the run reports (α and the modal
/// coordinates) over its wall time; the best implicit method's ratio.
#[derive(Debug, Clone, Serialize)]
pub struct Headline {
    pub rtol: f64,
    pub implicit: Option<&'static str>,
    pub explicit: Option<&'static str>,
    pub explicit_rtol: Option<f64>,
    /// Explicit wall over implicit wall (None: no explicit run is as accurate).
    pub ratio: Option<f64>,
}

/// The "best implicit over best explicit" headline of `rows` for each of `rtols`.
pub fn best_implicit_over_explicit(rows: &[BenchRow], rtols: &[f64]) -> Vec<Headline> {
    let explicit = |r: &BenchRow| Variant::parse(r.method).is_some_and(|v| v.is_explicit());
    rtols
        .iter()
        .map(|&tol| {
            let mut best = Headline {
                rtol: tol,
                implicit: None,
                explicit: None,
                explicit_rtol: None,
                ratio: None,
            };
            for imp in rows.iter().filter(|r| r.rtol == tol && !explicit(r)) {
                let cheapest = rows
                    .iter()
                    .filter(|e| {
                        explicit(e)
                            && e.error_alpha_rad <= imp.error_alpha_rad
                            && e.error_modal.unwrap_or(0.0) <= imp.error_modal.unwrap_or(0.0)
                    })
                    .min_by(|a, b| a.wall_median_s.total_cmp(&b.wall_median_s));
                if let Some(e) = cheapest {
                    let ratio = e.wall_median_s / imp.wall_median_s;
                    if best.ratio.is_none_or(|b| ratio > b) {
                        best = Headline {
                            rtol: tol,
                            implicit: Some(imp.method),
                            explicit: Some(e.method),
                            explicit_rtol: Some(e.rtol),
                            ratio: Some(ratio),
                        };
                    }
                }
            }
            best
        })
        .collect()
}

/// One run of a cell: its wall time and the parts of it before and in the integrator (s).
#[derive(Debug, Clone, Copy, PartialEq)]
struct CellTime {
    wall_s: f64,
    setup_s: f64,
    integrate_s: f64,
}

/// The run of median wall time (for an even count, the mean of the two middle runs: the parts
/// still add up to no more than the wall time). `runs` is not empty.
fn median_run(runs: &[CellTime]) -> CellTime {
    let mut v = runs.to_vec();
    v.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        let (a, b) = (v[n / 2 - 1], v[n / 2]);
        CellTime {
            wall_s: 0.5 * (a.wall_s + b.wall_s),
            setup_s: 0.5 * (a.setup_s + b.setup_s),
            integrate_s: 0.5 * (a.integrate_s + b.integrate_s),
        }
    }
}

/// Cost of one Jacobian in RHS evaluations, timed at the scenario's initial state.
pub fn jacobian_cost(s: &Scenario) -> Result<f64, BenchError> {
    jacobian_cost_of(crate::model::build(s)?.as_mut())
}

/// [`jacobian_cost`] of a model at its initial state.
fn jacobian_cost_of(model: &mut dyn Model) -> Result<f64, BenchError> {
    use crate::solver::{JacobianMatrix, JacobianStructure, OdeSystem};
    let time = |sys: &mut dyn OdeSystem, y: &[f64]| -> Result<f64, String> {
        let n = sys.dim();
        let mut f = vec![0.0; n];
        // The model's own storage: a dense n × n matrix of a 10,000-element ribbon would
        // take 13 GB.
        let band = match sys.jacobian_structure() {
            JacobianStructure::Band { upper, lower } => Some((upper, lower, upper + lower)),
            JacobianStructure::Dense => None,
        };
        let mut data = match band {
            Some((_, lower, smu)) => vec![0.0; n * (smu + lower + 1)],
            None => vec![0.0; n * n],
        };
        // Interleaved batches of about 5 ms of each kind, six rounds, the fastest batch of
        // each: the minimum is what the code costs, the rest is the machine (on a shared VM a
        // single 20-Jacobian timing moved by ±20 %). Round 0's single calls size the batches.
        // Every call's error is returned: a model that fails here would time its error returns.
        let mut f_jac = vec![0.0; n];
        sys.rhs(0.1, y, &mut f_jac).map_err(|e| e.to_string())?;
        let (mut rhs, mut jac) = (f64::INFINITY, f64::INFINITY);
        let (mut batch_rhs, mut batch_jac) = (1, 1);
        for round in 0..7 {
            let t = Instant::now();
            for _ in 0..batch_rhs {
                sys.rhs(0.1, y, &mut f).map_err(|e| e.to_string())?;
            }
            let per_rhs = t.elapsed().as_secs_f64() / batch_rhs as f64;
            let t = Instant::now();
            for _ in 0..batch_jac {
                // Entries start at zero, as SUNDIALS hands them over.
                data.fill(0.0);
                let mut j = match band {
                    Some((upper, lower, smu)) => {
                        JacobianMatrix::band(&mut data, n, upper, lower, smu, smu + lower + 1)
                    }
                    None => JacobianMatrix::dense(&mut data, n),
                };
                sys.analytic_jacobian()
                    .ok_or("the model has no analytic Jacobian")?
                    .jacobian(0.1, y, &f_jac, &mut j)
                    .map_err(|e| e.to_string())?;
            }
            let per_jac = t.elapsed().as_secs_f64() / batch_jac as f64;
            if round == 0 {
                let size = |single: f64| ((5e-3 / single.max(1e-9)).ceil() as usize).min(100_000);
                (batch_rhs, batch_jac) = (size(per_rhs), size(per_jac));
            } else {
                rhs = rhs.min(per_rhs);
                jac = jac.min(per_jac);
            }
        }
        Ok(jac / rhs)
    };
    let y = model.initial_state().to_vec();
    time(model, &y).map_err(BenchError::JacobianCost)
}

/// log-log interpolation of wall time at `error` on a curve of (error, time) points.
fn time_at_error(curve: &[(f64, f64)], error: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|(e, t)| *e > 0.0 && *t > 0.0)
        .map(|(e, t)| (e.log10(), t.log10()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let x = error.log10();
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x >= x0 && x <= x1 {
            let y = if x1 == x0 {
                y0.min(y1)
            } else {
                y0 + (y1 - y0) * (x - x0) / (x1 - x0)
            };
            return Some(10f64.powf(y));
        }
    }
    // An explicit run at least as accurate as the target: its time bounds the cost from above.
    pts.iter()
        .filter(|(e, _)| *e <= x)
        .map(|(_, t)| 10f64.powf(*t))
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
}

/// The model of the design, built once, and what building it took (s).
struct Design {
    model: Box<dyn Model>,
    setup_s: f64,
}

impl Design {
    fn build(s: &Scenario) -> Result<Self, BenchError> {
        let t0 = Instant::now();
        let mut model = crate::model::build(s)?;
        // The design's linearisations once, not in every cell's summary.
        model.precompute_design();
        Ok(Self {
            model,
            setup_s: t0.elapsed().as_secs_f64(),
        })
    }

    /// [`trajectory_of`] a fresh copy of the model, untimed.
    fn trajectory(&self, s: &Scenario) -> Result<Trajectory, BenchError> {
        trajectory_of(
            s,
            self.model.clone_model().as_mut(),
            &mut RunTiming::default(),
        )
    }

    /// `repeat` timed runs of `s`, each on its own copy of the model (the copy in the run's
    /// set-up and its wall time); the last run's trajectory. `label(k)` is reported before
    /// run k.
    fn cell(
        &self,
        s: &Scenario,
        repeat: usize,
        progress: &mut dyn FnMut(&str),
        label: &dyn Fn(usize) -> String,
    ) -> Result<(Trajectory, Vec<CellTime>), BenchError> {
        let mut times = Vec::new();
        let mut last = None;
        for k in 0..repeat.max(1) {
            progress(&label(k));
            let t0 = Instant::now();
            let mut model = self.model.clone_model();
            let copied_s = t0.elapsed().as_secs_f64();
            let mut timing = RunTiming::default();
            let traj = trajectory_of(s, model.as_mut(), &mut timing)?;
            drop(model);
            times.push(CellTime {
                wall_s: t0.elapsed().as_secs_f64(),
                setup_s: copied_s + timing.setup_s,
                integrate_s: timing.integrate_s,
            });
            last = Some(traj);
        }
        let traj = last.expect("at least one run");
        Ok((traj, times))
    }
}

/// The row of variant `v` at `tol` from its runs' trajectory and times (not empty); errors
/// against `reference`, Jacobians weighted by `jacobian_cost_rhs`.
fn bench_row(
    v: Variant,
    tol: f64,
    traj: &Trajectory,
    reference: &Trajectory,
    times: &[CellTime],
    jacobian_cost_rhs: f64,
    has_modal: bool,
) -> BenchRow {
    let (ea, eq) = errors(traj, reference);
    let st = &traj.stats;
    let walls = times.iter().map(|t| t.wall_s);
    let (lo, hi) = (
        walls.clone().fold(f64::INFINITY, f64::min),
        walls.fold(0.0, f64::max),
    );
    let median = median_run(times);
    // Every variant but bdf-dq evaluates the model's exact Jacobian (`configure`), and
    // `auto` resolves to one of them; bdf-dq's difference quotients are already counted
    // in `rhs_evals_jacobian`, and explicit methods take none. IDA's iteration matrix
    // needs no M⁻¹ product, so this weight overstates its Jacobians a little.
    let jac_work = if v == Variant::BdfDq {
        0.0
    } else {
        st.jac_evals as f64 * jacobian_cost_rhs
    };
    let work = (st.rhs_evals + st.rhs_evals_jacobian) as f64 + jac_work;
    BenchRow {
        method: v.name(),
        rtol: tol,
        error_alpha_rad: ea,
        error_modal: has_modal.then_some(eq),
        wall_median_s: median.wall_s,
        wall_min_s: lo,
        wall_max_s: hi,
        setup_s: median.setup_s,
        integrate_s: median.integrate_s,
        steps: st.steps,
        rhs_evals: st.rhs_evals,
        rhs_evals_jacobian: st.rhs_evals_jacobian,
        jac_evals: st.jac_evals,
        lin_setups: st.lin_setups,
        err_test_fails: st.err_test_fails,
        nonlin_conv_fails: st.nonlin_conv_fails,
        rhs_equivalent_work: work,
        rhs_equiv_per_step: (st.steps > 0).then(|| work / st.steps as f64),
    }
}

/// Runs the benchmark; `progress(message)` reports each run.
pub fn run_bench(
    base: &Scenario,
    variants: &[Variant],
    rtols: &[f64],
    repeat: usize,
    reference_rtol: f64,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchReport, BenchError> {
    let design = Design::build(base)?;
    let (ref_variant, check_variant) = Variant::reference_pair(base.model);
    progress(&format!("reference ({})", ref_variant.name()));
    let reference = design.trajectory(&ref_variant.configure(base, reference_rtol))?;
    progress(&format!("reference check ({})", check_variant.name()));
    let check = design.trajectory(&check_variant.configure(base, reference_rtol))?;
    let (reference_check_alpha_rad, reference_check_modal) = errors(&check, &reference);
    // A model without modal outputs (the rigid one) has no modal error to report.
    let has_modal = reference.modal.iter().any(|q| !q.is_empty());
    let reference_check_modal = has_modal.then_some(reference_check_modal);
    let jacobian_cost_rhs = jacobian_cost_of(design.model.clone_model().as_mut())?;
    let mut rows = Vec::new();
    for &v in variants {
        for &tol in rtols {
            let label = |k: usize| {
                format!(
                    "{} rtol {} ({}/{})",
                    v.name(),
                    crate::check::show(tol),
                    k + 1,
                    repeat.max(1)
                )
            };
            let s = v.configure(base, tol);
            let (traj, times) = design.cell(&s, repeat, progress, &label)?;
            rows.push(bench_row(
                v,
                tol,
                &traj,
                &reference,
                &times,
                jacobian_cost_rhs,
                has_modal,
            ));
        }
    }
    let mut ratios = Vec::new();
    let bdf: Vec<&BenchRow> = rows.iter().filter(|r| r.method == "bdf").collect();
    for explicit in variants.iter().filter(|v| v.is_explicit()) {
        let curve: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.method == explicit.name())
            .map(|r| (r.error_alpha_rad, r.wall_median_s))
            .collect();
        for b in &bdf {
            let ratio = time_at_error(&curve, b.error_alpha_rad).map(|t| t / b.wall_median_s);
            ratios.push((format!("{}/bdf", explicit.name()), b.rtol, ratio));
        }
    }
    let headline = best_implicit_over_explicit(&rows, rtols);
    Ok(BenchReport {
        model: base.model,
        reference_method: ref_variant.name(),
        reference_check_method: check_variant.name(),
        reference_rtol,
        model_setup_s: design.setup_s,
        reference_check_modal,
        reference_check_alpha_rad,
        jacobian_cost_rhs,
        rows,
        ratios,
        headline,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &'static str, rtol: f64, ea: f64, eq: f64, wall: f64) -> BenchRow {
        BenchRow {
            method,
            rtol,
            error_alpha_rad: ea,
            error_modal: Some(eq),
            wall_median_s: wall,
            wall_min_s: wall,
            wall_max_s: wall,
            setup_s: 0.0,
            integrate_s: wall,
            steps: 0,
            rhs_evals: 0,
            rhs_evals_jacobian: 0,
            jac_evals: 0,
            lin_setups: 0,
            err_test_fails: 0,
            nonlin_conv_fails: 0,
            rhs_equivalent_work: 0.0,
            rhs_equiv_per_step: None,
        }
    }

    #[test]
    fn headline_takes_the_cheapest_explicit_run_as_accurate_in_every_output() {
        let rows = [
            row("bdf", 1e-4, 7e-9, 2e-7, 2.6),
            row("ARKODE_ESDIRK547L2SA2_7_4_5", 1e-4, 4e-10, 2e-8, 2.4),
            // As accurate in α but not in the modal coordinates: not eligible.
            row("erk-dp", 1e-4, 2e-10, 1e-7, 0.5),
            row("erk-dp", 1e-6, 2e-11, 1e-9, 7.2),
            row("erk-default", 1e-6, 1e-11, 1e-8, 9.0),
        ];
        let h = best_implicit_over_explicit(&rows, &[1e-4, 1e-6]);
        assert_eq!(h[0].implicit, Some("ARKODE_ESDIRK547L2SA2_7_4_5"));
        assert_eq!(h[0].explicit, Some("erk-dp"));
        assert_eq!(h[0].explicit_rtol, Some(1e-6));
        assert!((h[0].ratio.unwrap() - 7.2 / 2.4).abs() < 1e-12);
        assert!(h[1].ratio.is_none());
    }

    /// The median run's parts: the middle run's for an odd count, the mean of the two middle
    /// runs' for an even one, within the median wall time either way.
    #[test]
    fn median_run_keeps_the_parts_within_the_wall_time() {
        let t = |wall_s, setup_s, integrate_s| CellTime {
            wall_s,
            setup_s,
            integrate_s,
        };
        // Medians taken part by part (0.5 and 1.8) would add up to more than the wall (2.0).
        let odd = [t(3.0, 0.6, 2.3), t(1.0, 0.5, 0.4), t(2.0, 0.1, 1.8)];
        assert_eq!(median_run(&odd), t(2.0, 0.1, 1.8));
        let even = [
            t(4.0, 0.5, 3.4),
            t(1.0, 0.5, 0.4),
            t(2.0, 0.1, 1.8),
            t(3.0, 0.6, 2.3),
        ];
        let m = median_run(&even);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(m.wall_s, 2.5) && close(m.setup_s, 0.35) && close(m.integrate_s, 2.05));
        assert!(m.setup_s + m.integrate_s <= m.wall_s);
    }

    #[test]
    fn interpolation_in_log_log() {
        let curve = [(1e-4, 1.0), (1e-6, 10.0), (1e-8, 100.0)];
        let t = time_at_error(&curve, 1e-5).unwrap();
        assert!((t - 10f64.sqrt()).abs() < 1e-12);
        // Beyond the most accurate point: no interpolation.
        assert!(time_at_error(&curve, 1e-10).is_none());
        // Less accurate than every point: the cheapest point that is at least as accurate.
        assert_eq!(time_at_error(&curve, 1e-2), Some(1.0));
    }
}
