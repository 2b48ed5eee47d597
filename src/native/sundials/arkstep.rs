//! ARKODE's ARKStep: diagonally implicit (DIRK) or implicit–explicit (ARK) Runge–Kutta, with
//! Newton iteration and a dense or band direct solver.

use super::check::{attach_direct_solver, c_value, call, counter, root_info, CounterFn, Package};
use super::drive::Stepper;
use super::owners::{AbsTolerance, ArkMemory, Context, LinearSolver, Matrix, NewtonPackage};
use super::owners::{UserData, Vector};
use super::raw;
use super::trampolines::{self, CallbackData, System};
use crate::solver::Shape;
use crate::solver::SolverError;
use crate::solver::{DirkTable, ImexTable, Interpolant, JacobianMode, Method, OdeSystem};
use crate::solver::{LinearSolverChoice, SolverOptions, SolverStats};
use std::ffi::{c_int, c_long};
use std::ptr;

const PKG: Package = Package::Arkode;

/// ARKODE's number of a DIRK table (they are numbered consecutively in `DirkTable::ALL`'s
/// order from `ARKODE_MIN_DIRK_NUM`; `tests.rs` checks each against its loaded table).
pub(super) fn dirk_id(table: DirkTable) -> Result<raw::ARKODE_DIRKTableID, SolverError> {
    let offset: raw::ARKODE_DIRKTableID = c_value("the DIRK table index", table.index())?;
    Ok(raw::ARKODE_MIN_DIRK_NUM + offset)
}

/// ARKODE's numbers of an IMEX pair's implicit and explicit tables.
pub(super) fn imex_ids(
    pair: ImexTable,
) -> Result<(raw::ARKODE_DIRKTableID, raw::ARKODE_ERKTableID), SolverError> {
    let erk = match pair {
        ImexTable::Ark324 => raw::ARKODE_ARK324L2SA_ERK_4_2_3,
        ImexTable::Ark436 => raw::ARKODE_ARK436L2SA_ERK_6_3_4,
        ImexTable::Ark548 => raw::ARKODE_ARK548L2SA_ERK_8_4_5,
    };
    Ok((dirk_id(pair.implicit())?, erk))
}

/// ARKStep with everything it uses. Fields in the order SUNDIALS frees them (Rust drops
/// fields in declaration order): integrator memory, linear solver, matrix, vectors, user data
/// (which the memory pointed to), context last.
#[derive(Debug)]
pub(super) struct ArkSession<'a> {
    mem: ArkMemory,
    linear_solver: Option<LinearSolver>,
    matrix: Option<Matrix>,
    y: Vector,
    atol: AbsTolerance,
    data: UserData<'a>,
    ctx: Context,
    nroots: usize,
}

impl<'a> ArkSession<'a> {
    /// `options.method` must be [`Method::Dirk`] or [`Method::Imex`] (the latter with a
    /// system that has a split; `solve` checks both).
    pub(super) fn new(
        model: &'a mut dyn OdeSystem,
        shape: Shape,
        t0: f64,
        y0: &[f64],
        options: &SolverOptions,
    ) -> Result<Self, SolverError> {
        let structure = shape.structure;
        let analytic = options.jacobian == JacobianMode::Analytic;
        let (fe, fi, jac, tables): (raw::ARKRhsFn, raw::ARKRhsFn, raw::ARKLsJacFn, _) =
            match options.method {
                Method::Dirk(table) => (
                    None,
                    Some(trampolines::rhs),
                    (analytic && shape.jacobian).then_some(trampolines::jacobian as _),
                    (dirk_id(table)?, raw::ARKODE_ERK_NONE),
                ),
                Method::Imex(pair) => (
                    Some(trampolines::rhs_explicit),
                    Some(trampolines::rhs_implicit),
                    (analytic && shape.implicit_jacobian)
                        .then_some(trampolines::jacobian_implicit as _),
                    imex_ids(pair)?,
                ),
                other => {
                    return Err(SolverError::Input(format!(
                        "method {other:?} does not run on ARKStep"
                    )))
                }
            };
        // The model's own Newton solver serves the fully implicit tables (the Newton matrix
        // is I − γ ∂f/∂y there; with IMEX it would be of f_I only).
        let own_newton = matches!(options.method, Method::Dirk(_))
            && analytic
            && shape.newton_solver
            && options.linear_solver == LinearSolverChoice::Auto;
        let nroots = shape.nroots;
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let atol = AbsTolerance::new(&ctx, &options.atol)?;
        let data = UserData::new(CallbackData::with_shape(System::Ode(model), shape));
        let mem = ArkMemory::new(fe, fi, t0, &y, &ctx)?;
        // Until here an early return drops the locals in reverse order of creation (user
        // data, vectors, context), which is SUNDIALS's order too. From here on every object
        // is a field, so an early return frees them in field order, like a normal end.
        let mut session = Self {
            mem,
            linear_solver: None,
            matrix: None,
            y,
            atol,
            data,
            ctx,
            nroots,
        };
        // ARKStepCreate initialised the stepper under SUNDIALS's default error handler: ours
        // is installed first and the initialisation run again under it.
        session.init_with_error_handler(fe, fi, t0)?;
        session.set_options(t0, options, tables)?;
        use raw::*;
        if own_newton {
            let m = session.mem.as_ptr();
            let ls = session.linear_solver.insert(LinearSolver::embedded(
                &session.ctx,
                m,
                NewtonPackage::ArkStep,
            )?);
            let d = &mut session.data;
            call!(
                d,
                PKG,
                t0,
                ARKStepSetLinearSolver(m, ls.as_ptr(), std::ptr::null_mut())
            )?;
        } else {
            attach_direct_solver!(session, y, structure, PKG, t0, ARKStepSetLinearSolver)?;
        }
        let (m, d) = (session.mem.as_ptr(), &mut session.data);
        if jac.is_some() && !own_newton {
            call!(d, PKG, t0, ARKStepSetJacFn(m, jac))?;
        }
        // The linear-solver interface's settings (after ARKStepSetLinearSolver).
        let implicit = &options.implicit;
        // A single Newton iteration is exact Newton only on a current Jacobian.
        let linear = implicit.linear == Some(true);
        let jac_every = implicit.jac_eval_frequency.or(linear.then_some(1));
        if let Some(k) = jac_every {
            let k: c_long = c_value("implicit.jac_eval_frequency", k)?;
            call!(d, PKG, t0, ARKStepSetJacEvalFrequency(m, k))?;
        }
        Ok(session)
    }

