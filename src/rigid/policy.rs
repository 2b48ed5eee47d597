//! The rigid ribbon's entry in the model registry ([`crate::model::registry`]): its `auto`
//! rule, its digest lines, its `modes` report and the ribbon `launch` releases from.

use crate::design::{DesignError, Ribbon};
use crate::launch::LibratingRibbon;
use crate::model::registry::{AutoSettings, ModelPolicy, ModesReport, ModesRequest, ReportError};
use crate::model::Model;
use crate::run::RunSummary;
use crate::scenario::{MethodName, RunParams, Scenario, ScenarioError};
use crate::solver::{DirkTable, ImplicitOptions};

/// Loosest rtol at which `auto` keeps CVODE BDF for the rigid model with a free base; from
/// here up it takes `ARKODE_ESDIRK436L2SA_6_3_4` (the thesis figures run at 1e-9: BDF).
pub const RIGID_ESDIRK_RTOL: f64 = 1e-6;

/// The rigid ribbon with a mobile base (Chs. 3–4).
#[derive(Debug, Clone, Copy)]
pub struct RigidPolicy;

impl ModelPolicy for RigidPolicy {
    fn name(&self) -> &'static str {
        "rigid"
    }

    /// `modes` on a rigid scenario reports the elastic ribbon of the same design
    /// ([`Self::modes_report`]), with the modes and basis of its `[elastic]` section.
    fn own_sections(&self) -> &'static [&'static str] {
        &["elastic"]
    }

    fn build(&self, scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
        Ok(Box::new(super::RigidModel::from_scenario(scenario)?))
    }

    /// With a free base at rtol ≥ [`RIGID_ESDIRK_RTOL`], no BDF setting given: the free
    /// base's 84-minute mode (ω_b ≈ 17 per τ) is stiff against the 5.5-day libration, and an
    /// L-stable ESDIRK steps over it (Fig. 4.2 at rtol 1e-6: 342 steps against BDF's 7,212,
    /// d_b as accurate; docs/benchmarks.md). With ARKODE's maximum-order stage predictor and
    /// the stage derivatives deduced from the Newton solution where the run sets no ARKODE
    /// option: with the trivial predictor the stage iterations start from the last step's
    /// solution and the Newton errors, which the embedded error estimate does not see,
    /// dominate the global error of lightly damped oscillations (a free libration at rtol
    /// 1e-6: α error 2.2e-5 rad with ESDIRK547, 2.3e-10 with predictor 1). At tighter rtol (or
    /// a fixed base): the generic rule.
    fn auto_settings(&self, model: &dyn Model, run: &RunParams) -> Option<AutoSettings> {
        let given = run.implicit_options();
        let bdf_settings = run.max_order.is_some() || run.stability_limit_detection;
        (model.dim() == 4 && run.rtol >= RIGID_ESDIRK_RTOL && !bdf_settings).then(|| AutoSettings {
            method: MethodName::Dirk(DirkTable::Esdirk436L2sa634),
            max_order: None,
            implicit: if given == ImplicitOptions::default() {
                ImplicitOptions {
                    predictor: Some(1),
                    deduce_implicit_rhs: Some(true),
                    ..given
                }
            } else {
                given
            },
        })
    }

    fn digest_lines(&self, s: &RunSummary) -> String {
        let f = |k: &str| s.detail_f64(k).unwrap_or(f64::NAN);
        let mut out = String::new();
        if let Some(p) = s.detail_f64("wind_closed_form_peak_rad") {
            out.push_str(&format!(
                "  wind closed form (Eq. 4.42): peak {:.4} mrad, numerical peak {:.4} mrad\n",
                p * 1e3,
                s.max_abs_libration_rad * 1e3
            ));
        }
        if let Some(cf) = s.details.get("closed_form").filter(|v| !v.is_null()) {
            let g = |k: &str| cf.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
            out.push_str(&format!(
                "  closed form (Eq. 4.24, constant speed): residual {:.4} mrad, transit {:.2} days\n",
                g("residual_libration_rad") * 1e3,
                g("transit_days")
            ));
        }
        out.push_str(&format!(
            "  max |base displacement| {:.3} m\n",
            f("max_abs_base_displacement_m")
        ));
        out
    }

    /// The bare rigid ribbon of the design with its base fixed: W of Eq. (4.16).
    fn release_ribbon(&self, scenario: &Scenario) -> Result<Box<dyn LibratingRibbon>, DesignError> {
        let ribbon = Ribbon::rigid(scenario.earth, scenario.ribbon)?;
        Ok(Box::new(super::RigidModel::new(
            ribbon,
            super::BaseParams {
                fixed: true,
                ..scenario.base
            },
            vec![],
            None,
        )))
    }

    /// The rigid ribbon has no elastic modes of its own: `modes` reports the elastic ribbon
    /// (Ch. 5) of the same design.
    fn modes_report(
        &self,
        scenario: &Scenario,
        request: &ModesRequest,
        warn: &mut dyn FnMut(&str),
    ) -> Result<ModesReport, ReportError> {
        crate::elastic::policy::ElasticPolicy.modes_report(scenario, request, warn)
    }
}
