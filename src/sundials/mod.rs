//! The FFI boundary: every `unsafe` block of the crate lives in this module.
//!
//! * One RAII owner per SUNDIALS object ([`Context`], [`Vector`], [`Matrix`],
//!   [`LinearSolver`], [`CvodeMemory`], [`ErkMemory`]), each freeing its object on drop.
//!   [`CvodeSession`] and [`ErkSession`] own several; their fields are declared in the order
//!   SUNDIALS frees them (integrator memory, linear solver, matrix, vectors, context last), and
//!   Rust drops fields in declaration order.
//! * Every SUNDIALS return code passes [`check`], which builds a [`SolverError`] with the
//!   function, the flag's name, the time reached and SUNDIALS's own message.
//! * Every `extern "C"` callback runs the model inside `catch_unwind`; a panic or a model error
//!   is stored in [`CallbackData`], the callback returns SUNDIALS's failure code and the error
//!   comes back as an `Err` once the C call has returned. Nothing unwinds into C.
#![allow(unsafe_code)]

pub mod raw;

use crate::solver::{
    ErkTable, JacobianMatrix, JacobianMode, JacobianStructure, Method, ModelError, OdeSystem,
    RootEvent, Solution, SolverError, SolverOptions, SolverStats, Tolerance,
};
use std::ffi::{c_char, c_int, c_long, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::{self, NonNull};
use std::sync::atomic::{AtomicIsize, Ordering};
use sundials_sys as sys;

/// The SUNDIALS version the crate was bound against (read from Debian's headers).
pub const SUNDIALS_VERSION: &str = env!("SPACE_ELEVATOR_SUNDIALS_VERSION");

static LIVE_OBJECTS: AtomicIsize = AtomicIsize::new(0);

/// Number of SUNDIALS objects created by this crate and not yet freed (for leak tests).
pub fn live_objects() -> isize {
    LIVE_OBJECTS.load(Ordering::SeqCst)
}

fn created() {
    LIVE_OBJECTS.fetch_add(1, Ordering::SeqCst);
}

fn freed() {
    LIVE_OBJECTS.fetch_sub(1, Ordering::SeqCst);
}

extern "C" {
    /// The C library's `free`, for the strings that `*GetReturnFlagName` allocate with `malloc`.
    fn free(p: *mut c_void);
}

/// Which integrator a return code came from (they name their flags differently).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Package {
    Cvode,
    Arkode,
}

fn flag_name(package: Package, flag: c_int) -> String {
    // SAFETY: both functions take any integer and return either NULL or a NUL-terminated
    // string allocated with malloc, which we copy and then free exactly once.
    unsafe {
        let p = match package {
            Package::Cvode => sys::CVodeGetReturnFlagName(flag as c_long),
            Package::Arkode => raw::ERKStepGetReturnFlagName(flag as c_long),
        };
        if p.is_null() {
            return format!("flag {flag}");
        }
        let name = CStr::from_ptr(p).to_string_lossy().into_owned();
        free(p.cast());
        name
    }
}

// ---------------------------------------------------------------------------------------
// Callback data, shared with C through `user_data`.
// ---------------------------------------------------------------------------------------

/// A failure caught inside a callback.
#[derive(Debug)]
struct CallbackFailure {
    callback: &'static str,
    t: f64,
    cause: String,
    panicked: bool,
    recoverable: bool,
}

/// What the callbacks reach through SUNDIALS's `user_data` pointer.
struct CallbackData<'a> {
    system: &'a mut dyn OdeSystem,
    n: usize,
    nroots: usize,
    failure: Option<CallbackFailure>,
    /// SUNDIALS's last error message (from its error handler).
    message: Option<String>,
    warnings: Vec<String>,
}

const MAX_WARNINGS: usize = 20;

