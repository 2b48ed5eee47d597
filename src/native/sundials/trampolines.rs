//! The `extern "C"` callbacks SUNDIALS calls, and the data they reach through `user_data`.
//!
//! Every callback body runs inside `catch_unwind` (through [`CallbackData::guard`] or, for
//! the error handler, directly); every failure return records its cause, which `check`
//! turns into the `Err` of the SUNDIALS call that ran the callback.

use crate::solver::Shape;
use crate::solver::{DaeSystem, JacobianMatrix, ModelError, NonlinearSystem, OdeSystem};
use std::ffi::{c_char, c_int, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use sundials_sys as sys;

/// A failure caught inside a callback.
#[derive(Debug)]
pub(super) struct CallbackFailure {
    pub(super) callback: &'static str,
    pub(super) t: f64,
    pub(super) cause: String,
    pub(super) panicked: bool,
    pub(super) recoverable: bool,
}

/// The model behind a session: an ODE system (CVODE, ARKODE), a DAE (IDA) or a nonlinear
/// system (KINSOL).
pub(super) enum System<'a> {
    Ode(&'a mut dyn OdeSystem),
    Dae(&'a mut dyn DaeSystem),
    Nonlinear(&'a mut dyn NonlinearSystem),
}

impl System<'_> {
    /// The ODE system (a DAE session never registers the ODE callbacks), checked to still
    /// have the dimension `n` the integration started with.
    pub(super) fn ode(&mut self, n: usize) -> Result<&mut dyn OdeSystem, ModelError> {
        match self {
            System::Ode(s) => {
                same_size("dim()", s.dim(), n)?;
                Ok(&mut **s)
            }
            _ => Err(ModelError::fatal(
                "an ODE callback was given another kind of system",
            )),
        }
    }

    /// The DAE (an ODE session never registers the DAE callbacks), checked as by `ode`.
    fn dae(&mut self, n: usize) -> Result<&mut dyn DaeSystem, ModelError> {
        match self {
            System::Dae(s) => {
                same_size("dim()", s.dim(), n)?;
                Ok(&mut **s)
            }
            _ => Err(ModelError::fatal(
                "a DAE callback was given another kind of system",
            )),
        }
    }

    /// The nonlinear system (the integrators never register the KINSOL callbacks).
    fn nonlinear(&mut self) -> Result<&mut dyn NonlinearSystem, ModelError> {
        match self {
            System::Nonlinear(s) => Ok(&mut **s),
            _ => Err(ModelError::fatal(
                "a KINSOL callback was given another kind of system",
            )),
        }
    }
}

/// A size a callback reads again, against the one the integration started with (SUNDIALS's
/// buffers have that size): another one is a fatal error naming both.
fn same_size(what: &str, now: usize, start: usize) -> Result<(), ModelError> {
    if now == start {
        Ok(())
    } else {
        Err(ModelError::fatal(format!(
            "the system's {what} is {now}, but it was {start} when the integration started \
             (sizes must not change during an integration)"
        )))
    }
}

/// A capability the integration registered at its start and the system no longer offers.
pub(super) fn gone(what: &str) -> ModelError {
    ModelError::fatal(format!(
        "the system no longer offers {what}, which it had when the integration started"
    ))
}

/// What the callbacks reach through SUNDIALS's `user_data` pointer.
pub(super) struct CallbackData<'a> {
    system: System<'a>,
    n: usize,
    nroots: usize,
    /// The last callback failure not yet reported or recovered from.
    pub(super) failure: Option<CallbackFailure>,
    /// SUNDIALS's last error message (from its error handler).
    pub(super) message: Option<String>,
    /// SUNDIALS's warnings (at most [`MAX_WARNINGS`]).
    pub(super) warnings: Vec<String>,
    /// Forward sensitivities' parameters, when CVODES integrates them.
    pub(super) sens: Option<super::cvodes::SensData>,
}

const MAX_WARNINGS: usize = 20;

impl<'a> CallbackData<'a> {
    /// The data of an ODE system, its shape read here (tests; the integrators read it once
    /// in `solve` and pass it to [`with_shape`](Self::with_shape)).
    #[cfg(test)]
    pub(super) fn new(system: &'a mut dyn OdeSystem) -> Self {
        let shape = Shape::of(system);
        Self::with_shape(System::Ode(system), shape)
    }

    /// The data of a system whose sizes were read once, in `shape`: every callback uses
    /// those sizes.
    pub(super) fn with_shape(system: System<'a>, shape: Shape) -> Self {
        Self::with(system, shape.dim, shape.nroots)
    }

    pub(super) fn new_nonlinear(system: &'a mut dyn NonlinearSystem) -> Self {
        let n = system.dim();
        Self::with(System::Nonlinear(system), n, 0)
    }

    /// Whether root `k` ends the integration ([`Roots::root_stops`](crate::solver::Roots::root_stops);
    /// never for a DAE).
    pub(super) fn root_stops(&mut self, k: usize) -> bool {
        match &mut self.system {
            System::Ode(s) => s.roots().is_some_and(|r| r.root_stops(k)),
            _ => false,
        }
    }

    fn with(system: System<'a>, n: usize, nroots: usize) -> Self {
        Self {
            system,
            n,
            nroots,
            failure: None,
            message: None,
            warnings: Vec::new(),
            sens: None,
        }
    }

    /// Runs `body(system, dim, num_roots)` inside `catch_unwind`, turning a model error or a
    /// panic into a return code (0 success, 1 recoverable, −1 fatal) and recording its cause.
    /// A success of the callback that last failed recoverably clears that failure: SUNDIALS
    /// recovered from it, so it must not be blamed for a later, different failure.
    pub(super) fn guard(
        &mut self,
        callback: &'static str,
        t: f64,
        body: impl FnOnce(&mut System<'a>, usize, usize) -> Result<(), ModelError>,
    ) -> c_int {
        let (n, nroots) = (self.n, self.nroots);
        let (system, sens) = (&mut self.system, &mut self.sens);
        // CVODES's difference quotients perturb the parameters in place: every callback
        // sees the values of the moment.
        let run = || {
            super::cvodes::push_parameters(sens, system, n)?;
            body(system, n, nroots)
        };
        let (code, failure) = match catch_unwind(AssertUnwindSafe(run)) {
            Ok(Ok(())) => {
                if self
                    .failure
                    .as_ref()
                    .is_some_and(|f| f.recoverable && f.callback == callback)
                {
                    self.failure = None;
                }
                return 0;
            }
            Ok(Err(e)) => (
                if e.recoverable { 1 } else { -1 },
                CallbackFailure {
                    callback,
                    t,
                    cause: e.message,
                    panicked: false,
                    recoverable: e.recoverable,
                },
            ),
            Err(payload) => (
                -1,
                CallbackFailure {
                    callback,
                    t,
                    cause: panic_message(payload.as_ref()),
                    panicked: true,
                    recoverable: false,
                },
            ),
        };
        self.failure = Some(failure);
        code
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic with a non-string payload".into())
}

/// Runs `f` on the [`CallbackData`] behind `user_data` (or returns `missing` for NULL). The
/// reference cannot outlive `f`.
///
/// # Safety
/// `user_data` must be NULL or the pointer of a live [`UserData`](super::owners::UserData),
/// with no other reference to its data while `f` runs (true inside a SUNDIALS callback: the
/// owner holds none across the C call).
pub(super) unsafe fn with_data<R>(
    user_data: *mut c_void,
    missing: R,
    f: impl FnOnce(&mut CallbackData<'_>) -> R,
) -> R {
    // SAFETY: guaranteed by the caller, see above.
    match unsafe { user_data.cast::<CallbackData<'_>>().as_mut() } {
        Some(data) => f(data),
        None => missing,
    }
}

/// Which vector a callback was given, for the failure message.
fn vector_error(name: &str, n: usize, len: Option<sys::sunindextype>) -> ModelError {
    ModelError::fatal(match len {
        None => format!("SUNDIALS passed no data for {name}"),
        Some(len) => format!("SUNDIALS passed {name} of length {len}, the system has {n}"),
    })
}

/// The data pointer of `v`, checked to be present and to have `n` elements.
///
/// # Safety
/// `v` must be NULL or a live serial `N_Vector`.
unsafe fn vector_data(v: sys::N_Vector, n: usize, name: &str) -> Result<*mut f64, ModelError> {
    if v.is_null() {
        return Err(vector_error(name, n, None));
    }
    // SAFETY: `v` is a live serial vector (caller); both are read through its own operations.
    let (len, data) = unsafe { (sys::N_VGetLength(v), sys::N_VGetArrayPointer(v)) };
    if data.is_null() {
        return Err(vector_error(name, n, None));
    }
    if usize::try_from(len) != Ok(n) {
        return Err(vector_error(name, n, Some(len)));
    }
    Ok(data)
}

/// The data of `v`, checked as by [`vector_data`].
///
/// # Safety
/// `v` must be NULL or a live serial `N_Vector` whose data nobody writes during `'a`.
pub(super) unsafe fn vector<'a>(
    v: sys::N_Vector,
    n: usize,
    name: &str,
) -> Result<&'a [f64], ModelError> {
    // SAFETY: the pointer has `n` elements (checked) and is not written during 'a (caller).
    unsafe { vector_data(v, n, name).map(|p| std::slice::from_raw_parts(p, n)) }
}

/// As [`vector`], for the output vector.
///
/// # Safety
/// `v` must be NULL or a live serial `N_Vector` that nobody else reads or writes during `'a`.
pub(super) unsafe fn vector_mut<'a>(
    v: sys::N_Vector,
    n: usize,
    name: &str,
) -> Result<&'a mut [f64], ModelError> {
    // SAFETY: the pointer has `n` elements (checked) and is not aliased during 'a (caller).
    unsafe { vector_data(v, n, name).map(|p| std::slice::from_raw_parts_mut(p, n)) }
}

