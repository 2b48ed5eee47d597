//! Forward sensitivities `s_i = ∂y/∂p_i` of an ODE system `y' = f(t, y; p)` by CVODES:
//! `s_i' = (∂f/∂y) s_i + ∂f/∂p_i`, integrated beside the state with the same BDF or Adams
//! method ([`solve_sensitivities`]).
//!
//! A system offers its parameters through [`OdeSystem::parameters`]; the sensitivity
//! right-hand side is then either the system's own ([`Parameters::exact_rhs`], for example
//! one directional derivative by dual numbers) or CVODES's difference quotients, which perturb
//! the parameters through [`Parameters::set_param_values`].

use super::{ModelError, OdeSystem, Solution, SolverError, SolverOptions};
use serde::Serialize;

/// The parameters `p` of an ODE system, for forward sensitivities.
pub trait Parameters {
    /// Number of parameters (read once when a sensitivity integration starts).
    fn param_count(&self) -> usize;

    /// Writes the current values of `p` (length [`param_count`](Self::param_count)).
    fn param_values(&self, p: &mut [f64]);

    /// Makes `f` use `p` from now on. CVODES's difference quotients perturb one parameter
    /// at a time through it; the system's own values are restored when the integration ends.
    fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError>;

    /// The exact sensitivity right-hand side; without it CVODES uses difference quotients.
    fn exact_rhs(&mut self) -> Option<&mut dyn SensitivityRhs> {
        None
    }
}

/// The exact sensitivity right-hand side of a system ([`Parameters::exact_rhs`]).
pub trait SensitivityRhs {
    /// Writes `sdot = (∂f/∂y)(t, y) s + (∂f/∂p_i)(t, y)` for parameter `i` (an index of the
    /// system's parameters); `fy` is `f(t, y)`.
    fn sensitivity_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        i: usize,
        s: &[f64],
        sdot: &mut [f64],
    ) -> Result<(), ModelError>;
}

/// How CVODES corrects the sensitivities in each step (CVODES guide, §5.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensitivityMethod {
    /// States and sensitivities in one Newton system (`CV_SIMULTANEOUS`).
    #[default]
    Simultaneous,
    /// The state's corrector first, then all sensitivities together (`CV_STAGGERED`).
    Staggered,
    /// As staggered, one sensitivity at a time (`CV_STAGGERED1`).
    Staggered1,
}

/// The sensitivity right-hand side CVODES uses.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensitivityRhsMode {
    /// The system's own ([`Parameters::exact_rhs`]); refused when it has none.
    #[default]
    Exact,
    /// CVODES's difference quotients, centred or forward, with its `DQrhomax` (0: one
    /// simultaneous perturbation of y and p_i; CVODES guide, `CVodeSetSensDQMethod`).
    DifferenceQuotient { centered: bool, rho_max: f64 },
}

/// The sensitivities' tolerances.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum SensitivityTolerances {
    /// Estimated from the state's (`CVodeSensEEtolerances`): `rtol` and `atol / |p̄_i|`.
    #[default]
    Estimated,
    /// A relative tolerance and one absolute tolerance per sensitivity
    /// (`CVodeSensSStolerances`).
    Scalar { rtol: f64, atol: Vec<f64> },
}

/// What to differentiate and how ([`solve_sensitivities`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensitivityOptions {
    pub method: SensitivityMethod,
    /// Whether the sensitivities take part in the error test (`CVodeSetSensErrCon`).
    pub error_control: bool,
    /// Which of the system's parameters (indices, CVODES's `plist`); empty: all.
    pub params: Vec<usize>,
    /// Scales `p̄_i` of the chosen parameters (CVODES's `pbar`); None: `|p_i|`, or 1 for a
    /// parameter at 0.
    pub scales: Option<Vec<f64>>,
    pub rhs: SensitivityRhsMode,
    pub tolerances: SensitivityTolerances,
    /// `s_i(t0)` of each chosen parameter; None: zero (y0 independent of p).
    pub initial: Option<Vec<Vec<f64>>>,
    /// `s_i'(t0)` of each chosen parameter, for DAEs ([`solve_dae_sensitivities`](super::solve_dae_sensitivities))
    /// only; None: zero. IDAS's consistent initial conditions
    /// ([`DaeOptions::consistent_initial_conditions`](super::DaeOptions)) correct both.
    pub initial_derivative: Option<Vec<Vec<f64>>>,
}

