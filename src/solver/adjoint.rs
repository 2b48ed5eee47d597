//! Adjoint sensitivities of an ODE system `y' = f(t, y; p)` by CVODES ([`solve_adjoint`]).
//!
//! A forward run stores checkpoints (every [`AdjointOptions::checkpoint_steps`] steps) and
//! may integrate a quadrature `q' = g(t, y)` beside the state ([`OdeSystem::quadrature`]).
//! Then each [`BackwardRun`] integrates the system's adjoint problem
//! ([`OdeSystem::adjoint`]) from its own final time `t_B0` back towards `t0`, with the forward
//! state interpolated from the checkpoints:
//!
//! * `λ' = h(t, y, λ)`, the [`AdjointSystem::adjoint_rhs`], from `λ(t_B0)`;
//! * optionally a backward quadrature `μ' = k(t, y, λ)` ([`AdjointQuadrature`]) from
//!   `μ(t_B0)`.
//!
//! What `h` and `k` are is the system's choice. For `G = ∫_{t0}^{t_B0} g(t, y; p) dt` they
//! are, as in CVODES's `cvsRoberts_ASAi_dns` example, `h = −(∂f/∂y)ᵀ λ − (∂g/∂y)ᵀ` and
//! `k = (∂f/∂p)ᵀ λ + (∂g/∂p)ᵀ` with `λ(t_B0) = 0`, `μ(t_B0) = 0`: then
//! `dG/dp = −μ(t0) + λ(t0)ᵀ ∂y0/∂p` (and `dG/dy0 = λ(t0)`). A terminal functional
//! `Φ(y(t_B0))` takes `h = −(∂f/∂y)ᵀ λ`, `k = (∂f/∂p)ᵀ λ` and starts from `λ(t_B0) = ∂Φ/∂y`.
//! The runs share the one forward run (the second and later ones by `CVodeReInitB`).

use super::{JacobianMatrix, Method, ModelError, OdeSystem, Solution, SolverError};
use super::{JacobianMode, SolverOptions, SolverStats, Tolerance};
use serde::Serialize;

/// A quadrature `q' = g(t, y)` integrated with the forward run ([`OdeSystem::quadrature`]).
pub trait Quadrature {
    /// Number of quadrature components (at least 1; read once when a run starts).
    fn quadrature_count(&self) -> usize;

    /// Writes `g(t, y)` into `qdot` (length [`quadrature_count`](Self::quadrature_count)).
    fn quadrature_rhs(&mut self, t: f64, y: &[f64], qdot: &mut [f64]) -> Result<(), ModelError>;
}

/// The adjoint (backward) problem of an ODE system ([`OdeSystem::adjoint`]): `λ` has the
/// system's dimension.
pub trait AdjointSystem {
    /// Writes the backward right-hand side `λ'` at `(t, y(t), λ)` into `lambda_dot`.
    fn adjoint_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        lambda: &[f64],
        lambda_dot: &mut [f64],
    ) -> Result<(), ModelError>;

    /// The analytic Jacobian `∂λ'/∂λ` of [`adjoint_rhs`](Self::adjoint_rhs); without it
    /// CVODES uses difference quotients.
    fn adjoint_jacobian(&mut self) -> Option<&mut dyn AdjointJacobian> {
        None
    }

    /// The backward quadrature `μ' = h(t, y, λ)`, for example the gradient's integrand.
    fn adjoint_quadrature(&mut self) -> Option<&mut dyn AdjointQuadrature> {
        None
    }
}

/// The analytic Jacobian of an adjoint problem ([`AdjointSystem::adjoint_jacobian`]).
pub trait AdjointJacobian {
    /// Writes `∂λ'/∂λ` at `(t, y, λ)` into `jac` (entries start at zero; dense, or banded
    /// with the forward system's bandwidths swapped); `lambda_dot` is `λ'(t, y, λ)`.
    fn jacobian_adjoint(
        &mut self,
        t: f64,
        y: &[f64],
        lambda: &[f64],
        lambda_dot: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError>;
}

/// The backward quadrature of an adjoint problem ([`AdjointSystem::adjoint_quadrature`]).
pub trait AdjointQuadrature {
    /// Number of components of `μ` (at least 1, e.g. the number of parameters).
    fn adjoint_quadrature_count(&self) -> usize;

    /// Writes `μ'` at `(t, y, λ)` into `mu_dot`.
    fn adjoint_quadrature_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        lambda: &[f64],
        mu_dot: &mut [f64],
    ) -> Result<(), ModelError>;
}

/// How the forward solution between checkpoints is interpolated for the backward runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AdjointInterpolation {
    /// Cubic Hermite (`CV_HERMITE`).
    #[default]
    Hermite,
    /// Variable-degree polynomial (`CV_POLYNOMIAL`).
    Polynomial,
}

