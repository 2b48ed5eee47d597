//! Forward sensitivities `s_i = ∂y/∂p_i` of a DAE `F(t, y, y'; p) = 0` by IDAS: the
//! sensitivity equations `(∂F/∂y) s_i + (∂F/∂y') s_i' + ∂F/∂p_i = 0`, integrated beside the
//! state by the same BDF method ([`solve_dae_sensitivities`]).
//!
//! A DAE offers its parameters through [`DaeSystem::parameters`] (the [`Parameters`] of the
//! ODEs) and its sensitivity residual through [`DaeSystem::exact_sensitivity_residual`]; without
//! the latter IDAS uses difference quotients, perturbing the parameters through
//! [`Parameters::set_param_values`].

use super::dae::solve_dae_with;
use super::sensitivity::setup_of;
use super::{DaeOptions, DaeSystem, ModelError, Solution, SolverError};
use super::{SensitivityMethod, SensitivityOptions};

/// The exact sensitivity residual of a DAE ([`DaeSystem::exact_sensitivity_residual`]), IDAS's
/// `IDASensResFn` one sensitivity at a time.
pub trait DaeSensitivityResidual {
    /// Writes `rs = (∂F/∂y) s + (∂F/∂y') s' + ∂F/∂p_i` at `(t, y, y')` for parameter `i` (an
    /// index of the system's parameters); `r` is `F(t, y, y')`.
    #[allow(clippy::too_many_arguments)]
    fn sensitivity_residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &[f64],
        i: usize,
        s: &[f64],
        sp: &[f64],
        rs: &mut [f64],
    ) -> Result<(), ModelError>;
}

/// Integrates the DAE `system` and the sensitivities of its unknowns to the chosen parameters
/// with IDAS. The solution's [`sensitivities`](Solution::sensitivities) holds `s_i` at every
/// output time and event and `s_i'` at every output time. IDAS corrects the sensitivities
/// simultaneously with the state or staggered after it; [`SensitivityMethod::Staggered1`]
/// is CVODES's only and refused. With
/// [`consistent_initial_conditions`](DaeOptions::consistent_initial_conditions), `IDACalcIC`
/// corrects `s_i(t0)` and `s_i'(t0)` as it corrects y and y' (an output time at `t0` shows
/// the corrected values).
pub fn solve_dae_sensitivities(
    system: &mut dyn DaeSystem,
    t0: f64,
    y0: &[f64],
    yp0: &[f64],
    output_times: &[f64],
    options: &DaeOptions,
    sensitivity: &SensitivityOptions,
) -> Result<Solution, SolverError> {
    if sensitivity.method == SensitivityMethod::Staggered1 {
        return Err(SolverError::Input(
            "IDAS corrects the sensitivities simultaneously or staggered, not one at a time: \
             Staggered1 is CVODES's only"
                .into(),
        ));
    }
    let (dim, has_exact) = (system.dim(), system.exact_sensitivity_residual().is_some());
    let Some(parameters) = system.parameters() else {
        return Err(SolverError::Input(
            "the DAE declares no parameters (DaeSystem::parameters)".into(),
        ));
    };
    let setup = setup_of(
        parameters,
        has_exact,
        "the DAE has no exact sensitivity residual (DaeSystem::exact_sensitivity_residual)",
        dim,
        sensitivity,
    )?;
    let observer = &mut |_: f64, _: &[f64]| {};
    let sens = Some((sensitivity, setup));
    solve_dae_with(system, t0, y0, yp0, output_times, options, observer, sens)
}