/// A safe view of the dense or band matrix CVODE passes to the Jacobian callback, its layout
/// checked against the system's dimension (so that `JacobianMatrix`'s asserts hold).
///
/// # Safety
/// `jac` must be NULL or a live `SUNMatrix` whose data nobody else touches during `'a`.
pub(super) unsafe fn matrix_view<'a>(
    jac: sys::SUNMatrix,
    n: usize,
) -> Result<JacobianMatrix<'a>, ModelError> {
    let bad = |what: String| Err(ModelError::fatal(format!("SUNDIALS passed {what}")));
    if jac.is_null() {
        return bad("no Jacobian matrix".into());
    }
    let size = |v: sys::sunindextype| usize::try_from(v).unwrap_or(usize::MAX);
    // SAFETY: `jac` is a live matrix (caller); each accessor is called only for the matrix
    // type it belongs to, and the slices cover exactly the data length SUNDIALS reports.
    unsafe {
        match sys::SUNMatGetID(jac) {
            sys::SUNMatrix_ID_SUNMATRIX_DENSE => {
                let (rows, cols) = (
                    sys::SUNDenseMatrix_Rows(jac),
                    sys::SUNDenseMatrix_Columns(jac),
                );
                let (len, data) = (
                    sys::SUNDenseMatrix_LData(jac),
                    sys::SUNDenseMatrix_Data(jac),
                );
                let len_ok = n.checked_mul(n) == Some(size(len));
                if size(rows) != n || size(cols) != n || !len_ok || data.is_null() {
                    return bad(format!(
                        "a {rows} × {cols} dense matrix, the system has {n}"
                    ));
                }
                Ok(JacobianMatrix::dense(
                    std::slice::from_raw_parts_mut(data, n * n),
                    n,
                ))
            }
            sys::SUNMatrix_ID_SUNMATRIX_BAND => {
                let cols = size(sys::SUNBandMatrix_Columns(jac));
                let mu = size(sys::SUNBandMatrix_UpperBandwidth(jac));
                let ml = size(sys::SUNBandMatrix_LowerBandwidth(jac));
                let smu = size(sys::SUNBandMatrix_StoredUpperBandwidth(jac));
                let ldim = size(sys::SUNBandMatrix_LDim(jac));
                let data = sys::SUNBandMatrix_Data(jac);
                let layout_ok =
                    smu >= mu && smu.checked_add(ml).and_then(|s| s.checked_add(1)) == Some(ldim);
                if cols != n || !layout_ok || data.is_null() || n.checked_mul(ldim).is_none() {
                    return bad(format!(
                        "a band matrix with {cols} columns, bandwidths {mu}/{ml}, stored upper \
                         {smu}, leading dimension {ldim}; the system has {n}"
                    ));
                }
                let slice = std::slice::from_raw_parts_mut(data, n * ldim);
                Ok(JacobianMatrix::band(slice, n, mu, ml, smu, ldim))
            }
            other => bad(format!("a matrix of type {other}, neither dense nor band")),
        }
    }
}

