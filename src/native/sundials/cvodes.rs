//! CVODES's forward sensitivities on a CVODE session: the sensitivity right-hand side's
//! trampoline, the parameters CVODES perturbs for its difference quotients, the setup, the
//! read-out of `s_i` and the counters.

use super::check::{c_value, call, counter, CounterFn, Package};
use super::cvode::CvodeSession;
use super::owners::Vector;
use super::trampolines::{gone, vector, vector_mut, with_data, System};
use crate::solver::{ModelError, SensitivityMethod, SensitivityOptions, SensitivityRhsMode};
use crate::solver::{SensitivitySetup, SensitivityStats, SensitivityTolerances, SolverError};
use std::cell::Cell;
use std::ffi::{c_int, c_long, c_void};
use sundials_sys as sys;

const PKG: Package = Package::Cvode;

/// The sensitivities' part of the callback data.
pub(super) struct SensData {
    /// The system's parameter index of each sensitivity (CVODES's `plist`).
    pub(super) params: Vec<usize>,
    /// For difference quotients: CVODES's `p`, which it perturbs in place between callbacks
    /// (cells: written through the pointer CVODES holds while Rust holds shared views), and
    /// a copy handed to the system before each callback.
    values: Option<(PerturbedValues, Vec<f64>)>,
}

/// CVODES's `p`: the parameter values it perturbs in place.
type PerturbedValues = Box<[Cell<f64>]>;

/// Hands CVODES's current parameter values to the system before a callback (difference
/// quotients only; a no-op otherwise).
pub(super) fn push_parameters(
    sens: &mut Option<SensData>,
    system: &mut System<'_>,
    n: usize,
) -> Result<(), ModelError> {
    let Some((cells, copy)) = sens.as_mut().and_then(|s| s.values.as_mut()) else {
        return Ok(());
    };
    for (c, v) in cells.iter().zip(copy.iter_mut()) {
        *v = c.get();
    }
    system
        .ode(n)?
        .parameters()
        .ok_or_else(|| gone("its parameters"))?
        .set_param_values(copy)
}

