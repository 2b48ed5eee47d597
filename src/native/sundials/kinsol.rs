//! KINSOL (Newton's method for `F(u) = 0`, with or without a line search, on a dense or band
//! direct solver with the system's Jacobian or KINSOL's difference quotients).

use super::check::{attach_direct_solver, c_value, call, counter, CounterFn, Package};
use super::owners::{Context, KinsolMemory, LinearSolver, Matrix};
use super::owners::{UserData, Vector};
use super::trampolines::{self, CallbackData};
use crate::solver::{Globalization, JacobianMode, JacobianStructure, NonlinearOptions};
use crate::solver::{NonlinearStats, NonlinearSystem, SolverError};
use std::ffi::{c_int, c_long};
use sundials_sys as sys;

const PKG: Package = Package::Kinsol;

/// KINSOL has no time; errors carry NaN, which their messages leave out.
const NO_TIME: f64 = f64::NAN;

/// KINSOL with everything it uses. Fields in the order SUNDIALS frees them (Rust drops fields
/// in declaration order): solver memory, linear solver, matrix, vectors, user data, context.
#[derive(Debug)]
pub(super) struct KinsolSession<'a> {
    mem: KinsolMemory,
    linear_solver: Option<LinearSolver>,
    matrix: Option<Matrix>,
    u: Vector,
    u_scale: Vector,
    f_scale: Vector,
    constraints: Option<Vector>,
    data: UserData<'a>,
    ctx: Context,
    structure: JacobianStructure,
}

impl<'a> KinsolSession<'a> {
    pub(super) fn new(
        model: &'a mut dyn NonlinearSystem,
        u0: &[f64],
        options: &NonlinearOptions,
    ) -> Result<Self, SolverError> {
        let structure = model.jacobian_structure();
        let analytic =
            model.analytic_jacobian().is_some() && options.jacobian == JacobianMode::Analytic;
        let n = u0.len();
        let ones = || vec![1.0; n];
        let ctx = Context::new()?;
        let u = Vector::from_slice(&ctx, u0)?;
        let u_scale = Vector::from_slice(&ctx, options.u_scale.as_deref().unwrap_or(&ones()))?;
        let f_scale = Vector::from_slice(&ctx, options.f_scale.as_deref().unwrap_or(&ones()))?;
        let constraints = match &options.constraints {
            Some(c) => Some(Vector::from_slice(&ctx, c)?),
            None => None,
        };
        let data = UserData::new(CallbackData::new_nonlinear(model));
        let mem = KinsolMemory::new(&ctx)?;
        // Until here an early return drops the locals in reverse order of creation (user
        // data, vectors, context), which is SUNDIALS's order too. From here on every object
        // is a field, so an early return frees them in field order, like a normal end.
        let mut session = Self {
            mem,
            linear_solver: None,
            matrix: None,
            u,
            u_scale,
            f_scale,
            constraints,
            data,
            ctx,
            structure,
        };
        session.init(options)?;
        use sys::*;
        attach_direct_solver!(session, u, structure, PKG, NO_TIME, KINSetLinearSolver)?;
        let (m, d) = (session.mem.as_ptr(), &mut session.data);
        if analytic {
            call!(
                d,
                PKG,
                NO_TIME,
                KINSetJacFn(m, Some(trampolines::nonlinear_jacobian))
            )?;
        }
        session.set_options(options)?;
        Ok(session)
    }

    /// Error handler, user data and `KINInit`, in `kinLaplace_bnd.c`'s order.
    fn init(&mut self, options: &NonlinearOptions) -> Result<(), SolverError> {
        use sys::*;
        let (m, ud) = (self.mem.as_ptr(), self.data.as_ptr());
        let (u, d) = (self.u.as_ptr(), &mut self.data);
        call!(
            d,
            PKG,
            NO_TIME,
            KINSetErrHandlerFn(m, Some(trampolines::error_handler), ud)
        )?;
        call!(d, PKG, NO_TIME, KINSetUserData(m, ud))?;
        call!(
            d,
            PKG,
            NO_TIME,
            KINInit(m, Some(trampolines::nonlinear_residual), u)
        )?;
        call!(d, PKG, NO_TIME, KINSetFuncNormTol(m, options.ftol))?;
        call!(d, PKG, NO_TIME, KINSetScaledStepTol(m, options.steptol))?;
        Ok(())
    }

