//! IDA (variable-order BDF for DAEs `F(t, y, y') = 0`, Newton iteration with a dense or band
//! direct solver).

use super::check::{attach_direct_solver, c_value, call, counter, root_info, CounterFn, Package};
use super::dae_trampolines as trampolines;
use super::drive::Stepper;
use super::owners::{AbsTolerance, Context, IdaMemory, LinearSolver, Matrix};
use super::owners::{UserData, Vector};
use super::trampolines::{error_handler, CallbackData, System};
use crate::solver::Shape;
use crate::solver::{
    DaeOptions, DaeSystem, JacobianMode, SensitivityStats, SolverError, SolverStats,
};
use std::ffi::{c_int, c_long};
use sundials_sys as sys;

const PKG: Package = Package::Ida;

/// IDA with everything it uses. Fields in the order SUNDIALS frees them (Rust drops fields in
/// declaration order): integrator memory, linear solver, matrix, vectors, user data, context.
#[derive(Debug)]
pub(super) struct IdaSession<'a> {
    pub(super) mem: IdaMemory,
    /// IDAS's forward sensitivities, when asked for.
    pub(super) sens: Option<super::idas::DaeSensitivity>,
    linear_solver: Option<LinearSolver>,
    matrix: Option<Matrix>,
    y: Vector,
    yp: Vector,
    id: Option<Vector>,
    atol: AbsTolerance,
    pub(super) data: UserData<'a>,
    pub(super) ctx: Context,
    nroots: usize,
}

impl<'a> IdaSession<'a> {
    pub(super) fn new(
        model: &'a mut dyn DaeSystem,
        shape: Shape,
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        differential: Option<&[bool]>,
        options: &DaeOptions,
    ) -> Result<Self, SolverError> {
        let structure = shape.structure;
        let analytic = shape.jacobian && options.jacobian == JacobianMode::Analytic;
        let nroots = shape.nroots;
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let yp = Vector::from_slice(&ctx, yp0)?;
        let id = match differential {
            Some(d) => {
                let values: Vec<f64> = d.iter().map(|&x| if x { 1.0 } else { 0.0 }).collect();
                Some(Vector::from_slice(&ctx, &values)?)
            }
            None => None,
        };
        let atol = AbsTolerance::new(&ctx, &options.atol)?;
        let data = UserData::new(CallbackData::with_shape(System::Dae(model), shape));
        let mem = IdaMemory::new(&ctx)?;
        // Until here an early return drops the locals in reverse order of creation (user
        // data, vectors, context), which is SUNDIALS's order too. From here on every object
        // is a field, so an early return frees them in field order, like a normal end.
        let mut session = Self {
            mem,
            sens: None,
            linear_solver: None,
            matrix: None,
            y,
            yp,
            id,
            atol,
            data,
            ctx,
            nroots,
        };
        session.init(t0, options)?;
        use sys::*;
        attach_direct_solver!(session, y, structure, PKG, t0, IDASetLinearSolver)?;
        let (m, d) = (session.mem.as_ptr(), &mut session.data);
        if analytic {
            call!(d, PKG, t0, IDASetJacFn(m, Some(trampolines::dae_jacobian)))?;
        }
        session.set_options(t0, options)?;
        Ok(session)
    }

    /// `IDAInit`, tolerances and root functions, in `idaRoberts_dns.c`'s order.
    fn init(&mut self, t0: f64, options: &DaeOptions) -> Result<(), SolverError> {
        use sys::*;
        let (m, ud) = (self.mem.as_ptr(), self.data.as_ptr());
        let (y, yp, d) = (self.y.as_ptr(), self.yp.as_ptr(), &mut self.data);
        call!(d, PKG, t0, IDASetErrHandlerFn(m, Some(error_handler), ud))?;
        call!(d, PKG, t0, IDASetUserData(m, ud))?;
        call!(
            d,
            PKG,
            t0,
            IDAInit(m, Some(trampolines::residual), t0, y, yp)
        )?;
        match &self.atol {
            AbsTolerance::Scalar(a) => call!(d, PKG, t0, IDASStolerances(m, options.rtol, *a)),
            AbsTolerance::PerComponent(v) => {
                call!(d, PKG, t0, IDASVtolerances(m, options.rtol, v.as_ptr()))
            }
        }?;
        if self.nroots > 0 {
            let nroots: c_int = c_value("the number of root functions", self.nroots)?;
            call!(
                d,
                PKG,
                t0,
                IDARootInit(m, nroots, Some(trampolines::dae_roots))
            )?;
        }
        Ok(())
    }

