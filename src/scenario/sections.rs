//! Scenario sections of a simulation run: model, climbers, initial state, solver settings
//! (all SI), and their conversion to the non-dimensional model.

use crate::check;
use crate::climber::{Climber, Leg};
use crate::solver::{ImplicitOptions, Interpolant, JacobianMode, LinearSolverChoice};
use serde::{Deserialize, Serialize};

/// Which model a run integrates: the registry's list.
pub use crate::model::registry::ModelKind;

/// The elastic model's modes and damping (scenario table `[elastic]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElasticParams {
    /// N, longitudinal assumed modes, 1 to 60.
    pub longitudinal_modes: usize,
    /// M, lateral sinusoidal modes, 0 to 400.
    pub lateral_modes: usize,
    /// Add the aerodynamic lateral basis V_a (Eq. 5.6); needs `[aerodynamics]` with wind.
    pub aerodynamic_mode: bool,
    /// Longitudinal basis: "legendre" (well conditioned) or "monomial" (the thesis's).
    pub basis: crate::elastic::basis::LongitudinalBasis,
    /// ζ, Kelvin–Voigt damping as the damping ratio of the first longitudinal mode, [0, 1).
    pub damping_ratio: f64,
    /// Or the Kelvin–Voigt time constant η of σ = E(ε + η ε̇) directly (s), ≥ 0; exclusive
    /// with `damping_ratio`.
    pub kelvin_voigt_time_s: Option<f64>,
    /// Altitudes (m along the ribbon) whose lateral displacement is written out.
    pub output_altitudes_m: Vec<f64>,
}

impl Default for ElasticParams {
    fn default() -> Self {
        Self {
            longitudinal_modes: 3,
            lateral_modes: 3,
            aerodynamic_mode: false,
            basis: crate::elastic::basis::LongitudinalBasis::Legendre,
            damping_ratio: 0.0,
            kelvin_voigt_time_s: None,
            output_altitudes_m: vec![1.0e5, 3.5786e7],
        }
    }
}

/// One leg of a climber's path (scenario `[[climbers]]` … `legs = [{…}]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    /// Destination as a fraction of the ribbon length, in [0, 1] …
    pub to_fraction: Option<f64>,
    /// … or as a distance along the ribbon from the base (m): the altitude of a vertical ribbon.
    pub to_altitude_m: Option<f64>,
    /// V_c, cruise speed (km/h), > 0.
    pub speed_km_h: f64,
    /// T_R = T_a/T_c ≥ 0, Eq. (3.37); 0 is constant speed.
    pub time_ratio: f64,
    /// Rest before this leg (s), ≥ 0.
    #[serde(default)]
    pub dwell_s: f64,
    /// Departure time of this leg (s); by default the previous arrival plus `dwell_s`.
    pub start_s: Option<f64>,
}

/// A climber (scenario `[[climbers]]`): a single leg given inline (`to_fraction`,
/// `speed_km_h`, `time_ratio`) or a list of `legs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ClimberSpec {
    /// m_e (kg), > 0, at most m_e,max of Eq. (2.29) unless `run.accept_overstress`.
    pub mass_kg: f64,
    /// Departure time (s), ≥ 0.
    #[serde(default)]
    pub start_s: f64,
    /// Starting point, a fraction of the ribbon length in [0, 1] (default 0) …
    pub from_fraction: Option<f64>,
    /// … or a distance along the ribbon (m).
    pub from_altitude_m: Option<f64>,
    pub to_fraction: Option<f64>,
    pub to_altitude_m: Option<f64>,
    pub speed_km_h: Option<f64>,
    pub time_ratio: Option<f64>,
    #[serde(default)]
    pub legs: Vec<LegSpec>,
}

/// Initial state (scenario `[initial]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    pub alpha_rad: f64,
    pub alpha_rate_rad_s: f64,
    pub base_displacement_m: f64,
    pub base_velocity_m_s: f64,
}

/// Integrator names and their policy: the table in [`crate::solver::methods`].
pub use crate::solver::MethodName;

