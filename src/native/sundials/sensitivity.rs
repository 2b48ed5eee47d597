//! What CVODES's and IDAS's forward sensitivities share: the parameters they perturb for
//! their difference quotients (handed to the system before each callback), the sensitivity
//! vectors, the arrays of their `SetSensParams` and the counters read at the end.

use super::check::{check, counter, CounterFn, Package};
use super::owners::{Context, UserData, Vector};
use super::trampolines::{gone, System};
use crate::solver::{ModelError, Parameters, SensitivitySetup, SensitivityStats, SolverError};
use std::cell::Cell;
use std::ffi::{c_int, c_void};
use sundials_sys as sys;

/// The sensitivities' part of the callback data.
pub(super) struct SensData {
    /// The system's parameter index of each sensitivity (SUNDIALS's `plist`).
    pub(super) params: Vec<usize>,
    /// For difference quotients: SUNDIALS's `p`, which it perturbs in place between
    /// callbacks (cells: written through the pointer SUNDIALS holds while Rust holds shared
    /// views), and a copy handed to the system before each callback.
    values: Option<(PerturbedValues, Vec<f64>)>,
}

/// SUNDIALS's `p`: the parameter values it perturbs in place.
type PerturbedValues = Box<[Cell<f64>]>;

impl System<'_> {
    /// The parameters of the ODE system or DAE, checked to still be offered (and the system
    /// to still have `n` unknowns).
    pub(super) fn parameters(&mut self, n: usize) -> Result<&mut dyn Parameters, ModelError> {
        let p = if matches!(self, System::Dae(_)) {
            self.dae(n)?.parameters()
        } else {
            self.ode(n)?.parameters()
        };
        p.ok_or_else(|| gone("its parameters"))
    }
}

/// Hands SUNDIALS's current parameter values to the system before a callback (difference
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
    system.parameters(n)?.set_param_values(copy)
}

/// What `SetSensParams` takes: `p` (NULL with the system's own sensitivity equations, else
/// the values SUNDIALS perturbs, kept in the callback data), `pbar` and `plist`.
pub(super) struct SensParams {
    pub(super) count: c_int,
    pub(super) p: *mut f64,
    pub(super) pbar: Vec<f64>,
    pub(super) plist: Vec<c_int>,
}

/// Puts the sensitivities' data of `setup` into the callback data and returns the arrays
/// for `SetSensParams` (SUNDIALS keeps `p` and copies `pbar` and `plist`).
pub(super) fn install(
    data: &mut UserData<'_>,
    setup: &SensitivitySetup,
) -> Result<SensParams, SolverError> {
    let count = super::check::c_value("the number of sensitivities", setup.params.len())?;
    let mut plist = Vec::with_capacity(setup.params.len());
    for &i in &setup.params {
        plist.push(super::check::c_value::<c_int, _>("a parameter index", i)?);
    }
    let values = (!setup.exact).then(|| {
        let cells: PerturbedValues = setup.values.iter().copied().map(Cell::new).collect();
        (cells, setup.values.clone())
    });
    let d = data.get();
    d.sens = Some(SensData {
        params: setup.params.clone(),
        values,
    });
    let p: *mut f64 = match d.sens.as_ref().and_then(|s| s.values.as_ref()) {
        Some((cells, _)) => Cell::as_ptr(&cells[0]),
        None => std::ptr::null_mut(),
    };
    Ok(SensParams {
        count,
        p,
        pbar: setup.scales.clone(),
        plist,
    })
}

/// The parameter index of sensitivity `is` (of `ns`), as the callback data has it.
pub(super) fn param_of(sens: &Option<SensData>, is: c_int, ns: c_int) -> Result<usize, ModelError> {
    sens.as_ref()
        .and_then(|s| s.params.get(usize::try_from(is).ok()?).copied())
        .ok_or_else(|| ModelError::fatal(format!("SUNDIALS asked for sensitivity {is} of {ns}")))
}

/// After each quotient SUNDIALS puts the parameter back, so the values it holds are the
/// system's own: handing them over once more restores the system (quotients only).
pub(super) fn restore_parameters(data: &mut UserData<'_>) -> Result<(), SolverError> {
    let d = data.get();
    let perturbed = d.sens.as_ref().is_some_and(|s| s.values.is_some());
    if perturbed && d.guard("parameters", f64::NAN, |_, _, _| Ok(())) != 0 {
        let cause = d.failure.take().map_or_else(String::new, |f| f.cause);
        return Err(SolverError::Input(format!(
            "setting the system's parameters back failed: {cause}"
        )));
    }
    Ok(())
}

/// One serial vector per sensitivity, and the array of their pointers SUNDIALS takes.
#[derive(Debug)]
pub(super) struct SensVectors {
    vectors: Vec<Vector>,
    pointers: Vec<sys::N_Vector>,
}