/// Tolerances of a quadrature that takes part in the error test (`CVodeQuadSStolerances`,
/// `CVodeSetQuadErrCon`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadratureTolerances {
    pub rtol: f64,
    pub atol: f64,
}

/// The backward problems' integrator settings.
#[derive(Debug, Clone, PartialEq)]
pub struct BackwardOptions {
    /// [`Method::Bdf`] or [`Method::Adams`].
    pub method: Method,
    pub rtol: f64,
    pub atol: Tolerance,
    /// Steps allowed per output interval (`CVodeSetMaxNumStepsB`).
    pub max_steps: u64,
    /// The system's [`AdjointJacobian`], when it has one, or difference quotients.
    pub jacobian: JacobianMode,
    /// Error control of the backward quadrature: None leaves it out of the error test.
    pub quadrature: Option<QuadratureTolerances>,
}

impl Default for BackwardOptions {
    fn default() -> Self {
        Self {
            method: Method::Bdf,
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-8),
            max_steps: 500,
            jacobian: JacobianMode::Analytic,
            quadrature: None,
        }
    }
}

/// What [`solve_adjoint`] does besides the forward settings.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjointOptions {
    /// Forward steps between two checkpoints (`CVodeAdjInit`'s `steps`).
    pub checkpoint_steps: usize,
    pub interpolation: AdjointInterpolation,
    /// Error control of the forward quadrature: None leaves it out of the error test.
    pub quadrature: Option<QuadratureTolerances>,
    pub backward: BackwardOptions,
}

impl Default for AdjointOptions {
    fn default() -> Self {
        Self {
            checkpoint_steps: 100,
            interpolation: AdjointInterpolation::Hermite,
            quadrature: None,
            backward: BackwardOptions::default(),
        }
    }
}

/// One backward integration: from `t_start` (between `t0` and the forward run's last output
/// time) with `λ(t_start) = lambda` and `μ(t_start) = mu` (None: zero) through
/// `output_times` (decreasing, below `t_start`, not before `t0`).
#[derive(Debug, Clone, PartialEq)]
pub struct BackwardRun {
    pub t_start: f64,
    pub lambda: Vec<f64>,
    pub mu: Option<Vec<f64>>,
    pub output_times: Vec<f64>,
}

/// Counters and step data `CVodePrintAllStats` prints beyond [`SolverStats`].
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AdjointStats {
    /// Quadrature right-hand-side evaluations (`nfQe`, "Quad fn evals"; 0 without one).
    pub quad_rhs_evals: u64,
    /// Quadrature error-test failures (`netfQ`).
    pub quad_err_test_fails: u64,
    /// The step size and order the next step would use.
    pub current_step: f64,
    pub current_order: i32,
}

/// The results of one [`BackwardRun`], at each of its output times.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BackwardSolution {
    /// Times returned (`CVodeGetB`).
    pub t: Vec<f64>,
    pub lambda: Vec<Vec<f64>>,
    /// `μ` (empty rows without a backward quadrature).
    pub mu: Vec<Vec<f64>>,
    /// The forward state interpolated at `t` (`CVodeGetAdjY`).
    pub y: Vec<Vec<f64>>,
    /// The backward integrator's counters at the end of the run (since its start:
    /// `CVodeReInitB` resets them).
    pub stats: SolverStats,
    pub extra: AdjointStats,
}

/// The forward run, its quadrature and the backward runs of [`solve_adjoint`].
#[derive(Debug, Clone, PartialEq)]
pub struct AdjointSolution {
    pub forward: Solution,
    /// `q` at the forward run's last output time (empty without a quadrature).
    pub quadrature: Vec<f64>,
    pub forward_extra: AdjointStats,
    /// Checkpoints stored (`CVodeF`'s `ncheck`).
    pub checkpoints: usize,
    pub backward: Vec<BackwardSolution>,
}

/// What [`solve_adjoint`] reads of a system at its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct AdjointSetup {
    /// Forward quadrature components (0: none).
    pub(crate) nq: usize,
    /// Backward quadrature components (0: none).
    pub(crate) nqb: usize,
    /// Whether the backward Jacobian is the system's own.
    pub(crate) analytic: bool,
}

/// Integrates `system` forward through `output_times` (the last one ends the run) with
/// checkpoints, then each of `runs` backward (CVODES, `options.method` BDF or Adams).
pub fn solve_adjoint(
    system: &mut dyn OdeSystem,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
    adjoint: &AdjointOptions,
    runs: &[BackwardRun],
) -> Result<AdjointSolution, SolverError> {
    let shape = super::Shape::of(system);
    super::validate_problem(&shape, t0, y0, output_times)?;
    options.validate(shape.dim)?;
    let input = |m: String| Err(SolverError::Input(m));
    if !matches!(options.method, Method::Bdf | Method::Adams) {
        return input(format!(
            "adjoint sensitivities are CVODES's: the method must be BDF or Adams, not {:?}",
            options.method
        ));
    }
    if shape.nroots > 0 {
        return input(format!(
            "adjoint runs take no root functions; the system has {}",
            shape.nroots
        ));
    }
    let Some(&t_final) = output_times.last().filter(|&&t| t > t0) else {
        return input(format!(
            "the forward run needs an output time after t0 = {t0}, its end"
        ));
    };
    let setup = setup(system, adjoint, !runs.is_empty())?;
    validate_backward(&adjoint.backward, shape.dim)?;
    for (k, run) in runs.iter().enumerate() {
        validate_run(run, k, t0, t_final, shape.dim, setup.nqb)?;
    }
    crate::sundials::integrate_adjoint(
        system,
        shape,
        (t0, y0, output_times),
        options,
        adjoint,
        setup,
        runs,
    )
}

