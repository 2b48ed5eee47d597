//! The return-code chokepoint: every SUNDIALS return code passes [`check`].

use super::owners::UserData;
use super::raw;
use crate::solver::SolverError;
use std::ffi::{c_int, c_long, c_void, CStr};
use sundials_sys as sys;

extern "C" {
    /// The C library's `free`, for the strings that `*GetReturnFlagName` allocate with `malloc`.
    fn free(p: *mut c_void);
}

/// Which integrator a return code came from (they name their flags differently).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Package {
    Cvode,
    Arkode,
    Ida,
    Kinsol,
}

fn flag_name(package: Package, flag: c_int) -> String {
    // SAFETY: the four functions take any integer and return either NULL or a NUL-terminated
    // string allocated with malloc, which we copy and then free exactly once.
    unsafe {
        let p = match package {
            Package::Cvode => sys::CVodeGetReturnFlagName(c_long::from(flag)),
            Package::Arkode => raw::ERKStepGetReturnFlagName(c_long::from(flag)),
            Package::Ida => sys::IDAGetReturnFlagName(c_long::from(flag)),
            Package::Kinsol => sys::KINGetReturnFlagName(c_long::from(flag)),
        };
        if p.is_null() {
            return format!("flag {flag}");
        }
        let name = CStr::from_ptr(p).to_string_lossy().into_owned();
        free(p.cast());
        name
    }
}

/// Turns a SUNDIALS return code into a `Result`: negative flags become errors carrying the
/// function, the flag's name, the time reached and SUNDIALS's own message (or the model's
/// error or panic, when a callback caused it). A success clears what the callbacks kept from
/// failures SUNDIALS recovered from, so that they are not blamed later.
pub(super) fn check(
    flag: c_int,
    function: &'static str,
    package: Package,
    t: f64,
    data: &mut UserData<'_>,
) -> Result<c_int, SolverError> {
    let data = data.get();
    if flag >= 0 {
        if data.failure.as_ref().is_some_and(|f| f.recoverable) {
            data.failure = None;
        }
        data.message = None;
        return Ok(flag);
    }
    let flag_name = flag_name(package, flag);
    if let Some(f) = data.failure.take() {
        data.message = None;
        return Err(SolverError::Callback {
            callback: f.callback,
            function,
            flag,
            flag_name,
            t: f.t,
            cause: f.cause,
            panicked: f.panicked,
        });
    }
    Err(SolverError::Sundials {
        function,
        flag,
        flag_name,
        t,
        message: data.message.take(),
    })
}

/// `call!(data, package, t, Function(args…))`: calls a SUNDIALS function that returns a flag
/// and passes the flag through [`check`] under the function's name.
macro_rules! call {
    ($data:expr, $pkg:expr, $t:expr, $f:ident ( $($arg:expr),* $(,)? )) => {{
        // SAFETY (for every use): the integrator memory and the objects passed are live,
        // owned by the calling session and belong to the same context; output pointers point
        // to live locals or fields of the expected type.
        let flag = unsafe { $f($($arg),*) };
        $crate::sundials::check::check(flag, stringify!($f), $pkg, $t, $data)
    }};
}
pub(super) use call;

/// `attach_direct_solver!(session, y, structure, package, t, SetLinearSolver)`: makes the
/// session's matrix and direct linear solver for `structure` (sized by its vector field `y`)
/// in its `matrix` and `linear_solver` slots, and attaches them to its `mem` with the
/// package's `SetLinearSolver`, through [`check`].
macro_rules! attach_direct_solver {
    ($s:expr, $y:ident, $structure:expr, $pkg:expr, $t:expr, $set:ident) => {{
        let (matrix, ls) = $crate::sundials::owners::direct_solver(
            &$s.ctx,
            &$s.$y,
            $structure,
            &mut $s.matrix,
            &mut $s.linear_solver,
        )?;
        let (m, d) = ($s.mem.as_ptr(), &mut $s.data);
        $crate::sundials::check::call!(d, $pkg, $t, $set(m, ls.as_ptr(), matrix.as_ptr()))
    }};
}
pub(super) use attach_direct_solver;

/// A count or size as the C integer type a SUNDIALS setter takes, refused (not wrapped) when
/// it does not fit: a negative `max_steps`, for example, would mean "no limit" to CVODE.
pub(super) fn c_value<T, V>(name: &str, value: V) -> Result<T, SolverError>
where
    T: TryFrom<V>,
    V: Copy + std::fmt::Display,
{
    T::try_from(value).map_err(|_| {
        SolverError::Input(format!(
            "{name} = {value} does not fit SUNDIALS's C type {}",
            std::any::type_name::<T>()
        ))
    })
}

/// The signature of SUNDIALS's `long` counters (`CVodeGetNumSteps`, `ERKStepGetNumSteps`, …).
pub(super) type CounterFn = unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int;

/// Reads one counter of the integrator memory `mem`, through [`check`].
pub(super) fn counter(
    mem: *mut c_void,
    get: CounterFn,
    name: &'static str,
    package: Package,
    t: f64,
    data: &mut UserData<'_>,
) -> Result<u64, SolverError> {
    let mut v: c_long = 0;
    // SAFETY: `mem` is the caller's live integrator memory of `package`, which `get` belongs
    // to; the getter writes one long.
    let flag = unsafe { get(mem, &mut v) };
    check(flag, name, package, t, data)?;
    Ok(u64::try_from(v).unwrap_or(0))
}

/// The signature of SUNDIALS's `*GetRootInfo` functions.
pub(super) type RootInfoFn = unsafe extern "C" fn(*mut c_void, *mut c_int) -> c_int;

/// Which of the `nroots` root functions of the integrator memory `mem` fired (+1 rising, −1
/// falling, 0 not), read through [`check`].
pub(super) fn root_info_of(
    mem: *mut c_void,
    get: RootInfoFn,
    name: &'static str,
    nroots: usize,
    package: Package,
    t: f64,
    data: &mut UserData<'_>,
) -> Result<Vec<c_int>, SolverError> {
    let mut fired = vec![0 as c_int; nroots];
    // SAFETY: `mem` is the caller's live integrator memory of `package`, which `get` belongs
    // to, with `nroots` root functions registered: `fired` has one slot for each.
    let flag = unsafe { get(mem, fired.as_mut_ptr()) };
    check(flag, name, package, t, data)?;
    Ok(fired)
}

/// `root_info!(session, package, t, GetRootInfo)`: [`root_info_of`] of a session (fields `mem`,
/// `nroots`, `data`) under the getter's own name.
macro_rules! root_info {
    ($s:expr, $pkg:expr, $t:expr, $f:ident) => {{
        let (m, n) = ($s.mem.as_ptr(), $s.nroots);
        $crate::sundials::check::root_info_of(m, $f, stringify!($f), n, $pkg, $t, &mut $s.data)
    }};
}
pub(super) use root_info;