impl CallbackData<'_> {
    /// Runs a model callback, turning a model error or a panic into a return code:
    /// 0 success, 1 recoverable, −1 fatal.
    fn guard(
        &mut self,
        callback: &'static str,
        t: f64,
        f: impl FnOnce(&mut dyn OdeSystem) -> Result<(), ModelError>,
    ) -> c_int {
        let system = &mut *self.system;
        match catch_unwind(AssertUnwindSafe(|| f(system))) {
            Ok(Ok(())) => 0,
            Ok(Err(e)) => {
                let code = if e.recoverable { 1 } else { -1 };
                self.failure = Some(CallbackFailure {
                    callback,
                    t,
                    cause: e.message,
                    panicked: false,
                    recoverable: e.recoverable,
                });
                code
            }
            Err(payload) => {
                let cause = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "panic with a non-string payload".into());
                self.failure = Some(CallbackFailure {
                    callback,
                    t,
                    cause,
                    panicked: true,
                    recoverable: false,
                });
                -1
            }
        }
    }
}

/// Owner of the boxed [`CallbackData`] handed to C as a raw pointer. All access after
/// creation goes through that pointer, so no Rust reference aliases what C is using.
struct UserData<'a>(NonNull<CallbackData<'a>>);

impl<'a> UserData<'a> {
    fn new(data: CallbackData<'a>) -> Self {
        Self(NonNull::from(Box::leak(Box::new(data))))
    }

    fn as_ptr(&self) -> *mut c_void {
        self.0.as_ptr().cast()
    }

    /// Mutable access between C calls.
    fn get(&mut self) -> &mut CallbackData<'a> {
        // SAFETY: the pointer came from Box::leak and is freed only in Drop; `&mut self`
        // guarantees no other Rust reference exists, and this is never called while a
        // SUNDIALS call (which could run a callback) is in progress.
        unsafe { self.0.as_mut() }
    }
}

impl Drop for UserData<'_> {
    fn drop(&mut self) {
        // SAFETY: the pointer came from Box::leak in `new` and is reclaimed exactly once;
        // the integrator memory that referenced it is freed before (field order).
        unsafe { drop(Box::from_raw(self.0.as_ptr())) }
    }
}

/// # Safety
/// `user_data` must be the pointer of a live [`UserData`], with no Rust reference to it
/// held across the SUNDIALS call that invokes the callback.
unsafe fn callback_data<'a>(user_data: *mut c_void) -> &'a mut CallbackData<'a> {
    &mut *user_data.cast::<CallbackData<'a>>()
}

/// # Safety
/// `v` must be a live serial N_Vector of length at least `n`.
unsafe fn vector_slice<'a>(v: sys::N_Vector, n: usize) -> &'a [f64] {
    std::slice::from_raw_parts(sys::N_VGetArrayPointer(v), n)
}

/// # Safety
/// As [`vector_slice`], and no other reference to the vector's data may exist.
unsafe fn vector_slice_mut<'a>(v: sys::N_Vector, n: usize) -> &'a mut [f64] {
    std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(v), n)
}

unsafe extern "C" fn rhs_callback(
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: SUNDIALS passes back the user_data we registered (a live CallbackData) and two
    // distinct serial vectors of the system's length; `ydot` is not aliased by `y`.
    let data = callback_data(user_data);
    let (y, ydot) = (vector_slice(y, data.n), vector_slice_mut(ydot, data.n));
    data.guard("right-hand side", t, |s| s.rhs(t, y, ydot))
}

unsafe extern "C" fn root_callback(
    t: sys::realtype,
    y: sys::N_Vector,
    gout: *mut sys::realtype,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is our CallbackData; `gout` has room for the nroots functions
    // registered with CVodeRootInit / ERKStepRootInit.
    let data = callback_data(user_data);
    let y = vector_slice(y, data.n);
    let g = std::slice::from_raw_parts_mut(gout, data.nroots);
    data.guard("root functions", t, |s| s.roots(t, y, g))
}

