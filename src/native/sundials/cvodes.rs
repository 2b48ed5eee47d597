//! CVODES's forward sensitivities on a CVODE session: the sensitivity right-hand side's
//! trampoline, the parameters CVODES perturbs for its difference quotients, the setup, the
//! read-out of `s_i` and the counters.

use super::check::{call, Package};
use super::cvode::CvodeSession;
use super::sensitivity::{self as shared, sensitivity_settings, SensCounters, SensVectors};
use super::trampolines::{gone, vector, vector_mut, with_data};
use crate::solver::{SensitivityMethod, SensitivityOptions, SensitivitySetup};
use crate::solver::{SensitivityStats, SolverError};
use std::ffi::{c_int, c_void};
use sundials_sys as sys;

const PKG: Package = Package::Cvode;

/// The forward sensitivities of a CVODE session: `s_i` as CVODES returns them.
#[derive(Debug)]
pub(super) struct ForwardSensitivity {
    vectors: SensVectors,
    method: SensitivityMethod,
}

/// `CVSensRhs1Fn`: `ySdot = (∂f/∂y) yS + ∂f/∂p_i` for sensitivity `iS`.
#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn sensitivity_rhs1(
    ns: c_int,
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    is: c_int,
    ys: sys::N_Vector,
    ysdot: sys::N_Vector,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
) -> c_int {
    // SAFETY: user_data is our CallbackData (registered with CVodeSetUserData); y, ydot, yS
    // and ySdot are distinct live serial vectors CVODES does not touch during the callback.
    unsafe {
        with_data(user_data, -1, |data| {
            let param = shared::param_of(&data.sens, is, ns);
            data.guard("sensitivity right-hand side", t, |system, n, _| {
                let param = param?;
                let (y, fy) = (vector(y, n, "y")?, vector(ydot, n, "ydot")?);
                let (s, sdot) = (vector(ys, n, "yS")?, vector_mut(ysdot, n, "ySdot")?);
                let rhs = system
                    .parameters(n)?
                    .exact_rhs()
                    .ok_or_else(|| gone("its exact sensitivity right-hand side"))?;
                rhs.sensitivity_rhs(t, y, fy, param, s, sdot)
            })
        })
    }
}

impl CvodeSession<'_> {
    /// Activates CVODES's forward sensitivities (after `CVodeInit`, before stepping).
    pub(super) fn init_sensitivities(
        &mut self,
        t0: f64,
        options: &SensitivityOptions,
        setup: SensitivitySetup,
    ) -> Result<(), SolverError> {
        use sys::*;
        let mut vectors = SensVectors::new(&self.ctx, &setup.initial)?;
        let ism = match options.method {
            SensitivityMethod::Simultaneous => CV_SIMULTANEOUS,
            SensitivityMethod::Staggered => CV_STAGGERED,
            SensitivityMethod::Staggered1 => CV_STAGGERED1,
        };
        let fs1: CVSensRhs1Fn = if setup.exact {
            Some(sensitivity_rhs1)
        } else {
            None
        };
        let mut sp = shared::install(&mut self.data, &setup)?;
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let yss = vectors.as_mut_ptr();
        call!(d, PKG, t0, CVodeSensInit1(m, sp.count, ism, fs1, yss))?;
        sensitivity_settings!(
            d,
            PKG,
            t0,
            m,
            options,
            sp,
            [
                CVodeSensEEtolerances,
                CVodeSensSStolerances,
                CVodeSetSensErrCon,
                CVodeSetSensParams,
                CVodeSetSensDQMethod
            ],
            (CV_CENTERED, CV_FORWARD)
        );
        self.sens = Some(ForwardSensitivity {
            vectors,
            method: options.method,
        });
        Ok(())
    }

    /// `s_i` at the time the last step returned (`CVodeGetSens`); None without sensitivities.
    pub(super) fn read_sensitivities(
        &mut self,
        t: f64,
    ) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        let Some(sens) = self.sens.as_mut() else {
            return Ok(None);
        };
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let mut tret = 0.0;
        let ys = sens.vectors.as_mut_ptr();
        use sys::CVodeGetSens;
        call!(d, PKG, t, CVodeGetSens(m, &mut tret, ys))?;
        Ok(Some(sens.vectors.values()))
    }

    /// The sensitivities' counters, and the system's own parameter values set back.
    pub(super) fn finish_sensitivities(&mut self) -> Result<Option<SensitivityStats>, SolverError> {
        use sys::*;
        let Some(sens) = self.sens.as_ref() else {
            return Ok(None);
        };
        let (method, ns) = (sens.method, sens.vectors.len());
        shared::restore_parameters(&mut self.data)?;
        const COUNTERS: SensCounters = [
            (CVodeGetSensNumRhsEvals, "CVodeGetSensNumRhsEvals"),
            (CVodeGetNumRhsEvalsSens, "CVodeGetNumRhsEvalsSens"),
            (CVodeGetSensNumErrTestFails, "CVodeGetSensNumErrTestFails"),
            (CVodeGetSensNumLinSolvSetups, "CVodeGetSensNumLinSolvSetups"),
            (
                CVodeGetSensNumNonlinSolvIters,
                "CVodeGetSensNumNonlinSolvIters",
            ),
            (
                CVodeGetSensNumNonlinSolvConvFails,
                "CVodeGetSensNumNonlinSolvConvFails",
            ),
            (
                CVodeGetNumStepSensSolveFails,
                "CVodeGetNumStepSensSolveFails",
            ),
        ];
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let staggered = method != SensitivityMethod::Simultaneous;
        let mut s = shared::read_counters(m, &COUNTERS, staggered, PKG, d)?;
        if method == SensitivityMethod::Staggered1 {
            let mut per = |get, name| shared::per_sensitivity(m, get, name, ns, PKG, d);
            s.staggered1_nonlin_iters = per(
                CVodeGetStgrSensNumNonlinSolvIters,
                "CVodeGetStgrSensNumNonlinSolvIters",
            )?;
            s.staggered1_nonlin_conv_fails = per(
                CVodeGetStgrSensNumNonlinSolvConvFails,
                "CVodeGetStgrSensNumNonlinSolvConvFails",
            )?;
            s.staggered1_nonlin_step_fails = per(
                CVodeGetNumStepStgrSensSolveFails,
                "CVodeGetNumStepStgrSensSolveFails",
            )?;
        }
        Ok(Some(s))
    }
}
