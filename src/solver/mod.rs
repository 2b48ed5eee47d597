//! The solver layer every model and benchmark plugs into: one ODE-system trait, the
//! integrators SUNDIALS provides (CVODE BDF/Adams, ARKODE ERKStep and ARKStep), their options, statistics
//! and errors; IDA for DAEs ([`DaeSystem`]) and KINSOL for nonlinear systems `F(u) = 0`
//! ([`NonlinearSystem`], [`solve_nonlinear`]); CVODES's forward ([`solve_sensitivities`])
//! and adjoint ([`solve_adjoint`]) sensitivities. This module is safe Rust; the FFI lives in
//! [`crate::sundials`].

mod adjoint;
mod dae;
mod dae_sensitivity;
mod error;
#[cfg(any(test, feature = "selftest"))]
pub mod goldens;
mod matrix;
pub mod methods;
mod nonlinear;
mod options;
#[cfg(any(test, feature = "selftest"))]
pub mod problems;
mod sensitivity;

pub(crate) use adjoint::AdjointSetup;
pub use adjoint::{
    solve_adjoint, AdjointInterpolation, AdjointJacobian, AdjointOptions, AdjointQuadrature,
    AdjointSolution, AdjointStats, AdjointSystem, BackwardOptions, BackwardRun, BackwardSolution,
    Quadrature, QuadratureTolerances,
};
pub use dae::{solve_dae, solve_dae_observed, DaeJacobian, DaeOptions, DaeRoots, DaeSystem};
pub use dae_sensitivity::{solve_dae_sensitivities, DaeSensitivityResidual};
pub use error::{ModelError, SolverError};
pub use matrix::{JacobianMatrix, JacobianStructure};
pub use methods::MethodName;
pub use nonlinear::{
    solve_nonlinear, Globalization, NonlinearJacobian, NonlinearOptions, NonlinearStats,
    NonlinearSystem,
};
pub use options::{
    DirkTable, ErkTable, ImexTable, ImplicitOptions, Interpolant, JacobianMode, LinearSolverChoice,
    Method, SolverOptions, Tolerance,
};
pub(crate) use sensitivity::SensitivitySetup;
pub use sensitivity::{
    solve_sensitivities, Parameters, Sensitivities, SensitivityMethod, SensitivityOptions,
    SensitivityRhs, SensitivityRhsMode, SensitivityStats, SensitivityTolerances,
};

use serde::Serialize;

/// An ODE system `y' = f(t, y)`, the seam between models and integrators.
///
/// Callbacks take `&mut self` so that a model can keep its workspaces and reuse them: a
/// right-hand side should allocate nothing. Each optional capability is one accessor that
/// returns the part implementing it (usually `Some(self)`), or `None`. An integration reads
/// the sizes and capabilities once, when it starts ([`Shape`]); a callback that later finds
/// another dimension, root count or a capability gone fails with an error naming it.
pub trait OdeSystem {
    /// Number of states (at least 1; [`solve`] refuses 0).
    fn dim(&self) -> usize;

    /// Writes `f(t, y)` into `ydot` (both of length [`dim`](Self::dim)).
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError>;

    /// Storage of the Jacobian and so of the direct linear solver: dense, or banded with
    /// the given bandwidths (the band solver is used even with difference quotients).
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Dense
    }

    /// The analytic Jacobian `∂f/∂y`. Without it CVODE and ARKStep use difference quotients,
    /// whatever [`JacobianMode`] asks.
    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        None
    }

    /// A split `f = f_E + f_I` for [`Method::Imex`].
    fn split(&mut self) -> Option<&mut dyn SplitRhs> {
        None
    }

    /// The system's own solver of its Newton systems `(I − γ ∂f/∂y) x = b`, for example by a
    /// reduction SUNDIALS's dense and band solvers cannot see (a second-order system's
    /// half-size band system). CVODE and ARKStep's DIRK methods then use it as a
    /// matrix-embedded linear solver, with the analytic Jacobian, unless
    /// [`LinearSolverChoice::Sundials`] asks for theirs.
    fn newton_solver(&mut self) -> Option<&mut dyn NewtonSolver> {
        None
    }

    /// Root (event) functions.
    fn roots(&mut self) -> Option<&mut dyn Roots> {
        None
    }

    /// Parameters `p` of `f(t, y; p)` for forward sensitivities ([`solve_sensitivities`]).
    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        None
    }

    /// A quadrature `q' = g(t, y)` integrated with the forward run of [`solve_adjoint`].
    fn quadrature(&mut self) -> Option<&mut dyn Quadrature> {
        None
    }

    /// The adjoint problem [`solve_adjoint`]'s backward runs integrate.
    fn adjoint(&mut self) -> Option<&mut dyn AdjointSystem> {
        None
    }
}

