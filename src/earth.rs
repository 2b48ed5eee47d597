//! Earth's constants, parameters of every model (thesis symbols μ, R, Ω).
use serde::{Deserialize, Serialize};

/// Sidereal rotation rate of the Earth (rad/s), IERS.
pub const SIDEREAL_RATE_RAD_S: f64 = 7.292_115_9e-5;
/// One revolution per 86,400 s (rad/s): the rate the thesis's Chapter 2 figures match.
pub const SOLAR_DAY_RATE_RAD_S: f64 = 2.0 * std::f64::consts::PI / 86_400.0;

/// The planet the elevator stands on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Earth {
    /// μ, gravitational parameter (m³/s²); default WGS-84 / IERS 3.986004418e14.
    pub gravitational_parameter_m3_s2: f64,
    /// R, radius at the equator, where the base sits (m); default WGS-84 6,378,137 m.
    pub radius_m: f64,
    /// Ω, rotation rate (rad/s); default the sidereal rate 7.2921159e-5. The thesis's
    /// figures follow from 2π/86,400 s = 7.2722052e-5 (a solar day taken as the period).
    pub rotation_rate_rad_s: f64,
}

impl Default for Earth {
    fn default() -> Self {
        Self {
            gravitational_parameter_m3_s2: 3.986_004_418e14,
            radius_m: 6_378_137.0,
            rotation_rate_rad_s: SIDEREAL_RATE_RAD_S,
        }
    }
}

impl Earth {
    /// R_G = (μ/Ω²)^(1/3), Eq. (2.4) (m).
    pub fn geosynchronous_radius_m(&self) -> f64 {
        (self.gravitational_parameter_m3_s2 / self.rotation_rate_rad_s.powi(2)).cbrt()
    }

    /// g₀ = μ/R², Eq. (2.15) (m/s²).
    pub fn surface_gravity_m_s2(&self) -> f64 {
        self.gravitational_parameter_m3_s2 / self.radius_m.powi(2)
    }

    /// Net radial load per unit mass at radius r, gravity minus centrifugal, μ/r² − Ω²r
    /// (m/s², positive towards the Earth); zero at R_G.
    pub fn net_load_per_mass(&self, r: f64) -> f64 {
        self.gravitational_parameter_m3_s2 / (r * r) - self.rotation_rate_rad_s.powi(2) * r
    }
}
