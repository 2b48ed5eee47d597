//! The SUNDIALS boundary (inside [`crate::native`], the one module with `unsafe` code).
//!
//! * `raw`: the bindgen output for ARKODE's ERKStep and ARKStep (nothing else).
//! * `owners`: one RAII owner per SUNDIALS object (context, vector, matrix, linear solver,
//!   integrator memory) and of the boxed callback data, each freeing its object on drop.
//! * `trampolines` (and `dae_trampolines`, IDA's): the `extern "C"` callbacks. Each runs
//!   inside `catch_unwind`; a panic or a model error is stored in the callback data, the
//!   callback returns SUNDIALS's failure code and the error comes back as an `Err` once the C
//!   call has returned. Nothing unwinds into C.
//! * `check`: the return-code chokepoint. Every SUNDIALS return code passes `check`, which
//!   builds a [`SolverError`](crate::solver::SolverError) with the function, the flag's name,
//!   the time reached and SUNDIALS's own message (or the callback's failure that caused it).
//! * `cvodes`, `idas`: CVODES's and IDAS's forward sensitivities on a CVODE or IDA session;
//!   `sensitivity`: what the two share.
//! * `cvodes_adjoint`: CVODES's adjoint sensitivities (quadratures, checkpointed forward
//!   run, backward problems) on a CVODE session.
//! * `cvode`, `erkstep`, `arkstep`, `ida`, `kinsol`: one session per integrator (and KINSOL), owning everything it uses, with fields
//!   declared in the order SUNDIALS frees them (Rust drops fields in declaration order).
//! * `drive`: the output loop the integrators share.
//! * `dense_lu`: compiled replacements for the dense direct solver's LU and solve (built
//!   without optimisation too), the same arithmetic.
//! * `vector_ops`: compiled replacements for the serial vector's plain operations (Debian's
//!   SUNDIALS is built without optimisation), bit for bit the same arithmetic.
mod arkstep;
mod check;
mod cvode;
mod cvodes;
mod cvodes_adjoint;
mod dae_trampolines;
mod dense_lu;
mod drive;
mod erkstep;
mod ida;
mod idas;
mod kinsol;
mod owners;
mod raw;
mod sensitivity;
#[cfg(test)]
mod tests;
mod trampolines;
mod vector_ops;

use crate::solver::{DaeOptions, DaeSystem, Method, OdeSystem, Solution, SolverError};
use crate::solver::{NonlinearOptions, NonlinearStats, NonlinearSystem};
use crate::solver::{SensitivityOptions, SensitivitySetup, Shape, SolverOptions};

pub(crate) use cvodes_adjoint::integrate_adjoint;

/// The SUNDIALS version the crate was bound against (read from Debian's headers).
pub const SUNDIALS_VERSION: &str = env!("SPACE_ELEVATOR_SUNDIALS_VERSION");

/// Number of SUNDIALS objects that the calling thread created through this crate and has not
/// yet freed (for leak tests). The owners are neither `Send` nor `Sync`, so every object is
/// freed on the thread that made it, and tests running in parallel do not see each other's.
pub fn live_objects() -> isize {
    owners::live_objects()
}

/// Runs the integration described by `options` (see [`crate::solver::solve`], which
/// validates the arguments first).
pub(crate) fn integrate(
    system: &mut dyn OdeSystem,
    shape: Shape,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    match options.method {
        Method::Bdf | Method::Adams => {
            let mut s = cvode::CvodeSession::new(system, shape, t0, y0, options)?;
            drive::drive(&mut s, t0, output_times, observer)
        }
        Method::Erk(table) => {
            let mut s = erkstep::ErkSession::new(system, shape, t0, y0, options, table)?;
            drive::drive(&mut s, t0, output_times, observer)
        }
        Method::Dirk(_) | Method::Imex(_) => {
            let mut s = arkstep::ArkSession::new(system, shape, t0, y0, options)?;
            drive::drive(&mut s, t0, output_times, observer)
        }
    }
}

/// Runs CVODES with forward sensitivities (see [`crate::solver::solve_sensitivities`], which
/// validates the arguments and reads the setup first).
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_sensitivities(
    system: &mut dyn OdeSystem,
    shape: Shape,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
    sensitivity: &SensitivityOptions,
    setup: SensitivitySetup,
) -> Result<Solution, SolverError> {
    let params = setup.params.clone();
    let mut s = cvode::CvodeSession::new(system, shape, t0, y0, options)?;
    s.init_sensitivities(t0, sensitivity, setup)?;
    let mut solution = drive::drive(&mut s, t0, output_times, &mut |_, _| {})?;
    if let Some(sens) = solution.sensitivities.as_mut() {
        sens.params = params;
    }
    Ok(solution)
}

/// Runs IDA on a DAE (see [`crate::solver::solve_dae`], which validates the arguments first),
/// with IDAS's forward sensitivities when `sensitivity` has their options and setup (see
/// [`crate::solver::solve_dae_sensitivities`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_dae(
    system: &mut dyn DaeSystem,
    shape: Shape,
    t0: f64,
    y0: &[f64],
    yp0: &[f64],
    differential: Option<&[bool]>,
    output_times: &[f64],
    options: &DaeOptions,
    observer: &mut dyn FnMut(f64, &[f64]),
    sensitivity: Option<(&SensitivityOptions, SensitivitySetup)>,
) -> Result<Solution, SolverError> {
    let mut s = ida::IdaSession::new(system, shape, t0, y0, yp0, differential, options)?;
    let mut params = None;
    if let Some((sens, setup)) = sensitivity {
        params = Some(setup.params.clone());
        s.init_sensitivities(t0, sens, setup)?;
    }
    if options.consistent_initial_conditions {
        let tout1 = output_times.iter().copied().find(|t| *t > t0);
        s.consistent_initial_conditions(t0, tout1.unwrap_or(t0))?;
    }
    let mut solution = drive::drive(&mut s, t0, output_times, observer)?;
    if let (Some(sens), Some(params)) = (solution.sensitivities.as_mut(), params) {
        sens.params = params;
    }
    Ok(solution)
}

/// Runs KINSOL on `F(u) = 0` from the guess in `u` (see [`crate::solver::solve_nonlinear`],
/// which validates the arguments first); `u` gets the solution on success only.
pub(crate) fn solve_nonlinear(
    system: &mut dyn NonlinearSystem,
    u: &mut [f64],
    options: &NonlinearOptions,
) -> Result<NonlinearStats, SolverError> {
    let mut s = kinsol::KinsolSession::new(system, u, options)?;
    s.solve(options.globalization)?;
    let stats = s.stats()?;
    u.copy_from_slice(s.solution());
    Ok(stats)
}