/// Solver and output settings (scenario `[run]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunParams {
    /// Length of the run (s); default: the last arrival plus 10 days (30 days without climbers).
    pub duration_s: Option<f64>,
    /// Spacing of the output rows (s).
    pub output_interval_s: f64,
    pub method: MethodName,
    pub rtol: f64,
    pub atol_alpha_rad: f64,
    pub atol_alpha_rate_rad_s: f64,
    pub atol_base_m: f64,
    pub atol_base_velocity_m_s: f64,
    /// Absolute tolerance of the elastic model's modal coordinates A_k, B_k, C and their
    /// τ-rates (dimensionless: strains and lengths over L0).
    pub atol_modal: f64,
    /// Absolute tolerance of the elastic ribbon's displacement (m): when set, it replaces
    /// `atol_modal` for the modal coordinates A_k, B_k, C, converted once to model units
    /// (a modal coordinate of 1 moves the ribbon by at most L0), so that "1 m" means the same
    /// in every model.
    pub atol_elastic_m: Option<f64>,
    /// Absolute tolerance of the elastic ribbon's velocity (m/s): when set, it replaces
    /// `atol_modal` for the modal rates (converted with L0 Ω).
    pub atol_elastic_velocity_m_s: Option<f64>,
    pub jacobian: JacobianMode,
    /// Internal steps allowed per output interval.
    pub max_steps: u64,
    pub max_step_s: Option<f64>,
    pub max_order: Option<u32>,
    pub stability_limit_detection: bool,
    /// Run climbers heavier than m_e,max of Eq. (2.29) (with a warning naming the ratio).
    pub accept_overstress: bool,
    /// Newton iteration of the implicit methods (CVODE BDF and Adams, ARKODE's DIRK and IMEX
    /// tables); unset: SUNDIALS's default. The safety factor of the convergence test
    /// (default 0.1 of the local error tolerance), in (0, 1].
    pub newton_conv_coef: Option<f64>,
    /// Newton iterations per stage (per step for CVODE) before a convergence failure
    /// (default 3), in [1, 100].
    pub newton_max_iters: Option<u32>,
    /// Steps between Newton-matrix setups (default 20), in [1, 10^6].
    pub newton_setup_frequency: Option<u32>,
    /// Steps between Jacobian evaluations (default 51), in [1, 10^9].
    pub newton_jacobian_frequency: Option<u64>,
    /// Relative change of h·γ that triggers a Newton-matrix setup (default 0.2 ARKODE,
    /// 0.3 CVODE), in (0, 10].
    pub newton_delta_gamma_max: Option<f64>,
    /// ARKODE only: the stage predictor (0 trivial, the default; 1 maximum order; 2 variable
    /// order; 3 cutoff order; 4 bootstrap).
    pub implicit_predictor: Option<u32>,
    /// ARKODE only: take a stage's f_I from its Newton solution instead of a new evaluation.
    pub implicit_deduce_rhs: Option<bool>,
    /// ARKODE only: one Newton iteration per stage on a current Newton matrix
    /// (`ARKStepSetLinear`), the Jacobian evaluated at every matrix setup unless
    /// `newton_jacobian_frequency` says otherwise.
    pub implicit_linear: Option<bool>,
    /// ARKODE only: dense output between internal steps, `"hermite"` (ARKODE's default) or
    /// `"lagrange"`.
    pub implicit_interpolant: Option<Interpolant>,
    /// The Newton iterations' linear solver: `"auto"` (the model's own where it has one:
    /// the finite-element ribbon's half-size band system; SUNDIALS's dense or band solver
    /// otherwise) or `"sundials"` (SUNDIALS's, always).
    pub linear_solver: LinearSolverChoice,
}

