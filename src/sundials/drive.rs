//! The output loop both integrators share.

use super::check::{check, Package};
use super::owners::UserData;
use crate::solver::{RootEvent, Solution, SolverError, SolverStats};
use std::ffi::c_int;

/// Operations the output loop needs from either integrator's session.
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
    fn data(&mut self) -> &mut UserData<'a>;
    fn stats(&mut self) -> Result<SolverStats, SolverError>;
}

/// Integrates through `output_times`, recording the state at each and every root on the
/// way, then reads the statistics and the warnings SUNDIALS reported.
pub(super) fn drive<'a, S: Stepper<'a>>(
    session: &mut S,
    output_times: &[f64],
    observer: &mut dyn FnMut(f64, &[f64]),
) -> Result<Solution, SolverError> {
    let mut solution = Solution {
        t: Vec::with_capacity(output_times.len()),
        y: Vec::with_capacity(output_times.len()),
        events: Vec::new(),
        stats: SolverStats::default(),
        warnings: Vec::new(),
    };
    let mut t = f64::NAN;
    for &tout in output_times {
        loop {
            let flag = session.advance(tout, &mut t);
            let flag = check(flag, S::NAME, S::PACKAGE, t, session.data())?;
            if flag != S::ROOT_RETURN {
                break;
            }
            let fired = session.root_info(t)?;
            solution.events.push(RootEvent {
                t,
                y: session.state().to_vec(),
                fired,
            });
        }
        let y = session.state();
        observer(t, y);
        solution.t.push(t);
        solution.y.push(y.to_vec());
    }
    solution.stats = session.stats()?;
    solution.warnings = std::mem::take(&mut session.data().get().warnings);
    Ok(solution)
}