    fn set_options(&mut self, t0: f64, options: &DaeOptions) -> Result<(), SolverError> {
        use sys::*;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let max_steps: c_long = c_value("max_steps", options.max_steps)?;
        call!(d, PKG, t0, IDASetMaxNumSteps(m, max_steps))?;
        if let Some(q) = options.max_order {
            call!(d, PKG, t0, IDASetMaxOrd(m, c_value("max_order", q)?))?;
        }
        if let Some(h) = options.initial_step {
            call!(d, PKG, t0, IDASetInitStep(m, h))?;
        }
        if let Some(h) = options.max_step {
            call!(d, PKG, t0, IDASetMaxStep(m, h))?;
        }
        if let Some(id) = &self.id {
            call!(d, PKG, t0, IDASetId(m, id.as_ptr()))?;
        }
        Ok(())
    }

    /// `IDACalcIC(IDA_YA_YDP_INIT)` towards `tout1`, then the corrected y and y' (and
    /// sensitivities) into the session's vectors (so that outputs at t0 see them).
    pub(super) fn consistent_initial_conditions(
        &mut self,
        t0: f64,
        tout1: f64,
    ) -> Result<(), SolverError> {
        use sys::*;
        let (m, y, yp) = (self.mem.as_ptr(), self.y.as_ptr(), self.yp.as_ptr());
        let d = &mut self.data;
        call!(d, PKG, t0, IDACalcIC(m, IDA_YA_YDP_INIT, tout1))?;
        call!(d, PKG, t0, IDAGetConsistentIC(m, y, yp))?;
        self.consistent_sensitivities(t0)
    }
}

impl<'a> Stepper<'a> for IdaSession<'a> {
    const PACKAGE: Package = PKG;
    const NAME: &'static str = "IDASolve";
    const ROOT_RETURN: c_int = sys::IDA_ROOT_RETURN;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        let (y, yp) = (self.y.as_ptr(), self.yp.as_ptr());
        // SAFETY: live memory and vectors; callbacks reach the model only through the
        // user-data pointer, and no Rust reference to it is held during the call.
        unsafe { sys::IDASolve(self.mem.as_ptr(), tout, t, y, yp, sys::IDA_NORMAL) }
    }

    fn root_info(&mut self, t: f64) -> Result<Vec<c_int>, SolverError> {
        use sys::IDAGetRootInfo;
        root_info!(self, PKG, t, IDAGetRootInfo)
    }

    fn state(&self) -> &[f64] {
        self.y.as_slice()
    }

    fn derivative(&self) -> Option<&[f64]> {
        Some(self.yp.as_slice())
    }

    fn data(&mut self) -> &mut UserData<'a> {
        &mut self.data
    }

    fn sensitivities(&mut self, t: f64) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        self.read_sensitivities(t, 0)
    }

    fn sensitivity_derivatives(&mut self, t: f64) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        self.read_sensitivities(t, 1)
    }

    fn sensitivity_stats(&mut self) -> Result<Option<SensitivityStats>, SolverError> {
        self.finish_sensitivities()
    }

    fn stats(&mut self) -> Result<SolverStats, SolverError> {
        use sys::*;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let mut t = 0.0;
        call!(d, PKG, f64::NAN, IDAGetCurrentTime(m, &mut t))?;
        let mut count = |get: CounterFn, name| counter(m, get, name, PKG, t, d);
        let mut s = SolverStats {
            steps: count(IDAGetNumSteps, "IDAGetNumSteps")?,
            rhs_evals: count(IDAGetNumResEvals, "IDAGetNumResEvals")?,
            rhs_evals_jacobian: count(IDAGetNumLinResEvals, "IDAGetNumLinResEvals")?,
            jac_evals: count(IDAGetNumJacEvals, "IDAGetNumJacEvals")?,
            lin_setups: count(IDAGetNumLinSolvSetups, "IDAGetNumLinSolvSetups")?,
            nonlin_iters: count(IDAGetNumNonlinSolvIters, "IDAGetNumNonlinSolvIters")?,
            nonlin_conv_fails: count(IDAGetNumNonlinSolvConvFails, "IDAGetNumNonlinSolvConvFails")?,
            nonlin_step_fails: count(IDAGetNumStepSolveFails, "IDAGetNumStepSolveFails")?,
            err_test_fails: count(IDAGetNumErrTestFails, "IDAGetNumErrTestFails")?,
            current_time: t,
            ..SolverStats::default()
        };
        if self.nroots > 0 {
            s.root_evals = count(IDAGetNumGEvals, "IDAGetNumGEvals")?;
        }
        s.step_attempts = s.steps + s.err_test_fails + s.nonlin_step_fails;
        let d = &mut self.data;
        call!(d, PKG, t, IDAGetLastOrder(m, &mut s.last_order))?;
        call!(d, PKG, t, IDAGetLastStep(m, &mut s.last_step))?;
        call!(d, PKG, t, IDAGetActualInitStep(m, &mut s.initial_step))?;
        call!(d, PKG, t, IDAGetCurrentStep(m, &mut s.current_step))?;
        call!(d, PKG, t, IDAGetCurrentOrder(m, &mut s.current_order))?;
        s.ic_backtracks = counter(m, IDAGetNumBacktrackOps, "IDAGetNumBacktrackOps", PKG, t, d)?;
        Ok(s)
    }
}
