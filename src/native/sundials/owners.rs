//! One RAII owner per SUNDIALS object, each freeing its object exactly once on drop, and the
//! owner of the boxed callback data that C reaches through `user_data`.
//!
//! The owners hold raw pointers, so they are neither `Send` nor `Sync`: an object is created
//! and freed on one thread, which is what makes the per-thread live-object counter exact.

use super::trampolines::CallbackData;
use crate::solver::{JacobianStructure, SolverError, Tolerance};
use std::cell::Cell;
use std::ffi::{c_int, c_void};
use std::ptr::{self, NonNull};
use sundials_sys as sys;

thread_local! {
    static LIVE_OBJECTS: Cell<isize> = const { Cell::new(0) };
}

pub(super) fn live_objects() -> isize {
    LIVE_OBJECTS.with(Cell::get)
}

fn created() {
    LIVE_OBJECTS.with(|c| c.set(c.get() + 1));
}

fn freed() {
    LIVE_OBJECTS.with(|c| c.set(c.get() - 1));
}

/// A length or bandwidth as SUNDIALS's index type.
fn index(what: &str, value: usize) -> Result<sys::sunindextype, SolverError> {
    sys::sunindextype::try_from(value).map_err(|_| {
        SolverError::Input(format!(
            "{what} is {value}, more than SUNDIALS's index type holds ({})",
            sys::sunindextype::MAX
        ))
    })
}

/// `SUNContext`.
#[derive(Debug)]
pub(super) struct Context(sys::SUNContext);

impl Context {
    pub(super) fn new() -> Result<Self, SolverError> {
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

    pub(super) fn as_ptr(&self) -> sys::SUNContext {
        self.0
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

/// A serial `N_Vector` of `len ≥ 1` components.
#[derive(Debug)]
pub(super) struct Vector {
    ptr: sys::N_Vector,
    len: usize,
}

impl Vector {
    /// A new vector holding a copy of `values` (refused when empty: SUNDIALS's serial vector
    /// of length 0 has no data array).
    pub(super) fn from_slice(ctx: &Context, values: &[f64]) -> Result<Self, SolverError> {
        if values.is_empty() {
            return Err(SolverError::Input(
                "a SUNDIALS vector needs at least 1 component, found 0".into(),
            ));
        }
        let len = index("the vector length", values.len())?;
        // SAFETY: N_VNew_Serial allocates a vector of the given length (or returns NULL).
        let ptr = unsafe { sys::N_VNew_Serial(len, ctx.as_ptr()) };
        if ptr.is_null() {
            return Err(SolverError::Allocation("an N_Vector"));
        }
        created();
        // SAFETY: a live serial vector just made, its ops table ours; every clone an
        // integrator makes of it copies the table.
        unsafe { super::vector_ops::install(ptr) };
        let mut v = Self {
            ptr,
            len: values.len(),
        };
        // SAFETY: `v` owns a live serial vector; reading its data pointer has no precondition.
        if unsafe { sys::N_VGetArrayPointer(v.ptr) }.is_null() {
            return Err(SolverError::Allocation("the data of an N_Vector"));
        }
        v.as_mut_slice().copy_from_slice(values);
        Ok(v)
    }

    pub(super) fn as_ptr(&self) -> sys::N_Vector {
        self.ptr
    }

    pub(super) fn as_slice(&self) -> &[f64] {
        // SAFETY: the data array is non-NULL and has `len` elements (checked in from_slice);
        // `&self` keeps the vector alive, and SUNDIALS writes to it only inside calls that
        // take the owning session by `&mut`, so not while this borrow lives.
        unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(self.ptr), self.len) }
    }

    pub(super) fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as for as_slice, and `&mut self` makes this the only reference.
        unsafe { std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(self.ptr), self.len) }
    }
}

impl Drop for Vector {
    fn drop(&mut self) {
        // SAFETY: the vector was made by N_VNew_Serial and is destroyed exactly once.
        unsafe { sys::N_VDestroy(self.ptr) };
        freed();
    }
}