/// Which right-hand side of the system a callback evaluates.
type RhsBody = fn(&mut dyn OdeSystem, f64, &[f64], &mut [f64]) -> Result<(), ModelError>;

/// The body of every right-hand-side trampoline: `body(system, t, y, ydot)` under the
/// callback name `callback`.
///
/// # Safety
/// As for [`rhs`]: `user_data` is the registered pointer, `y` and `ydot` are NULL or two
/// distinct live serial vectors nobody else touches while the callback runs.
unsafe fn rhs_of(
    callback: &'static str,
    body: RhsBody,
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: guaranteed by the caller, see above.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard(callback, t, |system, n, _| {
                let (y, ydot) = (vector(y, n, "y")?, vector_mut(ydot, n, "ydot")?);
                body(system.ode(n)?, t, y, ydot)
            })
        })
    }
}

/// `CVRhsFn` / `ARKRhsFn`: `ydot = f(t, y)`.
pub(super) unsafe extern "C" fn rhs(
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: SUNDIALS passes back the user_data we registered (a live CallbackData, no Rust
    // reference to it held during the C call) and two distinct serial vectors that nobody
    // else touches while the callback runs.
    unsafe {
        rhs_of(
            "right-hand side",
            |s, t, y, yd| s.rhs(t, y, yd),
            t,
            y,
            ydot,
            user_data,
        )
    }
}

/// `ARKRhsFn` for ARKStep's explicit part: `ydot = f_E(t, y)`.
pub(super) unsafe extern "C" fn rhs_explicit(
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as for `rhs`.
    unsafe {
        let body: RhsBody = |s, t, y, yd| {
            let split = s
                .split()
                .ok_or_else(|| gone("its explicit/implicit split"))?;
            split.rhs_explicit(t, y, yd)
        };
        rhs_of("explicit right-hand side", body, t, y, ydot, user_data)
    }
}

/// `ARKRhsFn` for ARKStep's implicit part: `ydot = f_I(t, y)`.
pub(super) unsafe extern "C" fn rhs_implicit(
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as for `rhs`.
    unsafe {
        let body: RhsBody = |s, t, y, yd| {
            let split = s
                .split()
                .ok_or_else(|| gone("its explicit/implicit split"))?;
            split.rhs_implicit(t, y, yd)
        };
        rhs_of("implicit right-hand side", body, t, y, ydot, user_data)
    }
}

/// `CVRootFn` / `ARKRootFn`: `gout = g(t, y)`.
pub(super) unsafe extern "C" fn roots(
    t: sys::realtype,
    y: sys::N_Vector,
    gout: *mut sys::realtype,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is our CallbackData, as for `rhs`; `gout` is NULL or has room for
    // the `nroots` functions registered with CVodeRootInit / ERKStepRootInit: `nroots` is
    // the count stored when the session was made, which registered it, not the system's
    // answer now (checked against it, an error if it changed).
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("root functions", t, |system, n, nroots| {
                let y = vector(y, n, "y")?;
                if gout.is_null() {
                    return Err(ModelError::fatal("SUNDIALS passed no array for the roots"));
                }
                let roots = system
                    .ode(n)?
                    .roots()
                    .ok_or_else(|| gone("root functions"))?;
                same_size("number of root functions", roots.root_count(), nroots)?;
                let g = std::slice::from_raw_parts_mut(gout, nroots);
                roots.root_values(t, y, g)
            })
        })
    }
}