unsafe extern "C" fn jacobian_callback(
    t: sys::realtype,
    y: sys::N_Vector,
    fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: user_data is our CallbackData; `jac` is the dense or band matrix we attached
    // to CVODE's linear solver, whose data array has the length its own accessors report and
    // is not aliased while the callback runs.
    let data = callback_data(user_data);
    let n = data.n;
    let (y, fy) = (vector_slice(y, n), vector_slice(fy, n));
    let mut view = match sys::SUNMatGetID(jac) {
        sys::SUNMatrix_ID_SUNMATRIX_DENSE => {
            let len = sys::SUNDenseMatrix_LData(jac) as usize;
            let slice = std::slice::from_raw_parts_mut(sys::SUNDenseMatrix_Data(jac), len);
            JacobianMatrix::dense(slice, n)
        }
        sys::SUNMatrix_ID_SUNMATRIX_BAND => {
            let len = (sys::SUNBandMatrix_Columns(jac) * sys::SUNBandMatrix_LDim(jac)) as usize;
            let slice = std::slice::from_raw_parts_mut(sys::SUNBandMatrix_Data(jac), len);
            JacobianMatrix::band(
                slice,
                n,
                sys::SUNBandMatrix_UpperBandwidth(jac) as usize,
                sys::SUNBandMatrix_LowerBandwidth(jac) as usize,
                sys::SUNBandMatrix_StoredUpperBandwidth(jac) as usize,
                sys::SUNBandMatrix_LDim(jac) as usize,
            )
        }
        _ => return -1,
    };
    view.fill_zero();
    data.guard("Jacobian", t, |s| s.jacobian(t, y, fy, &mut view))
}

unsafe extern "C" fn error_handler(
    error_code: c_int,
    module: *const c_char,
    function: *const c_char,
    msg: *mut c_char,
    user_data: *mut c_void,
) {
    // SAFETY: SUNDIALS passes NUL-terminated strings (or NULL) and the eh_data pointer we
    // registered, a live CallbackData. Nothing here can panic across the boundary except
    // allocation failure, which aborts rather than unwinds.
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    let data = callback_data(user_data);
    let line = format!("{} {}: {}", text(module), text(function), text(msg));
    if error_code < 0 {
        data.message = Some(line);
    } else if data.warnings.len() < MAX_WARNINGS {
        data.warnings.push(line);
    }
}

// ---------------------------------------------------------------------------------------
// RAII owners.
// ---------------------------------------------------------------------------------------

/// `SUNContext`.
struct Context(sys::SUNContext);

impl Context {
    fn new() -> Result<Self, SolverError> {
        let mut ctx: sys::SUNContext = ptr::null_mut();
        // SAFETY: SUNContext_Create writes a new context into `ctx`; with SUNDIALS 6 and no
        // MPI the communicator argument is NULL.
        let flag = unsafe { sys::SUNContext_Create(ptr::null_mut(), &mut ctx) };
        if flag != 0 || ctx.is_null() {
            return Err(SolverError::Allocation("a SUNContext"));
        }
        created();
        Ok(Self(ctx))
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the context was created by SUNContext_Create and every object made with it
        // has been freed before (field order of the owning session).
        unsafe { sys::SUNContext_Free(&mut self.0) };
        freed();
    }
}

/// A serial `N_Vector`.
struct Vector(sys::N_Vector);

impl Vector {
    fn from_slice(ctx: &Context, values: &[f64]) -> Result<Self, SolverError> {
        // SAFETY: N_VNew_Serial allocates a vector of the given length (or returns NULL);
        // we then copy exactly `values.len()` elements into its data array.
        unsafe {
            let v = sys::N_VNew_Serial(values.len() as sys::sunindextype, ctx.0);
            if v.is_null() {
                return Err(SolverError::Allocation("an N_Vector"));
            }
            created();
            vector_slice_mut(v, values.len()).copy_from_slice(values);
            Ok(Self(v))
        }
    }

    fn as_slice(&self, n: usize) -> &[f64] {
        // SAFETY: the vector has length n (made by from_slice) and `&self` keeps it alive.
        unsafe { vector_slice(self.0, n) }
    }
}

impl Drop for Vector {
    fn drop(&mut self) {
        // SAFETY: the vector was made by N_VNew_Serial and is destroyed exactly once.
        unsafe { sys::N_VDestroy(self.0) };
        freed();
    }
}