    /// Installs the error handler (which keeps SUNDIALS's messages for the error), then
    /// initialises the stepper again (`ARKStepReInit`, before any option is set): what
    /// `ARKStepCreate`'s own initialisation reported went to SUNDIALS's default handler.
    pub(super) fn init_with_error_handler(
        &mut self,
        fe: raw::ARKRhsFn,
        fi: raw::ARKRhsFn,
        t0: f64,
    ) -> Result<(), SolverError> {
        use raw::*;
        let (m, ud, y) = (self.mem.as_ptr(), self.data.as_ptr(), self.y.as_ptr());
        let d = &mut self.data;
        call!(
            d,
            PKG,
            t0,
            ARKStepSetErrHandlerFn(m, Some(trampolines::error_handler), ud)
        )?;
        call!(d, PKG, t0, ARKStepReInit(m, fe, fi, t0, y))?;
        Ok(())
    }

    fn set_options(
        &mut self,
        t0: f64,
        options: &SolverOptions,
        (itable, etable): (raw::ARKODE_DIRKTableID, raw::ARKODE_ERKTableID),
    ) -> Result<(), SolverError> {
        use raw::*;
        let (m, ud, d) = (self.mem.as_ptr(), self.data.as_ptr(), &mut self.data);
        call!(d, PKG, t0, ARKStepSetUserData(m, ud))?;
        call!(d, PKG, t0, ARKStepSetTableNum(m, itable, etable))?;
        if let Some(h) = options.initial_step {
            call!(d, PKG, t0, ARKStepSetInitStep(m, h))?;
        }
        if let Some(h) = options.max_step {
            call!(d, PKG, t0, ARKStepSetMaxStep(m, h))?;
        }
        let implicit = &options.implicit;
        if let Some(k) = implicit.max_err_test_fails {
            let k: c_int = c_value("implicit.max_err_test_fails", k)?;
            call!(d, PKG, t0, ARKStepSetMaxErrTestFails(m, k))?;
        }
        if let Some(k) = implicit.max_nonlin_iters {
            let k: c_int = c_value("implicit.max_nonlin_iters", k)?;
            call!(d, PKG, t0, ARKStepSetMaxNonlinIters(m, k))?;
        }
        if let Some(c) = implicit.nonlin_conv_coef {
            call!(d, PKG, t0, ARKStepSetNonlinConvCoef(m, c))?;
        }
        let max_steps: c_long = c_value("max_steps", options.max_steps)?;
        call!(d, PKG, t0, ARKStepSetMaxNumSteps(m, max_steps))?;
        if let Some(p) = implicit.predictor {
            let p: c_int = c_value("implicit.predictor", p)?;
            call!(d, PKG, t0, ARKStepSetPredictorMethod(m, p))?;
        }
        if let Some(k) = implicit.lsetup_frequency {
            let k: c_int = c_value("implicit.lsetup_frequency", k)?;
            call!(d, PKG, t0, ARKStepSetLSetupFrequency(m, k))?;
        }
        if let Some(g) = implicit.delta_gamma_max {
            call!(d, PKG, t0, ARKStepSetDeltaGammaMax(m, g))?;
        }
        if implicit.linear == Some(true) {
            // The Jacobian "time-independent": ARKODE sets the Newton matrix up when γ = h a_ii
            // changes (its threshold becomes 100 ε), not at every stage (timedepend = 1
            // would set up, and with the Jacobian current re-evaluate, at all seven stages
            // of ARK548's step). ARKODE keeps h when the controller's change is within its
            // fixed-step bounds ([1, 1.5] by default), which would leave the matrix, and the
            // one iteration, on an old Jacobian: bounds [1, 1] make every step's h its own,
            // so each step sets up once on its own Jacobian.
            call!(d, PKG, t0, ARKStepSetLinear(m, 0))?;
            call!(d, PKG, t0, ARKStepSetFixedStepBounds(m, 1.0, 1.0))?;
        }
        if let Some(deduce) = implicit.deduce_implicit_rhs {
            call!(
                d,
                PKG,
                t0,
                ARKStepSetDeduceImplicitRhs(m, c_int::from(deduce))
            )?;
        }
        if let Some(kind) = implicit.interpolant {
            let itype = match kind {
                Interpolant::Hermite => ARK_INTERP_HERMITE,
                Interpolant::Lagrange => ARK_INTERP_LAGRANGE,
            };
            let itype: c_int = c_value("implicit.interpolant", itype)?;
            call!(d, PKG, t0, ARKStepSetInterpolantType(m, itype))?;
        }
        match &self.atol {
            AbsTolerance::Scalar(a) => call!(d, PKG, t0, ARKStepSStolerances(m, options.rtol, *a)),
            AbsTolerance::PerComponent(v) => {
                call!(d, PKG, t0, ARKStepSVtolerances(m, options.rtol, v.as_ptr()))
            }
        }?;
        if self.nroots > 0 {
            let nroots: c_int = c_value("the number of root functions", self.nroots)?;
            call!(
                d,
                PKG,
                t0,
                ARKStepRootInit(m, nroots, Some(trampolines::roots))
            )?;
        }
        Ok(())
    }
}