    fn set_options(&mut self, options: &NonlinearOptions) -> Result<(), SolverError> {
        use sys::*;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let max_iters: c_long = c_value("max_iters", options.max_iters)?;
        call!(d, PKG, NO_TIME, KINSetNumMaxIters(m, max_iters))?;
        if let Some(msbset) = options.msbset {
            let v: c_long = c_value("msbset", msbset)?;
            call!(d, PKG, NO_TIME, KINSetMaxSetupCalls(m, v))?;
        }
        if let Some(sub) = options.msbset_sub {
            let v: c_long = c_value("msbset_sub", sub)?;
            call!(d, PKG, NO_TIME, KINSetMaxSubSetupCalls(m, v))?;
        }
        if let Some(step) = options.max_newton_step {
            call!(d, PKG, NO_TIME, KINSetMaxNewtonStep(m, step))?;
        }
        if let Some(c) = &self.constraints {
            call!(d, PKG, NO_TIME, KINSetConstraints(m, c.as_ptr()))?;
        }
        Ok(())
    }

    /// `KINSol` from the guess given to [`new`](Self::new); the solution (or the last iterate)
    /// stays in the session's vector, [`solution`](Self::solution).
    pub(super) fn solve(&mut self, globalization: Globalization) -> Result<c_int, SolverError> {
        use sys::*;
        let strategy: c_int = match globalization {
            Globalization::None => KIN_NONE,
            Globalization::LineSearch => KIN_LINESEARCH,
        };
        let (m, u) = (self.mem.as_ptr(), self.u.as_ptr());
        let (us, fs, d) = (self.u_scale.as_ptr(), self.f_scale.as_ptr(), &mut self.data);
        let flag = call!(d, PKG, NO_TIME, KINSol(m, u, strategy, us, fs))?;
        if flag == KIN_STEP_LT_STPTOL {
            let mut fnorm = f64::NAN;
            call!(d, PKG, NO_TIME, KINGetFuncNorm(m, &mut fnorm))?;
            return Err(SolverError::Sundials {
                function: "KINSol",
                flag,
                flag_name: "KIN_STEP_LT_STPTOL".into(),
                t: NO_TIME,
                message: Some(format!(
                    "the scaled Newton step fell below steptol while the scaled residual norm \
                     {fnorm:e} is above ftol: KINSOL stalled (a local minimum of ‖F‖ or a bad \
                     scaling), not a root"
                )),
            });
        }
        Ok(flag)
    }

    pub(super) fn solution(&self) -> &[f64] {
        self.u.as_slice()
    }

    pub(super) fn stats(&mut self) -> Result<NonlinearStats, SolverError> {
        use sys::*;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let mut count = |get: CounterFn, name| counter(m, get, name, PKG, NO_TIME, d);
        let mut s = NonlinearStats {
            iterations: count(KINGetNumNonlinSolvIters, "KINGetNumNonlinSolvIters")?,
            residual_evals: count(KINGetNumFuncEvals, "KINGetNumFuncEvals")?,
            jacobian_evals: count(KINGetNumJacEvals, "KINGetNumJacEvals")?,
            residual_evals_jacobian: count(KINGetNumLinFuncEvals, "KINGetNumLinFuncEvals")?,
            backtracks: count(KINGetNumBacktrackOps, "KINGetNumBacktrackOps")?,
            beta_condition_fails: count(KINGetNumBetaCondFails, "KINGetNumBetaCondFails")?,
            linear_solver: match self.structure {
                JacobianStructure::Dense => "dense",
                JacobianStructure::Band { .. } => "band",
            },
            ..NonlinearStats::default()
        };
        let d = &mut self.data;
        call!(d, PKG, NO_TIME, KINGetFuncNorm(m, &mut s.final_fnorm))?;
        call!(d, PKG, NO_TIME, KINGetStepLength(m, &mut s.step_length))?;
        let (mut rw, mut iw, mut lrw, mut liw): (c_long, c_long, c_long, c_long) = (0, 0, 0, 0);
        call!(d, PKG, NO_TIME, KINGetWorkSpace(m, &mut rw, &mut iw))?;
        call!(d, PKG, NO_TIME, KINGetLinWorkSpace(m, &mut lrw, &mut liw))?;
        let words = |v: c_long| u64::try_from(v).unwrap_or(0);
        (s.real_workspace, s.int_workspace) = (words(rw), words(iw));
        (s.linear_real_workspace, s.linear_int_workspace) = (words(lrw), words(liw));
        s.warnings = std::mem::take(&mut self.data.get().warnings);
        Ok(s)
    }
}