/// The analytic Jacobian of an [`OdeSystem`] ([`OdeSystem::analytic_jacobian`]).
pub trait Jacobian {
    /// Writes `∂f/∂y` at `(t, y)` into `jac`, whose entries start at zero; `fy` is `f(t, y)`.
    fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError>;
}

/// An explicit/implicit split `f = f_E + f_I` ([`OdeSystem::split`]).
pub trait SplitRhs {
    /// Writes the explicit (non-stiff) part `f_E(t, y)` into `ydot`.
    fn rhs_explicit(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError>;

    /// Writes the implicit (stiff) part `f_I(t, y)` into `ydot`.
    fn rhs_implicit(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError>;

    /// The analytic Jacobian of the implicit part. Without it ARKStep uses difference
    /// quotients of `f_I`, whatever [`JacobianMode`] asks.
    fn implicit_jacobian(&mut self) -> Option<&mut dyn ImplicitJacobian> {
        None
    }
}

/// The analytic Jacobian of a split's implicit part ([`SplitRhs::implicit_jacobian`]).
pub trait ImplicitJacobian {
    /// Writes `∂f_I/∂y` at `(t, y)` into `jac` (entries start at zero, structure
    /// [`OdeSystem::jacobian_structure`]); `fy` is `f_I(t, y)`.
    fn jacobian_implicit(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError>;
}

/// A system's own Newton solver ([`OdeSystem::newton_solver`]).
pub trait NewtonSolver {
    /// Prepares [`newton_solve`](Self::newton_solve) for the Newton matrix `I − γ ∂f/∂y` at
    /// `(t, y)` (the integrator's predicted state): evaluates the Jacobian and factors.
    fn newton_setup(&mut self, t: f64, y: &[f64], gamma: f64) -> Result<(), ModelError>;

    /// Overwrites `b` with `(I − γ ∂f/∂y)⁻¹ b`, with the factors of the last
    /// [`newton_setup`](Self::newton_setup).
    fn newton_solve(&mut self, b: &mut [f64]) -> Result<(), ModelError>;
}

/// Root (event) functions of an [`OdeSystem`] ([`OdeSystem::roots`]).
pub trait Roots {
    /// Number of root functions (at most `i32::MAX`, SUNDIALS's C `int`), read once when an
    /// integration starts; a later call that answers otherwise fails the integration.
    fn root_count(&self) -> usize;

    /// Writes the root functions `g_i(t, y)` into `g` (length [`root_count`](Self::root_count));
    /// an event fires where one changes sign.
    fn root_values(&mut self, t: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError>;

    /// Whether root `k` firing ends the integration there: the solution then holds the
    /// outputs before it, the event is the last of `events`, and `stopped_at_root` is set.
    fn root_stops(&mut self, _k: usize) -> bool {
        false
    }
}

/// What an integration reads of a system once, when it starts: the sizes the callbacks then
/// use (SUNDIALS's buffers are made for them) and the capabilities it registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Shape {
    pub(crate) dim: usize,
    pub(crate) nroots: usize,
    pub(crate) structure: JacobianStructure,
    pub(crate) jacobian: bool,
    pub(crate) split: bool,
    pub(crate) implicit_jacobian: bool,
    pub(crate) newton_solver: bool,
}

impl Shape {
    /// The shape of an ODE system.
    pub(crate) fn of(system: &mut dyn OdeSystem) -> Self {
        let (split, implicit_jacobian) = match system.split() {
            Some(s) => (true, s.implicit_jacobian().is_some()),
            None => (false, false),
        };
        Self {
            dim: system.dim(),
            nroots: system.roots().map_or(0, |r| r.root_count()),
            structure: system.jacobian_structure(),
            jacobian: system.analytic_jacobian().is_some(),
            split,
            implicit_jacobian,
            newton_solver: system.newton_solver().is_some(),
        }
    }

    /// A system of `dim` unknowns with no optional capability (KINSOL's input check).
    pub(crate) fn plain(dim: usize, structure: JacobianStructure) -> Self {
        Self {
            dim,
            nroots: 0,
            structure,
            jacobian: false,
            split: false,
            implicit_jacobian: false,
            newton_solver: false,
        }
    }

    /// The shape of a DAE (no split, no Newton solver of its own).
    pub(crate) fn of_dae(system: &mut dyn DaeSystem) -> Self {
        Self {
            dim: system.dim(),
            nroots: system.roots().map_or(0, |r| r.dae_root_count()),
            structure: system.jacobian_structure(),
            jacobian: system.analytic_jacobian().is_some(),
            split: false,
            implicit_jacobian: false,
            newton_solver: false,
        }
    }
}

/// A root that fired during the integration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RootEvent {
    pub t: f64,
    pub y: Vec<f64>,
    /// Per root function: +1 (g rising), −1 (falling) or 0 (did not fire).
    pub fired: Vec<i32>,
}

/// Counters read from the integrator at the end of a run (SUNDIALS's own names in the docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SolverStats {
    /// Internal steps taken (`nst`).
    pub steps: u64,
    /// Step attempts, successful or not (ARKODE's count; for CVODE steps + failures).
    pub step_attempts: u64,
    /// Right-hand-side evaluations by the integrator itself (`nfe`; for ARKStep the sum
    /// `nfe + nfi` of explicit and implicit evaluations, the implicit ones also in
    /// [`rhs_evals_implicit`](Self::rhs_evals_implicit)).
    pub rhs_evals: u64,
    /// Of [`rhs_evals`](Self::rhs_evals), the evaluations of the implicit part (ARKStep's
    /// `nfi`; 0 for CVODE and ERKStep).
    pub rhs_evals_implicit: u64,
    /// Right-hand-side evaluations spent on difference-quotient Jacobians (`nfeLS`).
    pub rhs_evals_jacobian: u64,
    /// Jacobian evaluations, analytic or by difference quotients (`nje`).
    pub jac_evals: u64,
    /// Linear-solver setups (`nsetups`).
    pub lin_setups: u64,
    /// Nonlinear (Newton) iterations (`nni`).
    pub nonlin_iters: u64,
    /// Nonlinear convergence failures (`ncfn`; ARKStep counts each failed stage solve).
    pub nonlin_conv_fails: u64,
    /// Steps that failed because a stage's nonlinear solve failed (ARKStep's
    /// `ARKStepGetNumStepSolveFails`, "NLS step fails"; for CVODE the same as
    /// [`nonlin_conv_fails`](Self::nonlin_conv_fails); 0 for ERKStep).
    pub nonlin_step_fails: u64,
    /// Error-test failures (`netf`).
    pub err_test_fails: u64,
    /// Root-function evaluations (`nge`).
    pub root_evals: u64,
    /// Order reductions by BDF stability-limit detection.
    pub stab_lim_order_reductions: u64,
    /// Method order of the last step (fixed for Runge–Kutta tables).
    pub last_order: i32,
    /// Size of the last step taken.
    pub last_step: f64,
    /// Initial step actually used.
    pub initial_step: f64,
    /// The integrator's current internal time at the end.
    pub current_time: f64,
    /// IDA only (0 for the others), and not in the run summaries: the step size and order
    /// it would try next (`IDAGetCurrentStep`, `IDAGetCurrentOrder`) and the line-search
    /// backtracks of its consistent initial conditions (`IDAGetNumBacktrackOps`).
    #[serde(skip)]
    pub current_step: f64,
    #[serde(skip)]
    pub current_order: i32,
    #[serde(skip)]
    pub ic_backtracks: u64,
}

impl SolverStats {
    /// All right-hand-side evaluations, including those of difference-quotient Jacobians.
    pub fn total_rhs_evals(&self) -> u64 {
        self.rhs_evals + self.rhs_evals_jacobian
    }
}

/// States at the requested output times, events and statistics of one integration.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Output times reached (all requested ones, unless a stopping root ended the
    /// integration: [`Roots::root_stops`]).
    pub t: Vec<f64>,
    /// States, row `k` (`dim` values) at `t[k]`.
    pub y: Vec<Vec<f64>>,
    /// Derivatives y' at `t[k]`, for DAEs ([`solve_dae`]) only: IDA returns them with y.
    /// Empty for the ODE integrators.
    pub yp: Vec<Vec<f64>>,
    /// Roots in the order they fired.
    pub events: Vec<RootEvent>,
    pub stats: SolverStats,
    /// Warnings SUNDIALS reported on the way (for example `t + h = t`).
    pub warnings: Vec<String>,
    /// A root that stops the integration fired (the last event); later outputs are missing.
    pub stopped_at_root: bool,
    /// The forward sensitivities at each output time and event ([`solve_sensitivities`]
    /// only).
    pub sensitivities: Option<Sensitivities>,
}