impl Default for RunParams {
    fn default() -> Self {
        Self {
            duration_s: None,
            output_interval_s: 3600.0,
            method: MethodName::Auto,
            rtol: 1e-9,
            atol_alpha_rad: 1e-12,
            atol_alpha_rate_rad_s: 1e-17,
            atol_base_m: 1e-6,
            atol_base_velocity_m_s: 1e-11,
            atol_modal: 1e-12,
            atol_elastic_m: None,
            atol_elastic_velocity_m_s: None,
            jacobian: JacobianMode::Analytic,
            max_steps: 100_000,
            max_step_s: None,
            max_order: None,
            stability_limit_detection: false,
            accept_overstress: false,
            newton_conv_coef: None,
            newton_max_iters: None,
            newton_setup_frequency: None,
            newton_jacobian_frequency: None,
            newton_delta_gamma_max: None,
            implicit_predictor: None,
            implicit_deduce_rhs: None,
            implicit_linear: None,
            implicit_interpolant: None,
            linear_solver: LinearSolverChoice::Auto,
        }
    }
}

impl RunParams {
    /// The solver's implicit (Newton) options of these settings.
    pub fn implicit_options(&self) -> ImplicitOptions {
        ImplicitOptions {
            max_nonlin_iters: self.newton_max_iters,
            nonlin_conv_coef: self.newton_conv_coef,
            max_err_test_fails: None,
            predictor: self.implicit_predictor,
            lsetup_frequency: self.newton_setup_frequency,
            jac_eval_frequency: self.newton_jacobian_frequency,
            delta_gamma_max: self.newton_delta_gamma_max,
            deduce_implicit_rhs: self.implicit_deduce_rhs,
            linear: self.implicit_linear,
            interpolant: self.implicit_interpolant,
        }
    }

    /// Range checks of the Newton and ARKODE keys, and their refusal where the scenario's
    /// method is one they do not fit (with `auto`, or a method given on the command line,
    /// they apply to the methods they fit: `ImplicitOptions::for_method`).
    fn validate_implicit(&self) -> Result<(), SpecError> {
        let key = |k: &str| format!("run.{k}");
        if let Some(c) = self.newton_conv_coef {
            check::within(
                &key("newton_conv_coef"),
                c,
                1e-12,
                1.0,
                "fraction of the local error tolerance",
            )?;
        }
        if let Some(g) = self.newton_delta_gamma_max {
            check::within(
                &key("newton_delta_gamma_max"),
                g,
                1e-12,
                10.0,
                "relative change of h·γ",
            )?;
        }
        for (k, v, lo, hi, unit) in [
            (
                "newton_max_iters",
                self.newton_max_iters.map(u64::from),
                1,
                100,
                "iterations",
            ),
            (
                "newton_setup_frequency",
                self.newton_setup_frequency.map(u64::from),
                1,
                1_000_000,
                "steps",
            ),
            (
                "newton_jacobian_frequency",
                self.newton_jacobian_frequency,
                1,
                1_000_000_000,
                "steps",
            ),
            (
                "implicit_predictor",
                self.implicit_predictor.map(u64::from),
                0,
                4,
                "0 trivial, 1 maximum order, 2 variable order, 3 cutoff order, 4 bootstrap",
            ),
        ] {
            if let Some(n) = v.filter(|n| !(lo..=hi).contains(n)) {
                return Err((
                    key(k),
                    format!("must be in [{lo}, {hi}] ({unit}), found {n}"),
                ));
            }
        }
        let arkode_only = self.implicit_predictor.is_some()
            || self.implicit_deduce_rhs.is_some()
            || self.implicit_linear.is_some()
            || self.implicit_interpolant.is_some();
        let newton = arkode_only
            || self.newton_conv_coef.is_some()
            || self.newton_max_iters.is_some()
            || self.newton_setup_frequency.is_some()
            || self.newton_jacobian_frequency.is_some()
            || self.newton_delta_gamma_max.is_some();
        // The error names the first key given that the method does not take.
        let (newton_keys, arkode_keys) = self.method_specific_keys();
        let method = self.method.name();
        match self.method {
            MethodName::ErkDp | MethodName::ErkDefault if newton => Err((
                key(newton_keys.first().or(arkode_keys.first()).copied().unwrap_or("method")),
                format!("the run.newton_* and run.implicit_* keys apply to the implicit methods (bdf, adams, the ARKODE DIRK and IMEX tables), not to an explicit Runge–Kutta method (run.method = \"{method}\"); remove the key or choose an implicit method"),
            )),
            MethodName::Bdf | MethodName::Adams if arkode_only => Err((
                key(arkode_keys.first().copied().unwrap_or("method")),
                format!("run.implicit_predictor, run.implicit_deduce_rhs, run.implicit_linear and run.implicit_interpolant apply to the ARKODE DIRK and IMEX tables only, not to CVODE's bdf and adams (run.method = \"{method}\"); remove the key or choose an ARKODE table"),
            )),
            _ => Ok(()),
        }
    }