impl<'a> Stepper<'a> for ArkSession<'a> {
    const PACKAGE: Package = PKG;
    const NAME: &'static str = "ARKStepEvolve";
    const ROOT_RETURN: c_int = raw::ARK_ROOT_RETURN as c_int;

    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int {
        // SAFETY: as for CVode: live memory and vector, no Rust reference to the user data
        // held during the call.
        unsafe {
            raw::ARKStepEvolve(
                self.mem.as_ptr(),
                tout,
                self.y.as_ptr(),
                t,
                raw::ARK_NORMAL as c_int,
            )
        }
    }

    fn root_info(&mut self, t: f64) -> Result<Vec<c_int>, SolverError> {
        use raw::ARKStepGetRootInfo;
        root_info!(self, PKG, t, ARKStepGetRootInfo)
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
        call!(d, PKG, f64::NAN, ARKStepGetCurrentTime(m, &mut t))?;
        let mut count = |get: CounterFn, name| counter(m, get, name, PKG, t, d);
        let mut s = SolverStats {
            steps: count(ARKStepGetNumSteps, "ARKStepGetNumSteps")?,
            step_attempts: count(ARKStepGetNumStepAttempts, "ARKStepGetNumStepAttempts")?,
            rhs_evals_jacobian: count(ARKStepGetNumLinRhsEvals, "ARKStepGetNumLinRhsEvals")?,
            jac_evals: count(ARKStepGetNumJacEvals, "ARKStepGetNumJacEvals")?,
            lin_setups: count(ARKStepGetNumLinSolvSetups, "ARKStepGetNumLinSolvSetups")?,
            nonlin_iters: count(ARKStepGetNumNonlinSolvIters, "ARKStepGetNumNonlinSolvIters")?,
            nonlin_conv_fails: count(
                ARKStepGetNumNonlinSolvConvFails,
                "ARKStepGetNumNonlinSolvConvFails",
            )?,
            nonlin_step_fails: count(ARKStepGetNumStepSolveFails, "ARKStepGetNumStepSolveFails")?,
            err_test_fails: count(ARKStepGetNumErrTestFails, "ARKStepGetNumErrTestFails")?,
            current_time: t,
            ..SolverStats::default()
        };
        if self.nroots > 0 {
            s.root_evals = count(ARKStepGetNumGEvals, "ARKStepGetNumGEvals")?;
        }
        if let Some(ls) = &self.linear_solver {
            ls.add_newton_counts(&mut s);
        }
        let d = &mut self.data;
        let (mut fe, mut fi): (c_long, c_long) = (0, 0);
        call!(d, PKG, t, ARKStepGetNumRhsEvals(m, &mut fe, &mut fi))?;
        s.rhs_evals_implicit = u64::try_from(fi).unwrap_or(0);
        s.rhs_evals = u64::try_from(fe).unwrap_or(0) + s.rhs_evals_implicit;
        call!(d, PKG, t, ARKStepGetLastStep(m, &mut s.last_step))?;
        call!(d, PKG, t, ARKStepGetActualInitStep(m, &mut s.initial_step))?;
        let (mut bi, mut be): (ARKodeButcherTable, ARKodeButcherTable) =
            (ptr::null_mut(), ptr::null_mut());
        call!(
            d,
            PKG,
            t,
            ARKStepGetCurrentButcherTables(m, &mut bi, &mut be)
        )?;
        let table = if bi.is_null() { be } else { bi };
        if !table.is_null() {
            // SAFETY: ARKStep returned its own live table; we only read its order field.
            s.last_order = unsafe { (*table).q };
        }
        Ok(s)
    }
}
