//! ARKODE's ERKStep (explicit Runge–Kutta with an embedded error estimate).

use super::check::{c_value, call, counter, root_info, CounterFn, Package};
use super::drive::Stepper;
use super::owners::{AbsTolerance, Context, ErkMemory, UserData, Vector};
use super::raw;
use super::trampolines::{self, CallbackData, System};
use crate::solver::Shape;
use crate::solver::{ErkTable, OdeSystem, SolverError, SolverOptions, SolverStats};
use std::ffi::{c_int, c_long};
use std::ptr;

const PKG: Package = Package::Arkode;

/// ERKStep with everything it uses. Fields in the order SUNDIALS frees them (Rust drops
/// fields in declaration order): integrator memory, vectors, user data, context last.
#[derive(Debug)]
pub(super) struct ErkSession<'a> {
    mem: ErkMemory,
    y: Vector,
    atol: AbsTolerance,
    data: UserData<'a>,
    _ctx: Context,
    nroots: usize,
}

impl<'a> ErkSession<'a> {
    pub(super) fn new(
        model: &'a mut dyn OdeSystem,
        shape: Shape,
        t0: f64,
        y0: &[f64],
        options: &SolverOptions,
        table: ErkTable,
    ) -> Result<Self, SolverError> {
        let nroots = shape.nroots;
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let atol = AbsTolerance::new(&ctx, &options.atol)?;
        let data = UserData::new(CallbackData::with_shape(System::Ode(model), shape));
        let mem = ErkMemory::new(Some(trampolines::rhs), t0, &y, &ctx)?;
        // Until here an early return drops the locals in reverse order of creation (user
        // data, vectors, context), which is SUNDIALS's order too. From here on every object
        // is a field, so an early return frees them in field order, like a normal end.
        let mut session = Self {
            mem,
            y,
            atol,
            data,
            _ctx: ctx,
            nroots,
        };
        session.set_options(t0, options, table)?;
        Ok(session)
    }

    fn set_options(
        &mut self,
        t0: f64,
        options: &SolverOptions,
        table: ErkTable,
    ) -> Result<(), SolverError> {
        use raw::*;
        let (m, ud, d) = (self.mem.as_ptr(), self.data.as_ptr(), &mut self.data);
        call!(
            d,
            PKG,
            t0,
            ERKStepSetErrHandlerFn(m, Some(trampolines::error_handler), ud)
        )?;
        call!(d, PKG, t0, ERKStepSetUserData(m, ud))?;
        match &self.atol {
            AbsTolerance::Scalar(a) => call!(d, PKG, t0, ERKStepSStolerances(m, options.rtol, *a)),
            AbsTolerance::PerComponent(v) => {
                call!(d, PKG, t0, ERKStepSVtolerances(m, options.rtol, v.as_ptr()))
            }
        }?;
        if table == ErkTable::DormandPrince {
            call!(
                d,
                PKG,
                t0,
                ERKStepSetTableNum(m, ARKODE_DORMAND_PRINCE_7_4_5)
            )?;
        }
        let max_steps: c_long = c_value("max_steps", options.max_steps)?;
        call!(d, PKG, t0, ERKStepSetMaxNumSteps(m, max_steps))?;
        if let Some(h) = options.initial_step {
            call!(d, PKG, t0, ERKStepSetInitStep(m, h))?;
        }
        if let Some(h) = options.max_step {
            call!(d, PKG, t0, ERKStepSetMaxStep(m, h))?;
        }
        if self.nroots > 0 {
            let nroots: c_int = c_value("the number of root functions", self.nroots)?;
            call!(
                d,
                PKG,
                t0,
                ERKStepRootInit(m, nroots, Some(trampolines::roots))
            )?;
        }
        Ok(())
    }
}

impl<'a> Stepper<'a> for ErkSession<'a> {
    const PACKAGE: Package = PKG;
    const NAME: &'static str = "ERKStepEvolve";
    const ROOT_RETURN: c_int = raw::ARK_ROOT_RETURN as c_int;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        // SAFETY: as for CVode: live memory and vector, no Rust reference to the user data
        // held during the call.
        unsafe {
            raw::ERKStepEvolve(
                self.mem.as_ptr(),
                tout,
                self.y.as_ptr(),
                t,
                raw::ARK_NORMAL as c_int,
            )
        }
    }

    fn root_info(&mut self, t: f64) -> Result<Vec<c_int>, SolverError> {
        use raw::ERKStepGetRootInfo;
        root_info!(self, PKG, t, ERKStepGetRootInfo)
    }

    fn state(&self) -> &[f64] {
        self.y.as_slice()
    }

    fn data(&mut self) -> &mut UserData<'a> {
        &mut self.data
    }

    fn stats(&mut self) -> Result<SolverStats, SolverError> {
        use raw::*;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let mut t = 0.0;
        call!(d, PKG, f64::NAN, ERKStepGetCurrentTime(m, &mut t))?;
        let mut count = |get: CounterFn, name| counter(m, get, name, PKG, t, d);
        let mut s = SolverStats {
            steps: count(ERKStepGetNumSteps, "ERKStepGetNumSteps")?,
            step_attempts: count(ERKStepGetNumStepAttempts, "ERKStepGetNumStepAttempts")?,
            rhs_evals: count(ERKStepGetNumRhsEvals, "ERKStepGetNumRhsEvals")?,
            err_test_fails: count(ERKStepGetNumErrTestFails, "ERKStepGetNumErrTestFails")?,
            current_time: t,
            ..SolverStats::default()
        };
        if self.nroots > 0 {
            s.root_evals = count(ERKStepGetNumGEvals, "ERKStepGetNumGEvals")?;
        }
        let d = &mut self.data;
        call!(d, PKG, t, ERKStepGetLastStep(m, &mut s.last_step))?;
        call!(d, PKG, t, ERKStepGetActualInitStep(m, &mut s.initial_step))?;
        let mut table: ARKodeButcherTable = ptr::null_mut();
        call!(d, PKG, t, ERKStepGetCurrentButcherTable(m, &mut table))?;
        if !table.is_null() {
            // SAFETY: ERKStep returned its own live table; we only read its order field.
            s.last_order = unsafe { (*table).q };
        }
        Ok(s)
    }
}
