//! CVODES's adjoint sensitivities on a CVODE session: the forward quadrature, the
//! checkpointed forward run (`CVodeF`), the backward problem (`CVodeCreateB` … `CVodeB`, the
//! later runs by `CVodeReInitB`), their trampolines and the read-out.
//!
//! Ownership: `CVodeFree` of the session's memory frees CVODES's adjoint memory, the
//! checkpoints and each backward problem's integrator memory (`CVodeAdjFree`). Every vector,
//! matrix and linear solver handed to CVODES here is ours, in the session's `adjoint` field,
//! which is dropped after the memory (field order) and before the context.

use super::check::{c_value, call, counter, CounterFn, Package};
use super::cvode::{cvode_stats, CvodeSession};
use super::drive::{self, Stepper};
use super::owners::{direct_solver, LinearSolver, Matrix, UserData, Vector};
use super::trampolines::{gone, matrix_view, vector, vector_mut, with_data, System};
use crate::solver::{AdjointInterpolation, JacobianStructure, Method, ModelError, OdeSystem};
use crate::solver::{AdjointOptions, AdjointSetup, AdjointSolution, AdjointStats};
use crate::solver::{AdjointSystem, BackwardOptions, BackwardRun, BackwardSolution};
use crate::solver::{Shape, SolverError, SolverOptions, SolverStats, Tolerance};
use std::ffi::{c_int, c_long, c_void};
use sundials_sys as sys;

const PKG: Package = Package::Cvode;

/// The adjoint parts of a CVODE session.
#[derive(Debug)]
pub(super) struct AdjointParts {
    /// The backward problem, from the first backward run on (its solver before its matrix).
    backward: Option<Backward>,
    /// `q`: `CVodeQuadInit`'s initial value, then `CVodeGetQuad`'s output.
    quadrature: Option<Vector>,
    /// The forward state `CVodeGetAdjY` interpolates during the backward runs.
    y: Vector,
}

/// One backward problem: its index, linear solver, matrix, `λ` and `μ`.
#[derive(Debug)]
struct Backward {
    which: c_int,
    linear_solver: Option<LinearSolver>,
    matrix: Option<Matrix>,
    lambda: Vector,
    mu: Option<Vector>,
}

/// Runs the forward problem with checkpoints and then each backward run (see
/// [`crate::solver::solve_adjoint`], which validates the arguments and reads the setup).
pub(crate) fn integrate_adjoint(
    system: &mut dyn OdeSystem,
    shape: Shape,
    (t0, y0, output_times): (f64, &[f64], &[f64]),
    options: &SolverOptions,
    adjoint: &AdjointOptions,
    setup: AdjointSetup,
    runs: &[BackwardRun],
) -> Result<AdjointSolution, SolverError> {
    let mut s = CvodeSession::new(system, shape, t0, y0, options)?;
    s.init_adjoint(t0, adjoint, setup)?;
    let mut forward = Forward {
        session: &mut s,
        ncheck: 0,
    };
    let solution = drive::drive(&mut forward, t0, output_times, &mut |_, _| {})?;
    let checkpoints = usize::try_from(forward.ncheck).unwrap_or(0);
    let t_end = solution.t.last().copied().unwrap_or(t0);
    let quadrature = s.read_quadrature(t_end)?;
    let forward_extra = extra_stats(s.mem.as_ptr(), &mut s.data, setup.nq > 0)?;
    let mut backward = Vec::with_capacity(runs.len());
    for run in runs {
        backward.push(s.run_backward(run, &adjoint.backward, setup, shape.structure)?);
    }
    Ok(AdjointSolution {
        forward: solution,
        quadrature,
        forward_extra,
        checkpoints,
        backward,
    })
}

/// The session stepping by `CVodeF` (checkpointing) for the shared output loop.
struct Forward<'s, 'a> {
    session: &'s mut CvodeSession<'a>,
    ncheck: c_int,
}

impl<'a> Stepper<'a> for Forward<'_, 'a> {
    const PACKAGE: Package = PKG;
    const NAME: &'static str = "CVodeF";
    const ROOT_RETURN: c_int = sys::CV_ROOT_RETURN;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        let s = &mut *self.session;
        // SAFETY: live memory with adjoint memory (CVodeAdjInit) and state vector; the
        // callbacks reach the model only through the user-data pointer, no Rust reference to
        // it held during the call; ncheck is a live local.
        unsafe {
            let (m, y) = (s.mem.as_ptr(), s.y.as_ptr());
            sys::CVodeF(m, tout, y, t, sys::CV_NORMAL, &mut self.ncheck)
        }
    }

    fn root_info(&mut self, t: f64) -> Result<Vec<c_int>, SolverError> {
        self.session.root_info(t)
    }

    fn state(&self) -> &[f64] {
        self.session.state()
    }

    fn data(&mut self) -> &mut UserData<'a> {
        &mut self.session.data
    }

    fn stats(&mut self) -> Result<SolverStats, SolverError> {
        self.session.stats()
    }
}

