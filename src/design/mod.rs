//! Design properties of the space elevator (thesis Ch. 2): self-balanced length, strain,
//! taper, ribbon and counterweight masses, climber limit, energy and cost.
//!
//! Corrections to the OCR'd thesis, each checked by a test in this module:
//! * Eq. (2.26) reads `R + s + ε0`; the radius of the element at unstretched coordinate s is
//!   r = R + s + u(s) = R + s(1 + ε0) (Eqs. 2.6, 2.10). With it, the static ribbon and
//!   counterweight are in equilibrium with the base tension σ0·A0 (test
//!   `static_equilibrium_with_base_tension`); with `R + s + ε0` they are not.
//! * The taper ratio: Eq. (2.22) carries the (1 + ε0) of the force balance (2.12)–(2.13)
//!   (the element's mass is γA ds with ds = dr/(1 + ε0)), while the text's "exp(0.776 R/h̄)
//!   ≈ 6" and "5.9ν t" are Pearson's form without it. [`Ribbon::taper_ratio`] is Eq. (2.22),
//!   the one consistent with the masses of Eqs. (2.25)–(2.27); the report also prints
//!   Pearson's ratio under `taper_ratio_pearson`.
//! * Eq. (2.35) hard-codes 48.5 MJ/kg; the cost here uses the work computed by Eq. (2.32).

use crate::check::{self, show};
use crate::earth::Earth;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A computed quantity in a message: 6 significant digits (given values: [`show`], as given).
fn calc(v: f64) -> String {
    check::show_sig(v, 6)
}

mod report;
mod ribbon;

pub use report::{climb_work_j_per_kg, energy_gain_j_per_kg, self_balanced_length_m, DesignReport};
pub use ribbon::Ribbon;

/// Largest nominal strain σ0/E accepted: the models are small-strain (Eq. 2.5 and the
/// linear elastic energy of Ch. 5).
pub const MAX_NOMINAL_STRAIN: f64 = 0.1;

/// Largest maximum cross-section A_m accepted (m²), `ribbon.max_area_m2`: 1 m², 100,000
/// times the thesis's 10 mm²; the ribbon would weigh about 1e8 t (the thesis's 990 t scaled),
/// beyond anything that can be built or lifted. 1e300 m² gave a ribbon mass of 9.9e301 t.
pub const MAX_AREA_M2: f64 = 1.0;

/// The least mass a design must be able to carry (kg): m_e,max/ν = σ0 A0/(μ/R² − Ω²R) of
/// Eq. (2.29) with the whole nominal stress as margin. Below a kilogram the ribbon carries no
/// climber (the thesis's carries 5.9 t); every model and `design` refuse it.
pub const MIN_CARRIED_MASS_KG: f64 = 1.0;

/// A design parameter out of range, named by its scenario key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DesignError {
    /// Scenario key path, e.g. `ribbon.stress_pa`.
    pub key: String,
    pub message: String,
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` {}", self.key, self.message)
    }
}

impl std::error::Error for DesignError {}

fn err(key: &str, message: String) -> DesignError {
    DesignError {
        key: key.into(),
        message,
    }
}

fn positive(key: &str, value: f64, unit: &str) -> Result<(), DesignError> {
    check::positive(key, value, unit).map_err(|(key, message)| DesignError { key, message })
}

fn fraction(key: &str, value: f64, what: &str) -> Result<(), DesignError> {
    if value.is_finite() && value > 0.0 && value <= 1.0 {
        Ok(())
    } else {
        Err(err(
            key,
            format!(
                "must be in (0, 1] ({what}, dimensionless), found {}{}",
                show(value),
                if value.is_finite() {
                    ""
                } else {
                    " (not a finite number)"
                }
            ),
        ))
    }
}

/// Taper exponents below this are treated as zero section: exp(−60) ≈ 1e-26 of A_m, far below
/// round-off of any mass the report prints.
const NEGLIGIBLE_TAPER_EXPONENT: f64 = -60.0;

/// The ribbon's design parameters (scenario table `[ribbon]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RibbonParams {
    /// L, nominally stretched (deployed) length from base to counterweight (m);
    /// thesis baseline 100,000 km.
    pub length_m: f64,
    /// σ0, nominal stress of the unoccupied ribbon (Pa); 35 GPa = 70 GPa with a safety factor 2.
    pub stress_pa: f64,
    /// γ, bulk density of the ribbon material (kg/m³); carbon nanotubes 1,300.
    pub density_kg_m3: f64,
    /// E, modulus of elasticity (Pa); 1 TPa.
    pub modulus_pa: f64,
    /// A_m, maximum cross-sectional area, at the geosynchronous radius (m²); 10 mm².
    pub max_area_m2: f64,
}

