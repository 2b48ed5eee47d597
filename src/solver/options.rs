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

/// Declares [`DirkTable`] with ARKODE's own table names, in the order of ARKODE's
/// `ARKODE_DIRKTableID` enum (`arkode_butcher_dirk.h`, SUNDIALS 6.4.1), which numbers the
/// tables consecutively from `ARKODE_MIN_DIRK_NUM`.
macro_rules! dirk_tables {
    ($($(#[$doc:meta])* $variant:ident = $name:literal,)*) => {
        /// ARKODE's built-in diagonally implicit Runge–Kutta tables (ARKStep, fully
        /// implicit), named as ARKODE names them: `ARKODE_<name>_<stages>_<embedding
        /// order>_<order>`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum DirkTable {
            $($(#[$doc])* #[serde(rename = $name)] $variant,)*
        }

        impl DirkTable {
            /// Every table, in ARKODE's numbering order.
            pub const ALL: &'static [DirkTable] = &[$(DirkTable::$variant),*];

            /// ARKODE's name of the table, for example `"ARKODE_KVAERNO_7_4_5"`.
            pub fn name(self) -> &'static str {
                match self {
                    $(DirkTable::$variant => $name,)*
                }
            }
        }
    };
}

dirk_tables! {
    /// 2 stages, order 2 (implicit midpoint with a backward-Euler embedding).
    Sdirk212 = "ARKODE_SDIRK_2_1_2",
    Billington332 = "ARKODE_BILLINGTON_3_3_2",
    /// TR-BDF2, an ESDIRK.
    Trbdf2332 = "ARKODE_TRBDF2_3_3_2",
    Kvaerno423 = "ARKODE_KVAERNO_4_2_3",
    /// The implicit half of the ARK 3(2)4 pair.
    Ark324L2saDirk423 = "ARKODE_ARK324L2SA_DIRK_4_2_3",
    Cash524 = "ARKODE_CASH_5_2_4",
    Cash534 = "ARKODE_CASH_5_3_4",
    /// ARKStep's default implicit table (order 4).
    Sdirk534 = "ARKODE_SDIRK_5_3_4",
    Kvaerno534 = "ARKODE_KVAERNO_5_3_4",
    /// The implicit half of the ARK 4(3)6 pair.
    Ark436L2saDirk634 = "ARKODE_ARK436L2SA_DIRK_6_3_4",
    Kvaerno745 = "ARKODE_KVAERNO_7_4_5",
    /// The implicit half of the ARK 5(4)8 pair.
    Ark548L2saDirk845 = "ARKODE_ARK548L2SA_DIRK_8_4_5",
    Ark437L2saDirk734 = "ARKODE_ARK437L2SA_DIRK_7_3_4",
    Ark548L2sabDirk845 = "ARKODE_ARK548L2SAb_DIRK_8_4_5",
    Esdirk324L2sa423 = "ARKODE_ESDIRK324L2SA_4_2_3",
    Esdirk325L2sa523 = "ARKODE_ESDIRK325L2SA_5_2_3",
    Esdirk32I5L2sa523 = "ARKODE_ESDIRK32I5L2SA_5_2_3",
    Esdirk436L2sa634 = "ARKODE_ESDIRK436L2SA_6_3_4",
    Esdirk43I6L2sa634 = "ARKODE_ESDIRK43I6L2SA_6_3_4",
    Qesdirk436L2sa634 = "ARKODE_QESDIRK436L2SA_6_3_4",
    Esdirk437L2sa734 = "ARKODE_ESDIRK437L2SA_7_3_4",
    Esdirk547L2sa745 = "ARKODE_ESDIRK547L2SA_7_4_5",
    Esdirk547L2sa2745 = "ARKODE_ESDIRK547L2SA2_7_4_5",
}

impl DirkTable {
    /// The table ARKODE calls `name` (exactly as [`name`](Self::name) spells it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|t| t.name() == name)
    }

    /// Position in ARKODE's `ARKODE_DIRKTableID` numbering (offset from
    /// `ARKODE_MIN_DIRK_NUM`).
    pub(crate) fn index(self) -> usize {
        Self::ALL
            .iter()
            .position(|t| *t == self)
            .expect("every table is in ALL")
    }

    /// Stages, embedding order and order, as the name encodes them (`…_s_p_q`).
    pub fn stages_and_orders(self) -> (u32, u32, u32) {
        let mut parts = self
            .name()
            .rsplit('_')
            .map(|p| p.parse::<u32>().unwrap_or(0));
        let (q, p, s) = (
            parts.next().unwrap_or(0),
            parts.next().unwrap_or(0),
            parts.next().unwrap_or(0),
        );
        (s, p, q)
    }
}

/// ARKODE's additive Runge–Kutta (IMEX) pairs: an explicit table for `f_E` and a DIRK
/// table for `f_I` sharing their abscissae (Kennedy and Carpenter's ARK methods).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ImexTable {
    /// ARK 3(2)4L[2]SA: `ARKODE_ARK324L2SA_ERK_4_2_3` + `ARKODE_ARK324L2SA_DIRK_4_2_3`.
    #[serde(rename = "ARKODE_ARK324L2SA_4_2_3")]
    Ark324,
    /// ARK 4(3)6L[2]SA: `ARKODE_ARK436L2SA_ERK_6_3_4` + `ARKODE_ARK436L2SA_DIRK_6_3_4`.
    #[serde(rename = "ARKODE_ARK436L2SA_6_3_4")]
    Ark436,
    /// ARK 5(4)8L[2]SA: `ARKODE_ARK548L2SA_ERK_8_4_5` + `ARKODE_ARK548L2SA_DIRK_8_4_5`.
    #[serde(rename = "ARKODE_ARK548L2SA_8_4_5")]
    Ark548,
}

