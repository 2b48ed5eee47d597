//! Scenario files: TOML, SI units in every key name, unknown keys rejected, every error naming
//! the key path, the allowed range and the unit. `--set key.path=value` overrides any key.
//!
//! The schema is documented in the README ("Scenario schema"); `scenarios/thesis-baseline.toml`
//! shows every key with its default.

use crate::design::{DesignError, OperationsParams, RibbonParams};
use crate::earth::Earth;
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
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(ScenarioError::OverrideSyntax(text.into()));
        }
        let raw = raw.trim();
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.into()));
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
        let mut parts: Vec<&str> = self.key.split('.').collect();
        let last = parts.pop().expect("non-empty key");
        let mut node = table;
        let mut walked = String::new();
        for part in parts {
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(part);
            let entry = node
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            node = entry.as_table_mut().ok_or_else(|| ScenarioError::Key {
                key: walked.clone(),
                message: "is a value, not a table, so it has no sub-keys".into(),
            })?;
        }
        // Integers where the schema wants floats are accepted by serde; keep the value as is.
        node.insert(last.to_string(), self.value.clone());
        Ok(())
    }
}

impl Scenario {
    /// Reads a scenario file and applies the overrides.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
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
        let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            origin: origin.into(),
            message: e.message().to_string(),
        })?;
        for o in overrides {
            o.apply(&mut table)?;
        }
        let scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Key {
                key: e.path().to_string(),
                message: e.inner().message().to_string(),
            })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Range checks of every section (the design's own checks included).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.operations.validate()?;
        crate::design::Ribbon::new(self.earth, self.ribbon)?;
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
    fn resolved_scenarios_round_trip() {
        let s = Scenario::default_with(&[Override::number("earth.radius_m", 6.371e6)]).unwrap();
        let again = Scenario::from_toml(&s.to_toml(), "round trip", &[]).unwrap();
        assert_eq!(s, again);
    }
}
