//! The design report (Ch. 2): self-balanced length, climb work, energy gain and cost, and
//! the checks that its outputs are meaningful.

use super::{calc, err, DesignError, OperationsParams, Ribbon, RibbonParams};
use crate::check::show;
use crate::earth::Earth;
use serde::Serialize;

/// L of a self-balanced ribbon of uniform section, Eq. (2.3) (m).
pub fn self_balanced_length_m(earth: &Earth) -> f64 {
    let r = earth.radius_m;
    let rg = earth.geosynchronous_radius_m();
    0.5 * r * ((1.0 + 8.0 * (rg / r).powi(3)).sqrt() - 3.0)
}

/// W_T/m_e, Eq. (2.32): work per unit mass of the motor to climb at constant speed from the
/// surface to altitude d_f (J/kg).
pub fn climb_work_j_per_kg(earth: &Earth, d_f: f64) -> f64 {
    let (mu, r, om) = (
        earth.gravitational_parameter_m3_s2,
        earth.radius_m,
        earth.rotation_rate_rad_s,
    );
    mu / r * (d_f / (d_f + r)) - 0.5 * om * om * ((r + d_f).powi(2) - r * r)
}

/// E₁→₂/m_e, Eq. (2.34): gain of the climber's inertial energy per unit mass from the surface
/// to altitude d_f (J/kg). The difference from the work, Ω²((R + d_f)² − R²), comes from the
/// spin of the Earth.
pub fn energy_gain_j_per_kg(earth: &Earth, d_f: f64) -> f64 {
    let (mu, r, om) = (
        earth.gravitational_parameter_m3_s2,
        earth.radius_m,
        earth.rotation_rate_rad_s,
    );
    mu / r * (d_f / (d_f + r)) + 0.5 * om * om * ((r + d_f).powi(2) - r * r)
}

/// Everything `space-elevator design` reports, SI with units in the keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    pub earth: Earth,
    pub ribbon: RibbonParams,
    pub operations: OperationsParams,
    pub geosynchronous_radius_m: f64,
    pub surface_gravity_m_s2: f64,
    pub self_balanced_length_m: f64,
    /// (L + R)/R_G of the self-balanced ribbon.
    pub self_balanced_radius_over_geosynchronous: f64,
    pub nominal_strain: f64,
    pub stretched_length_m: f64,
    pub unstretched_length_m: f64,
    pub characteristic_height_m: f64,
    /// A_m/A0 by Eq. (2.22), with the (1 + ε0) consistent with the masses below.
    pub taper_ratio: f64,
    /// A_m/A0 in Pearson's form (no (1 + ε0)): the thesis text's "≈ 6".
    pub taper_ratio_pearson: f64,
    pub base_area_m2: f64,
    pub ribbon_mass_kg: f64,
    pub counterweight_mass_kg: f64,
    pub total_mass_kg: f64,
    /// m_e,max for the given ν, Eq. (2.29).
    pub max_climber_mass_kg: f64,
    /// m_e,max/ν (the thesis's "5.9ν t").
    pub max_climber_mass_per_nu_kg: f64,
    /// σ_e(R)/σ0 for `operations.climber_mass_kg`, if given.
    pub climber_stress_increase_fraction: Option<f64>,
    pub work_to_geo_j_per_kg: f64,
    pub energy_gain_to_geo_j_per_kg: f64,
    /// Ω²(R_G² − R²): energy per kg taken from the Earth's spin.
    pub energy_from_earth_spin_j_per_kg: f64,
    /// C_SE = (W_T/m_e) C_e/(η M̄p), Eq. (2.35) with the computed work.
    pub cost_to_geo_usd_per_kg: f64,
}

