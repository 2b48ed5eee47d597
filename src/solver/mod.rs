//! The solver layer every model and benchmark plugs into: one ODE-system trait, the
//! integrators SUNDIALS provides (CVODE BDF/Adams, ARKODE ERKStep and ARKStep), their options, statistics
//! and errors; IDA for DAEs ([`DaeSystem`]) and KINSOL for nonlinear systems `F(u) = 0`
//! ([`NonlinearSystem`], [`solve_nonlinear`]). This module is safe Rust; the FFI lives in
//! [`crate::sundials`].

mod dae;
mod error;
pub mod goldens;
mod matrix;
mod nonlinear;
mod options;
pub mod problems;

pub use dae::{solve_dae, solve_dae_observed, DaeOptions, DaeSystem};
pub use error::{ModelError, SolverError};
pub use matrix::{JacobianMatrix, JacobianStructure};
pub use nonlinear::{
    solve_nonlinear, Globalization, NonlinearOptions, NonlinearStats, NonlinearSystem,
};
pub use options::{
    DirkTable, ErkTable, ImexTable, ImplicitOptions, Interpolant, JacobianMode, LinearSolverChoice,
    Method, SolverOptions, Tolerance,
};

use serde::Serialize;

/// An ODE system `y' = f(t, y)`, the seam between models and integrators.
///
/// Callbacks take `&mut self` so that a model can keep its workspaces and reuse them: a
/// right-hand side should allocate nothing.
pub trait OdeSystem {
    /// Number of states (at least 1; [`solve`] refuses 0).
    fn dim(&self) -> usize;

    /// Writes `f(t, y)` into `ydot` (both of length [`dim`](Self::dim)).
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError>;

    /// Whether [`jacobian`](Self::jacobian) is implemented. Without it CVODE uses its
    /// difference quotients, whatever [`JacobianMode`] asks.
    fn has_jacobian(&self) -> bool {
        false
    }

    /// Storage of the Jacobian and so of the direct linear solver: dense, or banded with
    /// the given bandwidths (the band solver is used even with difference quotients).
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Dense
    }

    /// Writes `∂f/∂y` at `(t, y)` into `jac`, whose entries start at zero; `fy` is `f(t, y)`.
    fn jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _fy: &[f64],
        _jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        Err(ModelError::fatal("this system has no analytic Jacobian"))
    }

    /// Whether the system supplies a split `f = f_E + f_I` for [`Method::Imex`]:
    /// [`rhs_explicit`](Self::rhs_explicit) (non-stiff, treated explicitly) and
    /// [`rhs_implicit`](Self::rhs_implicit) (stiff, treated implicitly).
    fn has_split(&self) -> bool {
        false
    }

    /// Writes the explicit part `f_E(t, y)` into `ydot` (with a split only).
    fn rhs_explicit(&mut self, _t: f64, _y: &[f64], _ydot: &mut [f64]) -> Result<(), ModelError> {
        Err(ModelError::fatal(
            "this system has no explicit/implicit split",
        ))
    }

    /// Writes the implicit part `f_I(t, y)` into `ydot` (with a split only).
    fn rhs_implicit(&mut self, _t: f64, _y: &[f64], _ydot: &mut [f64]) -> Result<(), ModelError> {
        Err(ModelError::fatal(
            "this system has no explicit/implicit split",
        ))
    }

    /// Whether [`jacobian_implicit`](Self::jacobian_implicit) is implemented. Without it
    /// ARKStep uses difference quotients of `f_I`, whatever [`JacobianMode`] asks.
    fn has_jacobian_implicit(&self) -> bool {
        false
    }

    /// Writes `∂f_I/∂y` at `(t, y)` into `jac` (entries start at zero, structure
    /// [`jacobian_structure`](Self::jacobian_structure)); `fy` is `f_I(t, y)`.
    fn jacobian_implicit(
        &mut self,
        _t: f64,
        _y: &[f64],
        _fy: &[f64],
        _jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        Err(ModelError::fatal(
            "this system has no analytic Jacobian of its implicit part",
        ))
    }

    /// Whether the system solves its own Newton systems `(I − γ ∂f/∂y) x = b` through
    /// [`newton_setup`](Self::newton_setup) and [`newton_solve`](Self::newton_solve), for
    /// example by a reduction SUNDIALS's dense and band solvers cannot see (a second-order
    /// system's half-size band system). CVODE and ARKStep's DIRK methods then use it as a
    /// matrix-embedded linear solver, unless [`LinearSolverChoice::Sundials`] asks for theirs.
    fn has_newton_solver(&self) -> bool {
        false
    }

    /// Prepares [`newton_solve`](Self::newton_solve) for the Newton matrix `I − γ ∂f/∂y` at
    /// `(t, y)` (the integrator's predicted state): evaluates the Jacobian and factors.
    fn newton_setup(&mut self, _t: f64, _y: &[f64], _gamma: f64) -> Result<(), ModelError> {
        Err(ModelError::fatal(
            "this system has no Newton solver of its own",
        ))
    }

    /// Overwrites `b` with `(I − γ ∂f/∂y)⁻¹ b`, with the factors of the last
    /// [`newton_setup`](Self::newton_setup).
    fn newton_solve(&mut self, _b: &mut [f64]) -> Result<(), ModelError> {
        Err(ModelError::fatal(
            "this system has no Newton solver of its own",
        ))
    }

    /// Number of root (event) functions (at most `i32::MAX`, SUNDIALS's C `int`).
    fn num_roots(&self) -> usize {
        0
    }

    /// Writes the root functions `g_i(t, y)` into `g` (length [`num_roots`](Self::num_roots));
    /// an event fires where one changes sign.
    fn roots(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }

    /// Whether root `k` firing ends the integration there: the solution then holds the
    /// outputs before it, the event is the last of `events`, and `stopped_at_root` is set.
    fn root_stops(&self, _k: usize) -> bool {
        false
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
    /// integration: [`OdeSystem::root_stops`]).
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
    validate_problem(
        system.dim(),
        system.num_roots(),
        system.jacobian_structure(),
        t0,
        y0,
        output_times,
    )?;
    options.validate(system.dim())?;
    if matches!(options.method, Method::Imex(_)) && !system.has_split() {
        return Err(SolverError::Input(format!(
            "method {:?} needs a system split into explicit and implicit parts \
             (OdeSystem::has_split); this system has none",
            options.method
        )));
    }
    crate::sundials::integrate(system, t0, y0, output_times, options, observer)
}

/// The checks every integration makes before calling SUNDIALS: dimension, number of roots,
/// initial state, output times and band widths.
pub(crate) fn validate_problem(
    dim: usize,
    num_roots: usize,
    structure: JacobianStructure,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
) -> Result<(), SolverError> {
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
    if let JacobianStructure::Band { upper, lower } = structure {
        let n = dim;
        if upper >= n.max(1) || lower >= n.max(1) {
            return Err(SolverError::Input(format!(
                "band widths (upper {upper}, lower {lower}) must be below the dimension {n}"
            )));
        }
    }
    Ok(())
}