/// The absolute tolerance as SUNDIALS takes it: a number, or a vector it copies.
#[derive(Debug)]
pub(super) enum AbsTolerance {
    Scalar(f64),
    PerComponent(Vector),
}

impl AbsTolerance {
    pub(super) fn new(ctx: &Context, atol: &Tolerance) -> Result<Self, SolverError> {
        Ok(match atol {
            Tolerance::Scalar(a) => Self::Scalar(*a),
            Tolerance::PerComponent(v) => Self::PerComponent(Vector::from_slice(ctx, v)?),
        })
    }
}

/// A dense or band `SUNMatrix`.
#[derive(Debug)]
pub(super) struct Matrix(sys::SUNMatrix);

impl Matrix {
    pub(super) fn new(
        ctx: &Context,
        n: usize,
        structure: JacobianStructure,
    ) -> Result<Self, SolverError> {
        let n = index("the system dimension", n)?;
        let m = match structure {
            // SAFETY: allocates an n × n matrix of the context (or returns NULL).
            JacobianStructure::Dense => unsafe { sys::SUNDenseMatrix(n, n, ctx.as_ptr()) },
            JacobianStructure::Band { upper, lower } => {
                let (mu, ml) = (index("upper", upper)?, index("lower", lower)?);
                // SAFETY: allocates a band matrix (or returns NULL); SUNDIALS 6 stores
                // mu + ml upper diagonals itself, room for the LU fill-in.
                unsafe { sys::SUNBandMatrix(n, mu, ml, ctx.as_ptr()) }
            }
        };
        if m.is_null() {
            return Err(SolverError::Allocation("a SUNMatrix"));
        }
        created();
        Ok(Self(m))
    }

    pub(super) fn as_ptr(&self) -> sys::SUNMatrix {
        self.0
    }
}

impl Drop for Matrix {
    fn drop(&mut self) {
        // SAFETY: made by SUNDenseMatrix/SUNBandMatrix; the linear solver and the integrator
        // that used it have been freed before (field order of the owning session).
        unsafe { sys::SUNMatDestroy(self.0) };
        freed();
    }
}

/// Which integrator a matrix-embedded linear solver reads its Newton data from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum NewtonPackage {
    Cvode,
    ArkStep,
}

/// The `content` of the matrix-embedded linear solver that hands the Newton systems to the
/// model ([`OdeSystem::newton_setup`](crate::solver::OdeSystem::newton_setup) and
/// `newton_solve`).
#[derive(Debug)]
pub(super) struct EmbeddedState {
    /// The integrator memory whose `*GetNonlinearSystemData` gives t, the predicted state,
    /// γ and the user data at each solve.
    pub(super) mem: *mut c_void,
    pub(super) package: NewtonPackage,
    /// (t, γ) of the last setup: a solve at another (t, γ) sets up first. SUNDIALS never
    /// calls a matrix-embedded solver's setup itself, so the solver decides: once per step
    /// attempt (CVODE; a failed attempt always changes h) and once per stage (ARKStep),
    /// except that consecutive DIRK stages with the same abscissa and diagonal (five of
    /// ARKODE's tables, e.g. the last two stages of `ARKODE_KVAERNO_7_4_5`) keep the first
    /// one's factors: still a modified Newton iteration, as SUNDIALS's own solvers do.
    pub(super) last: Option<(f64, f64)>,
    /// Setups done (each one Jacobian evaluation and factorisation by the model).
    pub(super) setups: u64,
}

/// A `SUNLinearSolver`: SUNDIALS's dense or band direct solver, or the matrix-embedded one
/// that hands the Newton systems to the model.
#[derive(Debug)]
pub(super) struct LinearSolver {
    ls: sys::SUNLinearSolver,
    /// The matrix-embedded solver's state (its `content`), reclaimed on drop.
    embedded: Option<NonNull<EmbeddedState>>,
}