impl Default for RibbonParams {
    fn default() -> Self {
        Self {
            length_m: 1.0e8,
            stress_pa: 35.0e9,
            density_kg_m3: 1300.0,
            modulus_pa: 1.0e12,
            max_area_m2: 10.0e-6,
        }
    }
}

/// Operating parameters of Ch. 2 (scenario table `[operations]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperationsParams {
    /// ν, largest allowed increase of the ribbon stress due to a climber, as a fraction of σ0
    /// (Eq. 2.29); 0.1.
    pub max_stress_increase_fraction: f64,
    /// m_e, a climber mass to check against the limit of Eq. (2.29) (kg); none by default.
    pub climber_mass_kg: Option<f64>,
    /// C_e, cost of electricity (USD/MJ); 0.012.
    pub electricity_usd_per_mj: f64,
    /// η, overall efficiency of the energy conversion (power beaming and motor); 0.3.
    pub efficiency: f64,
    /// M̄p, payload mass over the climber's total mass; 0.65.
    pub payload_fraction: f64,
}

impl Default for OperationsParams {
    fn default() -> Self {
        Self {
            max_stress_increase_fraction: 0.1,
            climber_mass_kg: None,
            electricity_usd_per_mj: 0.012,
            efficiency: 0.3,
            payload_fraction: 0.65,
        }
    }
}

/// Heaviest climber accepted (kg), even with `run.accept_overstress`: 1,000 t, about the
/// mass of the whole thesis ribbon (990 t) and 1,700 times its m_e,max; far heavier climbers
/// (1e300 kg) only make the integration fail.
pub const MAX_CLIMBER_MASS_KG: f64 = 1.0e6;

/// Lightest climber accepted (kg): 1 kg. A subnormal mass (1e-320 kg) gives a thrust of 0 and
/// a climber that moves nothing; lighter than a kilogram is no climber of a ribbon.
pub const MIN_CLIMBER_MASS_KG: f64 = 1.0;

impl OperationsParams {
    pub fn validate(&self) -> Result<(), DesignError> {
        fraction(
            "operations.max_stress_increase_fraction",
            self.max_stress_increase_fraction,
            "ν, fraction of the nominal stress",
        )?;
        if let Some(m) = self.climber_mass_kg {
            check::within(
                "operations.climber_mass_kg",
                m,
                MIN_CLIMBER_MASS_KG,
                MAX_CLIMBER_MASS_KG,
                "kg",
            )
            .map_err(|(key, message)| DesignError { key, message })?;
        }
        check::non_negative(
            "operations.electricity_usd_per_mj",
            self.electricity_usd_per_mj,
            "USD/MJ",
        )
        .map_err(|(key, message)| DesignError { key, message })?;
        fraction("operations.efficiency", self.efficiency, "η")?;
        fraction(
            "operations.payload_fraction",
            self.payload_fraction,
            "M̄p, payload over climber mass",
        )
    }
}

