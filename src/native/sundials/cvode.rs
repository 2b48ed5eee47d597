//! CVODE (BDF or Adams, Newton iteration with a dense or band direct solver).

use super::check::{attach_direct_solver, c_value, call, counter, root_info, CounterFn, Package};
use super::drive::Stepper;
use super::owners::{AbsTolerance, Context, CvodeMemory, LinearSolver, Matrix, NewtonPackage};
use super::owners::{UserData, Vector};
use super::trampolines::{self, CallbackData, System};
use crate::solver::Shape;
use crate::solver::SolverError;
use crate::solver::{JacobianMode, JacobianStructure, LinearSolverChoice, Method, OdeSystem};
use crate::solver::{SensitivityStats, SolverOptions, SolverStats};
use std::ffi::{c_int, c_long};
use sundials_sys as sys;

const PKG: Package = Package::Cvode;

/// CVODE with everything it uses. Fields in the order SUNDIALS frees them (Rust drops fields
/// in declaration order): integrator memory, linear solver, matrix, vectors, user data (which
/// the memory pointed to), context last.
#[derive(Debug)]
pub(super) struct CvodeSession<'a> {
    pub(super) mem: CvodeMemory,
    /// CVODES's forward sensitivities, when asked for.
    pub(super) sens: Option<super::cvodes::ForwardSensitivity>,
    /// CVODES's adjoint parts (quadrature, backward problem), when asked for: their
    /// vectors, matrix and linear solver outlive the memory, which frees the adjoint memory.
    pub(super) adjoint: Option<super::cvodes_adjoint::AdjointParts>,
    linear_solver: Option<LinearSolver>,
    matrix: Option<Matrix>,
    pub(super) y: Vector,
    atol: AbsTolerance,
    pub(super) data: UserData<'a>,
    pub(super) ctx: Context,
    nroots: usize,
}

impl<'a> CvodeSession<'a> {
    pub(super) fn new(
        model: &'a mut dyn OdeSystem,
        shape: Shape,
        t0: f64,
        y0: &[f64],
        options: &SolverOptions,
    ) -> Result<Self, SolverError> {
        let structure = shape.structure;
        let analytic = shape.jacobian && options.jacobian == JacobianMode::Analytic;
        let own_newton =
            shape.newton_solver && analytic && options.linear_solver == LinearSolverChoice::Auto;
        let nroots = shape.nroots;
        let lmm = match options.method {
            Method::Adams => sys::CV_ADAMS,
            _ => sys::CV_BDF,
        };
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let atol = AbsTolerance::new(&ctx, &options.atol)?;
        let data = UserData::new(CallbackData::with_shape(System::Ode(model), shape));
        let mem = CvodeMemory::new(lmm, &ctx)?;
        // Until here an early return drops the locals in reverse order of creation (user
        // data, vectors, context), which is SUNDIALS's order too. From here on every object
        // is a field, so an early return frees them in field order, like a normal end.
        let mut session = Self {
            mem,
            sens: None,
            adjoint: None,
            linear_solver: None,
            matrix: None,
            y,
            atol,
            data,
            ctx,
            nroots,
        };
        session.init(t0, options)?;
        if own_newton {
            session.attach_newton_solver(t0)?;
        } else {
            session.attach_linear_solver(t0, structure, analytic)?;
        }
        session.set_options(t0, options)?;
        Ok(session)
    }

    fn init(&mut self, t0: f64, options: &SolverOptions) -> Result<(), SolverError> {
        use sys::*;
        let (m, ud, y) = (self.mem.as_ptr(), self.data.as_ptr(), self.y.as_ptr());
        let d = &mut self.data;
        call!(
            d,
            PKG,
            t0,
            CVodeSetErrHandlerFn(m, Some(trampolines::error_handler), ud)
        )?;
        call!(d, PKG, t0, CVodeSetUserData(m, ud))?;
        call!(d, PKG, t0, CVodeInit(m, Some(trampolines::rhs), t0, y))?;
        match &self.atol {
            AbsTolerance::Scalar(a) => call!(d, PKG, t0, CVodeSStolerances(m, options.rtol, *a)),
            AbsTolerance::PerComponent(v) => {
                call!(d, PKG, t0, CVodeSVtolerances(m, options.rtol, v.as_ptr()))
            }
        }?;
        Ok(())
    }