/// Which Jacobian of the system a callback evaluates.
type JacobianBody =
    fn(&mut dyn OdeSystem, f64, &[f64], &[f64], &mut JacobianMatrix<'_>) -> Result<(), ModelError>;

/// The body of both Jacobian trampolines: the matrix zeroed, then `body(system, t, y, fy,
/// jac)` under the callback name `callback`.
///
/// # Safety
/// As for [`jacobian`]: `user_data` is the registered pointer, `y`, `fy` NULL or live serial
/// vectors, `jac` NULL or the matrix attached to the linear solver, none aliased meanwhile.
unsafe fn jacobian_of(
    callback: &'static str,
    body: JacobianBody,
    t: sys::realtype,
    y: sys::N_Vector,
    fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: guaranteed by the caller, see above.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard(callback, t, |system, n, _| {
                let (y, fy) = (vector(y, n, "y")?, vector(fy, n, "f(t, y)")?);
                let mut view = matrix_view(jac, n)?;
                view.fill_zero();
                body(system.ode(n)?, t, y, fy, &mut view)
            })
        })
    }
}

/// `CVLsJacFn` / `ARKLsJacFn`: the Jacobian of `f` into the dense or band matrix.
#[allow(clippy::too_many_arguments)]
pub(super) unsafe extern "C" fn jacobian(
    t: sys::realtype,
    y: sys::N_Vector,
    fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: user_data is our CallbackData, as for `rhs`; `jac` is the matrix we attached
    // to the integrator's linear solver, not aliased while the callback runs.
    unsafe {
        let body: JacobianBody = |s, t, y, fy, j| {
            let jac = s
                .analytic_jacobian()
                .ok_or_else(|| gone("its analytic Jacobian"))?;
            jac.jacobian(t, y, fy, j)
        };
        jacobian_of("Jacobian", body, t, y, fy, jac, user_data)
    }
}

