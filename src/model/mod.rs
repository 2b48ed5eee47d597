//! The one model interface above the ODE seam.
//!
//! [`crate::solver::OdeSystem`] is what an integrator needs (dimension, right-hand side,
//! Jacobian). [`Model`] is what a *run* needs besides: the initial state and tolerances, the
//! climbers whose schedule cuts the run into segments, the libration and payload state that
//! events and releases read, the output columns and plot panels, the model's own summary, and
//! a hook for scheduled events that may reset the state. [`crate::run::run`] does everything
//! else — durations, schedules, releases and orbits, summaries, progress — once for every model.
//!
//! Adding a model is one folder that implements [`Model`] and its policy, and one row of
//! [`registry::MODELS`].

pub mod registry;

use crate::climber::Climber;
use crate::scenario::RunParams;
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

/// Largest |α| (rad) of every model's range of validity ([`Model::validity`]), the same bound
/// as `initial.alpha_rad`'s. The equations of motion themselves are exact in α (the rigid
/// ribbon's Eqs. 3.16–3.17 and the elastic and finite-element ribbons' geometry), but what the
/// models and the run build on them is small-angle: the aerodynamic quadrature covers the
/// lowest `top_altitude_m` of the ribbon as if it were vertical (cos α ≈ 1; 0.88 at 0.5 rad),
/// the wind bubble's basis V_a and Eq. (5.51) assume a near-vertical ribbon, and the
/// libration frequency W and the residual libration of Eq. (4.23) are the linearisation
/// about α = 0 (sin α = α within 4 % at 0.5 rad); the thesis expects |α| < 5° (Ch. 3). Beyond
/// π/2 a straight ribbon would pass below the ground at its base.
pub const MAX_LIBRATION_RAD: f64 = 0.5;

/// The libration bound of [`Model::validity`]: None within ±[`MAX_LIBRATION_RAD`].
pub fn libration_validity(model: &str, alpha_rad: f64) -> Option<String> {
    (alpha_rad.is_nan() || alpha_rad.abs() > MAX_LIBRATION_RAD)
        .then(|| libration_validity_message(model, alpha_rad))
}

/// The sentence of a run that left the libration bound at α (rad).
pub fn libration_validity_message(model: &str, alpha_rad: f64) -> String {
    format!(
        "the libration |α| = {} rad left the {model} model's range of validity |α| ≤ {} \
         rad (its aerodynamics, linear libration frequency and residual are small-angle)",
        crate::check::show_fixed(alpha_rad.abs(), 4),
        crate::check::show(MAX_LIBRATION_RAD)
    )
}

/// The libration bound as a smooth margin, positive inside: 1 − (α/α_max)².
pub fn libration_margin(alpha_rad: f64) -> f64 {
    1.0 - (alpha_rad / MAX_LIBRATION_RAD).powi(2)
}

/// A copy of a model in a new box, for a model built once and run many times (`bench`: once
/// per design, each cell on its own copy of the model as built). Every [`Model`] has it: it is
/// implemented for each model that is `Clone`.
pub trait CloneModel {
    /// A copy of the model in its present state.
    fn clone_model(&self) -> Box<dyn Model>;
}

impl<T: Model + Clone + 'static> CloneModel for T {
    fn clone_model(&self) -> Box<dyn Model> {
        Box::new(self.clone())
    }
}

/// A model a run can integrate. Times are τ = Ωt and states are in model units; everything a
/// model returns for output is SI. A model is `Clone` ([`CloneModel`]).
pub trait Model: OdeSystem + CloneModel {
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

    /// Computes and keeps what depends on the design alone and every run's summary needs (the
    /// libration mode and frequencies), so that copies of the model made afterwards share it:
    /// a benchmark calls it once before its cells. Models that keep nothing do nothing.
    fn precompute_design(&mut self) {}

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

    /// The model's residual form `F(τ, y, y') = 0` for IDA (`run.method = "ida"`), the same
    /// equations as its ODE form with the same states (so that `y' = f(τ, y)` is consistent
    /// with it).
    fn residual_form(&mut self) -> Option<&mut dyn DaeSystem> {
        None
    }

