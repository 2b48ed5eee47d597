//! IDAS's forward sensitivities on an IDA session: the sensitivity residual's trampoline,
//! the setup, the consistent initial sensitivities, the read-out of `s_i` and `s_i'` and the
//! counters. The parameters IDAS perturbs for its difference quotients reach the system as
//! CVODES's do ([`super::sensitivity`]).

use super::check::{call, counter, Package};
use super::ida::IdaSession;
use super::sensitivity::{self as shared, sensitivity_settings, SensCounters, SensVectors};
use super::trampolines::{gone, vector, vector_mut, with_data};
use crate::solver::{ModelError, SensitivityMethod, SensitivityOptions, SensitivitySetup};
use crate::solver::{SensitivityStats, SolverError};
use std::ffi::{c_int, c_void};
use sundials_sys as sys;

const PKG: Package = Package::Ida;

/// The forward sensitivities of an IDA session: `s_i` and `s_i'` as IDAS returns them.
#[derive(Debug)]
pub(super) struct DaeSensitivity {
    s: SensVectors,
    sp: SensVectors,
    method: SensitivityMethod,
}

/// `IDASensResFn`: `rS_i = (∂F/∂y) yS_i + (∂F/∂y') ypS_i + ∂F/∂p_i` for all `Ns`
/// sensitivities, through the system's [`DaeSensitivityResidual`](crate::solver::DaeSensitivityResidual)
/// one at a time.
#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn sensitivity_residual(
    ns: c_int,
    t: sys::realtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    yys: *mut sys::N_Vector,
    yps: *mut sys::N_Vector,
    rrs: *mut sys::N_Vector,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: user_data is our CallbackData (registered with IDASetUserData); yy, yp, rr and
    // the `Ns` vectors of each of yyS, ypS and rrS (arrays IDAS owns, checked for NULL) are
    // distinct live serial vectors IDAS does not touch during the callback.
    unsafe {
        with_data(user_data, -1, |data| {
            // The indices move out of the callback data for the call (no allocation) and
            // come back after it: `guard` catches every panic, so they always do.
            let params = data
                .sens
                .as_mut()
                .map(|s| std::mem::take(&mut s.params))
                .unwrap_or_default();
            let code = data.guard("sensitivity residual", t, |system, n, _| {
                let count = usize::try_from(ns).unwrap_or(usize::MAX);
                if count > params.len() || yys.is_null() || yps.is_null() || rrs.is_null() {
                    return Err(ModelError::fatal(format!(
                        "IDAS asked for {ns} sensitivities of {}",
                        params.len()
                    )));
                }
                let (y, yp) = (vector(yy, n, "y")?, vector(yp, n, "y'")?);
                let r = vector(rr, n, "F(t, y, y')")?;
                for (k, &param) in params.iter().enumerate().take(count) {
                    let s = vector(*yys.add(k), n, "yS")?;
                    let sp = vector(*yps.add(k), n, "ypS")?;
                    let rs = vector_mut(*rrs.add(k), n, "resS")?;
                    let res = system
                        .dae(n)?
                        .exact_sensitivity_residual()
                        .ok_or_else(|| gone("its exact sensitivity residual"))?;
                    res.sensitivity_residual(t, y, yp, r, param, s, sp, rs)?;
                }
                Ok(())
            });
            if let Some(s) = data.sens.as_mut() {
                s.params = params;
            }
            code
        })
    }
}