impl ImexTable {
    pub const ALL: &'static [ImexTable] = &[Self::Ark324, Self::Ark436, Self::Ark548];

    /// ARKODE's names of the explicit and the implicit table.
    pub fn names(self) -> (&'static str, &'static str) {
        match self {
            Self::Ark324 => (
                "ARKODE_ARK324L2SA_ERK_4_2_3",
                "ARKODE_ARK324L2SA_DIRK_4_2_3",
            ),
            Self::Ark436 => (
                "ARKODE_ARK436L2SA_ERK_6_3_4",
                "ARKODE_ARK436L2SA_DIRK_6_3_4",
            ),
            Self::Ark548 => (
                "ARKODE_ARK548L2SA_ERK_8_4_5",
                "ARKODE_ARK548L2SA_DIRK_8_4_5",
            ),
        }
    }

    /// The implicit table of the pair.
    pub fn implicit(self) -> DirkTable {
        match self {
            Self::Ark324 => DirkTable::Ark324L2saDirk423,
            Self::Ark436 => DirkTable::Ark436L2saDirk634,
            Self::Ark548 => DirkTable::Ark548L2saDirk845,
        }
    }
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
    /// ARKODE ARKStep, fully implicit (`f_I = f`) with the given DIRK table, Newton iteration
    /// with a direct solver.
    Dirk(DirkTable),
    /// ARKODE ARKStep, implicit–explicit on the system's split `f = f_E + f_I`
    /// ([`OdeSystem::has_split`](super::OdeSystem::has_split)), Newton on `f_I`.
    Imex(ImexTable),
}

impl Method {
    /// Whether the method runs on ARKODE's ARKStep.
    pub fn is_arkstep(self) -> bool {
        matches!(self, Method::Dirk(_) | Method::Imex(_))
    }
}