impl LinearSolver {
    pub(super) fn new(
        ctx: &Context,
        y: &Vector,
        a: &Matrix,
        structure: JacobianStructure,
    ) -> Result<Self, SolverError> {
        let (y, a, ctx) = (y.as_ptr(), a.as_ptr(), ctx.as_ptr());
        // SAFETY: y and a are live objects of the same context and compatible sizes (both
        // made for the system's dimension).
        let ls = unsafe {
            match structure {
                JacobianStructure::Dense => sys::SUNLinSol_Dense(y, a, ctx),
                JacobianStructure::Band { .. } => sys::SUNLinSol_Band(y, a, ctx),
            }
        };
        if ls.is_null() {
            return Err(SolverError::Allocation("a SUNLinearSolver"));
        }
        created();
        if structure == JacobianStructure::Dense {
            // SAFETY: a live SUNLinSol_Dense object just made, its ops table ours.
            unsafe { super::dense_lu::install(ls) };
        }
        Ok(Self { ls, embedded: None })
    }

    /// The matrix-embedded solver for the integrator memory `mem` of `package` (attached
    /// with a NULL matrix).
    pub(super) fn embedded(
        ctx: &Context,
        mem: *mut c_void,
        package: NewtonPackage,
    ) -> Result<Self, SolverError> {
        // SAFETY: SUNLinSolNewEmpty allocates an empty solver with its ops table (or NULL).
        let ls = unsafe { sys::SUNLinSolNewEmpty(ctx.as_ptr()) };
        if ls.is_null() {
            return Err(SolverError::Allocation("a matrix-embedded SUNLinearSolver"));
        }
        created();
        let state = NonNull::from(Box::leak(Box::new(EmbeddedState {
            mem,
            package,
            last: None,
            setups: 0,
        })));
        // SAFETY: `ls` and its ops table were just allocated by SUNDIALS and are ours; the
        // content pointer stays valid until Drop, which clears it before freeing.
        unsafe {
            let ops = (*ls).ops;
            (*ops).gettype = Some(super::trampolines::embedded_type);
            (*ops).getid = Some(super::trampolines::embedded_id);
            (*ops).solve = Some(super::trampolines::embedded_solve);
            (*ops).setscalingvectors = Some(super::trampolines::embedded_scaling);
            (*ls).content = state.as_ptr().cast();
        }
        Ok(Self {
            ls,
            embedded: Some(state),
        })
    }

    pub(super) fn as_ptr(&self) -> sys::SUNLinearSolver {
        self.ls
    }

    /// Writes the matrix-embedded solver's setups into `stats` as its Jacobian evaluations
    /// and linear-solver setups (one of each per setup: the integrator counts none); nothing
    /// for SUNDIALS's direct solvers.
    pub(super) fn add_newton_counts(&self, stats: &mut crate::solver::SolverStats) {
        // SAFETY: the state lives until Drop; no SUNDIALS call (so no solve callback) runs
        // while the session is borrowed for this read.
        if let Some(n) = self.embedded.map(|p| unsafe { p.as_ref().setups }) {
            stats.jac_evals = n;
            stats.lin_setups = n;
        }
    }
}

impl Drop for LinearSolver {
    fn drop(&mut self) {
        match self.embedded.take() {
            // SAFETY: SUNDIALS's solver: made by SUNLinSol_Dense/Band; the integrator
            // memory that used it is freed first (field order of the owning session).
            None => unsafe {
                sys::SUNLinSolFree(self.ls);
            },
            // SAFETY: made by SUNLinSolNewEmpty with our content, which is not SUNDIALS's to
            // free: cleared first, then the empty solver is freed and the state reclaimed
            // (it came from Box::leak in `embedded`).
            Some(state) => unsafe {
                (*self.ls).content = ptr::null_mut();
                sys::SUNLinSolFreeEmpty(self.ls);
                drop(Box::from_raw(state.as_ptr()));
            },
        }
        freed();
    }
}