/// Quadrature counters and the current step of the CVODE memory `m` (forward or backward).
fn extra_stats(
    m: *mut c_void,
    d: &mut UserData<'_>,
    quadrature: bool,
) -> Result<AdjointStats, SolverError> {
    use sys::*;
    let t = f64::NAN;
    let mut s = AdjointStats::default();
    if quadrature {
        let mut count = |get: CounterFn, name| counter(m, get, name, PKG, t, d);
        s.quad_rhs_evals = count(CVodeGetQuadNumRhsEvals, "CVodeGetQuadNumRhsEvals")?;
        s.quad_err_test_fails = count(CVodeGetQuadNumErrTestFails, "CVodeGetQuadNumErrTestFails")?;
    }
    call!(d, PKG, t, CVodeGetCurrentStep(m, &mut s.current_step))?;
    call!(d, PKG, t, CVodeGetCurrentOrder(m, &mut s.current_order))?;
    Ok(s)
}

/// `CVodeSetQuadErrCon(B)` and `CVodeQuadSStolerances(B)`, when the quadrature takes part in
/// the error test; `which` is the backward problem, or None for the forward one.
fn quadrature_error_control(
    m: *mut c_void,
    d: &mut UserData<'_>,
    which: Option<c_int>,
    tolerances: Option<crate::solver::QuadratureTolerances>,
    t: f64,
) -> Result<(), SolverError> {
    use sys::*;
    let Some(tol) = tolerances else {
        return Ok(());
    };
    let (r, a) = (tol.rtol, tol.atol);
    match which {
        None => {
            call!(d, PKG, t, CVodeSetQuadErrCon(m, 1))?;
            call!(d, PKG, t, CVodeQuadSStolerances(m, r, a))?;
        }
        Some(w) => {
            call!(d, PKG, t, CVodeSetQuadErrConB(m, w, 1))?;
            call!(d, PKG, t, CVodeQuadSStolerancesB(m, w, r, a))?;
        }
    }
    Ok(())
}

