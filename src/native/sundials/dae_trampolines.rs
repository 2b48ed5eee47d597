//! The `extern "C"` callbacks of IDA's DAEs (residual, root functions, iteration matrix),
//! as [`super::trampolines`] has them for the ODE integrators and KINSOL.

use super::trampolines::{gone, matrix_view, same_size, vector, vector_mut, with_data};
use crate::solver::ModelError;
use std::ffi::{c_int, c_void};
use sundials_sys as sys;

/// `IDAResFn`: `r = F(t, y, y')`.
pub(super) unsafe extern "C" fn residual(
    t: sys::realtype,
    y: sys::N_Vector,
    yp: sys::N_Vector,
    r: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is our CallbackData, as for `rhs`; y, y' and r are distinct serial
    // vectors that nobody else touches while the callback runs.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("residual", t, |system, n, _| {
                let (y, yp) = (vector(y, n, "y")?, vector(yp, n, "y'")?);
                system.dae(n)?.residual(t, y, yp, vector_mut(r, n, "r")?)
            })
        })
    }
}

/// `IDARootFn`: `gout = g(t, y, y')`.
pub(super) unsafe extern "C" fn dae_roots(
    t: sys::realtype,
    y: sys::N_Vector,
    yp: sys::N_Vector,
    gout: *mut sys::realtype,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as for `roots`; `gout` has room for the `nroots` functions registered with
    // IDARootInit (the stored count, checked against the system's answer now).
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("root functions", t, |system, n, nroots| {
                let (y, yp) = (vector(y, n, "y")?, vector(yp, n, "y'")?);
                if gout.is_null() {
                    return Err(ModelError::fatal("SUNDIALS passed no array for the roots"));
                }
                let roots = system
                    .dae(n)?
                    .roots()
                    .ok_or_else(|| gone("root functions"))?;
                same_size("number of root functions", roots.dae_root_count(), nroots)?;
                let g = std::slice::from_raw_parts_mut(gout, nroots);
                roots.dae_root_values(t, y, yp, g)
            })
        })
    }
}

/// `IDALsJacFn`: `dF/dy + c_j dF/dy'` into IDA's dense or band matrix, zeroed first.
#[allow(clippy::too_many_arguments)]
pub(super) unsafe extern "C" fn dae_jacobian(
    t: sys::realtype,
    cj: sys::realtype,
    y: sys::N_Vector,
    yp: sys::N_Vector,
    r: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: as for `jacobian`; `jac` is the matrix attached to IDA's linear solver.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("Jacobian", t, |system, n, _| {
                let (y, yp) = (vector(y, n, "y")?, vector(yp, n, "y'")?);
                let r = vector(r, n, "F(t, y, y')")?;
                let mut view = matrix_view(jac, n)?;
                view.fill_zero();
                let jac = system
                    .dae(n)?
                    .analytic_jacobian()
                    .ok_or_else(|| gone("its analytic Jacobian"))?;
                jac.iteration_matrix(t, cj, y, yp, r, &mut view)
            })
        })
    }
}