/// Counters of the sensitivity integration (CVODES's names in the docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SensitivityStats {
    /// Sensitivity right-hand-side evaluations (`nfSe`, "Sens fn evals").
    pub sens_rhs_evals: u64,
    /// Evaluations of `f` for difference-quotient sensitivity right-hand sides (`nfeS`).
    pub rhs_evals_for_sens: u64,
    /// Sensitivity error-test failures (`netfS`).
    pub err_test_fails: u64,
    /// Linear-solver setups caused by the sensitivities (`nsetupsS`).
    pub lin_setups: u64,
    /// Staggered correctors' nonlinear iterations and convergence failures (`nniS`,
    /// `ncfnS`; 0 for the simultaneous corrector, whose iterations count with the state's).
    pub nonlin_iters: u64,
    pub nonlin_conv_fails: u64,
    /// Steps failed because the sensitivities' nonlinear solve failed.
    pub nonlin_step_fails: u64,
    /// Per sensitivity, for [`SensitivityMethod::Staggered1`] only: iterations, convergence
    /// failures and step failures.
    pub staggered1_nonlin_iters: Vec<u64>,
    pub staggered1_nonlin_conv_fails: Vec<u64>,
    pub staggered1_nonlin_step_fails: Vec<u64>,
}

/// The sensitivity part of a solution: `s[k][i]`, the sensitivity to the `i`-th chosen
/// parameter at output time `k` (or at event `k`), with the integration's counters.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sensitivities {
    /// Indices of the system's parameters, in the order of the second index.
    pub params: Vec<usize>,
    pub at_outputs: Vec<Vec<Vec<f64>>>,
    /// `s_i'` at each output time, for DAEs only (IDAS returns them as IDA returns y' with
    /// y); empty for ODEs.
    pub derivatives_at_outputs: Vec<Vec<Vec<f64>>>,
    pub at_events: Vec<Vec<Vec<f64>>>,
    pub stats: SensitivityStats,
}

/// What the sensitivity integration reads of a system at its start.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SensitivitySetup {
    /// Chosen parameter indices (CVODES's `plist`).
    pub(crate) params: Vec<usize>,
    /// All the system's parameter values (CVODES's `p`, perturbed by its quotients).
    pub(crate) values: Vec<f64>,
    pub(crate) scales: Vec<f64>,
    pub(crate) initial: Vec<Vec<f64>>,
    /// `s_i'(t0)` (DAEs; zero unless given).
    pub(crate) initial_derivative: Vec<Vec<f64>>,
    pub(crate) exact: bool,
}

/// Integrates `system` and the sensitivities of its state to the chosen parameters with
/// CVODES (`options.method` BDF or Adams). The solution's
/// [`sensitivities`](Solution::sensitivities) holds them at every output time and event.
pub fn solve_sensitivities(
    system: &mut dyn OdeSystem,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
    sensitivity: &SensitivityOptions,
) -> Result<Solution, SolverError> {
    let shape = super::Shape::of(system);
    super::validate_problem(&shape, t0, y0, output_times)?;
    options.validate(shape.dim)?;
    if !matches!(options.method, super::Method::Bdf | super::Method::Adams) {
        return Err(SolverError::Input(format!(
            "forward sensitivities are CVODES's: the method must be BDF or Adams, not {:?}",
            options.method
        )));
    }
    let setup = setup(system, shape.dim, sensitivity)?;
    crate::sundials::integrate_sensitivities(
        system,
        shape,
        t0,
        y0,
        output_times,
        options,
        sensitivity,
        setup,
    )
}

fn setup(
    system: &mut dyn OdeSystem,
    dim: usize,
    options: &SensitivityOptions,
) -> Result<SensitivitySetup, SolverError> {
    if options.initial_derivative.is_some() {
        return Err(SolverError::Input(
            "initial sensitivity derivatives s'(t0) are for DAEs (solve_dae_sensitivities)".into(),
        ));
    }
    let Some(parameters) = system.parameters() else {
        return Err(SolverError::Input(
            "the system declares no parameters (OdeSystem::parameters)".into(),
        ));
    };
    let exact = parameters.exact_rhs().is_some();
    setup_of(
        parameters,
        exact,
        "the system has no exact sensitivity right-hand side (Parameters::exact_rhs)",
        dim,
        options,
    )
}