    /// The model's own root functions (state events: rupture, slack), found by rootfinding
    /// beside the releases'. Their number is read once, when a run starts.
    fn event_roots(&mut self) -> Option<&mut dyn EventRoots> {
        None
    }

    /// Quantities whose largest magnitude the run finds on the integrator's solution (the
    /// roots of their rates), not on the output rows: independent of `run.output_interval_s`.
    fn extrema(&mut self) -> Option<&mut dyn Extrema> {
        None
    }

    /// Where state `y` leaves the model's range of validity: None inside it, otherwise the
    /// sentence naming the bound left and its value. The run checks every output row and
    /// stops at the first one outside, with exit 1. By default |α| ≤ [`MAX_LIBRATION_RAD`].
    fn validity(&self, y: &[f64]) -> Option<String> {
        libration_validity(self.name(), self.libration(y)[0])
    }

    /// Number of the bounds of [`validity_margins`](Self::validity_margins) (read once, when
    /// a run starts): by default one, the libration's.
    fn validity_count(&self) -> usize {
        1
    }

    /// The bounds of the range of validity as smooth margins, positive inside and zero on the
    /// bound (order one): the run's stopping roots, so that it stops where a bound is
    /// crossed, between output rows too. By default [`libration_margin`].
    fn validity_margins(&self, y: &[f64], g: &mut [f64]) {
        g[0] = libration_margin(self.libration(y)[0]);
    }

    /// The sentence naming bound `k` of [`validity_margins`](Self::validity_margins) and its
    /// value at `y`, where the run crossed it.
    fn validity_message(&self, _k: usize, y: &[f64]) -> String {
        libration_validity_message(self.name(), self.libration(y)[0])
    }

    /// M̄e of climber `k` (Eq. 4.20), where the model defines it.
    fn climber_mass_ratio(&self, _k: usize) -> Option<f64> {
        None
    }

    /// The scenario keys of the parameters the model differentiates, in the order of its
    /// [`OdeSystem::parameters`] (empty: none; `space-elevator sensitivity`).
    fn parameter_keys(&self) -> Vec<String> {
        Vec::new()
    }
}

/// A model's own state events, found by rootfinding ([`Model::event_roots`]).
pub trait EventRoots {
    /// Number of root functions (read once when a run starts; a later answer that differs
    /// fails the run).
    fn event_root_count(&self) -> usize;

    /// Writes the root functions at (τ, y) into `g` (length
    /// [`event_root_count`](Self::event_root_count)); an event fires where one changes sign.
    fn event_root_values(&mut self, tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError>;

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
}

/// Quantities of a model whose maxima over a run come from the solution ([`Model::extrema`]):
/// each quantity's rate is a root function of the run, and the quantity at its roots (its
/// extrema), at the output rows and at the scheduled events gives the maximum (its largest
/// magnitude; for a key that starts with `min_`, its least value). The number of quantities is
/// read once, when a run starts.
pub trait Extrema {
    /// The summary key (SI) of each quantity's largest magnitude, e.g.
    /// `max_abs_base_displacement_m`; it replaces the model's own entry of that name.
    fn extremum_keys(&self) -> &'static [&'static str];

    /// Writes the quantities at (τ, y), in SI, into `q` (one per key).
    fn extremum_values(&mut self, tau: f64, y: &[f64], q: &mut [f64]);

    /// Writes their rates of change at (τ, y) into `rate` (one per key, any positive scale):
    /// the roots are the quantities' extrema.
    fn extremum_rates(&mut self, tau: f64, y: &[f64], rate: &mut [f64]);

    /// Receives the run's largest magnitudes (one per key) before [`Model::summary`] is
    /// called, for the model's entries derived from them.
    fn record_maxima(&mut self, _maxima: &[f64]) {}
}

/// Builds the model a scenario names ([`registry::build`]).
pub fn build(scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
    registry::build(scenario)
}