impl DesignReport {
    /// Computes the report; refuses impossible designs with the reason.
    pub fn new(
        earth: Earth,
        ribbon: RibbonParams,
        operations: OperationsParams,
    ) -> Result<Self, DesignError> {
        operations.validate()?;
        let rb = Ribbon::new(earth, ribbon)?;
        let rg = rb.geosynchronous_radius_m;
        let d_geo = rg - earth.radius_m;
        let lsb = self_balanced_length_m(&earth);
        let work = climb_work_j_per_kg(&earth, d_geo);
        let ribbon_mass = rb.ribbon_mass_kg();
        let counterweight = rb.counterweight_mass_kg();
        let nu = operations.max_stress_increase_fraction;
        if counterweight <= 0.0 {
            // exp F(L0) underflows: find the length at which it does, for the message.
            // Geometric bisection: the tip radius may be 1e300 m.
            let (mut ok, mut bad) = (rg, rb.radius_at(rb.unstretched_length_m).min(1e300));
            for _ in 0..200 {
                let mid = (ok * bad).sqrt();
                if rb.taper_exponent_at_radius(mid) > f64::MIN_POSITIVE.ln() {
                    ok = mid;
                } else {
                    bad = mid;
                }
            }
            return Err(err(
                "ribbon.length_m",
                format!(
                    "= {} m is too long for this design: the taper of Eq. (2.19) thins the ribbon \
                     to A(L0)/A_m = exp({}) at its tip, so the counterweight of Eq. (2.27) and the \
                     tip section underflow to 0 (the ribbon ends long before L); lengths up to \
                     about {} m are accepted with these ribbon.stress_pa and ribbon.density_kg_m3",
                    show(ribbon.length_m),
                    calc(rb.taper_exponent(rb.unstretched_length_m)),
                    calc(ok - earth.radius_m)
                ),
            ));
        }
        let report = Self {
            earth,
            ribbon,
            operations,
            geosynchronous_radius_m: rg,
            surface_gravity_m_s2: earth.surface_gravity_m_s2(),
            self_balanced_length_m: lsb,
            self_balanced_radius_over_geosynchronous: (lsb + earth.radius_m) / rg,
            nominal_strain: rb.strain,
            stretched_length_m: ribbon.length_m,
            unstretched_length_m: rb.unstretched_length_m,
            characteristic_height_m: rb.characteristic_height_m,
            taper_ratio: rb.taper_ratio(),
            taper_ratio_pearson: rb.taper_ratio_pearson(),
            base_area_m2: rb.base_area_m2(),
            ribbon_mass_kg: ribbon_mass,
            counterweight_mass_kg: counterweight,
            total_mass_kg: ribbon_mass + counterweight,
            max_climber_mass_kg: rb.max_climber_mass_kg(nu),
            max_climber_mass_per_nu_kg: rb.max_climber_mass_kg(1.0),
            climber_stress_increase_fraction: operations
                .climber_mass_kg
                .map(|m| rb.climber_stress_fraction(m)),
            work_to_geo_j_per_kg: work,
            energy_gain_to_geo_j_per_kg: energy_gain_j_per_kg(&earth, d_geo),
            energy_from_earth_spin_j_per_kg: earth.rotation_rate_rad_s.powi(2)
                * (rg * rg - earth.radius_m.powi(2)),
            cost_to_geo_usd_per_kg: work / 1e6 * operations.electricity_usd_per_mj
                / (operations.efficiency * operations.payload_fraction),
        };
        report.outputs_are_meaningful()?;
        Ok(report)
    }

    /// Every output finite, and every mass, section, ratio and length positive; otherwise the
    /// keys that make it not so (a guard: the checks in `Ribbon::new` and above catch the
    /// known causes with a physical reason first).
    fn outputs_are_meaningful(&self) -> Result<(), DesignError> {
        let design_keys = "ribbon.stress_pa, ribbon.density_kg_m3, ribbon.max_area_m2, \
                           ribbon.length_m and [earth]";
        let positive = [
            (
                "the geosynchronous radius R_G (m)",
                self.geosynchronous_radius_m,
                "[earth]",
            ),
            (
                "the self-balanced length (m)",
                self.self_balanced_length_m,
                "[earth]",
            ),
            (
                "the characteristic height h̄ (m)",
                self.characteristic_height_m,
                "ribbon.stress_pa, ribbon.density_kg_m3",
            ),
            ("the taper ratio A_m/A0", self.taper_ratio, design_keys),
            (
                "Pearson's taper ratio",
                self.taper_ratio_pearson,
                design_keys,
            ),
            (
                "the base cross-section A0 (m²)",
                self.base_area_m2,
                design_keys,
            ),
            ("the ribbon mass m_t (kg)", self.ribbon_mass_kg, design_keys),
            (
                "the counterweight mass m_c (kg)",
                self.counterweight_mass_kg,
                design_keys,
            ),
            ("the total mass (kg)", self.total_mass_kg, design_keys),
            (
                "the largest climber mass m_e,max (kg)",
                self.max_climber_mass_kg,
                // m_e,max is ν times its value per unit ν: when that is a positive number,
                // ν is the cause (ν = 1e-320 underflows it to 0).
                if self.max_climber_mass_per_nu_kg.is_finite()
                    && self.max_climber_mass_per_nu_kg > 0.0
                {
                    "operations.max_stress_increase_fraction"
                } else {
                    design_keys
                },
            ),
            (
                "the work to GEO (J/kg)",
                self.work_to_geo_j_per_kg,
                "[earth]",
            ),
        ];
        for (what, v, keys) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(
                    keys.split(',').next().unwrap_or(keys).trim(),
                    format!(
                        "gives {what} = {}, not a finite positive number: this design \
                         ({keys}) is outside what the model of Ch. 2 can represent",
                        calc(v)
                    ),
                ));
            }
        }
        let finite = [
            (
                "energy gain to GEO",
                self.energy_gain_to_geo_j_per_kg,
                "[earth]",
            ),
            (
                "spin energy",
                self.energy_from_earth_spin_j_per_kg,
                "[earth]",
            ),
            (
                "the energy cost to GEO (USD/kg)",
                self.cost_to_geo_usd_per_kg,
                "operations.electricity_usd_per_mj",
            ),
            (
                "the climber's stress increase σ_e/σ0",
                self.climber_stress_increase_fraction.unwrap_or(0.0),
                "operations.climber_mass_kg",
            ),
        ];
        for (what, v, key) in finite {
            if !v.is_finite() {
                return Err(err(
                    key,
                    format!("gives {what} = {}, not a finite number", calc(v)),
                ));
            }
        }
        Ok(())
    }
}
