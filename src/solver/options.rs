use super::SolverError;
use serde::{Deserialize, Serialize};

/// Explicit Runge–Kutta tables of ARKODE's ERKStep used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ErkTable {
    /// Dormand–Prince 5(4), 7 stages (FSAL): the method of MATLAB's `ode45`, which the thesis used.
    DormandPrince,
    /// ARKODE's default explicit table (order 4: Zonneveld 5(3)4 in SUNDIALS 6).
    ArkodeDefault,
}

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// CVODE's variable-order BDF (orders 1–5) with Newton iteration and a direct solver.
    Bdf,
    /// CVODE's Adams–Moulton (orders 1–12) with Newton iteration and a direct solver.
    Adams,
    /// ARKODE ERKStep with the given table.
    Erk(ErkTable),
}

/// Where CVODE's Newton matrix comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JacobianMode {
    /// The system's own [`jacobian`](super::OdeSystem::jacobian) (if it has one).
    Analytic,
    /// CVODE's internal difference quotients (dense or banded, by column groups).
    DifferenceQuotient,
}

/// Absolute tolerance: one value or one per state component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Tolerance {
    Scalar(f64),
    PerComponent(Vec<f64>),
}

/// Integrator settings. SUNDIALS's defaults apply where an option is `None`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    pub method: Method,
    /// Relative tolerance (≥ 0).
    pub rtol: f64,
    /// Absolute tolerance (≥ 0; not all zero together with `rtol = 0`).
    pub atol: Tolerance,
    /// Internal steps allowed per output interval (CVODE's default of 500 is too few for
    /// runs of weeks with a stiff base mode, so the default here is 100,000).
    pub max_steps: u64,
    /// Maximum method order (BDF ≤ 5, Adams ≤ 12; not for ERK).
    pub max_order: Option<u32>,
    pub initial_step: Option<f64>,
    pub max_step: Option<f64>,
    /// BDF stability-limit detection (`CVodeSetStabLimDet`), for oscillatory modes.
    pub stability_limit_detection: bool,
    pub jacobian: JacobianMode,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            method: Method::Bdf,
            rtol: 1e-8,
            atol: Tolerance::Scalar(1e-10),
            max_steps: 100_000,
            max_order: None,
            initial_step: None,
            max_step: None,
            stability_limit_detection: false,
            jacobian: JacobianMode::Analytic,
        }
    }
}

impl SolverOptions {
    /// Options for `method` with scalar tolerances, the rest at their defaults.
    pub fn new(method: Method, rtol: f64, atol: f64) -> Self {
        Self {
            method,
            rtol,
            atol: Tolerance::Scalar(atol),
            ..Self::default()
        }
    }

    pub(crate) fn validate(&self, dim: usize) -> Result<(), SolverError> {
        let bad = |m: String| Err(SolverError::Input(m));
        if !(self.rtol >= 0.0 && self.rtol.is_finite()) {
            return bad(format!("rtol must be finite and ≥ 0, found {}", self.rtol));
        }
        let atol_ok = match &self.atol {
            Tolerance::Scalar(a) => a.is_finite() && *a >= 0.0,
            Tolerance::PerComponent(v) => {
                if v.len() != dim {
                    return bad(format!(
                        "atol has {} components, the system has {dim}",
                        v.len()
                    ));
                }
                v.iter().all(|a| a.is_finite() && *a >= 0.0)
            }
        };
        if !atol_ok {
            return bad("atol must be finite and ≥ 0".into());
        }
        let atol_all_zero = match &self.atol {
            Tolerance::Scalar(a) => *a == 0.0,
            Tolerance::PerComponent(v) => v.iter().all(|a| *a == 0.0),
        };
        if self.rtol == 0.0 && atol_all_zero {
            return bad("rtol and atol are both 0: at least one must be > 0".into());
        }
        // CVODE and ERKStep take a C `long`; a wrapped (negative) value would mean "no limit".
        let max_steps_limit = std::ffi::c_long::MAX as u64;
        if self.max_steps == 0 || self.max_steps > max_steps_limit {
            return bad(format!(
                "max_steps (steps per output interval) must be in [1, {max_steps_limit}], found {}",
                self.max_steps
            ));
        }
        if let Some(q) = self.max_order {
            let limit = match self.method {
                Method::Bdf => 5,
                Method::Adams => 12,
                Method::Erk(_) => {
                    return bad("max_order applies to CVODE's BDF and Adams only".into())
                }
            };
            if q == 0 || q > limit {
                return bad(format!("max_order must be in [1, {limit}], found {q}"));
            }
        }
        for (name, v) in [
            ("initial_step", self.initial_step),
            ("max_step", self.max_step),
        ] {
            if let Some(h) = v {
                if !(h > 0.0 && h.is_finite()) {
                    return bad(format!("{name} must be > 0, found {h}"));
                }
            }
        }
        if self.stability_limit_detection && self.method != Method::Bdf {
            return bad("stability-limit detection applies to BDF only".into());
        }
        Ok(())
    }
}