/// A dense or band `SUNMatrix`.
struct Matrix(sys::SUNMatrix);

impl Matrix {
    fn new(ctx: &Context, n: usize, structure: JacobianStructure) -> Result<Self, SolverError> {
        let n = n as sys::sunindextype;
        // SAFETY: the constructors allocate a matrix (or return NULL). SUNBandMatrix in
        // SUNDIALS 6 stores mu + ml upper diagonals itself, room for the LU fill-in.
        let m = unsafe {
            match structure {
                JacobianStructure::Dense => sys::SUNDenseMatrix(n, n, ctx.0),
                JacobianStructure::Band { upper, lower } => sys::SUNBandMatrix(
                    n,
                    upper as sys::sunindextype,
                    lower as sys::sunindextype,
                    ctx.0,
                ),
            }
        };
        if m.is_null() {
            return Err(SolverError::Allocation("a SUNMatrix"));
        }
        created();
        Ok(Self(m))
    }
}

impl Drop for Matrix {
    fn drop(&mut self) {
        // SAFETY: made by SUNDenseMatrix/SUNBandMatrix; the linear solver that used it has
        // been freed before (field order).
        unsafe { sys::SUNMatDestroy(self.0) };
        freed();
    }
}

/// A dense or band direct `SUNLinearSolver`.
struct LinearSolver(sys::SUNLinearSolver);

impl LinearSolver {
    fn new(
        ctx: &Context,
        y: &Vector,
        a: &Matrix,
        structure: JacobianStructure,
    ) -> Result<Self, SolverError> {
        // SAFETY: y and a are live objects of the same context and compatible sizes.
        let ls = unsafe {
            match structure {
                JacobianStructure::Dense => sys::SUNLinSol_Dense(y.0, a.0, ctx.0),
                JacobianStructure::Band { .. } => sys::SUNLinSol_Band(y.0, a.0, ctx.0),
            }
        };
        if ls.is_null() {
            return Err(SolverError::Allocation("a SUNLinearSolver"));
        }
        created();
        Ok(Self(ls))
    }
}

impl Drop for LinearSolver {
    fn drop(&mut self) {
        // SAFETY: made by SUNLinSol_Dense/Band; CVODE's memory, which used it, is freed first.
        unsafe { sys::SUNLinSolFree(self.0) };
        freed();
    }
}

/// CVODE's integrator memory.
struct CvodeMemory(*mut c_void);

impl Drop for CvodeMemory {
    fn drop(&mut self) {
        // SAFETY: made by CVodeCreate; CVodeFree frees it and sets the pointer to NULL.
        unsafe { sys::CVodeFree(&mut self.0) };
        freed();
    }
}

/// ARKODE ERKStep's integrator memory.
struct ErkMemory(*mut c_void);

impl Drop for ErkMemory {
    fn drop(&mut self) {
        // SAFETY: made by ERKStepCreate; ERKStepFree frees it and sets the pointer to NULL.
        unsafe { raw::ERKStepFree(&mut self.0) };
        freed();
    }
}

// ---------------------------------------------------------------------------------------
// The return-code chokepoint.
// ---------------------------------------------------------------------------------------

/// Turns a SUNDIALS return code into a `Result`: negative flags become errors carrying the
/// function, the flag's name, the time reached and SUNDIALS's own message (or the model's
/// error or panic, when a callback caused it).
fn check(
    flag: c_int,
    function: &'static str,
    package: Package,
    t: f64,
    data: &mut UserData<'_>,
) -> Result<c_int, SolverError> {
    let data = data.get();
    if flag >= 0 {
        // A recoverable model error that SUNDIALS recovered from is no error.
        if data.failure.as_ref().is_some_and(|f| f.recoverable) {
            data.failure = None;
        }
        return Ok(flag);
    }
    let flag_name = flag_name(package, flag);
    if let Some(f) = data.failure.take() {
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

// ---------------------------------------------------------------------------------------
// Sessions: one integrator with everything it owns.
// ---------------------------------------------------------------------------------------

/// Operations the output loop needs from either integrator.
trait Stepper<'a> {
    const PACKAGE: Package;
    const NAME: &'static str;
    const ROOT_RETURN: c_int;
    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int;
    fn root_info(&mut self, fired: &mut [c_int]) -> c_int;
    fn state(&self) -> &[f64];
    fn data(&mut self) -> &mut UserData<'a>;
    fn stats(&mut self) -> Result<SolverStats, SolverError>;
}

/// CVODE with its linear solver. Fields in SUNDIALS's teardown order (Rust drops fields in
/// declaration order): integrator memory, linear solver, matrix, vectors, user data, context.
struct CvodeSession<'a> {
    mem: CvodeMemory,
    _linear_solver: Option<LinearSolver>,
    _matrix: Option<Matrix>,
    y: Vector,
    _atol: Option<Vector>,
    data: UserData<'a>,
    _ctx: Context,
    n: usize,
    nroots: usize,
}