    fn attach_linear_solver(
        &mut self,
        t0: f64,
        structure: JacobianStructure,
        analytic: bool,
    ) -> Result<(), SolverError> {
        use sys::*;
        attach_direct_solver!(self, y, structure, PKG, t0, CVodeSetLinearSolver)?;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        if analytic {
            call!(d, PKG, t0, CVodeSetJacFn(m, Some(trampolines::jacobian)))?;
        }
        Ok(())
    }

    /// The model's own Newton solver, as a matrix-embedded linear solver (no matrix).
    fn attach_newton_solver(&mut self, t0: f64) -> Result<(), SolverError> {
        let m = self.mem.as_ptr();
        let ls =
            self.linear_solver
                .insert(LinearSolver::embedded(&self.ctx, m, NewtonPackage::Cvode)?);
        let (d, ls) = (&mut self.data, ls.as_ptr());
        use sys::CVodeSetLinearSolver;
        call!(
            d,
            PKG,
            t0,
            CVodeSetLinearSolver(m, ls, std::ptr::null_mut())
        )
        .map(|_| ())
    }

    fn set_options(&mut self, t0: f64, options: &SolverOptions) -> Result<(), SolverError> {
        use sys::*;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let max_steps: c_long = c_value("max_steps", options.max_steps)?;
        call!(d, PKG, t0, CVodeSetMaxNumSteps(m, max_steps))?;
        if let Some(q) = options.max_order {
            call!(d, PKG, t0, CVodeSetMaxOrd(m, c_value("max_order", q)?))?;
        }
        if let Some(h) = options.initial_step {
            call!(d, PKG, t0, CVodeSetInitStep(m, h))?;
        }
        if let Some(h) = options.max_step {
            call!(d, PKG, t0, CVodeSetMaxStep(m, h))?;
        }
        if options.stability_limit_detection {
            call!(d, PKG, t0, CVodeSetStabLimDet(m, 1))?;
        }
        // The Newton settings CVODE shares with ARKStep (`validate` refuses the others).
        let implicit = &options.implicit;
        if let Some(k) = implicit.max_nonlin_iters {
            let k: c_int = c_value("implicit.max_nonlin_iters", k)?;
            call!(d, PKG, t0, CVodeSetMaxNonlinIters(m, k))?;
        }
        if let Some(c) = implicit.nonlin_conv_coef {
            call!(d, PKG, t0, CVodeSetNonlinConvCoef(m, c))?;
        }
        if let Some(k) = implicit.max_err_test_fails {
            let k: c_int = c_value("implicit.max_err_test_fails", k)?;
            call!(d, PKG, t0, CVodeSetMaxErrTestFails(m, k))?;
        }
        if let Some(k) = implicit.lsetup_frequency {
            let k: c_long = c_value("implicit.lsetup_frequency", k)?;
            call!(d, PKG, t0, CVodeSetLSetupFrequency(m, k))?;
        }
        if let Some(k) = implicit.jac_eval_frequency {
            let k: c_long = c_value("implicit.jac_eval_frequency", k)?;
            call!(d, PKG, t0, CVodeSetJacEvalFrequency(m, k))?;
        }
        if let Some(g) = implicit.delta_gamma_max {
            call!(d, PKG, t0, CVodeSetDeltaGammaMaxLSetup(m, g))?;
        }
        if self.nroots > 0 {
            let nroots: c_int = c_value("the number of root functions", self.nroots)?;
            call!(
                d,
                PKG,
                t0,
                CVodeRootInit(m, nroots, Some(trampolines::roots))
            )?;
        }
        Ok(())
    }
}

