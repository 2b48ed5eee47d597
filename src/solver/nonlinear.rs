//! Nonlinear algebraic systems `F(u) = 0`, solved by SUNDIALS's KINSOL (Newton's method, with
//! or without a line search, on a dense or band direct linear solver).
//!
//! # API (for the models that use it)
//!
//! ```text
//! pub trait NonlinearSystem {
//!     fn dim(&self) -> usize;
//!     fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError>;
//!     fn jacobian_structure(&self) -> JacobianStructure { JacobianStructure::Dense }
//!     fn analytic_jacobian(&mut self) -> Option<&mut dyn NonlinearJacobian> { None }
//! }
//! pub trait NonlinearJacobian {
//!     fn jacobian(&mut self, u: &[f64], f: &[f64], jac: &mut JacobianMatrix<'_>)
//!         -> Result<(), ModelError>;
//! }
//! pub enum Globalization { None, LineSearch }
//! pub struct NonlinearOptions {
//!     pub ftol: f64, pub steptol: f64, pub max_iters: u64,
//!     pub globalization: Globalization,
//!     pub u_scale: Option<Vec<f64>>, pub f_scale: Option<Vec<f64>>,
//!     pub max_newton_step: Option<f64>,
//!     pub msbset: Option<u64>,       // Jacobian reuse: at most this many iterations per setup
//!     pub msbset_sub: Option<u64>,   // residual-monitoring interval (KINSetMaxSubSetupCalls)
//!     pub jacobian: JacobianMode,    // Analytic (if the system has one) or DifferenceQuotient
//!     pub constraints: Option<Vec<f64>>, // per unknown 0 (none), 1 (≥ 0), 2 (> 0), −1, −2
//! }
//! impl Default for NonlinearOptions    // KINSOL's own defaults, line search
//! pub struct NonlinearStats { pub iterations: u64, pub residual_evals: u64,
//!     pub jacobian_evals: u64, pub residual_evals_jacobian: u64, pub backtracks: u64,
//!     pub beta_condition_fails: u64, pub final_fnorm: f64, pub step_length: f64,
//!     pub linear_solver: &'static str,
//!     pub real_workspace: u64, pub int_workspace: u64,
//!     pub linear_real_workspace: u64, pub linear_int_workspace: u64,
//!     pub warnings: Vec<String> }
//! pub fn solve_nonlinear(sys: &mut dyn NonlinearSystem, u: &mut [f64],
//!     opts: &NonlinearOptions) -> Result<NonlinearStats, SolverError>;
//! ```
//!
//! `u` holds the initial guess on entry and the solution on success (on failure it is left as
//! it was). Errors are [`SolverError`]s like the integrators' (the function, KINSOL's flag
//! name and message, or the callback's failure; their time is NaN, shown as nothing). A
//! residual with a NaN or infinite component is a recoverable failure of the residual
//! callback: KINSOL shortens the step, and if that does not help the error names the
//! component.
//!
//! Two KINSOL habits worth knowing: its default largest step is `1000 ‖D_u u0‖₂` but at least
//! 1, so from `u0 = 0` (or with large `u_scale`) set
//! [`max_newton_step`](NonlinearOptions::max_newton_step); and a stop on `steptol` with the
//! residual test unmet (`KIN_STEP_LT_STPTOL`) is returned as an error here, not a root.

use super::{validate_problem, JacobianMatrix, JacobianMode, JacobianStructure};
use super::{ModelError, Shape, SolverError};
use serde::{Deserialize, Serialize};

/// A system `F(u) = 0` of `dim` equations in `dim` unknowns, the seam between models and KINSOL.
pub trait NonlinearSystem {
    /// Number of unknowns and equations (at least 1).
    fn dim(&self) -> usize;

    /// Writes `F(u)` into `f` (both of length [`dim`](Self::dim)).
    fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError>;

    /// Storage of the Jacobian and so of the direct linear solver (band also with difference
    /// quotients).
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Dense
    }

    /// The analytic Jacobian, if the system has one. Without it KINSOL uses its difference
    /// quotients, whatever [`NonlinearOptions::jacobian`] asks.
    fn analytic_jacobian(&mut self) -> Option<&mut dyn NonlinearJacobian> {
        None
    }
}