/// ERKStep. Fields in teardown order, as for [`CvodeSession`].
struct ErkSession<'a> {
    mem: ErkMemory,
    y: Vector,
    _atol: Option<Vector>,
    data: UserData<'a>,
    _ctx: Context,
    n: usize,
    nroots: usize,
}

macro_rules! call {
    ($data:expr, $pkg:expr, $t:expr, $f:ident ( $($arg:expr),* $(,)? )) => {{
        // SAFETY (for every use): the integrator memory and the objects passed are live and
        // belong to the same context; the arguments are in the ranges SUNDIALS documents
        // (checked by SolverOptions::validate).
        let flag = unsafe { $f($($arg),*) };
        check(flag, stringify!($f), $pkg, $t, $data)
    }};
}

impl<'a> CvodeSession<'a> {
    fn new(
        model: &'a mut dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        options: &SolverOptions,
    ) -> Result<Self, SolverError> {
        use sys::*;
        let pkg = Package::Cvode;
        let n = model.dim();
        let nroots = model.num_roots();
        let structure = model.jacobian_structure();
        let analytic = model.has_jacobian() && options.jacobian == JacobianMode::Analytic;
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let atol = match &options.atol {
            Tolerance::PerComponent(v) => Some(Vector::from_slice(&ctx, v)?),
            Tolerance::Scalar(_) => None,
        };
        let lmm = if options.method == Method::Adams {
            CV_ADAMS
        } else {
            CV_BDF
        };
        // SAFETY: CVodeCreate allocates integrator memory for the context (or NULL).
        let mem = unsafe { CVodeCreate(lmm, ctx.0) };
        if mem.is_null() {
            return Err(SolverError::Allocation("CVODE memory"));
        }
        created();
        let mem = CvodeMemory(mem);
        let mut data = UserData::new(CallbackData {
            system: model,
            n,
            nroots,
            failure: None,
            message: None,
            warnings: Vec::new(),
        });
        let ud = data.as_ptr();
        let m = mem.0;
        let d = &mut data;
        call!(d, pkg, t0, CVodeSetErrHandlerFn(m, Some(error_handler), ud))?;
        call!(d, pkg, t0, CVodeSetUserData(m, ud))?;
        call!(d, pkg, t0, CVodeInit(m, Some(rhs_callback), t0, y.0))?;
        match (&options.atol, &atol) {
            (Tolerance::Scalar(a), _) => call!(d, pkg, t0, CVodeSStolerances(m, options.rtol, *a))?,
            (_, Some(v)) => call!(d, pkg, t0, CVodeSVtolerances(m, options.rtol, v.0))?,
            (Tolerance::PerComponent(_), None) => unreachable!("made above"),
        };
        call!(
            d,
            pkg,
            t0,
            CVodeSetMaxNumSteps(m, options.max_steps as c_long)
        )?;
        if let Some(q) = options.max_order {
            call!(d, pkg, t0, CVodeSetMaxOrd(m, q as c_int))?;
        }
        if let Some(h) = options.initial_step {
            call!(d, pkg, t0, CVodeSetInitStep(m, h))?;
        }
        if let Some(h) = options.max_step {
            call!(d, pkg, t0, CVodeSetMaxStep(m, h))?;
        }
        if options.stability_limit_detection {
            call!(d, pkg, t0, CVodeSetStabLimDet(m, 1))?;
        }
        if nroots > 0 {
            call!(
                d,
                pkg,
                t0,
                CVodeRootInit(m, nroots as c_int, Some(root_callback))
            )?;
        }
        let matrix = Matrix::new(&ctx, n, structure)?;
        let linear_solver = LinearSolver::new(&ctx, &y, &matrix, structure)?;
        call!(
            d,
            pkg,
            t0,
            CVodeSetLinearSolver(m, linear_solver.0, matrix.0)
        )?;
        if analytic {
            call!(d, pkg, t0, CVodeSetJacFn(m, Some(jacobian_callback)))?;
        }
        Ok(Self {
            mem,
            _linear_solver: Some(linear_solver),
            _matrix: Some(matrix),
            y,
            _atol: atol,
            data,
            _ctx: ctx,
            n,
            nroots,
        })
    }
}

