//! The output loop the integrators share.

use super::check::{check, Package};
use super::owners::UserData;
use crate::solver::SolverStats;
use crate::solver::{RootEvent, Sensitivities, SensitivityStats, Solution, SolverError};
use std::ffi::c_int;

/// Operations the output loop needs from each integrator's session.
pub(super) trait Stepper<'a> {
    const PACKAGE: Package;
    /// The stepping function, for error messages.
    const NAME: &'static str;
    /// Its return code for "stopped at a root".
    const ROOT_RETURN: c_int;
    /// Steps towards `tout` (normal mode), writing the time reached into `t`.
    fn advance(&mut self, tout: f64, t: &mut f64) -> c_int;
    /// Which roots fired at `t` (one entry per root function).
    fn root_info(&mut self, t: f64) -> Result<Vec<c_int>, SolverError>;
    fn state(&self) -> &[f64];
    /// The derivative y' that goes with the state, where the integrator returns one (IDA).
    fn derivative(&self) -> Option<&[f64]> {
        None
    }
    fn data(&mut self) -> &mut UserData<'a>;
    fn stats(&mut self) -> Result<SolverStats, SolverError>;
    /// The forward sensitivities at the time last returned, where the session has them.
    fn sensitivities(&mut self, _t: f64) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        Ok(None)
    }
    /// The sensitivities' derivatives `s_i'` at the time last returned (IDAS).
    fn sensitivity_derivatives(&mut self, _t: f64) -> Result<Option<Vec<Vec<f64>>>, SolverError> {
        Ok(None)
    }
    /// The sensitivities' counters, read at the end.
    fn sensitivity_stats(&mut self) -> Result<Option<SensitivityStats>, SolverError> {
        Ok(None)
    }
}

/// Integrates from `t0` through `output_times`, recording the state at each and every root
/// on the way, then reads the statistics and the warnings SUNDIALS reported. Output times at
/// `t0` (within roundoff, where SUNDIALS refuses to step: `CV_TOO_CLOSE`) get the initial
/// state without a SUNDIALS call.
pub(super) fn drive<'a, S: Stepper<'a>>(
    session: &mut S,
    t0: f64,
    output_times: &[f64],
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    let mut solution = Solution {
        t: Vec::with_capacity(output_times.len()),
        y: Vec::with_capacity(output_times.len()),
        yp: Vec::new(),
        events: Vec::new(),
        stats: SolverStats::default(),
        warnings: Vec::new(),
        stopped_at_root: false,
        sensitivities: None,
    };
    let mut sens = Sensitivities::default();
    let mut t = t0;
    // Root returns at one time, in a row: a guard against root functions that SUNDIALS reports
    // at the same time again and again without advancing (see run::roots::floor_roots).
    let mut same_time = (f64::NAN, 0usize);
    for &tout in output_times {
        if t == t0 && too_close(t0, tout) {
            let y = session.state();
            observer(tout, y);
            solution.t.push(tout);
            solution.y.push(y.to_vec());
            push_derivative(&mut solution, session);
            push_output_sensitivities(&mut sens, session, t)?;
            continue;
        }
        loop {
            let flag = session.advance(tout, &mut t);
            let flag = check(flag, S::NAME, S::PACKAGE, t, session.data())?;
            if flag != S::ROOT_RETURN {
                break;
            }
            let fired = session.root_info(t)?;
            same_time = if t == same_time.0 {
                (t, same_time.1 + 1)
            } else {
                (t, 1)
            };
            if same_time.1 > MAX_ROOTS_AT_ONE_TIME {
                let which: Vec<String> = fired
                    .iter()
                    .enumerate()
                    .filter(|(_, &f)| f != 0)
                    .map(|(k, _)| k.to_string())
                    .collect();
                return Err(SolverError::Sundials {
                    function: S::NAME,
                    flag: S::ROOT_RETURN,
                    flag_name: "a root return".into(),
                    t,
                    message: Some(format!(
                        "{} reported {MAX_ROOTS_AT_ONE_TIME} times at this time without the \
                         solution advancing",
                        if which.is_empty() {
                            "a root of no named root function was".to_string()
                        } else {
                            format!("roots of root functions {} were", which.join(", "))
                        }
                    )),
                });
            }
            let data = session.data().get();
            let stops = fired
                .iter()
                .enumerate()
                .any(|(k, &f)| f != 0 && data.root_stops(k));
            solution.events.push(RootEvent {
                t,
                y: session.state().to_vec(),
                fired,
            });
            push_sensitivities(&mut sens.at_events, session, t)?;
            if stops {
                solution.stopped_at_root = true;
                break;
            }
        }
        if solution.stopped_at_root {
            break;
        }
        let y = session.state();
        observer(t, y);
        solution.t.push(t);
        solution.y.push(y.to_vec());
        push_derivative(&mut solution, session);
        push_output_sensitivities(&mut sens, session, t)?;
    }
    solution.stats = session.stats()?;
    if let Some(stats) = session.sensitivity_stats()? {
        sens.stats = stats;
        solution.sensitivities = Some(sens);
    }
    solution.warnings = std::mem::take(&mut session.data().get().warnings);
    Ok(solution)
}

/// Root returns at one time accepted in a row (several functions with roots at the same time
/// are returned together, once).
const MAX_ROOTS_AT_ONE_TIME: usize = 100;

fn push_sensitivities<'a, S: Stepper<'a>>(
    to: &mut Vec<Vec<Vec<f64>>>,
    session: &mut S,
    t: f64,
) -> Result<(), SolverError> {
    if let Some(s) = session.sensitivities(t)? {
        to.push(s);
    }
    Ok(())
}

/// The sensitivities and, where the session has them, their derivatives at an output.
fn push_output_sensitivities<'a, S: Stepper<'a>>(
    sens: &mut Sensitivities,
    session: &mut S,
    t: f64,
) -> Result<(), SolverError> {
    push_sensitivities(&mut sens.at_outputs, session, t)?;
    if let Some(sp) = session.sensitivity_derivatives(t)? {
        sens.derivatives_at_outputs.push(sp);
    }
    Ok(())
}

fn push_derivative<'a, S: Stepper<'a>>(solution: &mut Solution, session: &S) {
    if let Some(yp) = session.derivative() {
        solution.yp.push(yp.to_vec());
    }
}

/// SUNDIALS's test for an output time too close to the initial time to start stepping
/// (`cvode.c`, `arkode.c`: `|tout − t0| < 2 u max(|t0|, |tout|)`, u the unit roundoff).
fn too_close(t0: f64, tout: f64) -> bool {
    (tout - t0).abs() < 2.0 * f64::EPSILON * t0.abs().max(tout.abs()) || tout == t0
}
