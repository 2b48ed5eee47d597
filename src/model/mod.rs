//! The one model interface above the ODE seam.
//!
//! [`crate::solver::OdeSystem`] is what an integrator needs (dimension, right-hand side,
//! Jacobian). [`Model`] is what a *run* needs besides: the initial state and tolerances, the
//! climbers whose schedule cuts the run into segments, the libration and payload state that
//! events and releases read, the output columns and plot panels, the model's own summary, and
//! a hook for scheduled events that may reset the state. [`crate::run::run`] does everything
//! else — durations, schedules, releases and orbits, summaries, progress — once for every model.
//!
//! Adding a model is one folder that implements [`Model`] and one line in [`build`].

use crate::climber::Climber;
use crate::scenario::{ModelKind, RunParams};
use crate::scenario::{Scenario, ScenarioError};
use crate::solver::{DaeSystem, ModelError, OdeSystem};

pub mod libration;
pub use libration::LibrationMode;

/// Where a payload is at an instant: Earth-centred position and velocity (m, m/s) in the
/// Earth-fixed (e_v, e_h) basis at the instant, the frame's rotation included, and the
/// climber's own speed along the ribbon (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadState {
    pub position_m: [f64; 2],
    pub velocity_m_s: [f64; 2],
    pub speed_along_ribbon_m_s: f64,
}

/// Per-climber output: position along the ribbon (m), altitude (m), speed (m/s), thrust (N).
pub const CLIMBER_COLUMNS: [&str; 4] = ["position_m", "altitude_m", "speed_m_s", "thrust_n"];

/// A scheduled instant of a run (a segment end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// A climber's acceleration jumps (ramp start or end): the integrator restarts.
    Kink,
    /// Climber `climber` reaches the end of leg `leg`.
    Arrival { climber: usize, leg: usize },
    /// Time-triggered payload release `index` of the scenario's `[[releases]]`.
    Release { index: usize },
}

/// A state event of a model's own (rupture, slack), found by rootfinding: what happened,
/// when and where.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModelEvent {
    /// `"rupture"`, `"slack"`, `"taut"`, …
    pub kind: String,
    pub t_s: f64,
    pub t_days: f64,
    /// Where, when the model resolves the ribbon (element index, its mid-element altitude).
    pub element: Option<usize>,
    pub altitude_m: Option<f64>,
    /// The stress there (Pa).
    pub stress_pa: Option<f64>,
    /// One sentence for the digest and error messages.
    pub message: String,
    /// The run stopped here.
    pub stopped_run: bool,
}

/// A plot panel: caption, y label and (legend, column, scale) series drawn from the output
/// table against days.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelSpec {
    pub caption: String,
    pub y_label: String,
    pub series: Vec<(String, String, f64)>,
}

impl PanelSpec {
    pub fn new(caption: &str, y_label: &str, series: Vec<(String, String, f64)>) -> Self {
        Self {
            caption: caption.into(),
            y_label: y_label.into(),
            series,
        }
    }
}

/// A model a run can integrate. Times are τ = Ωt and states are in model units; everything a
/// model returns for output is SI.
pub trait Model: OdeSystem {
    /// `"rigid"`, `"elastic"`: the scenario's `model` key.
    fn name(&self) -> &'static str;

    /// Ω (rad/s): the time scale, τ = Ωt.
    fn omega(&self) -> f64;

    /// The planet: releases and their orbits (Ch. 6) need μ and R.
    fn earth(&self) -> crate::earth::Earth;

    /// The climbers on their prescribed schedules (model units).
    fn climbers(&self) -> &[Climber];

    /// The initial state (model units).
    fn initial_state(&self) -> &[f64];

    /// Absolute tolerance of every state component (model units), from the SI tolerances of
    /// `run`, converted once.
    fn absolute_tolerances(&self, run: &RunParams) -> Vec<f64>;

    /// [α (rad), α' (rad per τ)] of state `y`: the libration every model reports.
    fn libration(&self, y: &[f64]) -> [f64; 2];

    /// The frequency (per τ) of free libration about the parked state, the W of Eq. (4.23)'s
    /// residual amplitude, and a sentence saying how it was found.
    fn libration_frequency(&mut self) -> (f64, String);

    /// The lowest ("libration") mode of the model's linearisation about the state with every
    /// climber parked after its last arrival ([`LibrationMode`]: frequency, where it came
    /// from, left and right eigenvectors): a run's residual libration is a state's projection
    /// onto it, and `plan` times and checks its climbs by it. None where the model has none
    /// (a run then reports Eq. 4.23's amplitude with [`libration_frequency`](Self::libration_frequency)).
    fn libration_mode(&mut self) -> Option<LibrationMode> {
        None
    }