impl<'a> Stepper<'a> for CvodeSession<'a> {
    const PACKAGE: Package = Package::Cvode;
    const NAME: &'static str = "CVode";
    const ROOT_RETURN: c_int = sys::CV_ROOT_RETURN;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        // SAFETY: live memory and state vector; callbacks reach the model only through the
        // user-data pointer, and no Rust reference to it is held during the call.
        unsafe { sys::CVode(self.mem.0, tout, self.y.0, t, sys::CV_NORMAL) }
    }

    fn root_info(&mut self, fired: &mut [c_int]) -> c_int {
        // SAFETY: `fired` has one slot per root function registered with CVodeRootInit.
        unsafe { sys::CVodeGetRootInfo(self.mem.0, fired.as_mut_ptr()) }
    }

    fn state(&self) -> &[f64] {
        self.y.as_slice(self.n)
    }

    fn data(&mut self) -> &mut UserData<'a> {
        &mut self.data
    }

    fn stats(&mut self) -> Result<SolverStats, SolverError> {
        use sys::*;
        let pkg = Package::Cvode;
        let m = self.mem.0;
        let mut s = SolverStats::default();
        let t = {
            let mut t = 0.0;
            call!(
                &mut self.data,
                pkg,
                f64::NAN,
                CVodeGetCurrentTime(m, &mut t)
            )?;
            t
        };
        let mut get = |f: unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int,
                       name: &'static str|
         -> Result<u64, SolverError> {
            let mut v: c_long = 0;
            // SAFETY: live memory; the getter writes one long.
            let flag = unsafe { f(m, &mut v) };
            check(flag, name, pkg, t, &mut self.data)?;
            Ok(v as u64)
        };
        s.steps = get(CVodeGetNumSteps, "CVodeGetNumSteps")?;
        s.rhs_evals = get(CVodeGetNumRhsEvals, "CVodeGetNumRhsEvals")?;
        s.rhs_evals_jacobian = get(CVodeGetNumLinRhsEvals, "CVodeGetNumLinRhsEvals")?;
        s.jac_evals = get(CVodeGetNumJacEvals, "CVodeGetNumJacEvals")?;
        s.lin_setups = get(CVodeGetNumLinSolvSetups, "CVodeGetNumLinSolvSetups")?;
        s.nonlin_iters = get(CVodeGetNumNonlinSolvIters, "CVodeGetNumNonlinSolvIters")?;
        s.nonlin_conv_fails = get(
            CVodeGetNumNonlinSolvConvFails,
            "CVodeGetNumNonlinSolvConvFails",
        )?;
        s.err_test_fails = get(CVodeGetNumErrTestFails, "CVodeGetNumErrTestFails")?;
        if self.nroots > 0 {
            s.root_evals = get(CVodeGetNumGEvals, "CVodeGetNumGEvals")?;
        }
        s.stab_lim_order_reductions =
            get(CVodeGetNumStabLimOrderReds, "CVodeGetNumStabLimOrderReds")?;
        s.step_attempts = s.steps + s.err_test_fails + s.nonlin_conv_fails;
        let mut order: c_int = 0;
        call!(&mut self.data, pkg, t, CVodeGetLastOrder(m, &mut order))?;
        s.last_order = order;
        call!(
            &mut self.data,
            pkg,
            t,
            CVodeGetLastStep(m, &mut s.last_step)
        )?;
        call!(
            &mut self.data,
            pkg,
            t,
            CVodeGetActualInitStep(m, &mut s.initial_step)
        )?;
        s.current_time = t;
        Ok(s)
    }
}

