//! Scenario files: TOML, SI units in every key name, unknown keys rejected, every error naming
//! the key path, the allowed range and the unit. `--set key.path=value` overrides any key.
//!
//! The schema is documented in the README ("Scenario schema"); `scenarios/thesis-baseline.toml`
//! shows every key with its default.

use crate::aero::AeroParams;
use crate::design::{DesignError, OperationsParams, Ribbon, RibbonParams};
use crate::earth::Earth;
use crate::elastic::{ElasticModel, ModeSet};
use crate::rigid::{BaseParams, RigidModel, RootSpec};
use crate::scenario_run::{
    ClimberSpec, ElasticParams, InitialState, ModelKind, ReleaseSpec, ReleaseTrigger, RunParams,
};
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

/// A validated elastic-model setup.
#[derive(Debug, Clone)]
pub struct ElasticSetup {
    pub model: ElasticModel,
    /// Initial state [q, q'] (the equilibrium of Eq. 5.36 with the scenario's α).
    pub y0: Vec<f64>,
    pub warnings: Vec<String>,
    /// The rigid model of the same scenario, for comparison.
    pub rigid: RigidSetup,
    /// ζ of the first longitudinal mode.
    pub damping_ratio: f64,
    /// Payload releases (thesis §6.2).
    pub releases: Vec<ReleaseSpec>,
}

/// A validated rigid-model setup: the model, its initial state and warnings.
#[derive(Debug, Clone)]
pub struct RigidSetup {
    pub model: RigidModel,
    /// Initial state in model units.
    pub y0: Vec<f64>,
    /// Non-fatal findings (for example an accepted overstress).
    pub warnings: Vec<String>,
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

/// Largest scenario file read (bytes): 16 MiB, a thousand times the largest scenario shipped.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// An override value that TOML does not read: a number TOML's grammar refuses but Rust reads
/// (`.5`, `1.`, `007`, or an integer beyond 64 bits, taken as a float), an error for a number
/// beyond the range of an f64 (`1e400`), and otherwise the text as a bare string.
fn bare_value(key: &str, raw: &str) -> Result<toml::Value, ScenarioError> {
    let numeric = raw.bytes().any(|b| b.is_ascii_digit())
        && raw
            .bytes()
            .all(|b| b.is_ascii_digit() || b"+-._eE".contains(&b));
    match raw.replace('_', "").parse::<f64>() {
        Ok(x) if numeric && x.is_finite() => Ok(toml::Value::Float(x)),
        Ok(_) if numeric => Err(beyond_f64(key, raw)),
        _ => Ok(toml::Value::String(raw.into())),
    }
}

/// The error for a number literal beyond the range of an f64.
fn beyond_f64(key: &str, raw: &str) -> ScenarioError {
    ScenarioError::Key {
        key: key.into(),
        message: format!(
            "{raw} is out of the range of a 64-bit float (magnitudes up to {})",
            crate::check::show(f64::MAX)
        ),
    }
}

/// serde's type errors with their floats as [`crate::check::show`] prints them: "invalid type:
/// floating point `1e300`", not 300 digits.
fn readable_floats(message: &str) -> String {
    const TAG: &str = "floating point `";
    let mut out = String::new();
    let mut rest = message;
    while let Some(i) = rest.find(TAG) {
        let (head, tail) = rest.split_at(i + TAG.len());
        out.push_str(head);
        let end = tail.find('`').unwrap_or(tail.len());
        match tail[..end].parse::<f64>() {
            Ok(x) => out.push_str(&crate::check::show(x)),
            Err(_) => out.push_str(&tail[..end]),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

/// One `key.path=value` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: toml::Value,
}

impl Override {
    /// Parses `key.path=value`; the value is read as a TOML value (number, boolean, array,
    /// quoted string) and otherwise taken as a bare string.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let (key, raw) = text
            .split_once('=')
            .ok_or_else(|| ScenarioError::OverrideSyntax(text.into()))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.is_empty() || p.starts_with('[')) {
            return Err(ScenarioError::OverrideSyntax(text.into()));
        }
        let raw = raw.trim();
        let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            // Exactly one key: a value with a newline cannot smuggle in other keys.
            Ok(mut t) if t.len() == 1 => t.remove("v"),
            _ => None,
        };
        let value = match value {
            // TOML reads `-1e400` as −∞ (and refuses `1e400`): only `inf`/`nan` spell them.
            Some(toml::Value::Float(x))
                if !x.is_finite()
                    && !matches!(raw.trim_start_matches(['+', '-']), "inf" | "nan") =>
            {
                return Err(beyond_f64(key, raw))
            }
            Some(v) => v,
            None => bare_value(key, raw)?,
        };
        Ok(Self {
            key: key.into(),
            value,
        })
    }

