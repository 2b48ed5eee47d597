//! Work–precision benchmarks: a scenario run with each integrator at several tolerances, its
//! error measured against a reference solution, wall time and the solvers' counts side by side.
//!
//! Times are measured here and only here (tests assert on counts and errors).

use crate::model::registry;
use crate::run::{RunError, ScenarioRunError};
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
    fn configure(self, base: &Scenario, rtol: f64) -> Scenario {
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
    let r = crate::run::Runner::new(s)
        .companion(false)
        .releases(false)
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
    pub wall_median_s: f64,
    pub wall_min_s: f64,
    pub wall_max_s: f64,
    pub steps: u64,
    pub rhs_evals: u64,
    pub rhs_evals_jacobian: u64,
    pub jac_evals: u64,
    pub lin_setups: u64,
    pub err_test_fails: u64,
    pub nonlin_conv_fails: u64,
    /// RHS evaluations plus Jacobians weighted by their measured cost in RHS evaluations.
    pub rhs_equivalent_work: f64,
}

/// A whole benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub model: ModelKind,
    /// The reference's integrator and its check's ([`Variant::reference_pair`]).
    pub reference_method: &'static str,
    pub reference_check_method: &'static str,
    pub reference_rtol: f64,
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

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Cost of one Jacobian in RHS evaluations, timed at the scenario's initial state.
pub fn jacobian_cost(s: &Scenario) -> Result<f64, BenchError> {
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
    let mut model = crate::model::build(s)?;
    let y = model.initial_state().to_vec();
    time(model.as_mut(), &y).map_err(BenchError::JacobianCost)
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

/// Runs the benchmark; `progress(message)` reports each run.
pub fn run_bench(
    base: &Scenario,
    variants: &[Variant],
    rtols: &[f64],
    repeat: usize,
    reference_rtol: f64,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchReport, BenchError> {
    let (ref_variant, check_variant) = Variant::reference_pair(base.model);
    progress(&format!("reference ({})", ref_variant.name()));
    let reference = trajectory(&ref_variant.configure(base, reference_rtol))?;
    progress(&format!("reference check ({})", check_variant.name()));
    let check = trajectory(&check_variant.configure(base, reference_rtol))?;
    let (reference_check_alpha_rad, reference_check_modal) = errors(&check, &reference);
    // A model without modal outputs (the rigid one) has no modal error to report.
    let has_modal = reference.modal.iter().any(|q| !q.is_empty());
    let modal = |e: f64| has_modal.then_some(e);
    let reference_check_modal = modal(reference_check_modal);
    let jacobian_cost_rhs = jacobian_cost(base)?;
    let mut rows = Vec::new();
    for &v in variants {
        for &tol in rtols {
            let s = v.configure(base, tol);
            let mut times = Vec::new();
            let mut last = None;
            for k in 0..repeat.max(1) {
                progress(&format!(
                    "{} rtol {} ({}/{})",
                    v.name(),
                    crate::check::show(tol),
                    k + 1,
                    repeat.max(1)
                ));
                let t0 = Instant::now();
                let traj = trajectory(&s)?;
                times.push(t0.elapsed().as_secs_f64());
                last = Some(traj);
            }
            let traj = last.expect("at least one run");
            let (ea, eq) = errors(&traj, &reference);
            let st = &traj.stats;
            let (lo, hi) = (
                times.iter().cloned().fold(f64::INFINITY, f64::min),
                times.iter().cloned().fold(0.0, f64::max),
            );
            // Every variant but bdf-dq evaluates the model's exact Jacobian (`configure`), and
            // `auto` resolves to one of them; bdf-dq's difference quotients are already counted
            // in `rhs_evals_jacobian`, and explicit methods take none. IDA's iteration matrix
            // needs no M⁻¹ product, so this weight overstates its Jacobians a little.
            let jac_work = if v == Variant::BdfDq {
                0.0
            } else {
                st.jac_evals as f64 * jacobian_cost_rhs
            };
            rows.push(BenchRow {
                method: v.name(),
                rtol: tol,
                error_alpha_rad: ea,
                error_modal: modal(eq),
                wall_median_s: median(&mut times),
                wall_min_s: lo,
                wall_max_s: hi,
                steps: st.steps,
                rhs_evals: st.rhs_evals,
                rhs_evals_jacobian: st.rhs_evals_jacobian,
                jac_evals: st.jac_evals,
                lin_setups: st.lin_setups,
                err_test_fails: st.err_test_fails,
                nonlin_conv_fails: st.nonlin_conv_fails,
                rhs_equivalent_work: (st.rhs_evals + st.rhs_evals_jacobian) as f64 + jac_work,
            });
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
            steps: 0,
            rhs_evals: 0,
            rhs_evals_jacobian: 0,
            jac_evals: 0,
            lin_setups: 0,
            err_test_fails: 0,
            nonlin_conv_fails: 0,
            rhs_equivalent_work: 0.0,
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
