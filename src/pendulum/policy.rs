//! The tethered pendulum's entry in the model registry ([`crate::model::registry`]): its
//! construction, its digest line and the ribbon `launch` releases from. Every other policy
//! is the generic default (the `auto` rule, bench outputs; no `modes` report).

use crate::design::{DesignError, Ribbon};
use crate::launch::LibratingRibbon;
use crate::model::registry::ModelPolicy;
use crate::model::Model;
use crate::run::RunSummary;
use crate::scenario::{Scenario, ScenarioError};

/// The tethered pendulum: the massless-tether limit of the rigid ribbon.
#[derive(Debug, Clone, Copy)]
pub struct PendulumPolicy;

impl ModelPolicy for PendulumPolicy {
    fn own_sections(&self) -> &'static [&'static str] {
        &["pendulum"]
    }

    fn name(&self) -> &'static str {
        "pendulum"
    }

    fn build(&self, scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
        Ok(Box::new(super::PendulumModel::from_scenario(scenario)?))
    }

    fn digest_lines(&self, s: &RunSummary) -> String {
        let f = |k: &str| s.detail_f64(k).unwrap_or(f64::NAN);
        format!(
            "  tethered pendulum: tip mass {:.4e} kg, W = {:.5} (period {:.3} days), libration energy {:.4e} J → {:.4e} J\n",
            f("tip_mass_kg"),
            f("libration_frequency_w"),
            f("libration_period_days"),
            f("initial_libration_energy_j"),
            f("final_libration_energy_j")
        )
    }

    /// The bare pendulum of the design (the tip mass alone).
    fn release_ribbon(&self, scenario: &Scenario) -> Result<Box<dyn LibratingRibbon>, DesignError> {
        let ribbon = Ribbon::rigid(scenario.earth, scenario.ribbon)?;
        let tip = scenario
            .pendulum
            .tip_mass_kg
            .unwrap_or_else(|| ribbon.counterweight_mass_kg());
        Ok(Box::new(super::PendulumModel::new(
            scenario.earth,
            scenario.ribbon.length_m,
            tip,
            scenario.pendulum.damping_ratio,
        )))
    }
}