/// The analytic Jacobian of a [`NonlinearSystem`] ([`NonlinearSystem::analytic_jacobian`]).
pub trait NonlinearJacobian {
    /// Writes `∂F/∂u` at `u` into the dense or band view `jac`, whose entries start at zero;
    /// `f` is `F(u)`, already computed.
    fn jacobian(
        &mut self,
        u: &[f64],
        f: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError>;
}

/// KINSOL's global strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Globalization {
    /// Full Newton steps (`KIN_NONE`).
    None,
    /// Newton with a backtracking line search (`KIN_LINESEARCH`).
    #[default]
    LineSearch,
}

/// Settings of one KINSOL solve. The defaults are KINSOL's own (and a line search).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NonlinearOptions {
    /// Stop when the scaled max norm `‖D_F F(u)‖∞` is at most this (`KINSetFuncNormTol`;
    /// KINSOL's default is `ε^(1/3)` ≈ 6.06e-6).
    pub ftol: f64,
    /// Stop when the scaled Newton step `‖D_u Δu‖∞` is at most this (`KINSetScaledStepTol`;
    /// default `ε^(2/3)` ≈ 3.67e-11). Stopping on the step while the residual test fails is a
    /// stall, reported as an error (`KIN_STEP_LT_STPTOL`), not a root.
    pub steptol: f64,
    /// Most nonlinear iterations (`KINSetNumMaxIters`, default 200).
    pub max_iters: u64,
    pub globalization: Globalization,
    /// Positive scale of each unknown, `D_u` (all 1 if `None`).
    pub u_scale: Option<Vec<f64>>,
    /// Positive scale of each residual component, `D_F` (all 1 if `None`).
    pub f_scale: Option<Vec<f64>>,
    /// Largest scaled Newton step `‖D_u Δu‖₂` (`KINSetMaxNewtonStep`; KINSOL's default is
    /// `1000 ‖D_u u0‖₂` but at least 1, so from `u0 = 0` every step is capped at 1 and five
    /// capped steps in a row fail with `KIN_MXNEWT_5X_EXCEEDED`: set it then).
    pub max_newton_step: Option<f64>,
    /// Jacobian reuse: most iterations between Jacobian evaluations (`KINSetMaxSetupCalls`;
    /// KINSOL's default 10; 1 is exact Newton).
    pub msbset: Option<u64>,
    /// Every this many iterations KINSOL checks whether the residual decreased enough to keep
    /// the Jacobian (`KINSetMaxSubSetupCalls`; default 5; a multiple of it must divide
    /// `msbset`).
    pub msbset_sub: Option<u64>,
    /// The system's own Jacobian (if it has one) or KINSOL's difference quotients.
    pub jacobian: JacobianMode,
    /// Sign constraints on the unknowns (`KINSetConstraints`), one per unknown: 0 none,
    /// 1 `u ≥ 0`, 2 `u > 0`, −1 `u ≤ 0`, −2 `u < 0`. The initial guess must satisfy them;
    /// KINSOL shortens steps that would leave them.
    #[serde(default)]
    pub constraints: Option<Vec<f64>>,
}

impl Default for NonlinearOptions {
    fn default() -> Self {
        Self {
            ftol: f64::EPSILON.powf(1.0 / 3.0),
            steptol: f64::EPSILON.powf(2.0 / 3.0),
            max_iters: 200,
            globalization: Globalization::LineSearch,
            u_scale: None,
            f_scale: None,
            max_newton_step: None,
            msbset: None,
            msbset_sub: None,
            jacobian: JacobianMode::Analytic,
            constraints: None,
        }
    }
}