impl CvodeSession<'_> {
    /// The forward quadrature and `CVodeAdjInit` (after `CVodeInit`, before stepping).
    fn init_adjoint(
        &mut self,
        t0: f64,
        options: &AdjointOptions,
        setup: AdjointSetup,
    ) -> Result<(), SolverError> {
        use sys::*;
        let n = self.y.as_slice().len();
        let y = Vector::from_slice(&self.ctx, &vec![0.0; n])?;
        let quadrature = match setup.nq {
            0 => None,
            nq => Some(Vector::from_slice(&self.ctx, &vec![0.0; nq])?),
        };
        let parts = self.adjoint.insert(AdjointParts {
            backward: None,
            quadrature,
            y,
        });
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        if let Some(q) = &parts.quadrature {
            let q = q.as_ptr();
            call!(d, PKG, t0, CVodeQuadInit(m, Some(quadrature_rhs), q))?;
            quadrature_error_control(m, d, None, options.quadrature, t0)?;
        }
        let steps: c_long = c_value("checkpoint_steps", options.checkpoint_steps)?;
        let interp = match options.interpolation {
            AdjointInterpolation::Hermite => CV_HERMITE,
            AdjointInterpolation::Polynomial => CV_POLYNOMIAL,
        };
        call!(d, PKG, t0, CVodeAdjInit(m, steps, interp))?;
        Ok(())
    }

    /// `q` at the end of the forward run (`CVodeGetQuad`; empty without a quadrature).
    fn read_quadrature(&mut self, t: f64) -> Result<Vec<f64>, SolverError> {
        let Some(q) = self.adjoint.as_ref().and_then(|a| a.quadrature.as_ref()) else {
            return Ok(Vec::new());
        };
        let (m, d, mut tret) = (self.mem.as_ptr(), &mut self.data, 0.0);
        use sys::CVodeGetQuad;
        call!(d, PKG, t, CVodeGetQuad(m, &mut tret, q.as_ptr()))?;
        Ok(q.as_slice().to_vec())
    }

    /// Makes the backward problem (first run) or re-initialises it at the run's start, then
    /// integrates it through the run's output times.
    fn run_backward(
        &mut self,
        run: &BackwardRun,
        options: &BackwardOptions,
        setup: AdjointSetup,
        structure: JacobianStructure,
    ) -> Result<BackwardSolution, SolverError> {
        use sys::*;
        let missing = || SolverError::Input("the adjoint memory was not initialised".into());
        let first = self
            .adjoint
            .as_ref()
            .ok_or_else(missing)?
            .backward
            .is_none();
        if first {
            self.create_backward(run, options, setup, structure)?;
        }
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let parts = self.adjoint.as_mut().ok_or_else(missing)?;
        let b = parts.backward.as_mut().ok_or_else(missing)?;
        let (w, t) = (b.which, run.t_start);
        if !first {
            b.lambda.as_mut_slice().copy_from_slice(&run.lambda);
            call!(d, PKG, t, CVodeReInitB(m, w, t, b.lambda.as_ptr()))?;
            if let Some(mu) = b.mu.as_mut() {
                write_mu(mu, run.mu.as_deref());
                call!(d, PKG, t, CVodeQuadReInitB(m, w, mu.as_ptr()))?;
            }
        }
        let mut sol = BackwardSolution::default();
        for &tout in &run.output_times {
            let mut t = tout;
            call!(d, PKG, tout, CVodeB(m, tout, CV_NORMAL))?;
            call!(d, PKG, tout, CVodeGetB(m, w, &mut t, b.lambda.as_ptr()))?;
            sol.t.push(t);
            sol.lambda.push(b.lambda.as_slice().to_vec());
            if let Some(mu) = &b.mu {
                call!(d, PKG, t, CVodeGetQuadB(m, w, &mut t, mu.as_ptr()))?;
                sol.mu.push(mu.as_slice().to_vec());
            } else {
                sol.mu.push(Vec::new());
            }
            call!(d, PKG, t, CVodeGetAdjY(m, tout, parts.y.as_ptr()))?;
            sol.y.push(parts.y.as_slice().to_vec());
        }
        // SAFETY: live memory with adjoint memory; `w` is the index CVodeCreateB returned.
        let bmem = unsafe { CVodeGetAdjCVodeBmem(m, w) };
        if bmem.is_null() {
            return Err(SolverError::Sundials {
                function: "CVodeGetAdjCVodeBmem",
                flag: CV_ILL_INPUT,
                flag_name: "NULL".into(),
                t: run.t_start,
                message: Some(format!("no backward problem {w}")),
            });
        }
        sol.stats = cvode_stats(bmem, d, 0, None)?;
        sol.extra = extra_stats(bmem, d, b.mu.is_some())?;
        Ok(sol)
    }

    /// `CVodeCreateB` and the backward problem's setup: tolerances, user data, steps, the
    /// dense or band solver (bandwidths swapped: the Jacobian of `λ'` is a transpose), the
    /// analytic Jacobian and the backward quadrature.
    fn create_backward(
        &mut self,
        run: &BackwardRun,
        options: &BackwardOptions,
        setup: AdjointSetup,
        structure: JacobianStructure,
    ) -> Result<(), SolverError> {
        use sys::*;
        let lambda = Vector::from_slice(&self.ctx, &run.lambda)?;
        let mu = match setup.nqb {
            0 => None,
            nqb => {
                let mut mu = Vector::from_slice(&self.ctx, &vec![0.0; nqb])?;
                write_mu(&mut mu, run.mu.as_deref());
                Some(mu)
            }
        };
        let Some(parts) = self.adjoint.as_mut() else {
            return Err(SolverError::Input(
                "the adjoint memory was not initialised".into(),
            ));
        };
        let b = parts.backward.insert(Backward {
            which: -1,
            linear_solver: None,
            matrix: None,
            lambda,
            mu,
        });
        let (m, ud, t) = (self.mem.as_ptr(), self.data.as_ptr(), run.t_start);
        let d = &mut self.data;
        let lmm = match options.method {
            Method::Adams => CV_ADAMS,
            _ => CV_BDF,
        };
        call!(d, PKG, t, CVodeCreateB(m, lmm, &mut b.which))?;
        let (w, l) = (b.which, b.lambda.as_ptr());
        call!(d, PKG, t, CVodeInitB(m, w, Some(adjoint_rhs), t, l))?;
        match &options.atol {
            Tolerance::Scalar(a) => call!(d, PKG, t, CVodeSStolerancesB(m, w, options.rtol, *a))?,
            Tolerance::PerComponent(v) => {
                // CVODES copies the vector.
                let v = Vector::from_slice(&self.ctx, v)?;
                let r = options.rtol;
                call!(d, PKG, t, CVodeSVtolerancesB(m, w, r, v.as_ptr()))?
            }
        };
        call!(d, PKG, t, CVodeSetUserDataB(m, w, ud))?;
        let max_steps: c_long = c_value("backward max_steps", options.max_steps)?;
        call!(d, PKG, t, CVodeSetMaxNumStepsB(m, w, max_steps))?;
        let transposed = match structure {
            JacobianStructure::Dense => JacobianStructure::Dense,
            JacobianStructure::Band { upper, lower } => JacobianStructure::Band {
                upper: lower,
                lower: upper,
            },
        };
        let (a, ls) = direct_solver(
            &self.ctx,
            &b.lambda,
            transposed,
            &mut b.matrix,
            &mut b.linear_solver,
        )?;
        let (a, ls) = (a.as_ptr(), ls.as_ptr());
        call!(d, PKG, t, CVodeSetLinearSolverB(m, w, ls, a))?;
        if setup.analytic {
            call!(d, PKG, t, CVodeSetJacFnB(m, w, Some(adjoint_jacobian)))?;
        }
        if let Some(mu) = &b.mu {
            let q = mu.as_ptr();
            call!(
                d,
                PKG,
                t,
                CVodeQuadInitB(m, w, Some(adjoint_quadrature_rhs), q)
            )?;
            quadrature_error_control(m, d, Some(w), options.quadrature, t)?;
        }
        Ok(())
    }
}

