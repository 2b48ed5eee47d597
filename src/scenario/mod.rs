//! Scenario files: TOML, SI units in every key name, unknown keys rejected, every error naming
//! the key path, the allowed range and the unit. `--set key.path=value` overrides any key.
//!
//! The sections a run reads besides the design (model, `[elastic]`, climbers, initial state,
//! `[run]`, releases) are in [`sections`] and re-exported here.
//!
//! The schema is documented in the README ("Scenario schema"); `scenarios/thesis-baseline.toml`
//! shows every key with its default.

use crate::aero::AeroParams;
use crate::design::{DesignError, OperationsParams, Ribbon, RibbonParams};
use crate::earth::Earth;
use crate::rigid::BaseParams;

mod edits;
mod inputs;
mod sections;
/// The finite-element ribbon's section, its own (src/fem/scenario.rs).
pub use crate::fem::scenario::*;
use edits::{
    expected_names, expected_number, fit_to_method, integer_message, not_a_name, not_a_number,
    readable_floats, unset,
};
pub use edits::{without_keys, Edits, Override};
pub use inputs::*;
pub use sections::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text naming the case.
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub earth: Earth,
    #[serde(default)]
    pub ribbon: RibbonParams,
    #[serde(default)]
    pub operations: OperationsParams,
    /// The model a `run` integrates.
    #[serde(default)]
    pub model: ModelKind,
    #[serde(default)]
    pub base: BaseParams,
    #[serde(default)]
    pub elastic: ElasticParams,
    #[serde(default)]
    pub finite_element: FiniteElementParams,
    #[serde(
        default,
        skip_serializing_if = "crate::pendulum::PendulumParams::is_default"
    )]
    pub pendulum: crate::pendulum::PendulumParams,
    #[serde(default)]
    pub climbers: Vec<ClimberSpec>,
    /// Aerodynamic loads; none without this table.
    #[serde(default)]
    pub aerodynamics: Option<AeroParams>,
    #[serde(default)]
    pub initial: InitialState,
    /// Payload releases during a run (thesis §6.2).
    #[serde(default)]
    pub releases: Vec<ReleaseSpec>,
    #[serde(default)]
    pub run: RunParams,
}

/// Why a scenario could not be used.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("scenario {origin} is not valid TOML: {message}")]
    Syntax { origin: String, message: String },
    #[error("scenario key `{key}`: {message}")]
    Key { key: String, message: String },
    #[error("--set {0}: expected key.path=value")]
    OverrideSyntax(String),
    #[error(transparent)]
    Design(#[from] DesignError),
}

/// Lightest and heaviest base accepted (kg), `base.mass_kg`: from 1 kg (a subnormal mass
/// makes the base's equations of motion infinite) to 1e15 kg (a billion tonnes, 20 million
/// times the thesis's 50,000 t platform).
pub const MIN_BASE_MASS_KG: f64 = 1.0;
pub const MAX_BASE_MASS_KG: f64 = 1.0e15;

/// The keys of a section whose values differ between `a` and `b`, in the section's order.
fn changed_keys<T: Serialize>(a: &T, b: &T) -> Vec<String> {
    let table = |v: &T| toml::Table::try_from(v).unwrap_or_default();
    let (a, b) = (table(a), table(b));
    a.iter()
        .filter(|(k, v)| b.get(*k) != Some(*v))
        .map(|(k, _)| k.clone())
        .chain(b.keys().filter(|k| !a.contains_key(*k)).cloned())
        .collect()
}

impl Scenario {
    /// Reads a scenario file and applies the overrides.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Self, ScenarioError> {
        Self::from_toml(&read_text(path)?, &path.display().to_string(), overrides)
    }

    /// A scenario file (or the defaults, for `None`) with command-line edits: the `--unset`
    /// keys cleared, the overrides applied, and a command-line method put in `run.method`
    /// with the keys that do not apply to it cleared; the warnings say which were cleared.
    pub fn load_edited(
        path: Option<&Path>,
        edits: &Edits,
    ) -> Result<(Self, Vec<String>), ScenarioError> {
        match path {
            Some(p) => Self::from_toml_edited(&read_text(p)?, &p.display().to_string(), edits),
            None => Self::from_toml_edited("", "(defaults)", edits),
        }
    }
}