/// Settings of the implicit methods' Newton iteration and error control (`None`: SUNDIALS's
/// default). The Newton settings apply to CVODE's BDF and Adams and to ARKStep's
/// [`Method::Dirk`] and [`Method::Imex`]; `predictor`, `deduce_implicit_rhs` and
/// `interpolant` to ARKStep only.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ImplicitOptions {
    /// Newton iterations per stage (per step for CVODE) before a convergence failure
    /// (`ARKStepSetMaxNonlinIters`, `CVodeSetMaxNonlinIters`, default 3).
    pub max_nonlin_iters: Option<u32>,
    /// Safety factor of the Newton convergence test (`ARKStepSetNonlinConvCoef`,
    /// `CVodeSetNonlinConvCoef`, default 0.1): the iteration stops when the estimated
    /// iteration error is below this fraction of the local error tolerance.
    pub nonlin_conv_coef: Option<f64>,
    /// Error-test failures allowed in one step (`ARKStepSetMaxErrTestFails`,
    /// `CVodeSetMaxErrTestFails`, default 7).
    pub max_err_test_fails: Option<u32>,
    /// Stage predictor (`ARKStepSetPredictorMethod`: 0 trivial, the default; 1 maximum
    /// order; 2 variable order; 3 cutoff order; 4 bootstrap).
    pub predictor: Option<u32>,
    /// Steps between Newton-matrix setups (`ARKStepSetLSetupFrequency`,
    /// `CVodeSetLSetupFrequency`, default 20).
    #[serde(default)]
    pub lsetup_frequency: Option<u32>,
    /// Steps between Jacobian evaluations (`ARKStepSetJacEvalFrequency`,
    /// `CVodeSetJacEvalFrequency`, default 51).
    #[serde(default)]
    pub jac_eval_frequency: Option<u64>,
    /// Relative change of γ = h·a_ii (h·β for BDF) that triggers a Newton-matrix setup
    /// (`ARKStepSetDeltaGammaMax`, `CVodeSetDeltaGammaMaxLSetup`, default 0.2 (0.3 CVODE)).
    #[serde(default)]
    pub delta_gamma_max: Option<f64>,
    /// Deduce a stage's f_I from its Newton solution instead of evaluating it
    /// (`ARKStepSetDeduceImplicitRhs`; saves one RHS per implicit stage).
    #[serde(default)]
    pub deduce_implicit_rhs: Option<bool>,
    /// One Newton iteration per stage, accepted without a convergence test
    /// (`ARKStepSetLinear`, Jacobian time-independent between setups): exact Newton when the
    /// matrix is current, so with it the Jacobian is evaluated at every setup
    /// (`jac_eval_frequency` 1) unless that is set. The embedded error estimate sees what the
    /// single iteration leaves.
    #[serde(default)]
    pub linear: Option<bool>,
    /// ARKODE's dense output between steps (`ARKStepSetInterpolantType`).
    #[serde(default)]
    pub interpolant: Option<Interpolant>,
}

impl ImplicitOptions {
    /// The options that apply to `method`: all of them for ARKStep, the Newton settings
    /// CVODE shares for BDF and Adams, none for the explicit methods. A run's settings
    /// apply to every method they fit (the reference and the rows of a benchmark too).
    pub fn for_method(self, method: Method) -> Self {
        match method {
            Method::Dirk(_) | Method::Imex(_) => self,
            Method::Bdf | Method::Adams => Self {
                predictor: None,
                deduce_implicit_rhs: None,
                linear: None,
                interpolant: None,
                ..self
            },
            Method::Erk(_) => Self::default(),
        }
    }

    /// Whether an option that only ARKStep has is set.
    fn has_arkstep_only(&self) -> bool {
        self.predictor.is_some()
            || self.deduce_implicit_rhs.is_some()
            || self.linear.is_some()
            || self.interpolant.is_some()
    }
}

/// ARKODE's interpolation module for output between internal steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolant {
    /// Hermite polynomials (ARKODE's default), of degree up to the method's order − 1.
    Hermite,
    /// Lagrange polynomials through the last stored steps (for stiff problems, ARKODE's
    /// recommendation).
    Lagrange,
}

/// Where the Newton matrix of CVODE, ARKStep and IDA comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JacobianMode {
    /// The system's own [`jacobian`](super::OdeSystem::jacobian) (if it has one).
    Analytic,
    /// The integrator's internal difference quotients (dense or banded, by column groups).
    DifferenceQuotient,
}