/// The forward sensitivities of a CVODE session: `s_i` as CVODES returns them.
#[derive(Debug)]
pub(super) struct ForwardSensitivity {
    vectors: Vec<Vector>,
    pointers: Vec<sys::N_Vector>,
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
            let param = data
                .sens
                .as_ref()
                .and_then(|s| s.params.get(usize::try_from(is).ok()?).copied());
            data.guard("sensitivity right-hand side", t, |system, n, _| {
                let param = param.ok_or_else(|| {
                    ModelError::fatal(format!("CVODES asked for sensitivity {is} of {ns}"))
                })?;
                let (y, fy) = (vector(y, n, "y")?, vector(ydot, n, "ydot")?);
                let (s, sdot) = (vector(ys, n, "yS")?, vector_mut(ysdot, n, "ySdot")?);
                let rhs = system
                    .ode(n)?
                    .parameters()
                    .ok_or_else(|| gone("its parameters"))?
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
        let ns: c_int = c_value("the number of sensitivities", setup.params.len())?;
        let mut vectors = Vec::with_capacity(setup.initial.len());
        for s0 in &setup.initial {
            vectors.push(Vector::from_slice(&self.ctx, s0)?);
        }
        let mut pointers: Vec<N_Vector> = vectors.iter().map(Vector::as_ptr).collect();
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
        let values = (!setup.exact).then(|| {
            let cells: Box<[Cell<f64>]> = setup.values.iter().copied().map(Cell::new).collect();
            (cells, setup.values.clone())
        });
        let mut plist = Vec::with_capacity(setup.params.len());
        for &i in &setup.params {
            plist.push(c_value::<c_int, _>("a parameter index", i)?);
        }
        let mut pbar = setup.scales.clone();
        let d = self.data.get();
        d.sens = Some(SensData {
            params: setup.params.clone(),
            values,
        });
        // CVODES keeps `p` (it perturbs it in place) and copies `pbar` and `plist`.
        let p: *mut f64 = match d.sens.as_ref().and_then(|s| s.values.as_ref()) {
            Some((cells, _)) => Cell::as_ptr(&cells[0]),
            None => std::ptr::null_mut(),
        };
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let yss = pointers.as_mut_ptr();
        call!(d, PKG, t0, CVodeSensInit1(m, ns, ism, fs1, yss))?;
        match &options.tolerances {
            SensitivityTolerances::Estimated => call!(d, PKG, t0, CVodeSensEEtolerances(m))?,
            SensitivityTolerances::Scalar { rtol, atol } => {
                let mut atol = atol.clone();
                call!(
                    d,
                    PKG,
                    t0,
                    CVodeSensSStolerances(m, *rtol, atol.as_mut_ptr())
                )?
            }
        };
        let errcon = c_int::from(options.error_control);
        call!(d, PKG, t0, CVodeSetSensErrCon(m, errcon))?;
        let (pb, pl) = (pbar.as_mut_ptr(), plist.as_mut_ptr());
        call!(d, PKG, t0, CVodeSetSensParams(m, p, pb, pl))?;
        if let SensitivityRhsMode::DifferenceQuotient { centered, rho_max } = options.rhs {
            let kind = if centered { CV_CENTERED } else { CV_FORWARD };
            call!(d, PKG, t0, CVodeSetSensDQMethod(m, kind, rho_max))?;
        }
        self.sens = Some(ForwardSensitivity {
            vectors,
            pointers,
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
        let ys = sens.pointers.as_mut_ptr();
        use sys::CVodeGetSens;
        call!(d, PKG, t, CVodeGetSens(m, &mut tret, ys))?;
        Ok(Some(
            sens.vectors.iter().map(|v| v.as_slice().to_vec()).collect(),
        ))
    }

    /// The sensitivities' counters, and the system's own parameter values set back.
    pub(super) fn finish_sensitivities(&mut self) -> Result<Option<SensitivityStats>, SolverError> {
        use sys::*;
        let Some(sens) = self.sens.as_ref() else {
            return Ok(None);
        };
        let (method, ns) = (sens.method, sens.vectors.len());
        let t = f64::NAN;
        // After each quotient CVODES puts the parameter back, so the values it holds are the
        // system's own: handing them over once more restores the system.
        let d = self.data.get();
        let perturbed = d.sens.as_ref().is_some_and(|s| s.values.is_some());
        if perturbed && d.guard("parameters", t, |_, _, _| Ok(())) != 0 {
            let cause = d.failure.take().map_or_else(String::new, |f| f.cause);
            return Err(SolverError::Input(format!(
                "setting the system's parameters back failed: {cause}"
            )));
        }
        let (m, d) = (self.mem.as_ptr(), &mut self.data);
        let mut count = |get: CounterFn, name| counter(m, get, name, PKG, t, d);
        let mut s = SensitivityStats {
            sens_rhs_evals: count(CVodeGetSensNumRhsEvals, "CVodeGetSensNumRhsEvals")?,
            rhs_evals_for_sens: count(CVodeGetNumRhsEvalsSens, "CVodeGetNumRhsEvalsSens")?,
            err_test_fails: count(CVodeGetSensNumErrTestFails, "CVodeGetSensNumErrTestFails")?,
            lin_setups: count(CVodeGetSensNumLinSolvSetups, "CVodeGetSensNumLinSolvSetups")?,
            ..SensitivityStats::default()
        };
        if method == SensitivityMethod::Simultaneous {
            return Ok(Some(s));
        }
        s.nonlin_iters = count(
            CVodeGetSensNumNonlinSolvIters,
            "CVodeGetSensNumNonlinSolvIters",
        )?;
        s.nonlin_conv_fails = count(
            CVodeGetSensNumNonlinSolvConvFails,
            "CVodeGetSensNumNonlinSolvConvFails",
        )?;
        s.nonlin_step_fails = count(
            CVodeGetNumStepSensSolveFails,
            "CVodeGetNumStepSensSolveFails",
        )?;
        if method == SensitivityMethod::Staggered1 {
            let mut per = |get: CounterFn, name| -> Result<Vec<u64>, SolverError> {
                let mut v: Vec<c_long> = vec![0; ns];
                // SAFETY: a staggered-1 session's getter writes one long per sensitivity.
                let flag = unsafe { get(m, v.as_mut_ptr()) };
                super::check::check(flag, name, PKG, t, d)?;
                Ok(v.iter().map(|&x| u64::try_from(x).unwrap_or(0)).collect())
            };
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
