//! The finite-element ribbon's entry in the model registry ([`crate::model::registry`]): its
//! `auto` rule, its digest lines, its benchmark reference and outputs and its `modes` report.

use crate::bench::Variant;
use crate::design::DesignError;
use crate::launch::LibratingRibbon;
use crate::model::registry::{AutoSettings, ModelPolicy, ModesReport, ModesRequest, ReportError};
use crate::model::Model;
use crate::run::{RunSummary, Table};
use crate::scenario::{MethodName, RunParams, Scenario, ScenarioError};
use crate::solver::{DirkTable, ImplicitOptions, LinearSolverChoice};

/// BDF's maximum order of `auto` on the finite-element ribbon.
pub const FEM_AUTO_MAX_ORDER: u32 = 2;
/// Steps between Jacobians (and Newton-matrix setups) of `auto` on the finite-element ribbon.
pub const FEM_AUTO_JACOBIAN_STEPS: u32 = 3;

/// The finite-element ribbon's outputs whose differences are its bench `error_modal` (m).
pub const FEM_POSITION_COLUMNS: [&str; 3] = [
    "base_displacement_m",
    "tip_extension_m",
    "max_lateral_displacement_m",
];

/// The elastic ribbon by finite elements, node by node (`[finite_element]`).
#[derive(Debug, Clone, Copy)]
pub struct FiniteElementPolicy;

impl ModelPolicy for FiniteElementPolicy {
    fn own_sections(&self) -> &'static [&'static str] {
        &["finite_element"]
    }

    fn name(&self) -> &'static str {
        "finite-element"
    }

    fn build(&self, scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
        Ok(Box::new(super::FemModel::from_scenario(scenario)?))
    }

    /// CVODE BDF of order ≤ [`FEM_AUTO_MAX_ORDER`] with a new Jacobian every
    /// [`FEM_AUTO_JACOBIAN_STEPS`] steps (with SUNDIALS's band solver only: the model's own
    /// sets up for every Newton system). Orders 3–5 are not A-stable and the undamped
    /// ribbon's element-scale modes sit on the imaginary axis; the climber's mass moves from
    /// node to node, so a Jacobian reused for SUNDIALS's default 51 steps carries it on the
    /// wrong nodes and Newton fails (1,000 elements, 3 days: 3,226 steps and 136 convergence
    /// failures at the defaults, 871 and 91 with a Jacobian every 3 steps, in 0.6 of the time;
    /// docs/benchmarks.md, "Finite-element ribbon"). ARKODE's ESDIRKs took fewer steps but
    /// more Newton work (measured there too).
    fn auto_settings(&self, _model: &dyn Model, run: &RunParams) -> Option<AutoSettings> {
        let given = run.implicit_options();
        Some(AutoSettings {
            method: MethodName::Bdf,
            max_order: Some(FEM_AUTO_MAX_ORDER),
            implicit: if run.linear_solver == LinearSolverChoice::Sundials {
                ImplicitOptions {
                    lsetup_frequency: given.lsetup_frequency.or(Some(FEM_AUTO_JACOBIAN_STEPS)),
                    jac_eval_frequency: given
                        .jac_eval_frequency
                        .or(Some(u64::from(FEM_AUTO_JACOBIAN_STEPS))),
                    ..given
                }
            } else {
                given
            },
        })
    }

    fn digest_lines(&self, s: &RunSummary) -> String {
        let f = |k: &str| s.detail_f64(k).unwrap_or(f64::NAN);
        format!(
            "  {} elements, {} base: stress {:.4}–{:.4} GPa, rupture margin {}, at most {} slack elements, max |base displacement| {:.3} m, max |tip extension| {:.3} m\n",
            f("elements"),
            s.details.get("base").and_then(|v| v.as_str()).unwrap_or("?"),
            f("min_stress_pa") * 1e-9,
            f("max_stress_pa") * 1e-9,
            s.detail_f64("rupture_margin")
                .map_or("-".into(), |m| format!("{:.2} %", 100.0 * m)),
            f("max_slack_elements"),
            f("max_abs_base_displacement_m"),
            f("max_abs_tip_extension_m"),
        )
    }

    /// CVODE BDF (orders 3–5) and Adams are unusable at a tight tolerance here (the undamped
    /// element-scale modes lie on the imaginary axis, where they are unstable, so they
    /// crawl): the L-stable ESDIRK 5(4), checked by the L-stable ESDIRK 4(3).
    fn bench_reference_pair(&self) -> (Variant, Variant) {
        (
            Variant::Method(MethodName::Dirk(DirkTable::Esdirk547L2sa2745)),
            Variant::Method(MethodName::Dirk(DirkTable::Esdirk436L2sa634)),
        )
    }

    /// The node-position outputs of [`FEM_POSITION_COLUMNS`] (m).
    fn bench_outputs(&self, t: &Table) -> Vec<Vec<f64>> {
        let cols: Vec<usize> = FEM_POSITION_COLUMNS
            .iter()
            .filter_map(|c| t.index(c))
            .collect();
        t.rows
            .iter()
            .map(|r| cols.iter().map(|&i| r[i]).collect())
            .collect()
    }

    fn bench_modal_legend(&self) -> Option<&'static str> {
        Some("max |Δ| of base displacement, tip extension and max lateral displacement (m)")
    }

    /// The finite-element ribbon has no closed form of a swinging release: the rigid ribbon of the same
    /// design (§6.2's Eq. 6.3 with W of Eq. 4.16).
    fn release_ribbon(&self, scenario: &Scenario) -> Result<Box<dyn LibratingRibbon>, DesignError> {
        crate::rigid::policy::RigidPolicy.release_ribbon(scenario)
    }

    fn modes_report(
        &self,
        scenario: &Scenario,
        request: &ModesRequest,
        _warn: &mut dyn FnMut(&str),
    ) -> Result<ModesReport, ReportError> {
        super::modes_report::report(scenario, request)
    }
}