/// `μ(t_B0)`: the run's, or zero.
fn write_mu(mu: &mut Vector, values: Option<&[f64]>) {
    let slice = mu.as_mut_slice();
    match values {
        Some(v) => slice.copy_from_slice(v),
        None => slice.fill(0.0),
    }
}

/// The system's adjoint problem, as the backward callbacks reach it.
fn adjoint_of<'s>(
    system: &'s mut System<'_>,
    n: usize,
) -> Result<&'s mut dyn AdjointSystem, ModelError> {
    system
        .ode(n)?
        .adjoint()
        .ok_or_else(|| gone("its adjoint system"))
}

/// `CVQuadRhsFn`: `qdot = g(t, y)`.
unsafe extern "C" fn quadrature_rhs(
    t: sys::realtype,
    y: sys::N_Vector,
    qdot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is our CallbackData (CVodeSetUserData); y and qdot are distinct live
    // serial vectors nobody else touches during the callback (qdot's length is checked
    // against the system's count).
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("quadrature right-hand side", t, |system, n, _| {
                let y = vector(y, n, "y")?;
                let q = system
                    .ode(n)?
                    .quadrature()
                    .ok_or_else(|| gone("its quadrature"))?;
                let qdot = vector_mut(qdot, q.quadrature_count(), "qdot")?;
                q.quadrature_rhs(t, y, qdot)
            })
        })
    }
}

/// `CVRhsFnB`: `λ' = h(t, y, λ)`.
unsafe extern "C" fn adjoint_rhs(
    t: sys::realtype,
    y: sys::N_Vector,
    yb: sys::N_Vector,
    ybdot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is our CallbackData (CVodeSetUserDataB); y (the interpolated forward
    // state), λ and λ' are distinct live serial vectors of the system's dimension, nobody
    // else touches them during the callback.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("backward right-hand side", t, |system, n, _| {
                let (y, lambda) = (vector(y, n, "y")?, vector(yb, n, "lambda")?);
                let lambda_dot = vector_mut(ybdot, n, "lambda'")?;
                adjoint_of(system, n)?.adjoint_rhs(t, y, lambda, lambda_dot)
            })
        })
    }
}

/// `CVLsJacFnB`: `∂λ'/∂λ` into the backward problem's dense or band matrix, zeroed first.
#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn adjoint_jacobian(
    t: sys::realtype,
    y: sys::N_Vector,
    yb: sys::N_Vector,
    fyb: sys::N_Vector,
    jb: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: as for `adjoint_rhs`; `jb` is the matrix attached to the backward problem's
    // linear solver, not aliased while the callback runs.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("backward Jacobian", t, |system, n, _| {
                let (y, lambda) = (vector(y, n, "y")?, vector(yb, n, "lambda")?);
                let lambda_dot = vector(fyb, n, "lambda'")?;
                let mut view = matrix_view(jb, n)?;
                view.fill_zero();
                let jac = adjoint_of(system, n)?
                    .adjoint_jacobian()
                    .ok_or_else(|| gone("its adjoint's analytic Jacobian"))?;
                jac.jacobian_adjoint(t, y, lambda, lambda_dot, &mut view)
            })
        })
    }
}

/// `CVQuadRhsFnB`: `μ' = k(t, y, λ)`.
unsafe extern "C" fn adjoint_quadrature_rhs(
    t: sys::realtype,
    y: sys::N_Vector,
    yb: sys::N_Vector,
    qbdot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as for `adjoint_rhs`; μ' is a distinct live serial vector whose length is
    // checked against the adjoint quadrature's count.
    unsafe {
        with_data(user_data, -1, |data| {
            data.guard("backward quadrature right-hand side", t, |system, n, _| {
                let (y, lambda) = (vector(y, n, "y")?, vector(yb, n, "lambda")?);
                let q = adjoint_of(system, n)?
                    .adjoint_quadrature()
                    .ok_or_else(|| gone("its adjoint quadrature"))?;
                let mu_dot = vector_mut(qbdot, q.adjoint_quadrature_count(), "mu'")?;
                q.adjoint_quadrature_rhs(t, y, lambda, mu_dot)
            })
        })
    }
}