impl<'a> ErkSession<'a> {
    fn new(
        model: &'a mut dyn OdeSystem,
        t0: f64,
        y0: &[f64],
        options: &SolverOptions,
        table: ErkTable,
    ) -> Result<Self, SolverError> {
        use raw::*;
        let pkg = Package::Arkode;
        let n = model.dim();
        let nroots = model.num_roots();
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let atol = match &options.atol {
            Tolerance::PerComponent(v) => Some(Vector::from_slice(&ctx, v)?),
            Tolerance::Scalar(_) => None,
        };
        // SAFETY: ERKStepCreate allocates the stepper for a live vector and context (or NULL).
        let mem = unsafe { ERKStepCreate(Some(rhs_callback), t0, y.0, ctx.0) };
        if mem.is_null() {
            return Err(SolverError::Allocation("ERKStep memory"));
        }
        created();
        let mem = ErkMemory(mem);
        let mut data = UserData::new(CallbackData {
            system: model,
            n,
            nroots,
            failure: None,
            message: None,
            warnings: Vec::new(),
        });
        let ud = data.as_ptr();
        let m = mem.0;
        let d = &mut data;
        call!(
            d,
            pkg,
            t0,
            ERKStepSetErrHandlerFn(m, Some(error_handler), ud)
        )?;
        call!(d, pkg, t0, ERKStepSetUserData(m, ud))?;
        match (&options.atol, &atol) {
            (Tolerance::Scalar(a), _) => {
                call!(d, pkg, t0, ERKStepSStolerances(m, options.rtol, *a))?
            }
            (_, Some(v)) => call!(d, pkg, t0, ERKStepSVtolerances(m, options.rtol, v.0))?,
            (Tolerance::PerComponent(_), None) => unreachable!("made above"),
        };
        if table == ErkTable::DormandPrince {
            call!(
                d,
                pkg,
                t0,
                ERKStepSetTableNum(m, ARKODE_DORMAND_PRINCE_7_4_5)
            )?;
        }
        call!(
            d,
            pkg,
            t0,
            ERKStepSetMaxNumSteps(m, options.max_steps as c_long)
        )?;
        if let Some(h) = options.initial_step {
            call!(d, pkg, t0, ERKStepSetInitStep(m, h))?;
        }
        if let Some(h) = options.max_step {
            call!(d, pkg, t0, ERKStepSetMaxStep(m, h))?;
        }
        if nroots > 0 {
            call!(
                d,
                pkg,
                t0,
                ERKStepRootInit(m, nroots as c_int, Some(root_callback))
            )?;
        }
        Ok(Self {
            mem,
            y,
            _atol: atol,
            data,
            _ctx: ctx,
            n,
            nroots,
        })
    }
}

