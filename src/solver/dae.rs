//! Differential-algebraic systems `F(t, y, y') = 0`, integrated by SUNDIALS's IDA (variable-
//! order BDF, Newton with a dense or band direct solver).

use super::{
    validate_problem, DaeSensitivityResidual, JacobianMatrix, JacobianMode, JacobianStructure,
    Method, ModelError, Parameters, SensitivityOptions, SensitivitySetup, Shape, Solution,
    SolverError, SolverOptions, Tolerance,
};
use serde::{Deserialize, Serialize};

/// A DAE `F(t, y, y') = 0` (implicit ODEs and index-1 DAEs), the seam between models and IDA.
/// Optional capabilities are accessors returning `Option`, read once when an integration
/// starts, as for [`OdeSystem`](super::OdeSystem).
pub trait DaeSystem {
    /// Number of unknowns (at least 1).
    fn dim(&self) -> usize;

    /// Writes the residual `F(t, y, y')` into `r` (all of length [`dim`](Self::dim)).
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), ModelError>;

    /// The analytic iteration matrix (otherwise IDA uses difference quotients, whatever
    /// [`JacobianMode`] asks).
    fn analytic_jacobian(&mut self) -> Option<&mut dyn DaeJacobian> {
        None
    }

    /// Storage of the iteration matrix and so of the direct solver.
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Dense
    }

    /// Root (event) functions.
    fn roots(&mut self) -> Option<&mut dyn DaeRoots> {
        None
    }

    /// Per component, whether it is differential (`true`: y' appears in F) or algebraic
    /// (`false`), IDA's `id` vector. Needed by [`DaeOptions::consistent_initial_conditions`].
    fn differential_components(&self) -> Option<Vec<bool>> {
        None
    }

    /// Parameters `p` of `F(t, y, y'; p)` for forward sensitivities
    /// ([`solve_dae_sensitivities`](super::solve_dae_sensitivities)). Their
    /// [`exact_rhs`](Parameters::exact_rhs) is the ODEs'; a DAE's own sensitivity equations
    /// are its [`exact_sensitivity_residual`](Self::exact_sensitivity_residual).
    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        None
    }

    /// The exact sensitivity residual; without it IDAS uses difference quotients.
    fn exact_sensitivity_residual(&mut self) -> Option<&mut dyn DaeSensitivityResidual> {
        None
    }
}

/// The analytic iteration matrix of a [`DaeSystem`] ([`DaeSystem::analytic_jacobian`]).
pub trait DaeJacobian {
    /// Writes `∂F/∂y + c_j ∂F/∂y'` at `(t, y, y')` into `jac` (entries start at zero); `r` is
    /// `F(t, y, y')`.
    #[allow(clippy::too_many_arguments)]
    fn iteration_matrix(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        r: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError>;
}

/// Root functions of a [`DaeSystem`] ([`DaeSystem::roots`]).
pub trait DaeRoots {
    /// Number of root functions (at most `i32::MAX`), read once when an integration starts.
    fn dae_root_count(&self) -> usize;

    /// Writes the root functions `g_i(t, y, y')` into `g` (length
    /// [`dae_root_count`](Self::dae_root_count)).
    fn dae_root_values(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ModelError>;
}

/// IDA's settings (SUNDIALS's defaults where an option is `None`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DaeOptions {
    /// Relative tolerance (≥ 0).
    pub rtol: f64,
    /// Absolute tolerance (≥ 0; not all zero together with `rtol = 0`).
    pub atol: Tolerance,
    /// Internal steps allowed per output interval.
    pub max_steps: u64,
    /// Maximum BDF order (1–5).
    pub max_order: Option<u32>,
    pub initial_step: Option<f64>,
    pub max_step: Option<f64>,
    pub jacobian: JacobianMode,
    /// Before the first step, make the initial conditions consistent with `IDACalcIC`
    /// (`IDA_YA_YDP_INIT`: the algebraic components of y and the differential ones of y'
    /// from the given differential y), towards the first output time after t0; needs
    /// [`DaeSystem::differential_components`].
    pub consistent_initial_conditions: bool,
}

impl Default for DaeOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: Tolerance::Scalar(1e-10),
            max_steps: 100_000,
            max_order: None,
            initial_step: None,
            max_step: None,
            jacobian: JacobianMode::Analytic,
            consistent_initial_conditions: false,
        }
    }
}