impl SensVectors {
    pub(super) fn new(ctx: &Context, values: &[Vec<f64>]) -> Result<Self, SolverError> {
        let mut vectors = Vec::with_capacity(values.len());
        for v in values {
            vectors.push(Vector::from_slice(ctx, v)?);
        }
        let pointers = vectors.iter().map(Vector::as_ptr).collect();
        Ok(Self { vectors, pointers })
    }

    /// The array of vectors for SUNDIALS to read or write (live as long as `self`).
    pub(super) fn as_mut_ptr(&mut self) -> *mut sys::N_Vector {
        self.pointers.as_mut_ptr()
    }

    pub(super) fn len(&self) -> usize {
        self.vectors.len()
    }

    /// Copies of the vectors' values.
    pub(super) fn values(&self) -> Vec<Vec<f64>> {
        self.vectors.iter().map(|v| v.as_slice().to_vec()).collect()
    }
}

/// A package's sensitivity counters by their getters: the four every corrector has (into
/// `sens_rhs_evals`, `rhs_evals_for_sens`, `err_test_fails`, `lin_setups`), then the three
/// of the staggered correctors (`nonlin_iters`, `nonlin_conv_fails`, `nonlin_step_fails`).
pub(super) type SensCounters = [(CounterFn, &'static str); 7];

/// Reads the counters of `getters` from the integrator memory `mem` (the staggered ones only
/// for a staggered corrector).
pub(super) fn read_counters(
    mem: *mut c_void,
    getters: &SensCounters,
    staggered: bool,
    package: Package,
    data: &mut UserData<'_>,
) -> Result<SensitivityStats, SolverError> {
    let mut v = [0u64; 7];
    let used = if staggered { 7 } else { 4 };
    for (slot, (get, name)) in v.iter_mut().zip(getters).take(used) {
        *slot = counter(mem, *get, name, package, f64::NAN, data)?;
    }
    Ok(SensitivityStats {
        sens_rhs_evals: v[0],
        rhs_evals_for_sens: v[1],
        err_test_fails: v[2],
        lin_setups: v[3],
        nonlin_iters: v[4],
        nonlin_conv_fails: v[5],
        nonlin_step_fails: v[6],
        ..SensitivityStats::default()
    })
}

/// Reads a per-sensitivity counter (CVODES's staggered-1 ones) of `ns` sensitivities.
pub(super) fn per_sensitivity(
    mem: *mut c_void,
    get: CounterFn,
    name: &'static str,
    ns: usize,
    package: Package,
    data: &mut UserData<'_>,
) -> Result<Vec<u64>, SolverError> {
    let mut v: Vec<std::ffi::c_long> = vec![0; ns];
    // SAFETY: `mem` is the caller's live integrator memory of a staggered-1 session, whose
    // getter writes one long per sensitivity: `v` has `ns` of them.
    let flag = unsafe { get(mem, v.as_mut_ptr()) };
    check(flag, name, package, f64::NAN, data)?;
    Ok(v.iter().map(|&x| u64::try_from(x).unwrap_or(0)).collect())
}

/// `sensitivity_settings!(data, package, t0, mem, options, params, [EEtolerances,
/// SStolerances, SetSensErrCon, SetSensParams, SetSensDQMethod], (CENTERED, FORWARD))`: after
/// a package's `SensInit`, the sensitivities' tolerances, error control, parameters
/// ([`SensParams`]) and difference-quotient method of `options`, by that package's functions
/// and constants, each through `check`.
macro_rules! sensitivity_settings {
    ($d:expr, $pkg:expr, $t:expr, $m:expr, $options:expr, $params:expr,
     [$ee:ident, $ss:ident, $errcon:ident, $set:ident, $dq:ident],
     ($centered:expr, $forward:expr)) => {{
        use $crate::solver::{SensitivityRhsMode, SensitivityTolerances};
        use $crate::sundials::check::call;
        match &$options.tolerances {
            SensitivityTolerances::Estimated => call!($d, $pkg, $t, $ee($m))?,
            SensitivityTolerances::Scalar { rtol, atol } => {
                let mut atol = atol.clone();
                call!($d, $pkg, $t, $ss($m, *rtol, atol.as_mut_ptr()))?
            }
        };
        let on = std::ffi::c_int::from($options.error_control);
        call!($d, $pkg, $t, $errcon($m, on))?;
        let (pb, pl) = ($params.pbar.as_mut_ptr(), $params.plist.as_mut_ptr());
        call!($d, $pkg, $t, $set($m, $params.p, pb, pl))?;
        if let SensitivityRhsMode::DifferenceQuotient { centered, rho_max } = $options.rhs {
            let kind = if centered { $centered } else { $forward };
            call!($d, $pkg, $t, $dq($m, kind, rho_max))?;
        }
    }};
}
pub(super) use sensitivity_settings;