fn setup(
    system: &mut dyn OdeSystem,
    options: &AdjointOptions,
    backward: bool,
) -> Result<AdjointSetup, SolverError> {
    let input = |m: String| Err(SolverError::Input(m));
    if options.checkpoint_steps == 0 {
        return input("checkpoint_steps must be at least 1".into());
    }
    let nq = system.quadrature().map_or(0, |q| q.quadrature_count());
    if system.quadrature().is_some() && nq == 0 {
        return input("the system's quadrature has 0 components; it needs at least 1".into());
    }
    if nq == 0 && options.quadrature.is_some() {
        return input(
            "quadrature tolerances given, but the system has no quadrature \
             (OdeSystem::quadrature)"
                .into(),
        );
    }
    let (mut nqb, mut analytic) = (0, false);
    if backward {
        let Some(adj) = system.adjoint() else {
            return input("backward runs need the system's adjoint (OdeSystem::adjoint)".into());
        };
        analytic =
            adj.adjoint_jacobian().is_some() && options.backward.jacobian == JacobianMode::Analytic;
        if let Some(q) = adj.adjoint_quadrature() {
            nqb = q.adjoint_quadrature_count();
            if nqb == 0 {
                return input(
                    "the adjoint's quadrature has 0 components; it needs at least 1".into(),
                );
            }
        }
        if nqb == 0 && options.backward.quadrature.is_some() {
            return input(
                "backward quadrature tolerances given, but the adjoint has no quadrature \
                 (AdjointSystem::adjoint_quadrature)"
                    .into(),
            );
        }
    }
    for t in [&options.quadrature, &options.backward.quadrature]
        .into_iter()
        .flatten()
    {
        if !(t.rtol.is_finite() && t.atol.is_finite() && t.rtol >= 0.0 && t.atol >= 0.0) {
            return input(format!(
                "quadrature tolerances must be finite and ≥ 0: rtol {}, atol {}",
                t.rtol, t.atol
            ));
        }
    }
    Ok(AdjointSetup { nq, nqb, analytic })
}

fn validate_backward(b: &BackwardOptions, dim: usize) -> Result<(), SolverError> {
    if !matches!(b.method, Method::Bdf | Method::Adams) {
        return Err(SolverError::Input(format!(
            "the backward method must be BDF or Adams, not {:?}",
            b.method
        )));
    }
    // The backward problem's tolerances obey the forward ones' rules.
    let check = SolverOptions {
        method: b.method,
        rtol: b.rtol,
        atol: b.atol.clone(),
        max_steps: b.max_steps,
        ..SolverOptions::default()
    };
    check.validate(dim).map_err(|e| match e {
        SolverError::Input(m) => SolverError::Input(format!("backward options: {m}")),
        other => other,
    })
}

fn validate_run(
    run: &BackwardRun,
    k: usize,
    t0: f64,
    t_final: f64,
    dim: usize,
    nqb: usize,
) -> Result<(), SolverError> {
    let bad = |m: String| Err(SolverError::Input(format!("backward run {k}: {m}")));
    if !(run.t_start.is_finite() && run.t_start > t0 && run.t_start <= t_final) {
        return bad(format!(
            "t_start = {} must lie in ({t0}, {t_final}], after t0 and not past the forward \
             run's end",
            run.t_start
        ));
    }
    if run.lambda.len() != dim || run.lambda.iter().any(|v| !v.is_finite()) {
        return bad(format!(
            "lambda must have {dim} finite components, found {:?}",
            run.lambda
        ));
    }
    if let Some(mu) = &run.mu {
        if mu.len() != nqb || mu.iter().any(|v| !v.is_finite()) {
            return bad(format!(
                "mu must have {nqb} finite components (the adjoint's quadrature), found {mu:?}"
            ));
        }
    }
    let mut previous = run.t_start;
    for &t in &run.output_times {
        if !t.is_finite() || t >= previous || t < t0 {
            return bad(format!(
                "output times must be finite, decreasing from t_start = {} and not before \
                 t0 = {t0}; found {t} after {previous}",
                run.t_start
            ));
        }
        previous = t;
    }
    Ok(())
}
