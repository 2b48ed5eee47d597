//! The `[pendulum]` section of a scenario and its range checks.

use crate::check::{self, KeyError};
use serde::{Deserialize, Serialize};

/// Range of `pendulum.tip_mass_kg` (kg): from 1 kg (a subnormal tip mass, 1e-320 kg, leaves
/// the tether's equations singular and the integration fails) to 1e12 kg, a million times the
/// thesis counterweight (≈ 1e6 kg) and beyond any mass a ribbon could hold (1e300 kg only
/// overflows the tension).
pub const TIP_MASS_RANGE_KG: (f64, f64) = (1.0, 1e12);

/// The tethered pendulum's settings (scenario table `[pendulum]`). The tether length is the
/// ribbon's, `ribbon.length_m`, so that climbers' fractions mean the same as on the ribbon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PendulumParams {
    /// ζ, the damping ratio of the bare tether's libration, [0, 1).
    pub damping_ratio: f64,
    /// The tip mass m_c (kg), in [`TIP_MASS_RANGE_KG`]; unset: the design's counterweight (Eq. 2.27's m_c of the
    /// rigid ribbon), which makes the model the massless-tether limit of the rigid ribbon.
    pub tip_mass_kg: Option<f64>,
}

impl PendulumParams {
    /// Whether every key has its default (the section is then not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Range checks: (key, message).
    pub fn validate(&self) -> Result<(), KeyError> {
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err((
                "pendulum.damping_ratio".into(),
                format!(
                    "must be in [0, 1) (dimensionless, a damping ratio), found {}",
                    check::show(self.damping_ratio)
                ),
            ));
        }
        if let Some(m) = self.tip_mass_kg {
            let (lo, hi) = TIP_MASS_RANGE_KG;
            check::within("pendulum.tip_mass_kg", m, lo, hi, "kg")?;
        }
        Ok(())
    }
}