/// Which linear solver the Newton iterations of CVODE and ARKStep's DIRK methods use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverChoice {
    /// The system's own ([`OdeSystem::has_newton_solver`](super::OdeSystem::has_newton_solver)),
    /// with an analytic Jacobian and a method it serves (CVODE BDF, ARKStep DIRK); SUNDIALS's
    /// dense or band direct solver otherwise.
    #[default]
    Auto,
    /// SUNDIALS's dense or band direct solver on `I − γJ`, always.
    Sundials,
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
    /// ARKStep's Newton and error-control settings (DIRK and IMEX only).
    #[serde(default)]
    pub implicit: ImplicitOptions,
    /// The Newton iterations' linear solver.
    #[serde(default)]
    pub linear_solver: LinearSolverChoice,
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
            implicit: ImplicitOptions::default(),
            linear_solver: LinearSolverChoice::Auto,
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
                Method::Erk(_) | Method::Dirk(_) | Method::Imex(_) => {
                    return bad(format!(
                        "max_order applies to CVODE's BDF and Adams only, not to {:?} (a \
                         Runge–Kutta table has a fixed order)",
                        self.method
                    ))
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
        if self.implicit != ImplicitOptions::default() {
            let i = &self.implicit;
            let cvode = matches!(self.method, Method::Bdf | Method::Adams);
            let fits = self.method.is_arkstep() || (cvode && !i.has_arkstep_only());
            if !fits {
                return bad(format!(
                    "{} apply to ARKStep's Dirk and Imex methods only, not to {:?}",
                    if cvode {
                        "implicit.predictor, implicit.deduce_implicit_rhs, implicit.linear and implicit.interpolant"
                    } else {
                        "implicit (Newton) options"
                    },
                    self.method
                ));
            }
            if i.max_nonlin_iters == Some(0) || i.max_err_test_fails == Some(0) {
                return bad(
                    "implicit.max_nonlin_iters and implicit.max_err_test_fails must be \
                            ≥ 1"
                    .into(),
                );
            }
            if i.lsetup_frequency == Some(0) || i.jac_eval_frequency == Some(0) {
                return bad(
                    "implicit.lsetup_frequency and implicit.jac_eval_frequency must be ≥ 1 (steps)"
                        .into(),
                );
            }
            if let Some(c) = i.nonlin_conv_coef {
                if !(c > 0.0 && c.is_finite()) {
                    return bad(format!("implicit.nonlin_conv_coef must be > 0, found {c}"));
                }
            }
            if let Some(g) = i.delta_gamma_max {
                if !(g > 0.0 && g.is_finite()) {
                    return bad(format!("implicit.delta_gamma_max must be > 0, found {g}"));
                }
            }
            if let Some(p) = i.predictor {
                if p > 4 {
                    return bad(format!("implicit.predictor must be in [0, 4], found {p}"));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_serialize_under_arkodes_names() {
        let m = Method::Dirk(DirkTable::Esdirk547L2sa2745);
        let text = serde_json::to_string(&m).unwrap();
        assert_eq!(text, r#"{"dirk":"ARKODE_ESDIRK547L2SA2_7_4_5"}"#);
        assert_eq!(serde_json::from_str::<Method>(&text).unwrap(), m);
        let imex = serde_json::to_string(&Method::Imex(ImexTable::Ark436)).unwrap();
        assert_eq!(imex, r#"{"imex":"ARKODE_ARK436L2SA_6_3_4"}"#);
        for &t in DirkTable::ALL {
            let quoted = serde_json::to_string(&t).unwrap();
            assert_eq!(quoted, format!("\"{}\"", t.name()));
        }
        assert_eq!(DirkTable::ALL.len(), 23);
        assert_eq!(DirkTable::Kvaerno745.stages_and_orders(), (7, 4, 5));
    }

    #[test]
    fn arkstep_options_are_refused_where_they_do_not_apply() {
        let bdf = SolverOptions {
            implicit: ImplicitOptions {
                predictor: Some(1),
                ..ImplicitOptions::default()
            },
            ..SolverOptions::default()
        };
        let e = bdf.validate(3).unwrap_err().to_string();
        assert!(e.contains("Dirk and Imex") && e.contains("Bdf"), "{e}");
        let bad = SolverOptions {
            method: Method::Dirk(DirkTable::Sdirk534),
            implicit: ImplicitOptions {
                predictor: Some(7),
                ..ImplicitOptions::default()
            },
            ..SolverOptions::default()
        };
        let e = bad.validate(3).unwrap_err().to_string();
        assert!(
            e.contains("implicit.predictor") && e.contains("[0, 4]"),
            "{e}"
        );
    }
}