    /// The Newton keys and the ARKODE-only keys that are set, by name (without `run.`).
    fn method_specific_keys(&self) -> (Vec<&'static str>, Vec<&'static str>) {
        let newton = [
            ("newton_conv_coef", self.newton_conv_coef.is_some()),
            ("newton_max_iters", self.newton_max_iters.is_some()),
            (
                "newton_setup_frequency",
                self.newton_setup_frequency.is_some(),
            ),
            (
                "newton_jacobian_frequency",
                self.newton_jacobian_frequency.is_some(),
            ),
            (
                "newton_delta_gamma_max",
                self.newton_delta_gamma_max.is_some(),
            ),
        ];
        let arkode = [
            ("implicit_predictor", self.implicit_predictor.is_some()),
            ("implicit_deduce_rhs", self.implicit_deduce_rhs.is_some()),
            ("implicit_linear", self.implicit_linear.is_some()),
            ("implicit_interpolant", self.implicit_interpolant.is_some()),
        ];
        let set = |keys: &[(&'static str, bool)]| {
            keys.iter().filter(|(_, s)| *s).map(|(k, _)| *k).collect()
        };
        (set(&newton), set(&arkode))
    }
}

/// (key, message) of a range error.
pub type SpecError = (String, String);

/// Most output rows a run may write (`run.duration_s / run.output_interval_s`), defined with
/// the run's own size check; a scenario with an explicit duration is refused beyond it already
/// when it is read.
pub use crate::run::MAX_OUTPUT_ROWS;

/// Fastest climber cruise speed accepted (km/h): 10 km/s, two orders of magnitude above any
/// climber concept and beyond which a "climber" would be a projectile (escape speed 11.2 km/s).
pub const MAX_CLIMBER_SPEED_KM_H: f64 = 36_000.0;

/// The climber-mass bounds of `climbers[].mass_kg`, the design's `operations.climber_mass_kg`
/// and `stability --climber-kg`: one range, [1, 1e6] kg.
pub use crate::design::{MAX_CLIMBER_MASS_KG, MIN_CLIMBER_MASS_KG};

/// Range of `run.output_interval_s` and `run.max_step_s` (s): from 1 µs (below it a time in
/// model units τ = Ωt, Ω ≈ 7.3e-5 rad/s, is a subnormal or 0 and the solver has no step) to
/// 1e12 s, about 32,000 years.
pub const TIME_STEP_RANGE_S: (f64, f64) = (1e-6, 1e12);

/// The smallest absolute tolerance accepted, as a fraction of the key's ceiling (e.g.
/// `run.atol_alpha_rad` in [1e-21, 0.1] rad): twenty orders of magnitude of error control, and
/// error weights that stay finite.
pub const ATOL_FLOOR: f64 = 1e-20;

/// Longest Kelvin–Voigt time constant η accepted (s), `elastic.kelvin_voigt_time_s` and
/// `finite_element.kelvin_voigt_time_s`: 11.6 days, about 70 times the critical damping of the
/// thesis ribbon's first longitudinal mode (η ω₁/2 ≈ 70); beyond it the ribbon's elastic
/// response is frozen over any run, and η = 1e300 overflows the stress.
pub const MAX_KELVIN_VOIGT_TIME_S: f64 = 1.0e6;

/// Tightest and loosest relative tolerance accepted: below ~100 ε (ε = 2.2e-16) SUNDIALS
/// cannot meet the tolerance and fails with too-much-accuracy errors; above 0.1 nothing
/// computed is meaningful.
pub const RTOL_RANGE: (f64, f64) = (1e-14, 1e-1);

fn fraction_or_altitude(
    key: &str,
    fraction: Option<f64>,
    altitude: Option<f64>,
    length_m: f64,
    default: Option<f64>,
) -> Result<f64, SpecError> {
    match (fraction, altitude) {
        (Some(_), Some(_)) => Err((
            format!("{key}_fraction"),
            format!("give {key}_fraction or {key}_altitude_m, not both"),
        )),
        (Some(f), None) => {
            check::within(
                &format!("{key}_fraction"),
                f,
                0.0,
                1.0,
                "fraction of the ribbon length",
            )?;
            Ok(f)
        }
        (None, Some(a)) => {
            check::within(
                &format!("{key}_altitude_m"),
                a,
                0.0,
                length_m,
                "m along the ribbon",
            )?;
            Ok(a / length_m)
        }
        (None, None) => default.ok_or_else(|| {
            (
                format!("{key}_fraction"),
                format!("is required (or {key}_altitude_m)"),
            )
        }),
    }
}

/// A cruise speed (km/h) in (0, [`MAX_CLIMBER_SPEED_KM_H`]].
fn check_speed(key: &str, v: f64) -> Result<(), SpecError> {
    check::positive(key, v, "km/h")?;
    if v > MAX_CLIMBER_SPEED_KM_H {
        return Err((
            key.into(),
            format!(
                "must be at most {} km/h (10 km/s: a climber, not a projectile), found {}",
                check::show(MAX_CLIMBER_SPEED_KM_H),
                check::show(v)
            ),
        ));
    }
    Ok(())
}

/// A leg's timing in model units must be finite: a speed that underflows (5e-324 km/h), a
/// time ratio that swallows the cruise (T_R = 1e308) or a start near the end of the f64 range
/// would give infinite or zero durations. The key (relative to the leg) and message.
fn check_leg_times(leg: &Leg, omega: f64) -> Result<(), (&'static str, String)> {
    let seconds = |tau: f64| check::show_sig(tau / omega, 6);
    if !(leg.cruise_speed > 0.0 && leg.cruise_time().is_finite()) {
        return Err((
            "speed_km_h",
            format!(
                "is too small: the leg would take {} s (not a finite time)",
                seconds(leg.cruise_time())
            ),
        ));
    }
    if !(leg.duration().is_finite() && leg.duration() > 0.0 && leg.ramp_time() > 0.0)
        && leg.time_ratio > 0.0
    {
        return Err((
            "time_ratio",
            format!(
                "= {} leaves the leg no finite, positive ramp and cruise times (T_R, dimensionless)",
                check::show(leg.time_ratio)
            ),
        ));
    }
    if !leg.arrival().is_finite() {
        return Err((
            "start_s",
            format!(
                "= {} s gives an arrival time beyond the range of a 64-bit float",
                seconds(leg.start)
            ),
        ));
    }
    Ok(())
}

/// `duration_s / output_interval_s` must not exceed [`MAX_OUTPUT_ROWS`].
fn check_row_count(duration_s: f64, output_interval_s: f64) -> Result<(), SpecError> {
    let rows = duration_s / output_interval_s;
    if rows > MAX_OUTPUT_ROWS as f64 {
        return Err((
            "run.duration_s".into(),
            format!(
                "= {} s at run.output_interval_s = {} s gives {} output rows; the limit is {MAX_OUTPUT_ROWS} rows: shorten the run or raise run.output_interval_s",
                check::show(duration_s),
                check::show(output_interval_s),
                check::show_sig(rows.ceil(), 6)
            ),
        ));
    }
    Ok(())
}

impl ClimberSpec {
    /// The climber in model units (τ = Ωt, fractions of L0), or the key and reason of an error
    /// (keys relative to this climber).
    pub fn to_climber(&self, omega: f64, length_m: f64) -> Result<Climber, SpecError> {
        check::within(
            "mass_kg",
            self.mass_kg,
            MIN_CLIMBER_MASS_KG,
            MAX_CLIMBER_MASS_KG,
            "kg",
        )?;
        check::non_negative("start_s", self.start_s, "s")?;
        let inline = self.to_fraction.is_some()
            || self.to_altitude_m.is_some()
            || self.speed_km_h.is_some()
            || self.time_ratio.is_some();
        let legs: Vec<(String, LegSpec)> = match (inline, self.legs.is_empty()) {
            (true, false) => {
                return Err((
                    "legs".into(),
                    "give either an inline leg (to_fraction, speed_km_h, time_ratio) or legs, not both"
                        .into(),
                ))
            }
            (false, true) => return Err(("legs".into(), "a climber needs a destination: to_fraction (or to_altitude_m), speed_km_h and time_ratio, or legs".into())),
            (true, true) => vec![(
                String::new(),
                LegSpec {
                    to_fraction: self.to_fraction,
                    to_altitude_m: self.to_altitude_m,
                    speed_km_h: self.speed_km_h.ok_or(("speed_km_h".to_string(), "is required (km/h)".to_string()))?,
                    time_ratio: self.time_ratio.ok_or(("time_ratio".to_string(), "is required (T_R ≥ 0, dimensionless)".to_string()))?,
                    dwell_s: 0.0,
                    start_s: None,
                },
            )],
            (false, false) => self
                .legs
                .iter()
                .enumerate()
                .map(|(i, l)| (format!("legs[{i}]."), l.clone()))
                .collect(),
        };
        let mut from = fraction_or_altitude(
            "from",
            self.from_fraction,
            self.from_altitude_m,
            length_m,
            Some(0.0),
        )?;
        let mut t = self.start_s;
        let mut out = Vec::new();
        for (prefix, l) in legs {
            let k = |name: &str| format!("{prefix}{name}");
            let to = fraction_or_altitude("to", l.to_fraction, l.to_altitude_m, length_m, None)
                .map_err(|(key, m)| (k(&key), m))?;
            check_speed(&k("speed_km_h"), l.speed_km_h)?;
            check::non_negative(&k("time_ratio"), l.time_ratio, "T_R, dimensionless")?;
            check::non_negative(&k("dwell_s"), l.dwell_s, "s")?;
            if to == from {
                return Err((
                    k("to_fraction"),
                    format!(
                        "equals the starting point {} (fraction of the ribbon length): a leg must move",
                        check::show(from)
                    ),
                ));
            }
            let start = match l.start_s {
                Some(s) if !(s.is_finite() && s >= t + l.dwell_s) => {
                    return Err((
                        k("start_s"),
                        format!(
                            "= {} s overlaps the previous leg, which ends (with dwell) at {} s",
                            check::show(s),
                            check::show_sig(t + l.dwell_s, 6)
                        ),
                    ))
                }
                Some(s) => s,
                None => t + l.dwell_s,
            };
            let leg = Leg {
                start: start * omega,
                from,
                to,
                cruise_speed: l.speed_km_h / 3.6 / (length_m * omega),
                time_ratio: l.time_ratio,
            };
            check_leg_times(&leg, omega).map_err(|(key, m)| (k(key), m))?;
            t = leg.arrival() / omega;
            from = to;
            out.push(leg);
        }
        Ok(Climber {
            mass_kg: self.mass_kg,
            legs: out,
        })
    }
}

impl RunParams {
    /// Range checks of `[run]`: (key, message). Documented limits: rtol in [`RTOL_RANGE`],
    /// at most [`MAX_OUTPUT_ROWS`] output rows, max_order 1–5 (BDF) or 1–12 (Adams).
    pub fn validate(&self) -> Result<(), SpecError> {
        let key = |k: &str| format!("run.{k}");
        let (step_lo, step_hi) = TIME_STEP_RANGE_S;
        check::within(
            &key("output_interval_s"),
            self.output_interval_s,
            step_lo,
            step_hi,
            "s",
        )?;
        if let Some(d) = self.duration_s {
            check::positive(&key("duration_s"), d, "s")?;
            check_row_count(d, self.output_interval_s)?;
        }
        let (lo, hi) = RTOL_RANGE;
        check::within(&key("rtol"), self.rtol, lo, hi, "dimensionless").map_err(|(k, m)| {
            let why = if self.rtol > hi {
                "looser tolerances control no digit of the results"
            } else {
                "below ~100 machine epsilons SUNDIALS cannot meet it"
            };
            (k, format!("{m}: {why}"))
        })?;
        // Ceilings far above any useful setting and below the quantities' own scales.
        for (k, v, max, unit) in [
            ("atol_alpha_rad", Some(self.atol_alpha_rad), 0.1, "rad"),
            (
                "atol_alpha_rate_rad_s",
                Some(self.atol_alpha_rate_rad_s),
                1e-3,
                "rad/s",
            ),
            ("atol_base_m", Some(self.atol_base_m), 1e4, "m"),
            (
                "atol_base_velocity_m_s",
                Some(self.atol_base_velocity_m_s),
                1e2,
                "m/s",
            ),
            (
                "atol_modal",
                Some(self.atol_modal),
                1e-2,
                "dimensionless, over L0",
            ),
            ("atol_elastic_m", self.atol_elastic_m, 1e5, "m"),
            (
                "atol_elastic_velocity_m_s",
                self.atol_elastic_velocity_m_s,
                1e2,
                "m/s",
            ),
        ] {
            if let Some(v) = v {
                // A floor far below any useful setting: SUNDIALS weighs errors by
                // 1/(rtol |y| + atol), which a subnormal atol (1e-320) makes infinite.
                // The product rounded to 15 digits: the decimal floor (1e-15, not
                // 9.999999999999999e-16), as the message shows it.
                let floor = format!("{:.14e}", max * ATOL_FLOOR)
                    .parse()
                    .unwrap_or(max * ATOL_FLOOR);
                check::within(&key(k), v, floor, max, unit)?;
            }
        }
        if let Some(h) = self.max_step_s {
            check::within(&key("max_step_s"), h, step_lo, step_hi, "s")?;
        }
        if self.max_steps == 0 {
            return Err((
                key("max_steps"),
                "must be at least 1 (internal steps per output interval), found 0".into(),
            ));
        }
        if let Some(q) = self.max_order {
            let limit = match self.method {
                // `auto` keeps BDF when max_order is set; IDASetMaxOrd takes 1–5 too.
                MethodName::Bdf | MethodName::Auto | MethodName::Ida => 5,
                MethodName::Adams => 12,
                _ => {
                    return Err((
                        key("max_order"),
                        "applies to method = \"bdf\" and \"ida\" (1–5) and \"adams\" (1–12) only; remove it for the explicit and ARKODE methods".into(),
                    ))
                }
            };
            if !(1..=limit).contains(&q) {
                return Err((
                    key("max_order"),
                    format!(
                        "must be in [1, {limit}] for method = \"{}\", found {q}",
                        match self.method {
                            MethodName::Auto => "bdf",
                            m => m.name(),
                        }
                    ),
                ));
            }
        }
        self.validate_implicit()?;
        if self.stability_limit_detection
            && !matches!(self.method, MethodName::Bdf | MethodName::Auto)
        {
            return Err((
                key("stability_limit_detection"),
                "applies to method = \"bdf\" only".into(),
            ));
        }
        Ok(())
    }
}

/// What triggers a payload release (scenario `[[releases]]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReleaseTrigger {
    /// At `time_s`.
    Time,
    /// At the first instant at or after `time_s` (default 0) when the ribbon is vertical.
    Vertical,
    /// When the climber first reaches `altitude_m`, at or after `time_s`.
    Altitude,
}

/// A payload released from a climber; its orbit is reported in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReleaseSpec {
    /// Index of the climber in `[[climbers]]`.
    pub climber: usize,
    pub trigger: ReleaseTrigger,
    pub time_s: Option<f64>,
    pub altitude_m: Option<f64>,
}