/// Validates Earth's constants.
pub fn validate_earth(earth: &Earth) -> Result<(), DesignError> {
    positive(
        "earth.gravitational_parameter_m3_s2",
        earth.gravitational_parameter_m3_s2,
        "m³/s²",
    )?;
    positive("earth.radius_m", earth.radius_m, "m")?;
    positive(
        "earth.rotation_rate_rad_s",
        earth.rotation_rate_rad_s,
        "rad/s",
    )?;
    let g0 = earth.surface_gravity_m_s2();
    if !g0.is_finite() {
        return Err(err(
            "earth.radius_m",
            format!(
                "= {} m with earth.gravitational_parameter_m3_s2 = {} m³/s² gives a surface \
                 gravity μ/R² = {} m/s², not a finite number",
                show(earth.radius_m),
                show(earth.gravitational_parameter_m3_s2),
                calc(g0)
            ),
        ));
    }
    let rg = earth.geosynchronous_radius_m();
    if !rg.is_finite() {
        return Err(err(
            "earth.rotation_rate_rad_s",
            format!(
                "= {} rad/s with earth.gravitational_parameter_m3_s2 = {} m³/s² gives a \
                 geosynchronous radius (μ/Ω²)^(1/3) = {} m, not a finite number",
                show(earth.rotation_rate_rad_s),
                show(earth.gravitational_parameter_m3_s2),
                calc(rg)
            ),
        ));
    }
    if earth.geosynchronous_radius_m() <= earth.radius_m {
        return Err(err(
            "earth.rotation_rate_rad_s",
            format!(
                "gives a geosynchronous radius of {} km, inside the planet (radius {} km)",
                calc(earth.geosynchronous_radius_m() / 1e3),
                show(earth.radius_m / 1e3)
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::SOLAR_DAY_RATE_RAD_S;
    use crate::quadrature::GaussLegendre;

    fn thesis_earth() -> Earth {
        Earth {
            rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
            ..Earth::default()
        }
    }

    #[test]
    fn static_equilibrium_with_base_tension() {
        // The base holds the ribbon down with its tension σ0 A0, which must balance the net
        // outward load of the whole static ribbon and counterweight:
        // σ0 A0 + ∫ γA(s)(μ/r² − Ω²r) ds + m_c(μ/r_c² − Ω² r_c) = 0.
        for earth in [Earth::default(), thesis_earth()] {
            for length in [6.0e7, 1.0e8, 1.5e8] {
                let p = RibbonParams {
                    length_m: length,
                    ..RibbonParams::default()
                };
                let rb = Ribbon::new(earth, p).unwrap();
                let g = GaussLegendre::new(20);
                let ribbon_load = g.integrate(0.0, rb.unstretched_length_m, 64, |s| {
                    rb.lineal_density_kg_m(s) * earth.net_load_per_mass(rb.radius_at(s))
                });
                let r_c = rb.radius_at(rb.unstretched_length_m);
                let cw_load = rb.counterweight_mass_kg() * earth.net_load_per_mass(r_c);
                let base_tension = p.stress_pa * rb.base_area_m2();
                let residual = (ribbon_load + cw_load + base_tension) / base_tension;
                assert!(
                    residual.abs() < 1e-11,
                    "L = {length}: residual {residual:e}"
                );
                assert!((r_c - earth.radius_m - length).abs() < 1e-6 * length);
            }
        }
    }

    #[test]
    fn constant_stress_along_the_ribbon() {
        // Eq. (2.13) along s: σ0 dA/ds = γA (μ/r² − Ω²r) (the (1 + ε0) of dr/ds cancels
        // the one of the taper), checked by central differences.
        let rb = Ribbon::new(Earth::default(), RibbonParams::default()).unwrap();
        for frac in [0.01, 0.2, 0.35, 0.6, 0.9] {
            let s = frac * rb.unstretched_length_m;
            let h = 1.0;
            let da_ds = (rb.area_m2(s + h) - rb.area_m2(s - h)) / (2.0 * h);
            let rhs = rb.lineal_density_kg_m(s) * rb.earth.net_load_per_mass(rb.radius_at(s))
                / rb.params.stress_pa;
            assert!((da_ds - rhs).abs() < 1e-6 * rhs.abs().max(1e-20), "s = {s}");
        }
    }

    #[test]
    fn taper_maximum_at_geosynchronous_radius_and_self_balanced_length() {
        let earth = thesis_earth();
        let rb = Ribbon::new(earth, RibbonParams::default()).unwrap();
        assert!(
            rb.taper_exponent_at_radius(rb.geosynchronous_radius_m)
                .abs()
                < 1e-15
        );
        // Eq. (2.24): the tapered ribbon balances at the same L as Eq. (2.3), because the
        // integrand is a derivative of exp F and F(R) = F(R + L) there.
        let l = self_balanced_length_m(&earth);
        let r = earth.radius_m;
        assert!(
            (rb.taper_exponent_at_radius(r) - rb.taper_exponent_at_radius(r + l)).abs() < 1e-12
        );
        let rg3 = rb.geosynchronous_radius_m.powi(3);
        let g = GaussLegendre::new(20);
        let scale = g.integrate(r, r + l, 64, |x| {
            rb.taper_exponent_at_radius(x).exp() / (x * x)
        });
        let integral = g.integrate(r, r + l, 64, |x| {
            rb.taper_exponent_at_radius(x).exp() * (1.0 / (x * x) - x / rg3)
        });
        assert!((integral / scale).abs() < 1e-12, "{integral:e}");
    }

    #[test]
    fn ribbon_mass_quadrature_is_converged() {
        let rb = Ribbon::new(Earth::default(), RibbonParams::default()).unwrap();
        let coarse = rb.ribbon_mass_with(&GaussLegendre::new(10), 16);
        let fine = rb.ribbon_mass_with(&GaussLegendre::new(30), 256);
        assert!(((rb.ribbon_mass_kg() - fine) / fine).abs() < 1e-13);
        assert!(((coarse - fine) / fine).abs() < 1e-10);
    }

    #[test]
    fn counterweight_balances_tip_tension_eq_2_18() {
        let rb = Ribbon::new(Earth::default(), RibbonParams::default()).unwrap();
        let r_tip = rb.earth.radius_m + rb.params.length_m;
        let lhs = rb.counterweight_mass_kg() * -rb.earth.net_load_per_mass(r_tip);
        let rhs = rb.params.stress_pa * rb.area_m2(rb.unstretched_length_m);
        assert!(((lhs - rhs) / rhs).abs() < 1e-13);
    }

    #[test]
    fn work_plus_spin_energy_is_energy_gain() {
        let earth = Earth::default();
        let d = earth.geosynchronous_radius_m() - earth.radius_m;
        let w = climb_work_j_per_kg(&earth, d);
        let e = energy_gain_j_per_kg(&earth, d);
        let spin = earth.rotation_rate_rad_s.powi(2)
            * (earth.geosynchronous_radius_m().powi(2) - earth.radius_m.powi(2));
        assert!(((e - w - spin) / e).abs() < 1e-14);
        // And the work is the integral of the thrust of Eq. (2.30) per unit mass.
        let g = GaussLegendre::new(20);
        let integral = g.integrate(0.0, d, 32, |x| earth.net_load_per_mass(earth.radius_m + x));
        assert!(((integral - w) / w).abs() < 1e-13);
    }

    #[test]
    fn ribbon_mass_of_very_long_ribbons_matches_an_integral_over_radius() {
        // Independent: m_t = γ A_m/(1 + ε0) ∫_R^{R+L} exp F(r) dr, over radius, on fine
        // panels up to 50 R_G (where F < −400; nothing beyond counts).
        let earth = Earth::default();
        let reference = |rb: &Ribbon| {
            let r = earth.radius_m;
            let top = (r + rb.params.length_m).min(50.0 * rb.geosynchronous_radius_m);
            let g = GaussLegendre::new(20);
            rb.params.density_kg_m3 * rb.params.max_area_m2 / (1.0 + rb.strain)
                * g.integrate(r, top, 4000, |x| rb.taper_exponent_at_radius(x).exp())
        };
        let mut masses = Vec::new();
        for length in [1e8, 1e9, 1e10, 1e12, 1e14, 1e20] {
            let p = RibbonParams {
                length_m: length,
                ..RibbonParams::default()
            };
            let rb = Ribbon::new(earth, p).unwrap();
            let (m, want) = (rb.ribbon_mass_kg(), reference(&rb));
            assert!(
                ((m - want) / want).abs() < 1e-12,
                "L = {length:e}: {m} vs {want}"
            );
            masses.push(m);
        }
        // Beyond a few R_G the ribbon is all but gone: its mass converges as L grows.
        assert!(((masses[5] - masses[2]) / masses[2]).abs() < 1e-12);
        assert!(masses[1] > masses[0]);
    }

    #[test]
    fn designs_with_meaningless_outputs_are_refused_with_the_reason() {
        let earth = Earth::default();
        // σ0 = 0.05 GPa: the taper ratio exp(1260) overflows and A0 = 0.
        let weak = RibbonParams {
            stress_pa: 0.05e9,
            ..RibbonParams::default()
        };
        for e in [
            Ribbon::new(earth, weak).unwrap_err(),
            Ribbon::rigid(earth, weak).unwrap_err(),
        ] {
            assert_eq!(e.key, "ribbon.stress_pa");
            assert!(e.message.contains("cannot hold its own weight"), "{e}");
            assert!(e.message.contains("overflows"), "{e}");
        }
        // A tiny A_m: the taper is finite but A0 underflows.
        let thin = RibbonParams {
            stress_pa: 3e9,
            max_area_m2: 1e-300,
            ..RibbonParams::default()
        };
        let e = Ribbon::new(earth, thin).unwrap_err();
        assert_eq!(e.key, "ribbon.max_area_m2");
        assert!(e.message.contains("underflows"), "{e}");
        // L = 1e12 m: the counterweight underflows to 0 kg.
        let long = RibbonParams {
            length_m: 1e12,
            ..RibbonParams::default()
        };
        let e = DesignReport::new(earth, long, OperationsParams::default()).unwrap_err();
        assert_eq!(e.key, "ribbon.length_m");
        assert!(
            e.message.contains("counterweight") && e.message.contains("1e12"),
            "{e}"
        );
        // Every report that is produced has finite, positive outputs.
        for stress in [10e9, 35e9, 100e9] {
            for length in [5e7, 1e8, 2e8] {
                let p = RibbonParams {
                    stress_pa: stress,
                    length_m: length,
                    ..RibbonParams::default()
                };
                let r = DesignReport::new(earth, p, OperationsParams::default()).unwrap();
                assert!(r.taper_ratio.is_finite() && r.base_area_m2 > 0.0);
                assert!(r.counterweight_mass_kg > 0.0 && r.max_climber_mass_kg > 0.0);
            }
        }
    }

    #[test]
    fn overflowing_planets_and_materials_name_their_key() {
        let ribbon = RibbonParams::default();
        let ops = OperationsParams::default();
        for (earth, key) in [
            (
                Earth {
                    rotation_rate_rad_s: 1e-300,
                    ..Earth::default()
                },
                "earth.rotation_rate_rad_s",
            ),
            (
                Earth {
                    radius_m: 1e-300,
                    ..Earth::default()
                },
                "earth.radius_m",
            ),
        ] {
            let e = DesignReport::new(earth, ribbon, ops).unwrap_err();
            assert_eq!(e.key, key, "{e}");
            assert!(e.message.contains("not a finite number"), "{e}");
        }
        let light = RibbonParams {
            density_kg_m3: 1e-300,
            ..RibbonParams::default()
        };
        let e = DesignReport::new(Earth::default(), light, ops).unwrap_err();
        assert_eq!(e.key, "ribbon.density_kg_m3", "{e}");
        // A tip radius of 1e303 m: the longest accepted length is still found (≈ 2.7e9 m).
        let huge = RibbonParams {
            length_m: 1e303,
            ..RibbonParams::default()
        };
        let e = DesignReport::new(Earth::default(), huge, ops).unwrap_err();
        assert!(e.message.contains("up to about 2.7"), "{e}");
        let costly = OperationsParams {
            electricity_usd_per_mj: 1e308,
            ..OperationsParams::default()
        };
        let e = DesignReport::new(Earth::default(), ribbon, costly).unwrap_err();
        assert_eq!(e.key, "operations.electricity_usd_per_mj", "{e}");
    }

    #[test]
    fn messages_print_numbers_as_given() {
        let p = RibbonParams {
            stress_pa: 100.1e9,
            ..RibbonParams::default()
        };
        let e = Ribbon::new(Earth::default(), p).unwrap_err();
        assert!(e.message.contains("σ0/E = 0.1001"), "{e}");
        assert!(e.message.contains("at most 0.1"), "{e}");
        let p = RibbonParams {
            density_kg_m3: f64::INFINITY,
            ..RibbonParams::default()
        };
        let e = Ribbon::new(Earth::default(), p).unwrap_err();
        assert!(e.message.contains("not a finite number"), "{e}");
    }

    #[test]
    fn impossible_designs_are_refused_with_the_key() {
        let earth = Earth::default();
        let short = RibbonParams {
            length_m: 3.0e7,
            ..RibbonParams::default()
        };
        let e = Ribbon::new(earth, short).unwrap_err();
        assert_eq!(e.key, "ribbon.length_m");
        assert!(e.message.contains("L + R > R_G"), "{e}");
        let soft = RibbonParams {
            modulus_pa: 1.0e11,
            stress_pa: 35.0e9,
            ..RibbonParams::default()
        };
        let e = Ribbon::new(earth, soft).unwrap_err();
        assert_eq!(e.key, "ribbon.stress_pa");
        assert!(e.message.contains("small-strain"), "{e}");
        for (key, p) in [
            (
                "ribbon.stress_pa",
                RibbonParams {
                    stress_pa: 0.0,
                    ..Default::default()
                },
            ),
            (
                "ribbon.density_kg_m3",
                RibbonParams {
                    density_kg_m3: -1.0,
                    ..Default::default()
                },
            ),
            (
                "ribbon.max_area_m2",
                RibbonParams {
                    max_area_m2: 0.0,
                    ..Default::default()
                },
            ),
            (
                "ribbon.modulus_pa",
                RibbonParams {
                    modulus_pa: f64::NAN,
                    ..Default::default()
                },
            ),
        ] {
            assert_eq!(Ribbon::new(earth, p).unwrap_err().key, key);
        }
        let ops = OperationsParams {
            max_stress_increase_fraction: 1.5,
            ..Default::default()
        };
        let e = DesignReport::new(earth, RibbonParams::default(), ops).unwrap_err();
        assert_eq!(e.key, "operations.max_stress_increase_fraction");
        assert!(e.message.contains("(0, 1]"));
    }
}