impl<'a> Stepper<'a> for ErkSession<'a> {
    const PACKAGE: Package = Package::Arkode;
    const NAME: &'static str = "ERKStepEvolve";
    const ROOT_RETURN: c_int = raw::ARK_ROOT_RETURN as c_int;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        // SAFETY: as for CVode: live memory and vector, no Rust reference to the user data
        // held during the call.
        unsafe { raw::ERKStepEvolve(self.mem.0, tout, self.y.0, t, raw::ARK_NORMAL as c_int) }
    }

    fn root_info(&mut self, fired: &mut [c_int]) -> c_int {
        // SAFETY: `fired` has one slot per root function registered with ERKStepRootInit.
        unsafe { raw::ERKStepGetRootInfo(self.mem.0, fired.as_mut_ptr()) }
    }

    fn state(&self) -> &[f64] {
        self.y.as_slice(self.n)
    }

    fn data(&mut self) -> &mut UserData<'a> {
        &mut self.data
    }

    fn stats(&mut self) -> Result<SolverStats, SolverError> {
        use raw::*;
        let pkg = Package::Arkode;
        let m = self.mem.0;
        let mut s = SolverStats::default();
        let mut t = 0.0;
        call!(
            &mut self.data,
            pkg,
            f64::NAN,
            ERKStepGetCurrentTime(m, &mut t)
        )?;
        let mut v: c_long = 0;
        call!(&mut self.data, pkg, t, ERKStepGetNumSteps(m, &mut v))?;
        s.steps = v as u64;
        call!(&mut self.data, pkg, t, ERKStepGetNumStepAttempts(m, &mut v))?;
        s.step_attempts = v as u64;
        call!(&mut self.data, pkg, t, ERKStepGetNumRhsEvals(m, &mut v))?;
        s.rhs_evals = v as u64;
        call!(&mut self.data, pkg, t, ERKStepGetNumErrTestFails(m, &mut v))?;
        s.err_test_fails = v as u64;
        if self.nroots > 0 {
            call!(&mut self.data, pkg, t, ERKStepGetNumGEvals(m, &mut v))?;
            s.root_evals = v as u64;
        }
        call!(
            &mut self.data,
            pkg,
            t,
            ERKStepGetLastStep(m, &mut s.last_step)
        )?;
        call!(
            &mut self.data,
            pkg,
            t,
            ERKStepGetActualInitStep(m, &mut s.initial_step)
        )?;
        let mut table: ARKodeButcherTable = ptr::null_mut();
        call!(
            &mut self.data,
            pkg,
            t,
            ERKStepGetCurrentButcherTable(m, &mut table)
        )?;
        if !table.is_null() {
            // SAFETY: ERKStep returned its own live table; we only read its order field.
            s.last_order = unsafe { (*table).q };
        }
        s.current_time = t;
        Ok(s)
    }
}

// ---------------------------------------------------------------------------------------
// The output loop.
// ---------------------------------------------------------------------------------------

/// Runs the integration described by `options` (see [`crate::solver::solve`], which
/// validates the arguments first).
pub(crate) fn integrate(
    system: &mut dyn OdeSystem,
    t0: f64,
    y0: &[f64],
    output_times: &[f64],
    options: &SolverOptions,
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    match options.method {
        Method::Bdf | Method::Adams => {
            let mut s = CvodeSession::new(system, t0, y0, options)?;
            drive(&mut s, output_times, observer)
        }
        Method::Erk(table) => {
            let mut s = ErkSession::new(system, t0, y0, options, table)?;
            drive(&mut s, output_times, observer)
        }
    }
}

fn drive<'a, S: Stepper<'a>>(
    session: &mut S,
    output_times: &[f64],
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    let nroots = session.data().get().nroots;
    let mut fired = vec![0 as c_int; nroots];
    let mut solution = Solution {
        t: Vec::with_capacity(output_times.len()),
        y: Vec::with_capacity(output_times.len()),
        events: Vec::new(),
        stats: SolverStats::default(),
        warnings: Vec::new(),
    };
    let mut t = f64::NAN;
    for &tout in output_times {
        loop {
            let flag = session.advance(tout, &mut t);
            let flag = check(flag, S::NAME, S::PACKAGE, t, session.data())?;
            if flag == S::ROOT_RETURN {
                let rf = session.root_info(&mut fired);
                check(rf, "GetRootInfo", S::PACKAGE, t, session.data())?;
                solution.events.push(RootEvent {
                    t,
                    y: session.state().to_vec(),
                    fired: fired.clone(),
                });
                continue;
            }
            let y = session.state();
            observer(t, y);
            solution.t.push(t);
            solution.y.push(y.to_vec());
            break;
        }
    }
    solution.stats = session.stats()?;
    solution.warnings = std::mem::take(&mut session.data().get().warnings);
    Ok(solution)
}