    /// Where the payload on climber `k` is at (τ, y).
    fn payload_state(&mut self, k: usize, tau: f64, y: &[f64]) -> PayloadState;

    /// Climber outputs in SI (see [`CLIMBER_COLUMNS`]) of every climber at (τ, y).
    fn climber_outputs(
        &mut self,
        tau: f64,
        y: &[f64],
        out: &mut [[f64; 4]],
    ) -> Result<(), ModelError>;

    /// Names (with units) of the model's own output columns, after `t_s` and `t_days` and
    /// before the climbers'.
    fn columns(&self) -> Vec<String>;

    /// Writes the model's columns at (τ, y) into `row` (length `columns().len()`).
    fn write_row(&mut self, tau: f64, y: &[f64], row: &mut [f64]) -> Result<(), ModelError>;

    /// Called at each scheduled event with the state there; may change the state (return
    /// `true` then), the integration restarts from it. An output row at the event's instant
    /// holds the state before the event; the event's record (arrival, release) the state after.
    fn on_event(&mut self, _event: Event, _tau: f64, _y: &mut [f64]) -> Result<bool, ModelError> {
        Ok(false)
    }

    /// The model's own summary entries (SI keys), from the whole output table.
    fn summary(&mut self, table: &crate::run::Table) -> serde_json::Map<String, serde_json::Value>;

    /// Plot panels of `plot.svg`, drawn from the output table.
    fn plot_panels(&self) -> Vec<PanelSpec>;

    /// Non-fatal findings of the set-up (an accepted overstress, …).
    fn warnings(&self) -> &[String];

    /// A simpler model to run beside this one over the same schedule, whose libration is
    /// written as `alpha_<name>_rad` and summarised as `<name>_…` (the elastic model's rigid
    /// comparison).
    fn companion(&self) -> Option<Box<dyn Model>> {
        None
    }

    /// Extra output files of the run (name, bytes), written by `run` in the same atomic set
    /// as timeseries.csv, from what the model gathered while the output table was written
    /// (the finite-element model's tension.csv), handed over: the model keeps no copy (the
    /// 1,000-element 30-day tension file alone is 63 MB).
    fn extra_files(&mut self) -> Vec<(String, Vec<u8>)> {
        Vec::new()
    }

    /// Whether the model has a residual form `F(τ, y, y') = 0` for IDA (`run.method =
    /// "ida"`): [`residual_form`](Self::residual_form) is `Some` then.
    fn has_residual_form(&self) -> bool {
        false
    }

    /// The model's residual form, the same equations as its ODE form with the same states
    /// (so that `y' = f(τ, y)` is consistent with it), for IDA.
    fn residual_form(&mut self) -> Option<&mut dyn DaeSystem> {
        None
    }

    /// Number of the model's own root functions (state events: rupture, slack), found by
    /// rootfinding beside the releases'.
    fn num_event_roots(&self) -> usize {
        0
    }

    /// Writes the model's root functions at (τ, y) into `g` (length `num_event_roots()`); an
    /// event fires where one changes sign.
    fn event_roots(&mut self, _tau: f64, _y: &[f64], _g: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }

    /// Whether root `k` ends the run where it fires (a rupture the scenario does not accept).
    fn event_root_stops(&self, _k: usize) -> bool {
        false
    }

    /// The record of root `k` firing in `direction` (+1 rising, −1 falling) at (τ, y); None
    /// for a crossing the model does not report.
    fn event_record(
        &mut self,
        _k: usize,
        _direction: i32,
        _tau: f64,
        _y: &[f64],
    ) -> Option<ModelEvent> {
        None
    }

    /// M̄e of climber `k` (Eq. 4.20), where the model defines it.
    fn climber_mass_ratio(&self, _k: usize) -> Option<f64> {
        None
    }
}

/// Builds the model a scenario names: the one dispatch over [`ModelKind`].
pub fn build(scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
    Ok(match scenario.model {
        ModelKind::Rigid => Box::new(crate::rigid::RigidModel::from_scenario(scenario)?),
        ModelKind::Elastic => Box::new(crate::elastic::ElasticModel::from_scenario(scenario)?),
        ModelKind::FiniteElement => Box::new(crate::fem::FemModel::from_scenario(scenario)?),
    })
}