impl<'a> Stepper<'a> for CvodeSession<'a> {
    const PACKAGE: Package = PKG;
    const NAME: &'static str = "CVode";
    const ROOT_RETURN: c_int = sys::CV_ROOT_RETURN;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        // SAFETY: live memory and state vector; callbacks reach the model only through the
        // user-data pointer, and no Rust reference to it is held during the call.
        unsafe { sys::CVode(self.mem.as_ptr(), tout, self.y.as_ptr(), t, sys::CV_NORMAL) }
    }

    fn root_info(&mut self, t: f64) -> Result<Vec<c_int>, SolverError> {
        use sys::CVodeGetRootInfo;
        root_info!(self, PKG, t, CVodeGetRootInfo)
    }

    fn state(&self) -> &[f64] {
        self.y.as_slice()
    }

    fn data(&mut self) -> &mut UserData<'a> {
        &mut self.data
    }

    fn sensitivities(&mut self, t: f64) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        self.read_sensitivities(t)
    }

    fn sensitivity_stats(&mut self) -> Result<Option<SensitivityStats>, SolverError> {
        self.finish_sensitivities()
    }

    fn stats(&mut self) -> Result<SolverStats, SolverError> {
        let ls = self.linear_solver.as_ref();
        cvode_stats(self.mem.as_ptr(), &mut self.data, self.nroots, ls)
    }
}

/// The counters of the CVODE memory `m`: a session's, or a backward problem's (from
/// `CVodeGetAdjCVodeBmem`), with `nroots` root functions and, for a session with its own
/// Newton solver, that `linear_solver`'s counts.
pub(super) fn cvode_stats(
    m: *mut std::ffi::c_void,
    data: &mut UserData<'_>,
    nroots: usize,
    linear_solver: Option<&LinearSolver>,
) -> Result<SolverStats, SolverError> {
    use sys::*;
    let mut t = 0.0;
    call!(data, PKG, f64::NAN, CVodeGetCurrentTime(m, &mut t))?;
    let d = &mut *data;
    let mut count = |get: CounterFn, name| counter(m, get, name, PKG, t, d);
    let mut s = SolverStats {
        steps: count(CVodeGetNumSteps, "CVodeGetNumSteps")?,
        rhs_evals: count(CVodeGetNumRhsEvals, "CVodeGetNumRhsEvals")?,
        rhs_evals_jacobian: count(CVodeGetNumLinRhsEvals, "CVodeGetNumLinRhsEvals")?,
        jac_evals: count(CVodeGetNumJacEvals, "CVodeGetNumJacEvals")?,
        lin_setups: count(CVodeGetNumLinSolvSetups, "CVodeGetNumLinSolvSetups")?,
        nonlin_iters: count(CVodeGetNumNonlinSolvIters, "CVodeGetNumNonlinSolvIters")?,
        nonlin_conv_fails: count(
            CVodeGetNumNonlinSolvConvFails,
            "CVodeGetNumNonlinSolvConvFails",
        )?,
        err_test_fails: count(CVodeGetNumErrTestFails, "CVodeGetNumErrTestFails")?,
        stab_lim_order_reductions: count(
            CVodeGetNumStabLimOrderReds,
            "CVodeGetNumStabLimOrderReds",
        )?,
        current_time: t,
        ..SolverStats::default()
    };
    if nroots > 0 {
        s.root_evals = count(CVodeGetNumGEvals, "CVodeGetNumGEvals")?;
    }
    if let Some(ls) = linear_solver {
        ls.add_newton_counts(&mut s);
    }
    // A failed attempt failed its error test or its nonlinear solve ("NLS step fails",
    // not the solver's convergence failures "NLS fails", of which a step may have several).
    s.nonlin_step_fails = count(CVodeGetNumStepSolveFails, "CVodeGetNumStepSolveFails")?;
    s.step_attempts = s.steps + s.err_test_fails + s.nonlin_step_fails;
    let d = &mut *data;
    call!(d, PKG, t, CVodeGetLastOrder(m, &mut s.last_order))?;
    call!(d, PKG, t, CVodeGetLastStep(m, &mut s.last_step))?;
    call!(d, PKG, t, CVodeGetActualInitStep(m, &mut s.initial_step))?;
    Ok(s)
}