/// Integrates `system` from `(t0, y0)` and returns the states at each of `output_times`
/// (increasing, not before `t0`).
pub fn solve(
    system: &mut dyn OdeSystem,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
) -> Result<Solution, SolverError> {
    solve_observed(system, t0, y0, output_times, options, &mut |_, _| {})
}

/// As [`solve`], calling `observer(t, y)` at each output time (progress bars, streaming).
pub fn solve_observed(
    system: &mut dyn OdeSystem,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    let shape = Shape::of(system);
    validate_problem(&shape, t0, y0, output_times)?;
    options.validate(shape.dim)?;
    if matches!(options.method, Method::Imex(_)) && !shape.split {
        return Err(SolverError::Input(format!(
            "method {:?} needs a system split into explicit and implicit parts \
             (OdeSystem::split); this system has none",
            options.method
        )));
    }
    crate::sundials::integrate(system, shape, t0, y0, output_times, options, observer)
}

/// The checks every integration makes before calling SUNDIALS: dimension, number of roots,
/// initial state, output times and band widths.
pub(crate) fn validate_problem(
    shape: &Shape,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
) -> Result<(), SolverError> {
    let (dim, num_roots) = (shape.dim, shape.nroots);
    if dim == 0 {
        return Err(SolverError::Input(
            "the system has 0 states; it needs at least 1".into(),
        ));
    }
    if i32::try_from(num_roots).is_err() {
        return Err(SolverError::Input(format!(
            "the system has {} root functions, more than SUNDIALS takes ({})",
            num_roots,
            i32::MAX
        )));
    }
    if y0.len() != dim {
        return Err(SolverError::Input(format!(
            "initial state has {} components, the system has {}",
            y0.len(),
            dim
        )));
    }
    if y0.iter().any(|v| !v.is_finite()) || !t0.is_finite() {
        return Err(SolverError::Input(
            "initial time and state must be finite".into(),
        ));
    }
    let mut previous = t0;
    for &t in output_times {
        if !t.is_finite() || t < previous {
            return Err(SolverError::Input(format!(
                "output times must be finite and increasing from t0 = {t0}; found {t} after {previous}"
            )));
        }
        previous = t;
    }
    if let JacobianStructure::Band { upper, lower } = shape.structure {
        let n = dim;
        if upper >= n.max(1) || lower >= n.max(1) {
            return Err(SolverError::Input(format!(
                "band widths (upper {upper}, lower {lower}) must be below the dimension {n}"
            )));
        }
    }
    Ok(())
}
