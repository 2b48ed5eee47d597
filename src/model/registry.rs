//! The one list of models: each model's name, how it is built from a scenario and the
//! policies it owns (its `auto` method rule, its digest lines, its benchmark outputs, its
//! `modes` report and the ribbon `launch` releases from), behind [`ModelPolicy`].
//!
//! Generic code (run, bench, the commands) asks [`entry`] or [`by_name`] and never names a
//! model. Adding a model is one folder with its [`crate::model::Model`] and its policy, one
//! [`ModelKind`] variant and one row of [`MODELS`].

use super::Model;
use crate::bench::Variant;
use crate::design::DesignError;
use crate::launch::LibratingRibbon;
use crate::run::{RunSummary, Table};
use crate::scenario::{MethodName, RunParams, Scenario, ScenarioError};
use crate::solver::ImplicitOptions;
use serde::{Deserialize, Serialize};

/// Which model a run integrates (the scenario's `model` key).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Rigid ribbon, mobile base (Chs. 3–4).
    #[default]
    Rigid,
    /// Elastic ribbon by assumed modes, fixed base (Ch. 5).
    Elastic,
    /// Elastic ribbon by finite elements, node by node (`[finite_element]`).
    FiniteElement,
    /// Tip mass on a massless tether (src/pendulum/, the worked example of docs/adding-a-model.md).
    Pendulum,
}

/// Every model, in the order of [`ModelKind`]: the one table.
pub static MODELS: [(ModelKind, &dyn ModelPolicy); 4] = [
    (ModelKind::Rigid, &crate::rigid::policy::RigidPolicy),
    (ModelKind::Elastic, &crate::elastic::policy::ElasticPolicy),
    (
        ModelKind::FiniteElement,
        &crate::fem::policy::FiniteElementPolicy,
    ),
    (
        ModelKind::Pendulum,
        &crate::pendulum::policy::PendulumPolicy,
    ),
];

/// The registry entry of a model kind.
pub fn entry(kind: ModelKind) -> &'static dyn ModelPolicy {
    MODELS
        .iter()
        .find(|(k, _)| *k == kind)
        .map(|(_, p)| *p)
        .expect("every ModelKind has a row in MODELS")
}

/// The registry entry of a model by its name ([`Model::name`], the scenario's `model` key);
/// None for a model outside the registry (a test's own model).
pub fn by_name(name: &str) -> Option<&'static dyn ModelPolicy> {
    MODELS.iter().map(|(_, p)| *p).find(|p| p.name() == name)
}

impl ModelKind {
    /// The scenario's `model` key: `"rigid"`, `"elastic"`, `"finite-element"`.
    pub fn name(self) -> &'static str {
        entry(self).name()
    }
}

/// Builds the model a scenario names.
pub fn build(scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
    entry(scenario.model).build(scenario)
}

/// What `auto` sets beyond [`MethodName::resolve`]'s rule for one model: the method, BDF's
/// maximum order and the Newton settings (each only where the run sets none).
#[derive(Debug, Clone, PartialEq)]
pub struct AutoSettings {
    pub method: MethodName,
    pub max_order: Option<u32>,
    pub implicit: ImplicitOptions,
}

/// What the `modes` command asks of a model (its flags, model-neutral).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModesRequest {
    /// `--longitudinal-modes`, `--lateral-modes`: N and M of the assumed modes.
    pub longitudinal_modes: Option<usize>,
    pub lateral_modes: Option<usize>,
    /// `--basis`: the longitudinal basis by its scenario name (`"legendre"`, `"monomial"`).
    pub basis: Option<String>,
    /// `--convergence`: also the convergence tables.
    pub convergence: bool,
    /// `--count`: modes per problem.
    pub count: Option<usize>,
    /// `--shapes-csv` was given: the report includes the mode shapes as CSV.
    pub shapes_csv: bool,
    /// `--json`: the report as pretty JSON instead of text.
    pub json: bool,
}

/// A `modes` report: what goes to stdout, and the shapes' CSV when asked for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModesReport {
    pub text: String,
    pub shapes_csv: Option<Vec<u8>>,
}

/// Why a `modes` report failed: the user's input (exit 2) or the computation (exit 1).
#[derive(Debug)]
pub enum ReportError {
    Input(Box<dyn std::error::Error + Send + Sync>),
    Run(Box<dyn std::error::Error + Send + Sync>),
}

impl ReportError {
    pub fn input(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self::Input(e.into())
    }

    pub fn run(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self::Run(e.into())
    }
}

impl From<ScenarioError> for ReportError {
    fn from(e: ScenarioError) -> Self {
        Self::input(e)
    }
}

/// Periods (h) of the positive frequencies; None for an unstable (ω² ≤ 0) mode.
pub fn periods_h(frequencies: &[f64], omega: f64) -> Vec<Option<f64>> {
    frequencies
        .iter()
        .map(|&f| (f > 0.0).then(|| 2.0 * std::f64::consts::PI / (f * omega) / 3600.0))
        .collect()
}

pub fn show_periods(periods: &[Option<f64>]) -> String {
    periods
        .iter()
        .take(8)
        .map(|p| p.map_or("unstable".into(), |p| format!("{p:.3}")))
        .collect::<Vec<_>>()
        .join("  ")
}

/// A model's entry: its name, its construction and the policies it owns. Every policy has a
/// default, the generic behaviour.
pub trait ModelPolicy: Sync {
    /// The scenario's `model` key and [`Model::name`].
    fn name(&self) -> &'static str;

    /// The model of a scenario.
    fn build(&self, scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError>;

    /// The model-specific scenario sections this model reads (`"elastic"`, `"finite_element"`,
    /// `"pendulum"`; a section may have several owners): a scenario that sets keys of a
    /// section its model does not own is refused, since the model would ignore them.
    fn own_sections(&self) -> &'static [&'static str] {
        &[]
    }

    /// `auto`'s model-specific settings for a run with `run.method = "auto"` (None: the
    /// generic rule, [`MethodName::resolve`]).
    fn auto_settings(&self, _model: &dyn Model, _run: &RunParams) -> Option<AutoSettings> {
        None
    }

    /// The model's own lines of the `run` digest, each ending in a newline.
    fn digest_lines(&self, _summary: &RunSummary) -> String {
        String::new()
    }

    /// The bench's reference integrator and its independent check.
    fn bench_reference_pair(&self) -> (Variant, Variant) {
        (Variant::BDF, Variant::ADAMS)
    }

    /// The outputs whose differences are the bench's `error_modal`, one row per output time
    /// of `table` (empty: α only).
    fn bench_outputs(&self, _table: &Table) -> Vec<Vec<f64>> {
        Vec::new()
    }

    /// What `error_modal` measures, for the bench table's legend (None: the modal
    /// coordinates, no legend).
    fn bench_modal_legend(&self) -> Option<&'static str> {
        None
    }

    /// The ribbon of a scenario whose free libration the release tables of `launch` read
    /// (§6.2: Eq. 6.3 and Fig. 6.5), with a fixed base and no climbers.
    fn release_ribbon(&self, scenario: &Scenario) -> Result<Box<dyn LibratingRibbon>, DesignError>;

    /// The `modes` report of a scenario of this model; `warn` receives its warnings as they
    /// are found. By default none: an input error naming the model.
    fn modes_report(
        &self,
        _scenario: &Scenario,
        _request: &ModesRequest,
        _warn: &mut dyn FnMut(&str),
    ) -> Result<ModesReport, ReportError> {
        Err(ReportError::input(format!(
            "`modes` has no report for model = \"{}\"",
            self.name()
        )))
    }
}