impl NonlinearOptions {
    /// Refuses what KINSOL would reject or misread, with the option's name and range.
    pub fn validate(&self, dim: usize) -> Result<(), SolverError> {
        let bad = |m: String| Err(SolverError::Input(m));
        for (name, v) in [("ftol", self.ftol), ("steptol", self.steptol)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!(
                    "{name} = {v}: a tolerance must be finite and ≥ 0 (dimensionless, scaled norm)"
                ));
            }
        }
        if self.max_iters == 0 {
            return bad("max_iters = 0: at least 1 nonlinear iteration is needed".into());
        }
        for (name, scale) in [("u_scale", &self.u_scale), ("f_scale", &self.f_scale)] {
            if let Some(s) = scale {
                if s.len() != dim {
                    return bad(format!(
                        "{name} has {} components, the system has {dim}",
                        s.len()
                    ));
                }
                if let Some((i, v)) = s
                    .iter()
                    .enumerate()
                    .find(|(_, v)| !(v.is_finite() && **v > 0.0))
                {
                    return bad(format!(
                        "{name}[{i}] = {v}: scales must be finite and > 0 (1 / the unit of the component)"
                    ));
                }
            }
        }
        if let Some(c) = &self.constraints {
            if c.len() != dim {
                return bad(format!(
                    "constraints has {} components, the system has {dim}",
                    c.len()
                ));
            }
            if let Some((i, v)) = c
                .iter()
                .enumerate()
                .find(|(_, v)| ![0.0, 1.0, 2.0, -1.0, -2.0].contains(*v))
            {
                return bad(format!(
                    "constraints[{i}] = {v}: must be 0 (none), 1 (≥ 0), 2 (> 0), -1 (≤ 0) or -2 (< 0)"
                ));
            }
        }
        if let Some(m) = self.max_newton_step {
            if !(m.is_finite() && m > 0.0) {
                return bad(format!(
                    "max_newton_step = {m}: must be finite and > 0 (scaled norm)"
                ));
            }
        }
        if self.msbset == Some(0) {
            return bad("msbset = 0: Jacobian reuse needs at least 1 iteration per setup".into());
        }
        if self.msbset_sub == Some(0) {
            return bad("msbset_sub = 0: the monitoring interval must be at least 1".into());
        }
        Ok(())
    }
}

/// Counters and norms read from KINSOL at the end of a solve (KINSOL's names in the docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct NonlinearStats {
    /// Nonlinear iterations (`nni`).
    pub iterations: u64,
    /// Residual evaluations by KINSOL itself (`nfe`).
    pub residual_evals: u64,
    /// Jacobian evaluations, analytic or by difference quotients (`nje`).
    pub jacobian_evals: u64,
    /// Residual evaluations spent on difference-quotient Jacobians (`nfeD` / `nfeB`).
    pub residual_evals_jacobian: u64,
    /// Line-search backtracks (`nbacktr`).
    pub backtracks: u64,
    /// Line-search β-condition failures (`nbcfails`).
    pub beta_condition_fails: u64,
    /// Scaled max norm of the residual at the solution (`KINGetFuncNorm`).
    pub final_fnorm: f64,
    /// Scaled length of the last step (`KINGetStepLength`).
    pub step_length: f64,
    /// `"dense"` or `"band"`.
    pub linear_solver: &'static str,
    /// KINSOL's real and integer workspace (`lenrw`, `leniw`), in words.
    pub real_workspace: u64,
    pub int_workspace: u64,
    /// The linear solver's real and integer workspace (`lenrwLS`, `leniwLS`).
    pub linear_real_workspace: u64,
    pub linear_int_workspace: u64,
    /// Warnings KINSOL reported on the way.
    pub warnings: Vec<String>,
}

/// Solves `F(u) = 0` by KINSOL from the initial guess in `u`, which holds the solution on
/// success (and is untouched on failure).
pub fn solve_nonlinear(
    sys: &mut dyn NonlinearSystem,
    u: &mut [f64],
    opts: &NonlinearOptions,
) -> Result<NonlinearStats, SolverError> {
    let n = sys.dim();
    if n == 0 {
        return Err(SolverError::Input(
            "the nonlinear system has 0 unknowns; it needs at least 1".into(),
        ));
    }
    if u.len() != n {
        return Err(SolverError::Input(format!(
            "the initial guess has {} components, the system has {n}",
            u.len()
        )));
    }
    if let Some((i, v)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SolverError::Input(format!(
            "the initial guess must be finite; component {i} is {v}"
        )));
    }
    // Band widths (the rest was checked above).
    validate_problem(&Shape::plain(n, sys.jacobian_structure()), 0.0, u, &[])?;
    opts.validate(n)?;
    if let Some(c) = &opts.constraints {
        let holds = |c: f64, v: f64| match c as i32 {
            1 => v >= 0.0,
            2 => v > 0.0,
            -1 => v <= 0.0,
            -2 => v < 0.0,
            _ => true,
        };
        if let Some(i) = (0..n).find(|&i| !holds(c[i], u[i])) {
            return Err(SolverError::Input(format!(
                "the initial guess violates constraints[{i}] = {}: component {i} is {}",
                c[i], u[i]
            )));
        }
    }
    crate::sundials::solve_nonlinear(sys, u, opts)
}