/// `ARKLsJacFn` for IMEX: the Jacobian of the implicit part `f_I` (`fy` is `f_I(t, y)`).
#[allow(clippy::too_many_arguments)]
pub(super) unsafe extern "C" fn jacobian_implicit(
    t: sys::realtype,
    y: sys::N_Vector,
    fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: as for `jacobian`.
    unsafe {
        let body: JacobianBody = |s, t, y, fy, j| {
            let split = s
                .split()
                .ok_or_else(|| gone("its explicit/implicit split"))?;
            let jac = split
                .implicit_jacobian()
                .ok_or_else(|| gone("the analytic Jacobian of its implicit part"))?;
            jac.jacobian_implicit(t, y, fy, j)
        };
        jacobian_of("implicit Jacobian", body, t, y, fy, jac, user_data)
    }
}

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

/// `KINSysFn`: `f = F(u)`. A residual with a NaN or infinite component is a recoverable
/// failure (KINSOL then shortens the step), named in the error if KINSOL gives up.
pub(super) unsafe extern "C" fn nonlinear_residual(
    u: sys::N_Vector,
    f: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is our CallbackData, as for `rhs`; u and f are distinct serial
    // vectors that nobody else touches while the callback runs.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("residual", f64::NAN, |system, n, _| {
                let (u, f) = (vector(u, n, "u")?, vector_mut(f, n, "F(u)")?);
                system.nonlinear()?.residual(u, f)?;
                match f.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    Some((i, v)) => Err(ModelError::recoverable(format!(
                        "F(u) is not finite: component {i} is {v}"
                    ))),
                    None => Ok(()),
                }
            })
        })
    }
}

/// `KINLsJacFn`: `∂F/∂u` into KINSOL's dense or band matrix, zeroed first.
pub(super) unsafe extern "C" fn nonlinear_jacobian(
    u: sys::N_Vector,
    fu: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
) -> c_int {
    // SAFETY: as for `jacobian`; `jac` is the matrix attached to KINSOL's linear solver.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("Jacobian", f64::NAN, |system, n, _| {
                let (u, fu) = (vector(u, n, "u")?, vector(fu, n, "F(u)")?);
                let mut view = matrix_view(jac, n)?;
                view.fill_zero();
                let jac = system
                    .nonlinear()?
                    .analytic_jacobian()
                    .ok_or_else(|| gone("its analytic Jacobian"))?;
                jac.jacobian(u, fu, &mut view)
            })
        })
    }
}

/// `CVErrHandlerFn` / `ARKErrHandlerFn` / `IDAErrHandlerFn` / `KINErrHandlerFn`: keeps SUNDIALS's last error message and its first
/// warnings.
pub(super) unsafe extern "C" fn error_handler(
    error_code: c_int,
    module: *const c_char,
    function: *const c_char,
    msg: *mut c_char,
    user_data: *mut c_void,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: SUNDIALS passes NUL-terminated strings or NULL.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: `user_data` is the eh_data pointer we registered, a live CallbackData with no
    // Rust reference held during the C call.
    unsafe {
        with_data(user_data, (), |data| {
            // A panic here (there is none to expect) loses the message, nothing more.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                let line = format!("{} {}: {}", text(module), text(function), text(msg));
                if error_code < 0 {
                    data.message = Some(line);
                } else if data.warnings.len() < MAX_WARNINGS {
                    data.warnings.push(line);
                }
            }));
        })
    }
}

/// `gettype` of the matrix-embedded solver.
pub(super) unsafe extern "C" fn embedded_type(
    _ls: sys::SUNLinearSolver,
) -> sys::SUNLinearSolver_Type {
    sys::SUNLinearSolver_Type_SUNLINEARSOLVER_MATRIX_EMBEDDED
}

