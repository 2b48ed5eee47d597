//! Parameters of any model by models rebuilt from the scenario ([`Rebuilt`]): for each
//! scenario key, the model built with the key at p + h and at p − h, once, before the run.
//! The sensitivity right-hand side is the central difference along the simultaneous
//! perturbation (y ± h s, p ± h):
//!
//!   ṡ = (∂f/∂y) s + ∂f/∂p ≈ [f_{p+h}(y + h s) − f_{p−h}(y − h s)] / 2h,
//!
//! second order in h (CVODES's own centred quotient, with the parameter moved by building the
//! model, not in place); h = 1e-4 |p|. The initial sensitivity is the central difference of
//! the two models' initial states (a finite element's static equilibrium moves with its
//! parameters). Used where the model does not differentiate a key itself.

use super::*;
use crate::scenario::{Override, Scenario};
use crate::solver::{Parameters, SensitivityRhs};

/// Relative step of the rebuilt models.
pub const REBUILT_STEP: f64 = 1e-4;

/// The pairs of rebuilt models, one pair per key.
pub struct Rebuilt {
    pub keys: Vec<String>,
    pub values: Vec<f64>,
    pub steps: Vec<f64>,
    /// (p + h, p − h) for each key.
    pub pairs: Vec<[Box<dyn Model>; 2]>,
    work: [Vec<f64>; 4],
}

impl std::fmt::Debug for Rebuilt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rebuilt")
            .field("keys", &self.keys)
            .field("values", &self.values)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

/// The value of `key` (a scenario key path such as `climbers[0].mass_kg`) in `scenario`.
pub fn scenario_value(scenario: &Scenario, key: &str) -> Result<f64, RunError> {
    let table: toml::Table = toml::from_str(&scenario.to_toml())
        .map_err(|e| RunError::refused(format!("the scenario does not read back: {e}")))?;
    let mut at = toml::Value::Table(table);
    for part in key.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let next = at.get(name).cloned();
        at = match (next, index) {
            (Some(v), None) => v,
            (Some(toml::Value::Array(a)), Some(i)) => a.get(i).cloned().ok_or_else(|| {
                RunError::refused(format!("--param {key}: {name} has {} entries", a.len()))
            })?,
            _ => {
                return Err(RunError::refused(format!(
                    "--param {key}: the scenario has no value for it (set it to differentiate it)"
                )))
            }
        };
    }
    match at {
        toml::Value::Float(v) => Ok(v),
        toml::Value::Integer(v) => Ok(v as f64),
        other => Err(RunError::refused(format!(
            "--param {key}: not a number (it is {})",
            other.type_str()
        ))),
    }
}

impl Rebuilt {
    /// The models of `scenario` with each of `keys` moved by ± h.
    pub fn new(scenario: &Scenario, keys: &[String]) -> Result<Self, RunError> {
        let text = scenario.to_toml();
        let (mut values, mut steps, mut pairs) = (Vec::new(), Vec::new(), Vec::new());
        for key in keys {
            if key.starts_with("run.") || key == "model" {
                return Err(RunError::refused(format!(
                    "--param {key}: the run's settings are not parameters of the model (its \
                     equations do not depend on them)"
                )));
            }
            let p = scenario_value(scenario, key)?;
            if p == 0.0 || !p.is_finite() {
                return Err(RunError::refused(format!(
                    "--param {key} = {p}: the rebuilt models' step is relative (1e-4 of the \
                     value), so a value of 0 cannot be moved"
                )));
            }
            let h = REBUILT_STEP * p.abs();
            let build = |v: f64| -> Result<Box<dyn Model>, RunError> {
                let o = Override::parse(&format!("{key}={v:e}"))
                    .map_err(|e| RunError::refused(format!("--param {key}: {e}")))?;
                let s = Scenario::from_toml(&text, "(the scenario)", &[o])
                    .map_err(|e| RunError::refused(format!("--param {key} = {v}: {e}")))?;
                crate::model::build(&s)
                    .map_err(|e| RunError::refused(format!("--param {key} = {v}: {e}")))
            };
            pairs.push([build(p + h)?, build(p - h)?]);
            values.push(p);
            steps.push(h);
        }
        Ok(Self {
            keys: keys.to_vec(),
            values,
            steps,
            pairs,
            work: Default::default(),
        })
    }

    /// s(0) of each key: the central difference of the two models' initial states.
    pub fn initial(&self, dim: usize) -> Result<Vec<Vec<f64>>, RunError> {
        self.pairs
            .iter()
            .zip(&self.steps)
            .zip(&self.keys)
            .map(|(([a, b], h), key)| {
                let (ya, yb) = (a.initial_state(), b.initial_state());
                if ya.len() != dim || yb.len() != dim {
                    return Err(RunError::refused(format!(
                        "--param {key}: the model's number of states changes with it"
                    )));
                }
                Ok(ya
                    .iter()
                    .zip(yb)
                    .map(|(u, v)| (u - v) / (2.0 * h))
                    .collect())
            })
            .collect()
    }
}

impl Parameters for Rebuilt {
    fn param_count(&self) -> usize {
        self.keys.len()
    }

    fn param_values(&self, p: &mut [f64]) {
        p.copy_from_slice(&self.values);
    }

    fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError> {
        if p == self.values.as_slice() {
            return Ok(());
        }
        Err(ModelError::fatal(
            "the rebuilt models' parameters are fixed (their sensitivity right-hand side is \
             their own central difference, not CVODES's quotients)",
        ))
    }

    fn exact_rhs(&mut self) -> Option<&mut dyn SensitivityRhs> {
        Some(self)
    }
}

impl SensitivityRhs for Rebuilt {
    fn sensitivity_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        _fy: &[f64],
        i: usize,
        s: &[f64],
        sdot: &mut [f64],
    ) -> Result<(), ModelError> {
        let h = self.steps[i];
        let [ya, yb, fa, fb] = &mut self.work;
        for v in [&mut *ya, &mut *yb, &mut *fa, &mut *fb] {
            v.resize(y.len(), 0.0);
        }
        for ((a, b), (y, s)) in ya.iter_mut().zip(yb.iter_mut()).zip(y.iter().zip(s)) {
            *a = y + h * s;
            *b = y - h * s;
        }
        let [plus, minus] = &mut self.pairs[i];
        plus.rhs(t, ya, fa)?;
        minus.rhs(t, yb, fb)?;
        for ((d, a), b) in sdot.iter_mut().zip(fa.iter()).zip(fb.iter()) {
            *d = (a - b) / (2.0 * h);
        }
        Ok(())
    }
}