/// Makes the matrix and the direct linear solver for `structure` in a session's two slots
/// (matrix first: the solver is made from it and freed before it, by field order).
pub(super) fn direct_solver<'s>(
    ctx: &Context,
    y: &Vector,
    structure: JacobianStructure,
    matrix: &'s mut Option<Matrix>,
    linear_solver: &'s mut Option<LinearSolver>,
) -> Result<(&'s Matrix, &'s LinearSolver), SolverError> {
    let n = y.as_slice().len();
    let matrix = matrix.insert(Matrix::new(ctx, n, structure)?);
    let ls = linear_solver.insert(LinearSolver::new(ctx, y, matrix, structure)?);
    Ok((matrix, ls))
}

/// CVODE's integrator memory.
#[derive(Debug)]
pub(super) struct CvodeMemory(*mut c_void);

impl CvodeMemory {
    /// `lmm` is `CV_BDF` or `CV_ADAMS`.
    pub(super) fn new(lmm: c_int, ctx: &Context) -> Result<Self, SolverError> {
        // SAFETY: CVodeCreate allocates integrator memory for the context (or returns NULL).
        let mem = unsafe { sys::CVodeCreate(lmm, ctx.as_ptr()) };
        if mem.is_null() {
            return Err(SolverError::Allocation("CVODE memory"));
        }
        created();
        Ok(Self(mem))
    }

    pub(super) fn as_ptr(&self) -> *mut c_void {
        self.0
    }
}

impl Drop for CvodeMemory {
    fn drop(&mut self) {
        // SAFETY: made by CVodeCreate; CVodeFree frees it (and the linear-solver interface,
        // which may still reach the attached solver and matrix: those are freed after).
        unsafe { sys::CVodeFree(&mut self.0) };
        freed();
    }
}

/// ARKODE ERKStep's integrator memory.
#[derive(Debug)]
pub(super) struct ErkMemory(*mut c_void);

impl ErkMemory {
    /// A stepper for `y' = rhs(t, y)` from `(t0, y0)`.
    pub(super) fn new(
        rhs: super::raw::ARKRhsFn,
        t0: f64,
        y0: &Vector,
        ctx: &Context,
    ) -> Result<Self, SolverError> {
        // SAFETY: ERKStepCreate copies the live vector y0 and allocates the stepper for the
        // context (or returns NULL).
        let mem = unsafe { super::raw::ERKStepCreate(rhs, t0, y0.as_ptr(), ctx.as_ptr()) };
        if mem.is_null() {
            return Err(SolverError::Allocation("ERKStep memory"));
        }
        created();
        Ok(Self(mem))
    }

    pub(super) fn as_ptr(&self) -> *mut c_void {
        self.0
    }
}

impl Drop for ErkMemory {
    fn drop(&mut self) {
        // SAFETY: made by ERKStepCreate; ERKStepFree frees it and sets the pointer to NULL.
        unsafe { super::raw::ERKStepFree(&mut self.0) };
        freed();
    }
}

/// ARKODE ARKStep's integrator memory.
#[derive(Debug)]
pub(super) struct ArkMemory(*mut c_void);

impl ArkMemory {
    /// A stepper for `y' = fe(t, y) + fi(t, y)` from `(t0, y0)` (either part may be `None`).
    pub(super) fn new(
        fe: super::raw::ARKRhsFn,
        fi: super::raw::ARKRhsFn,
        t0: f64,
        y0: &Vector,
        ctx: &Context,
    ) -> Result<Self, SolverError> {
        // SAFETY: ARKStepCreate copies the live vector y0 and allocates the stepper for the
        // context (or returns NULL, also when both parts are NULL).
        let mem = unsafe { super::raw::ARKStepCreate(fe, fi, t0, y0.as_ptr(), ctx.as_ptr()) };
        if mem.is_null() {
            return Err(SolverError::Allocation("ARKStep memory"));
        }
        created();
        Ok(Self(mem))
    }