    /// An override from a number (used by CLI flags that convert units).
    pub fn number(key: &str, value: f64) -> Self {
        Self {
            key: key.into(),
            value: toml::Value::Float(value),
        }
    }

    fn apply(&self, table: &mut toml::Table) -> Result<(), ScenarioError> {
        // Segments are `name` or `name[index]` (arrays of tables, e.g. climbers[0]).
        let mut segments: Vec<(&str, Option<usize>)> = Vec::new();
        for part in self.key.split('.') {
            match part.split_once('[') {
                Some((name, rest)) => {
                    let index = rest
                        .strip_suffix(']')
                        .and_then(|i| i.parse::<usize>().ok())
                        .ok_or_else(|| ScenarioError::OverrideSyntax(self.key.clone()))?;
                    segments.push((name, Some(index)));
                }
                None => segments.push((part, None)),
            }
        }
        let (last, last_index) = segments.pop().expect("non-empty key");
        if last_index.is_some() {
            return Err(ScenarioError::Key {
                key: self.key.clone(),
                message: "an override must end at a key, not at an array element".into(),
            });
        }
        let mut node = table;
        let mut walked = String::new();
        for (name, index) in segments {
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(name);
            let entry = node
                .entry(name.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let entry = match index {
                None => entry,
                Some(i) => {
                    walked.push_str(&format!("[{i}]"));
                    let array = entry.as_array_mut().ok_or_else(|| ScenarioError::Key {
                        key: walked.clone(),
                        message: "is not an array in this scenario".into(),
                    })?;
                    let len = array.len();
                    array.get_mut(i).ok_or_else(|| ScenarioError::Key {
                        key: walked.clone(),
                        message: format!("does not exist: the scenario has {len} element(s)"),
                    })?
                }
            };
            let message = if entry.is_array() {
                format!("is an array: name one element, e.g. {walked}[0]")
            } else {
                "is a value, not a table, so it has no sub-keys".into()
            };
            node = entry.as_table_mut().ok_or_else(|| ScenarioError::Key {
                key: walked.clone(),
                message,
            })?;
        }
        node.insert(last.to_string(), self.value.clone());
        Ok(())
    }
}

impl Scenario {
    /// Reads a scenario file and applies the overrides.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Self, ScenarioError> {
        use std::io::Read;
        let io = |source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        };
        // At most MAX_SCENARIO_BYTES (+1 to tell a larger input): `/dev/zero` or a mistyped
        // path to a data file must not exhaust memory. Pipes such as /dev/stdin still work.
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_string(&mut text))
            .map_err(io)?;
        if text.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(io(std::io::Error::other(format!(
                "larger than the limit of {} MiB for scenario files",
                MAX_SCENARIO_BYTES >> 20
            ))));
        }
        Self::from_toml(&text, &path.display().to_string(), overrides)
    }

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
        for o in overrides {
            o.apply(&mut table)?;
        }
        let scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Key {
                key: e.path().to_string(),
                message: readable_floats(e.inner().message()),
            })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Range checks of every section (the design's own checks included).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.operations.validate()?;
        Ribbon::new(self.earth, self.ribbon)?;
        if self.model == ModelKind::Elastic {
            self.elastic_setup()?;
        } else if !self.climbers.is_empty()
            || self.aerodynamics.is_some()
            || !self.releases.is_empty()
        {
            self.rigid_setup()?;
        }
        let key = |(k, m): (String, String)| ScenarioError::Key { key: k, message: m };
        self.base.validate().map_err(key)?;
        self.run.validate().map_err(key)?;
        Ok(())
    }

    /// Root functions for the state-triggered releases, in the order of `releases`.
    fn release_roots(&self) -> Vec<RootSpec> {
        self.releases
            .iter()
            .filter_map(|r| match r.trigger {
                ReleaseTrigger::Vertical => Some(RootSpec::Vertical),
                ReleaseTrigger::Altitude => Some(RootSpec::Altitude {
                    climber: r.climber,
                    altitude_m: r.altitude_m.unwrap_or(0.0),
                }),
                ReleaseTrigger::Time => None,
            })
            .collect()
    }

    /// The elastic model of this scenario (Ch. 5: fixed base, ε0 = σ0/E, L0 = L/(1 + ε0)).
    pub fn elastic_setup(&self) -> Result<ElasticSetup, ScenarioError> {
        let key = |k: &str, m: String| ScenarioError::Key {
            key: format!("elastic.{k}"),
            message: m,
        };
        let e = &self.elastic;
        if !(1..=crate::elastic::basis::MAX_LONGITUDINAL_MODES).contains(&e.longitudinal_modes) {
            return Err(key(
                "longitudinal_modes",
                format!(
                    "must be in [1, {}], found {}: the basis needs φ_1 = ξ to represent the equilibrium U = ε0 ξ (Eq. 5.36)",
                    crate::elastic::basis::MAX_LONGITUDINAL_MODES,
                    e.longitudinal_modes
                ),
            ));
        }
        if e.lateral_modes > 400 {
            return Err(key(
                "lateral_modes",
                format!("must be in [0, 400], found {}", e.lateral_modes),
            ));
        }
        if !(e.damping_ratio.is_finite() && (0.0..1.0).contains(&e.damping_ratio)) {
            return Err(key(
                "damping_ratio",
                format!(
                    "must be in [0, 1) (fraction of critical, first longitudinal mode), found {}",
                    e.damping_ratio
                ),
            ));
        }
        if let Some(t) = e.kelvin_voigt_time_s {
            if !(t.is_finite() && t >= 0.0) {
                return Err(key(
                    "kelvin_voigt_time_s",
                    format!("must be ≥ 0 (s), found {t}"),
                ));
            }
            if e.damping_ratio > 0.0 {
                return Err(key(
                    "kelvin_voigt_time_s",
                    "give damping_ratio or kelvin_voigt_time_s, not both".into(),
                ));
            }
        }
        if e.aerodynamic_mode && self.aerodynamics.is_none() {
            return Err(key(
                "aerodynamic_mode",
                "needs an [aerodynamics] table with wind data (wind_eastward_m_s or wind_table)"
                    .into(),
            ));
        }
        let rigid = {
            let mut s = self.clone();
            s.model = ModelKind::Rigid;
            s.base.fixed = true;
            // Validates the releases too; the comparison run itself does not release.
            s.rigid_setup()?;
            s.releases.clear();
            s.rigid_setup()?
        };
        let ribbon = Ribbon::new(self.earth, self.ribbon)?;
        let length = ribbon.params.length_m;
        for (i, a) in e.output_altitudes_m.iter().enumerate() {
            if !(a.is_finite() && *a >= 0.0 && *a <= length) {
                return Err(key(
                    &format!("output_altitudes_m[{i}]"),
                    format!("= {a} m is outside the ribbon, [0, {length}] m"),
                ));
            }
        }
        let omega = self.earth.rotation_rate_rad_s;
        let mut climbers = Vec::new();
        for (i, spec) in self.climbers.iter().enumerate() {
            // Fractions of the material coordinate; speeds over the stretched length L.
            climbers.push(
                spec.to_climber(omega, length)
                    .map_err(|(k, m)| ScenarioError::Key {
                        key: format!("climbers[{i}].{k}"),
                        message: m,
                    })?,
            );
        }
        if let Some(a) = &self.aerodynamics {
            a.validate(length)
                .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        }
        let modes = ModeSet {
            longitudinal: e.longitudinal_modes,
            lateral: e.lateral_modes,
            aerodynamic: e.aerodynamic_mode,
            basis: e.basis,
        };
        let h = self
            .aerodynamics
            .as_ref()
            .map_or(7074.0, |a| a.scale_height_m);
        let mut model = ElasticModel::new(
            ribbon,
            modes,
            climbers,
            self.aerodynamics.clone(),
            self.base.torsional_stiffness_n_m_rad,
            0.0,
            h,
        );
        if e.damping_ratio > 0.0 {
            let (m, k) = model.longitudinal_matrices();
            let first = crate::elastic::modes::generalized_eigen(&m, &k)
                .and_then(|md| md.frequencies.first().copied())
                .filter(|w| *w > 0.0)
                .ok_or_else(|| key("longitudinal_modes", "the longitudinal modal problem has no positive first frequency with this basis".into()))?;
            // Kelvin–Voigt: ζ_1 = η ω_1 / 2.
            model.eta = 2.0 * e.damping_ratio / first;
        }
        if let Some(t) = e.kelvin_voigt_time_s {
            model.eta = t * omega;
        }
        // Releases: the rigid setup above validated them against climbers and duration.
        model.roots = self.release_roots();
        let n = model.n;
        let mut y0 = model.equilibrium();
        y0[0] = self.initial.alpha_rad;
        y0.extend(vec![0.0; n]);
        y0[n] = self.initial.alpha_rate_rad_s / omega;
        Ok(ElasticSetup {
            model,
            y0,
            warnings: rigid.warnings.clone(),
            rigid,
            damping_ratio: e.damping_ratio,
            releases: self.releases.clone(),
        })
    }

    /// The rigid model of this scenario (Ch. 3: ε0 = 0, L0 = L), with every climber checked
    /// against the ribbon and against m_e,max of Eq. (2.29).
    pub fn rigid_setup(&self) -> Result<RigidSetup, ScenarioError> {
        let key = |(k, m): (String, String)| ScenarioError::Key { key: k, message: m };
        self.base.validate().map_err(key)?;
        let ribbon = Ribbon::rigid(self.earth, self.ribbon)?;
        let omega = self.earth.rotation_rate_rad_s;
        let length = ribbon.unstretched_length_m;
        let nu = self.operations.max_stress_increase_fraction;
        let limit = ribbon.max_climber_mass_kg(nu);
        let mut warnings = Vec::new();
        let mut climbers = Vec::with_capacity(self.climbers.len());
        for (i, spec) in self.climbers.iter().enumerate() {
            let c = spec
                .to_climber(omega, length)
                .map_err(|(k, m)| ScenarioError::Key {
                    key: format!("climbers[{i}].{k}"),
                    message: m,
                })?;
            if c.mass_kg > limit {
                let ratio = c.mass_kg / limit;
                let text = format!(
                    "climbers[{i}].mass_kg = {} kg exceeds m_e,max = {limit:.1} kg of Eq. (2.29) for ν = {nu} by a factor {ratio:.3}: the base stress would rise by {:.1} % of σ0",
                    c.mass_kg,
                    100.0 * ratio * nu
                );
                if !self.run.accept_overstress {
                    return Err(ScenarioError::Key {
                        key: format!("climbers[{i}].mass_kg"),
                        message: format!(
                            "{text}; lower the mass, raise operations.max_stress_increase_fraction, or set run.accept_overstress = true"
                        ),
                    });
                }
                warnings.push(format!("overstress accepted: {text}"));
            }
            climbers.push(c);
        }
        if let Some(a) = &self.aerodynamics {
            a.validate(length).map_err(key)?;
        }
        let duration = self.run.duration_s.unwrap_or_else(|| {
            let last = climbers
                .iter()
                .map(|c| c.final_arrival())
                .fold(0.0, f64::max)
                / omega;
            if climbers.is_empty() {
                30.0 * 86_400.0
            } else {
                last + 10.0 * 86_400.0
            }
        });
        for (i, r) in self.releases.iter().enumerate() {
            let k = |f: &str| format!("releases[{i}].{f}");
            if r.climber >= climbers.len() {
                return Err(ScenarioError::Key {
                    key: k("climber"),
                    message: format!(
                        "= {} but the scenario has {} climber(s)",
                        r.climber,
                        climbers.len()
                    ),
                });
            }
            if let Some(t) = r.time_s {
                if !(t.is_finite() && (0.0..=duration).contains(&t)) {
                    return Err(ScenarioError::Key {
                        key: k("time_s"),
                        message: format!("= {t} s is outside the run, [0, {duration}] s"),
                    });
                }
            } else if r.trigger == ReleaseTrigger::Time {
                return Err(ScenarioError::Key {
                    key: k("time_s"),
                    message: "is required for trigger = \"time\" (s)".into(),
                });
            }
            match (r.trigger, r.altitude_m) {
                (ReleaseTrigger::Altitude, Some(a))
                    if !(a.is_finite() && a > 0.0 && a < length) =>
                {
                    return Err(ScenarioError::Key {
                        key: k("altitude_m"),
                        message: format!("= {a} m is outside the ribbon, (0, {length}) m"),
                    })
                }
                (ReleaseTrigger::Altitude, None) => {
                    return Err(ScenarioError::Key {
                        key: k("altitude_m"),
                        message: "is required for trigger = \"altitude\" (m)".into(),
                    })
                }
                (ReleaseTrigger::Time | ReleaseTrigger::Vertical, Some(_)) => {
                    return Err(ScenarioError::Key {
                        key: k("altitude_m"),
                        message: "applies to trigger = \"altitude\" only".into(),
                    })
                }
                _ => {}
            }
        }
        let mut model = RigidModel::new(ribbon, self.base, climbers, self.aerodynamics.clone());
        model.roots = self.release_roots();
        let i = &self.initial;
        for (k, v) in [
            ("initial.alpha_rad", i.alpha_rad),
            ("initial.alpha_rate_rad_s", i.alpha_rate_rad_s),
            ("initial.base_displacement_m", i.base_displacement_m),
            ("initial.base_velocity_m_s", i.base_velocity_m_s),
        ] {
            if !v.is_finite() {
                return Err(ScenarioError::Key {
                    key: k.into(),
                    message: format!("must be finite, found {v}"),
                });
            }
        }
        if i.alpha_rad.abs() > 0.5 {
            return Err(ScenarioError::Key {
                key: "initial.alpha_rad".into(),
                message: format!(
                    "= {} rad is outside the model's range (|α| ≤ 0.5 rad; the thesis expects milliradians)",
                    i.alpha_rad
                ),
            });
        }
        let mut y0 = vec![i.alpha_rad, i.alpha_rate_rad_s / omega];
        if !self.base.fixed {
            y0.push(i.base_displacement_m / self.base.displacement_scale_m);
            y0.push(i.base_velocity_m_s / (self.base.displacement_scale_m * omega));
        } else if i.base_displacement_m != 0.0 || i.base_velocity_m_s != 0.0 {
            return Err(ScenarioError::Key {
                key: "initial.base_displacement_m".into(),
                message: "must be 0 with base.fixed = true".into(),
            });
        }
        Ok(RigidSetup {
            model,
            y0,
            warnings,
        })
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
}