/// The setup of a system's `parameters` for `options`: the chosen indices, values, scales and
/// initial sensitivities, checked. `has_exact` tells whether the system has its own
/// sensitivity equations, `no_exact` the message when [`SensitivityRhsMode::Exact`] asks for
/// them and it has none.
pub(crate) fn setup_of(
    parameters: &mut dyn Parameters,
    has_exact: bool,
    no_exact: &str,
    dim: usize,
    options: &SensitivityOptions,
) -> Result<SensitivitySetup, SolverError> {
    let input = |m: String| Err(SolverError::Input(m));
    let count = parameters.param_count();
    if count == 0 || i32::try_from(count).is_err() {
        return input(format!(
            "the system declares {count} parameters; sensitivities need 1 to {}",
            i32::MAX
        ));
    }
    let mut values = vec![0.0; count];
    parameters.param_values(&mut values);
    let params: Vec<usize> = if options.params.is_empty() {
        (0..count).collect()
    } else {
        options.params.clone()
    };
    if let Some(&bad) = params.iter().find(|&&i| i >= count) {
        return input(format!(
            "parameter index {bad} is out of range: the system has {count} parameters"
        ));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return input(format!(
            "the system's parameter values {values:?} are not all finite"
        ));
    }
    let scales = match &options.scales {
        Some(s) if s.len() != params.len() => {
            return input(format!(
                "{} parameter scales for {} parameters",
                s.len(),
                params.len()
            ))
        }
        Some(s) if s.iter().any(|v| !v.is_finite() || *v == 0.0) => {
            return input(format!(
                "parameter scales must be finite and nonzero: {s:?}"
            ))
        }
        Some(s) => s.clone(),
        None => params
            .iter()
            .map(|&i| {
                if values[i] == 0.0 {
                    1.0
                } else {
                    values[i].abs()
                }
            })
            .collect(),
    };
    let initial = initial_vectors(&options.initial, "", params.len(), dim)?;
    let initial_derivative = initial_vectors(
        &options.initial_derivative,
        " derivatives",
        params.len(),
        dim,
    )?;
    let exact = match options.rhs {
        SensitivityRhsMode::Exact if !has_exact => {
            return input(format!("{no_exact}; ask for difference quotients"))
        }
        SensitivityRhsMode::Exact => true,
        SensitivityRhsMode::DifferenceQuotient { rho_max, .. } if !rho_max.is_finite() => {
            return input(format!(
                "the quotients' rho_max must be finite, not {rho_max}"
            ))
        }
        SensitivityRhsMode::DifferenceQuotient { .. } => false,
    };
    if let SensitivityTolerances::Scalar { rtol, atol } = &options.tolerances {
        let bad = !rtol.is_finite() || *rtol < 0.0;
        if bad || atol.len() != params.len() || atol.iter().any(|a| !a.is_finite() || *a < 0.0) {
            return input(format!(
                "sensitivity tolerances: rtol ≥ 0 and one atol ≥ 0 per parameter ({}), \
                 found rtol {rtol}, atol {atol:?}",
                params.len()
            ));
        }
    }
    Ok(SensitivitySetup {
        params,
        values,
        scales,
        initial,
        initial_derivative,
        exact,
    })
}

/// Given initial sensitivities (or their derivatives: `what`), checked, or zero.
fn initial_vectors(
    given: &Option<Vec<Vec<f64>>>,
    what: &str,
    count: usize,
    dim: usize,
) -> Result<Vec<Vec<f64>>, SolverError> {
    match given {
        None => Ok(vec![vec![0.0; dim]; count]),
        Some(s) if s.len() != count || s.iter().any(|v| v.len() != dim) => Err(SolverError::Input(
            format!("initial sensitivities{what}: need {count} vectors of {dim} components"),
        )),
        Some(s) if s.iter().flatten().any(|v| !v.is_finite()) => Err(SolverError::Input(format!(
            "initial sensitivities{what} must be finite"
        ))),
        Some(s) => Ok(s.clone()),
    }
}