    pub(super) fn as_ptr(&self) -> *mut c_void {
        self.0
    }
}

impl Drop for ArkMemory {
    fn drop(&mut self) {
        // SAFETY: made by ARKStepCreate; ARKStepFree frees it (and its linear-solver
        // interface, which may still reach the attached solver and matrix: those are freed
        // after) and sets the pointer to NULL.
        unsafe { super::raw::ARKStepFree(&mut self.0) };
        freed();
    }
}

/// IDA's integrator memory.
#[derive(Debug)]
pub(super) struct IdaMemory(*mut c_void);

impl IdaMemory {
    pub(super) fn new(ctx: &Context) -> Result<Self, SolverError> {
        // SAFETY: IDACreate allocates integrator memory for the context (or returns NULL).
        let mem = unsafe { sys::IDACreate(ctx.as_ptr()) };
        if mem.is_null() {
            return Err(SolverError::Allocation("IDA memory"));
        }
        created();
        Ok(Self(mem))
    }

    pub(super) fn as_ptr(&self) -> *mut c_void {
        self.0
    }
}

impl Drop for IdaMemory {
    fn drop(&mut self) {
        // SAFETY: made by IDACreate; IDAFree frees it (and its linear-solver interface, which
        // may still reach the attached solver and matrix: those are freed after).
        unsafe { sys::IDAFree(&mut self.0) };
        freed();
    }
}

/// KINSOL's solver memory.
#[derive(Debug)]
pub(super) struct KinsolMemory(*mut c_void);

impl KinsolMemory {
    pub(super) fn new(ctx: &Context) -> Result<Self, SolverError> {
        // SAFETY: KINCreate allocates solver memory for the context (or returns NULL).
        let mem = unsafe { sys::KINCreate(ctx.as_ptr()) };
        if mem.is_null() {
            return Err(SolverError::Allocation("KINSOL memory"));
        }
        created();
        Ok(Self(mem))
    }

    pub(super) fn as_ptr(&self) -> *mut c_void {
        self.0
    }
}

impl Drop for KinsolMemory {
    fn drop(&mut self) {
        // SAFETY: made by KINCreate; KINFree frees it (and its linear-solver interface, which
        // may still reach the attached solver and matrix: those are freed after) and sets the
        // pointer to NULL.
        unsafe { sys::KINFree(&mut self.0) };
        freed();
    }
}

/// Owner of the boxed [`CallbackData`] handed to C as a raw pointer. All access after
/// creation goes through that pointer, so no Rust reference aliases what C is using.
pub(super) struct UserData<'a>(NonNull<CallbackData<'a>>);

impl std::fmt::Debug for UserData<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("UserData").field(&self.0).finish()
    }
}

impl<'a> UserData<'a> {
    pub(super) fn new(data: CallbackData<'a>) -> Self {
        Self(NonNull::from(Box::leak(Box::new(data))))
    }

    /// The pointer registered with SUNDIALS as `user_data` and `eh_data`.
    pub(super) fn as_ptr(&self) -> *mut c_void {
        self.0.as_ptr().cast()
    }

    /// Mutable access between C calls, for as long as `self` is borrowed.
    pub(super) fn get(&mut self) -> &mut CallbackData<'a> {
        // SAFETY: the pointer came from Box::leak and is freed only in Drop. The callbacks
        // make their own reference from the raw pointer, but only while a SUNDIALS call runs,
        // and every such call goes through the session that owns `self` by `&mut` (advance,
        // root_info, the setters), so it cannot overlap the `&mut self` borrow here.
        unsafe { self.0.as_mut() }
    }
}

impl Drop for UserData<'_> {
    fn drop(&mut self) {
        // SAFETY: the pointer came from Box::leak in `new` and is reclaimed exactly once; the
        // integrator memory that referenced it is freed before (field order).
        unsafe { drop(Box::from_raw(self.0.as_ptr())) }
    }
}