impl IdaSession<'_> {
    /// Activates IDAS's forward sensitivities (after `IDAInit`, before `IDACalcIC` and
    /// stepping).
    pub(super) fn init_sensitivities(
        &mut self,
        t0: f64,
        options: &SensitivityOptions,
        setup: SensitivitySetup,
    ) -> Result<(), SolverError> {
        use sys::*;
        let ism = match options.method {
            SensitivityMethod::Simultaneous => IDA_SIMULTANEOUS,
            SensitivityMethod::Staggered => IDA_STAGGERED,
            SensitivityMethod::Staggered1 => {
                return Err(SolverError::Input(
                    "IDAS has no staggered-1 corrector (Staggered1 is CVODES's only)".into(),
                ))
            }
        };
        let mut s = SensVectors::new(&self.ctx, &setup.initial)?;
        let mut sp = SensVectors::new(&self.ctx, &setup.initial_derivative)?;
        let res: IDASensResFn = setup.exact.then_some(sensitivity_residual as _);
        let mut params = shared::install(&mut self.data, &setup)?;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let (ys, yps) = (s.as_mut_ptr(), sp.as_mut_ptr());
        call!(d, PKG, t0, IDASensInit(m, params.count, ism, res, ys, yps))?;
        sensitivity_settings!(
            d,
            PKG,
            t0,
            m,
            options,
            params,
            [
                IDASensEEtolerances,
                IDASensSStolerances,
                IDASetSensErrCon,
                IDASetSensParams,
                IDASetSensDQMethod
            ],
            (IDA_CENTERED, IDA_FORWARD)
        );
        self.sens = Some(DaeSensitivity {
            s,
            sp,
            method: options.method,
        });
        Ok(())
    }

    /// After `IDACalcIC`: the corrected `s_i(t0)` and `s_i'(t0)` into the session's vectors
    /// (`IDAGetSensConsistentIC`), which outputs at t0 show.
    pub(super) fn consistent_sensitivities(&mut self, t0: f64) -> Result<(), SolverError> {
        let Some(sens) = self.sens.as_mut() else {
            return Ok(());
        };
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let (ys, yps) = (sens.s.as_mut_ptr(), sens.sp.as_mut_ptr());
        use sys::IDAGetSensConsistentIC;
        call!(d, PKG, t0, IDAGetSensConsistentIC(m, ys, yps))?;
        Ok(())
    }

    /// `s_i` (`k` = 0) or `s_i'` (`k` = 1) at `t`, the time IDAS last returned
    /// (`IDAGetSensDky`); before the first step, the initial ones. None without
    /// sensitivities.
    pub(super) fn read_sensitivities(
        &mut self,
        t: f64,
        k: c_int,
    ) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        use sys::{IDAGetNumSteps, IDAGetSensDky};
        let Some(sens) = self.sens.as_mut() else {
            return Ok(None);
        };
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let v = if k == 0 { &mut sens.s } else { &mut sens.sp };
        if counter(m, IDAGetNumSteps, "IDAGetNumSteps", PKG, t, d)? > 0 {
            call!(d, PKG, t, IDAGetSensDky(m, t, k, v.as_mut_ptr()))?;
        }
        Ok(Some(v.values()))
    }

    /// The sensitivities' counters, and the system's own parameter values set back.
    pub(super) fn finish_sensitivities(&mut self) -> Result<Option<SensitivityStats>, SolverError> {
        use sys::*;
        let Some(sens) = self.sens.as_ref() else {
            return Ok(None);
        };
        let staggered = sens.method != SensitivityMethod::Simultaneous;
        shared::restore_parameters(&mut self.data)?;
        const COUNTERS: SensCounters = [
            (IDAGetSensNumResEvals, "IDAGetSensNumResEvals"),
            (IDAGetNumResEvalsSens, "IDAGetNumResEvalsSens"),
            (IDAGetSensNumErrTestFails, "IDAGetSensNumErrTestFails"),
            (IDAGetSensNumLinSolvSetups, "IDAGetSensNumLinSolvSetups"),
            (IDAGetSensNumNonlinSolvIters, "IDAGetSensNumNonlinSolvIters"),
            (
                IDAGetSensNumNonlinSolvConvFails,
                "IDAGetSensNumNonlinSolvConvFails",
            ),
            (IDAGetNumStepSensSolveFails, "IDAGetNumStepSensSolveFails"),
        ];
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        shared::read_counters(m, &COUNTERS, staggered, PKG, d).map(Some)
    }
}