impl Scenario {
    /// The defaults (thesis baseline design, sidereal Earth rate) with the overrides.
    pub fn default_with(overrides: &[Override]) -> Result<Self, ScenarioError> {
        Self::from_toml("", "(defaults)", overrides)
    }

    /// Parses TOML text (`origin` names it in messages) and applies the overrides.
    pub fn from_toml(
        text: &str,
        origin: &str,
        overrides: &[Override],
    ) -> Result<Self, ScenarioError> {
        let edits = Edits {
            overrides: overrides.to_vec(),
            ..Edits::default()
        };
        Ok(Self::from_toml_edited(text, origin, &edits)?.0)
    }

    /// [`from_toml`](Self::from_toml) with command-line edits ([`Edits`]), and the warnings
    /// that name the keys a command-line method cleared.
    pub fn from_toml_edited(
        text: &str,
        origin: &str,
        edits: &Edits,
    ) -> Result<(Self, Vec<String>), ScenarioError> {
        let overrides = &edits.overrides;
        let mut warnings = Vec::new();
        let table = |warnings: &mut Vec<String>| -> Result<toml::Table, ScenarioError> {
            let mut table: toml::Table = toml::from_str(text).map_err(|e| {
                let at = e.span().map_or(String::new(), |span| {
                    let before = &text.as_bytes()[..span.start.min(text.len())];
                    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
                    format!(" (line {line})")
                });
                ScenarioError::Syntax {
                    origin: origin.into(),
                    message: format!("{}{at}", e.message().trim_end()),
                }
            })?;
            for key in &edits.unset {
                unset(&mut table, key)?;
            }
            // The file's keys give way to a command-line method; the command line's own
            // (--set) are validated against it.
            if let Some(m) = edits.method {
                warnings.clear();
                fit_to_method(&mut table, m, warnings);
            }
            for o in overrides {
                o.apply(&mut table)?;
            }
            if let Some(m) = edits.method {
                Override {
                    key: "run.method".into(),
                    value: toml::Value::String(m.name().into()),
                }
                .apply(&mut table)?;
            }
            Ok(table)
        };
        let scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table(
            &mut warnings,
        )?))
        .map_err(|e| {
            let key = e.path().to_string();
            let message = readable_floats(e.inner().message());
            let message = integer_message(&key, &message).unwrap_or(message);
            // The probe reads the table again (the error path only: no copy per load).
            let names = not_a_name(&message)
                .then(|| table(&mut Vec::new()))
                .and_then(Result::ok)
                .and_then(|t| expected_names(t, &key));
            let number = not_a_number(&message).map(|found| {
                table(&mut Vec::new())
                    .ok()
                    .and_then(|t| expected_number(t, &key, found))
                    .unwrap_or_else(|| format!("must be a number, found {found}"))
            });
            ScenarioError::Key {
                key,
                message: names.or(number).unwrap_or(message),
            }
        })?;
        scenario.validate()?;
        Ok((scenario, warnings))
    }

    /// Range checks of every section that does not need a model (the design's own checks
    /// included); the model's own checks run when it is built ([`crate::model::build`]).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.operations.validate()?;
        Ribbon::new(self.earth, self.ribbon)?;
        let key = |(k, m): (String, String)| ScenarioError::Key { key: k, message: m };
        self.base.validate().map_err(key)?;
        crate::check::within(
            "base.mass_kg",
            self.base.mass_kg,
            MIN_BASE_MASS_KG,
            MAX_BASE_MASS_KG,
            "kg",
        )
        .map_err(key)?;
        self.run.validate().map_err(key)?;
        self.validate_model_sections().map_err(key)?;
        self.finite_element
            .validate(
                self.model,
                self.ribbon.length_m,
                self.ribbon.stress_pa,
                self.ribbon.modulus_pa,
            )
            .map_err(key)?;
        let i = &self.initial;
        for (k, v, unit) in [
            ("initial.alpha_rad", i.alpha_rad, "rad"),
            ("initial.alpha_rate_rad_s", i.alpha_rate_rad_s, "rad/s"),
            ("initial.base_displacement_m", i.base_displacement_m, "m"),
            ("initial.base_velocity_m_s", i.base_velocity_m_s, "m/s"),
        ] {
            if !v.is_finite() {
                return Err(ScenarioError::Key {
                    key: k.into(),
                    message: format!("must be finite ({unit}), found {}", crate::check::show(v)),
                });
            }
        }
        // A rate that alone would swing the ribbon beyond |α| = 0.5 rad: |α̇| ≤ 0.5 Ω.
        let rate_max = 0.5 * self.earth.rotation_rate_rad_s;
        if i.alpha_rate_rad_s.abs() > rate_max {
            return Err(ScenarioError::Key {
                key: "initial.alpha_rate_rad_s".into(),
                message: format!(
                    "must be in [{}, {}] (rad/s, |α̇| ≤ 0.5 Ω: a faster start swings the ribbon \
                     beyond the model's |α| ≤ 0.5 rad), found {}",
                    crate::check::show_sig(-rate_max, 6),
                    crate::check::show_sig(rate_max, 6),
                    crate::check::show(i.alpha_rate_rad_s)
                ),
            });
        }
        if i.alpha_rad.abs() > crate::model::MAX_LIBRATION_RAD {
            return Err(ScenarioError::Key {
                key: "initial.alpha_rad".into(),
                message: format!(
                    "= {} rad is outside the model's range (|α| ≤ {} rad; the thesis expects milliradians)",
                    crate::check::show(i.alpha_rad),
                    crate::check::show(crate::model::MAX_LIBRATION_RAD)
                ),
            });
        }
        // The rigid model's free base slides along the local horizontal within 0.01 R (its
        // range of validity, crate::rigid::params::MAX_BASE_DISPLACEMENT_OVER_RADIUS): a start
        // beyond it is refused here, so that the run's validity roots only ever see the
        // bound crossed from inside.
        let base_max = crate::rigid::MAX_BASE_DISPLACEMENT_OVER_RADIUS * self.earth.radius_m;
        if i.base_displacement_m.abs() > base_max {
            return Err(ScenarioError::Key {
                key: "initial.base_displacement_m".into(),
                message: format!(
                    "must be in [{}, {}] (m, |d_b| ≤ 0.01 R: the base slides along the local \
                     horizontal, Ch. 3 assumes d_b ≪ R), found {}",
                    crate::check::show(-base_max),
                    crate::check::show(base_max),
                    crate::check::show(i.base_displacement_m)
                ),
            });
        }
        let climbers = self.climbers_in_model_units()?;
        let length = self.ribbon.length_m;
        if let Some(a) = &self.aerodynamics {
            a.validate(length)
                .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        }
        self.validate_releases(&climbers, length)
    }

    /// The sections of the other models refused where they would be ignored: the keys of a
    /// section that only another model reads ([`ModelPolicy::own_sections`]: those that differ
    /// from their defaults); and the elastic section's Kelvin–Voigt time constant checked
    /// against its ceiling.
    ///
    /// [`ModelPolicy::own_sections`]: crate::model::registry::ModelPolicy::own_sections
    fn validate_model_sections(&self) -> Result<(), crate::check::KeyError> {
        if let Some(t) = self.elastic.kelvin_voigt_time_s {
            crate::check::within(
                "elastic.kelvin_voigt_time_s",
                t,
                0.0,
                MAX_KELVIN_VOIGT_TIME_S,
                "s",
            )?;
        }
        let own = crate::model::registry::entry(self.model).own_sections();
        let sections = [
            (
                "elastic",
                changed_keys(&self.elastic, &ElasticParams::default()),
            ),
            (
                "finite_element",
                changed_keys(&self.finite_element, &FiniteElementParams::default()),
            ),
            (
                "pendulum",
                changed_keys(&self.pendulum, &crate::pendulum::PendulumParams::default()),
            ),
        ];
        for (section, given) in sections {
            if own.contains(&section) {
                continue;
            }
            if let Some(first) = given.first() {
                let owners: Vec<String> = crate::model::registry::MODELS
                    .iter()
                    .map(|(_, p)| *p)
                    .filter(|p| p.own_sections().contains(&section))
                    .map(|p| format!("\"{}\"", p.name()))
                    .collect();
                let owner = if owners.is_empty() {
                    "another model".to_string()
                } else {
                    owners.join(" or ")
                };
                return Err((
                    format!("{section}.{first}"),
                    format!(
                        "applies to model = {owner} only; this scenario's model is \
                         \"{}\", which would ignore [{section}] ({} set): remove the section or \
                         set model = {owner}",
                        self.model.name(),
                        given.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The climbers in model units (τ = Ωt, fractions of the ribbon length L), each leg
    /// checked; the mass limit of Eq. (2.29) is the model's check (its ribbon).
    pub fn climbers_in_model_units(&self) -> Result<Vec<crate::climber::Climber>, ScenarioError> {
        let omega = self.earth.rotation_rate_rad_s;
        self.climbers
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                spec.to_climber(omega, self.ribbon.length_m)
                    .map_err(|(k, m)| ScenarioError::Key {
                        key: format!("climbers[{i}].{k}"),
                        message: m,
                    })
            })
            .collect()
    }

    /// The climbers in model units, each checked against m_e,max of Eq. (2.29) for the model's
    /// `ribbon` (the excess refused, or accepted with a warning under `run.accept_overstress`).
    pub fn climbers_within_limit(
        &self,
        ribbon: &Ribbon,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<crate::climber::Climber>, ScenarioError> {
        let s = self;
        let nu = s.operations.max_stress_increase_fraction;
        let limit = ribbon.max_climber_mass_kg(nu);
        let climbers = s.climbers_in_model_units()?;
        for (i, c) in climbers.iter().enumerate() {
            if c.mass_kg > limit {
                let ratio = c.mass_kg / limit;
                let text = format!(
                "climbers[{i}].mass_kg = {} kg exceeds m_e,max = {} kg of Eq. (2.29) for ν = {} by a factor {}: the base stress would rise by {} % of σ0",
                crate::check::show(c.mass_kg),
                crate::check::show_fixed(limit, 1),
                crate::check::show(nu),
                crate::check::show_fixed(ratio, 3),
                crate::check::show_fixed(100.0 * ratio * nu, 1)
            );
                if !s.run.accept_overstress {
                    return Err(ScenarioError::Key {
                    key: format!("climbers[{i}].mass_kg"),
                    message: format!(
                        "{text}; lower the mass, raise operations.max_stress_increase_fraction, or set run.accept_overstress = true"
                    ),
                });
                }
                warnings.push(format!("overstress accepted: {text}"));
            }
        }
        warnings.extend(crate::climber::atmosphere_speed_warnings(
            &climbers,
            s.ribbon.length_m,
            s.earth.rotation_rate_rad_s,
        ));
        Ok(climbers)
    }

    /// Checks `[[releases]]` against the climbers, the ribbon length (m) and the run's length.
    pub fn validate_releases(
        &self,
        climbers: &[crate::climber::Climber],
        length_m: f64,
    ) -> Result<(), ScenarioError> {
        let climber_count = climbers.len();
        let omega = self.earth.rotation_rate_rad_s;
        let duration = self
            .run
            .duration_s
            .unwrap_or_else(|| crate::run::default_duration_s(climbers, omega));
        let err = |i: usize, f: &str, message: String| ScenarioError::Key {
            key: format!("releases[{i}].{f}"),
            message,
        };
        for (i, r) in self.releases.iter().enumerate() {
            if r.climber >= climber_count {
                return Err(err(
                    i,
                    "climber",
                    format!(
                        "= {} but the scenario has {climber_count} climber(s)",
                        r.climber
                    ),
                ));
            }
            if let Some(t) = r.time_s {
                if !(t.is_finite() && (0.0..=duration).contains(&t)) {
                    return Err(err(
                        i,
                        "time_s",
                        format!(
                            "= {} s is outside the run, [0, {}] s",
                            crate::check::show(t),
                            crate::check::show_sig(duration, 6)
                        ),
                    ));
                }
            } else if r.trigger == ReleaseTrigger::Time {
                return Err(err(
                    i,
                    "time_s",
                    "is required for trigger = \"time\" (s)".into(),
                ));
            }
            match (r.trigger, r.altitude_m) {
                (ReleaseTrigger::Altitude, Some(a))
                    if !(a.is_finite() && a > 0.0 && a < length_m) =>
                {
                    return Err(err(
                        i,
                        "altitude_m",
                        format!(
                            "= {} m is outside the ribbon, (0, {}) m",
                            crate::check::show(a),
                            crate::check::show(length_m)
                        ),
                    ))
                }
                (ReleaseTrigger::Altitude, None) => {
                    return Err(err(
                        i,
                        "altitude_m",
                        "is required for trigger = \"altitude\" (m)".into(),
                    ))
                }
                (ReleaseTrigger::Time | ReleaseTrigger::Vertical, Some(_)) => {
                    return Err(err(
                        i,
                        "altitude_m",
                        "applies to trigger = \"altitude\" only".into(),
                    ))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The resolved scenario as TOML (for manifests).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scenarios serialise")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_are_rejected_with_their_path() {
        let e = Scenario::from_toml("[ribbon]\nlenght_m = 1e8\n", "t", &[]).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("ribbon"), "{text}");
        assert!(text.contains("lenght_m"), "{text}");
        assert!(text.contains("length_m"), "suggests the known keys: {text}");
        let e = Scenario::from_toml("[ribon]\n", "t", &[]).unwrap_err();
        assert!(e.to_string().contains("ribon"));
    }

    #[test]
    fn wrong_types_name_the_key() {
        let e = Scenario::from_toml("[ribbon]\nstress_pa = \"high\"\n", "t", &[]).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("ribbon.stress_pa"), "{text}");
    }

    #[test]
    fn overrides_set_nested_keys_and_are_validated() {
        let o = [
            Override::parse("ribbon.length_m=1.2e8").unwrap(),
            Override::parse("operations.climber_mass_kg = 500").unwrap(),
            Override::parse("description=quick check").unwrap(),
        ];
        let s = Scenario::default_with(&o).unwrap();
        assert_eq!(s.ribbon.length_m, 1.2e8);
        assert_eq!(s.operations.climber_mass_kg, Some(500.0));
        assert_eq!(s.description.as_deref(), Some("quick check"));
        let e =
            Scenario::default_with(&[Override::parse("ribbon.length_m=2e7").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("`ribbon.length_m`"), "{e}");
        let e =
            Scenario::default_with(&[Override::parse("ribbon.colour=red").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        assert!(Override::parse("novalue").is_err());
        assert!(Override::parse("a..b=1").is_err());
        let e = Scenario::default_with(&[Override::parse("description.x=1").unwrap()]);
        assert!(e.is_err());
    }

    #[test]
    fn overrides_reach_array_elements() {
        let text = "[[climbers]]\nmass_kg = 500.0\nto_fraction = 1.0\nspeed_km_h = 200.0\ntime_ratio = 0.1\n\n[run]\naccept_overstress = false\n";
        let s = Scenario::from_toml(
            text,
            "t",
            &[Override::parse("climbers[0].time_ratio=1.5").unwrap()],
        )
        .unwrap();
        assert_eq!(s.climbers[0].time_ratio, Some(1.5));
        let e = Scenario::from_toml(
            text,
            "t",
            &[Override::parse("climbers[3].mass_kg=1").unwrap()],
        )
        .unwrap_err();
        assert!(e.to_string().contains("climbers[3]"), "{e}");
        assert!(e.to_string().contains("1 element"), "{e}");
        let e = Scenario::from_toml(
            text,
            "t",
            &[Override::parse("climbers[0].speed_km_h=-3").unwrap()],
        )
        .unwrap_err();
        assert!(e.to_string().contains("climbers[0].speed_km_h"), "{e}");
    }

    #[test]
    fn resolved_scenarios_round_trip() {
        let s = Scenario::default_with(&[Override::number("earth.radius_m", 6.371e6)]).unwrap();
        let again = Scenario::from_toml(&s.to_toml(), "round trip", &[]).unwrap();
        assert_eq!(s, again);
    }

    #[test]
    fn unset_clears_file_keys_and_a_command_line_method_wins_over_them() {
        let text = "[run]\nmethod = \"bdf\"\nmax_order = 2\nnewton_max_iters = 4\nstability_limit_detection = true\n";
        let edits = |unset: &[&str], method| Edits {
            unset: unset.iter().map(|k| k.to_string()).collect(),
            overrides: Vec::new(),
            method,
        };
        let (s, w) =
            Scenario::from_toml_edited(text, "t", &edits(&["run.max_order"], None)).unwrap();
        assert_eq!((s.run.max_order, w.len()), (None, 0));
        let e = Scenario::from_toml_edited(text, "t", &edits(&["run.rtol"], None)).unwrap_err();
        assert!(e.to_string().contains("`run.rtol`: is not set"), "{e}");
        let erk = MethodName::ErkDp;
        let (s, w) = Scenario::from_toml_edited(text, "t", &edits(&[], Some(erk))).unwrap();
        assert_eq!(s.run.method, erk);
        assert_eq!((s.run.max_order, s.run.newton_max_iters), (None, None));
        assert!(!s.run.stability_limit_detection);
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].contains("--method erk-dp: run.max_order = 2"), "{w:?}");
        // Keys that fit the method stay.
        let (s, w) =
            Scenario::from_toml_edited(text, "t", &edits(&[], Some(MethodName::Adams))).unwrap();
        assert_eq!(
            (s.run.max_order, s.run.newton_max_iters),
            (Some(2), Some(4))
        );
        assert_eq!(w.len(), 1, "stability_limit_detection only: {w:?}");
        let text = without_keys(text, "t", &["run.max_order".into()]).unwrap();
        assert!(
            !text.contains("max_order") && text.contains("newton_max_iters"),
            "{text}"
        );
    }

    #[test]
    fn integer_keys_state_their_range() {
        let e =
            Scenario::default_with(&[Override::parse("run.max_order=-1").unwrap()]).unwrap_err();
        assert!(
            e.to_string().contains("a whole number in [1, 5]")
                && e.to_string().contains("found -1"),
            "{e}"
        );
        let e = Scenario::default_with(&[Override::parse("elastic.lateral_modes=2.5").unwrap()])
            .unwrap_err();
        assert!(
            e.to_string().contains("in [0, 400] (modes)") && e.to_string().contains("found 2.5"),
            "{e}"
        );
        let e =
            Scenario::default_with(&[
                Override::parse("climbers[99999999999999999999].mass_kg=1").unwrap()
            ])
            .unwrap_err();
        assert!(e.to_string().contains("beyond any array"), "{e}");
    }
}