/// `getid` of the matrix-embedded solver.
pub(super) unsafe extern "C" fn embedded_id(_ls: sys::SUNLinearSolver) -> sys::SUNLinearSolver_ID {
    sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM
}

/// `setscalingvectors` of the matrix-embedded solver: a direct solve needs no scaling. Having
/// it spares CVODE the weight-norm it otherwise computes at every solve to rescale an
/// iterative solver's tolerance.
pub(super) unsafe extern "C" fn embedded_scaling(
    _ls: sys::SUNLinearSolver,
    _s1: sys::N_Vector,
    _s2: sys::N_Vector,
) -> c_int {
    sys::SUNLS_SUCCESS as c_int
}

/// `solve` of the matrix-embedded solver: `x = (I − γJ)⁻¹ b` by the model's
/// [`NewtonSolver::newton_solve`](crate::solver::NewtonSolver::newton_solve), after
/// [`NewtonSolver::newton_setup`](crate::solver::NewtonSolver::newton_setup) at the integrator's
/// predicted state whenever (t, γ) changed since the last setup. t, the predicted state, γ
/// and the user data come from the integrator's `*GetNonlinearSystemData`.
pub(super) unsafe extern "C" fn embedded_solve(
    ls: sys::SUNLinearSolver,
    _a: sys::SUNMatrix,
    x: sys::N_Vector,
    b: sys::N_Vector,
    _tol: sys::realtype,
) -> c_int {
    use super::owners::{EmbeddedState, NewtonPackage};
    let unrecoverable = sys::SUNLS_PACKAGE_FAIL_UNREC;
    // SAFETY: `ls` is the solver made by `LinearSolver::embedded`, whose content is its live
    // EmbeddedState; nothing else references that state while SUNDIALS runs the solve.
    let Some(state) = (unsafe {
        ls.as_ref()
            .and_then(|l| l.content.cast::<EmbeddedState>().as_mut())
    }) else {
        return sys::SUNLS_MEM_NULL;
    };
    let (mut t, mut gamma) = (0.0, 0.0);
    let mut ypred: sys::N_Vector = std::ptr::null_mut();
    let mut user_data: *mut c_void = std::ptr::null_mut();
    let (mut v1, mut v2, mut v3): (sys::N_Vector, sys::N_Vector, sys::N_Vector) = (
        std::ptr::null_mut(),
        std::ptr::null_mut(),
        std::ptr::null_mut(),
    );
    // SAFETY: `state.mem` is the live integrator memory of `state.package` the solver was
    // attached to; each getter writes the pointers and scalars given.
    let flag = unsafe {
        match state.package {
            NewtonPackage::Cvode => {
                let mut rl1 = 0.0;
                sys::CVodeGetNonlinearSystemData(
                    state.mem,
                    &mut t,
                    &mut ypred,
                    &mut v1,
                    &mut v2,
                    &mut gamma,
                    &mut rl1,
                    &mut v3,
                    &mut user_data,
                )
            }
            NewtonPackage::ArkStep => super::raw::ARKStepGetNonlinearSystemData(
                state.mem,
                &mut t,
                &mut ypred,
                &mut v1,
                &mut v2,
                &mut gamma,
                &mut v3,
                &mut user_data,
            ),
        }
    };
    if flag != 0 {
        return unrecoverable;
    }
    // SAFETY: user_data is our CallbackData (registered with the integrator); ypred, b and x
    // are live serial vectors of the system's length, x distinct from b and ypred (checked
    // for b below), none written by anyone else during the callback.
    unsafe {
        with_data(user_data, unrecoverable, |data| {
            let code = data.guard("Newton solve", t, |system, n, _| {
                let system = system
                    .ode(n)?
                    .newton_solver()
                    .ok_or_else(|| gone("its own Newton solver"))?;
                if state.last != Some((t, gamma)) {
                    state.last = None;
                    system.newton_setup(t, vector(ypred, n, "the predicted state")?, gamma)?;
                    state.last = Some((t, gamma));
                    state.setups += 1;
                }
                let xs = vector_mut(x, n, "x")?;
                if sys::N_VGetArrayPointer(b) != xs.as_mut_ptr() {
                    xs.copy_from_slice(vector(b, n, "b")?);
                }
                system.newton_solve(xs)
            });
            match code {
                0 => sys::SUNLS_SUCCESS as c_int,
                1 => sys::SUNLS_PACKAGE_FAIL_REC as c_int,
                _ => unrecoverable,
            }
        })
    }
}