impl DaeOptions {
    /// Options with scalar tolerances, the rest at their defaults.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol: Tolerance::Scalar(atol),
            ..Self::default()
        }
    }

    /// IDA's options for an ODE integrator's settings: the same tolerances, step limits,
    /// maximum order and Jacobian mode (IDA is a BDF code like CVODE's); what only the ODE
    /// integrators have (the method, stability-limit detection, ARKODE's options) is dropped.
    pub fn from_ode(o: &SolverOptions) -> Self {
        Self {
            rtol: o.rtol,
            atol: o.atol.clone(),
            max_steps: o.max_steps,
            max_order: o.max_order,
            initial_step: o.initial_step,
            max_step: o.max_step,
            jacobian: o.jacobian,
            consistent_initial_conditions: false,
        }
    }

    /// The same checks and messages as for CVODE's BDF (IDA is a BDF code too).
    fn validate(&self, dim: usize) -> Result<(), SolverError> {
        SolverOptions {
            method: Method::Bdf,
            rtol: self.rtol,
            atol: self.atol.clone(),
            max_steps: self.max_steps,
            max_order: self.max_order,
            initial_step: self.initial_step,
            max_step: self.max_step,
            jacobian: self.jacobian,
            ..SolverOptions::default()
        }
        .validate(dim)
    }
}

/// Integrates the DAE `system` from `(t0, y0, yp0)` and returns y and y' at each of
/// `output_times` (increasing, not before `t0`), the roots that fired and IDA's statistics
/// (`rhs_evals` counts residual evaluations).
pub fn solve_dae(
    system: &mut dyn DaeSystem,
    t0: f64,
    y0: &[f64],
    yp0: &[f64],
    output_times: &[f64],
    options: &DaeOptions,
) -> Result<Solution, SolverError> {
    solve_dae_observed(system, t0, y0, yp0, output_times, options, &mut |_, _| {})
}

/// As [`solve_dae`], calling `observer(t, y)` at each output time (progress bars, streaming).
pub fn solve_dae_observed(
    system: &mut dyn DaeSystem,
    t0: f64,
    y0: &[f64],
    yp0: &[f64],
    output_times: &[f64],
    options: &DaeOptions,
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    solve_dae_with(system, t0, y0, yp0, output_times, options, observer, None)
}

/// The checks, then IDA, with IDAS's forward sensitivities when `sensitivity` has their
/// options and setup ([`solve_dae_sensitivities`](super::solve_dae_sensitivities)).
#[allow(clippy::too_many_arguments)]
pub(super) fn solve_dae_with(
    system: &mut dyn DaeSystem,
    t0: f64,
    y0: &[f64],
    yp0: &[f64],
    output_times: &[f64],
    options: &DaeOptions,
    observer: &mut dyn FnMut(f64, &[f64]),
    sensitivity: Option<(&SensitivityOptions, SensitivitySetup)>,
) -> Result<Solution, SolverError> {
    let (shape, id) = validate_dae(system, t0, y0, yp0, output_times, options)?;
    crate::sundials::integrate_dae(
        system,
        shape,
        t0,
        y0,
        yp0,
        id.as_deref(),
        output_times,
        options,
        observer,
        sensitivity,
    )
}

/// The checks of a DAE integration before IDA is called; the system's shape and its
/// differential components.
fn validate_dae(
    system: &mut dyn DaeSystem,
    t0: f64,
    y0: &[f64],
    yp0: &[f64],
    output_times: &[f64],
    options: &DaeOptions,
) -> Result<(Shape, Option<Vec<bool>>), SolverError> {
    let shape = Shape::of_dae(system);
    let n = shape.dim;
    validate_problem(&shape, t0, y0, output_times)?;
    options.validate(n)?;
    if yp0.len() != n || yp0.iter().any(|v| !v.is_finite()) {
        return Err(SolverError::Input(format!(
            "initial y' has {} components, the system has {n}, and all must be finite",
            yp0.len()
        )));
    }
    let id = system.differential_components();
    if let Some(id) = &id {
        if id.len() != n {
            return Err(SolverError::Input(format!(
                "differential_components has {} entries, the system has {n}",
                id.len()
            )));
        }
    }
    if options.consistent_initial_conditions {
        if id.is_none() {
            return Err(SolverError::Input(
                "consistent_initial_conditions needs DaeSystem::differential_components".into(),
            ));
        }
        if !output_times.iter().any(|t| *t > t0) {
            return Err(SolverError::Input(format!(
                "consistent_initial_conditions needs an output time after t0 = {t0}"
            )));
        }
    }
    Ok((shape, id))
}
