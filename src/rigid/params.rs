use crate::check;
use serde::{Deserialize, Serialize};

/// Whether the climber's thrust loads the base (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ThrustReaction {
    /// Thrust and its reaction on the ribbon cancel: Q_db gets no thrust term.
    #[default]
    Internal,
    /// Table 3.1: Q_db = F_T sin α, as if the thrust were external.
    ThesisExternal,
}

/// The base, its anchor and the ribbon's attachment (scenario table `[base]`, Eq. 3.18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseParams {
    /// m_b (kg); 50,000 t, an oil tanker (thesis §4.2).
    pub mass_kg: f64,
    /// h, scale of the base displacement D_b = d_b/h (m); 10 m in the thesis. Changes only
    /// the scaling, not the physics.
    pub displacement_scale_m: f64,
    /// k_b, anchor spring (N/m); 0 = no anchor.
    pub anchor_stiffness_n_m: f64,
    /// c_b, anchor damper (N·s/m).
    pub anchor_damping_n_s_m: f64,
    /// k_t, torsional spring of the ribbon's attachment (N·m/rad).
    pub torsional_stiffness_n_m_rad: f64,
    /// Hold the base in place (d_b ≡ 0): the fixed-base model of Ch. 4's closed forms.
    pub fixed: bool,
    pub thrust_reaction: ThrustReaction,
}

impl Default for BaseParams {
    fn default() -> Self {
        Self {
            mass_kg: 5.0e7,
            displacement_scale_m: 10.0,
            anchor_stiffness_n_m: 0.0,
            anchor_damping_n_s_m: 0.0,
            torsional_stiffness_n_m_rad: 0.0,
            fixed: false,
            thrust_reaction: ThrustReaction::Internal,
        }
    }
}

/// Largest base displacement of the rigid model's range of validity, as a fraction of the
/// planet's radius (0.01 R = 64 km on Earth). Ch. 3 lets the base slide along the local
/// horizontal e_h only, "likely small compared to the radius of the Earth": at d_b the model's
/// base stands d_b²/(2R) above the sea (320 m at 0.01 R) and its local vertical is off by
/// d_b/R (0.01 rad), the order of the libration the thesis studies.
pub const MAX_BASE_DISPLACEMENT_OVER_RADIUS: f64 = 0.01;

/// The base bound of the rigid model's [`crate::model::Model::validity`]: None within
/// ±[`MAX_BASE_DISPLACEMENT_OVER_RADIUS`] R.
pub fn base_validity(base_displacement_m: f64, radius_m: f64) -> Option<String> {
    let max = MAX_BASE_DISPLACEMENT_OVER_RADIUS * radius_m;
    (base_displacement_m.is_nan() || base_displacement_m.abs() > max)
        .then(|| base_validity_message(base_displacement_m, radius_m))
}

/// The sentence of a run whose base left its bound at d_b (m).
pub fn base_validity_message(base_displacement_m: f64, radius_m: f64) -> String {
    let max = MAX_BASE_DISPLACEMENT_OVER_RADIUS * radius_m;
    format!(
        "the base displacement |d_b| = {} km left the rigid model's range of validity \
         |d_b| ≤ {} R = {} km (the base slides along the local horizontal: Ch. 3 assumes \
         d_b ≪ R)",
        check::show_fixed(base_displacement_m.abs() / 1e3, 1),
        check::show(MAX_BASE_DISPLACEMENT_OVER_RADIUS),
        check::show_fixed(max / 1e3, 1)
    )
}

/// The base bound as a smooth margin, positive inside: 1 − (d_b/d_max)².
pub fn base_margin(base_displacement_m: f64, radius_m: f64) -> f64 {
    1.0 - (base_displacement_m / (MAX_BASE_DISPLACEMENT_OVER_RADIUS * radius_m)).powi(2)
}

impl BaseParams {
    /// Range checks: (key, message).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let key = |k: &str| format!("base.{k}");
        check::positive(&key("mass_kg"), self.mass_kg, "kg")?;
        check::positive(&key("displacement_scale_m"), self.displacement_scale_m, "m")?;
        for (k, v, unit) in [
            ("anchor_stiffness_n_m", self.anchor_stiffness_n_m, "N/m"),
            ("anchor_damping_n_s_m", self.anchor_damping_n_s_m, "N·s/m"),
            (
                "torsional_stiffness_n_m_rad",
                self.torsional_stiffness_n_m_rad,
                "N·m/rad",
            ),
        ] {
            check::non_negative(&key(k), v, unit)?;
        }
        Ok(())
    }
}
