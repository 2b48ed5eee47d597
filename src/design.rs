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

/// A computed quantity in a message: 6 significant digits (given values: [`show`], as given).
fn calc(v: f64) -> String {
    check::show_sig(v, 6)
}
use crate::earth::Earth;
use crate::quadrature::GaussLegendre;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Largest nominal strain σ0/E accepted: the models are small-strain (Eq. 2.5 and the
/// linear elastic energy of Ch. 5).
pub const MAX_NOMINAL_STRAIN: f64 = 0.1;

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

impl OperationsParams {
    pub fn validate(&self) -> Result<(), DesignError> {
        fraction(
            "operations.max_stress_increase_fraction",
            self.max_stress_increase_fraction,
            "ν, fraction of the nominal stress",
        )?;
        if let Some(m) = self.climber_mass_kg {
            positive("operations.climber_mass_kg", m, "kg")?;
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

/// The ribbon of a design with every quantity the models need: built once per design.
#[derive(Debug, Clone)]
pub struct Ribbon {
    pub earth: Earth,
    pub params: RibbonParams,
    /// ε0, the nominal strain the taper is designed for: σ0/E for the elastic ribbon, 0 for
    /// the rigid ribbon of Ch. 3 (E → ∞).
    pub strain: f64,
    /// L0 = L/(1 + ε0), Eq. (2.7) (m).
    pub unstretched_length_m: f64,
    /// h̄ = σ0/(γ g0), Eq. (2.14) (m).
    pub characteristic_height_m: f64,
    /// R_G, Eq. (2.4) (m).
    pub geosynchronous_radius_m: f64,
    /// R²/(h̄ R_G (1 + ε0)), the prefactor of Eqs. (2.20) and (2.26).
    taper_coefficient: f64,
}

impl Ribbon {
    /// The elastic ribbon of Ch. 2: strain ε0 = σ0/E.
    pub fn new(earth: Earth, params: RibbonParams) -> Result<Self, DesignError> {
        Self::validate(&earth, &params)?;
        Self::with_strain(earth, params, params.stress_pa / params.modulus_pa).holding_itself()
    }

    /// The rigid ribbon of Chs. 3–4 (E → ∞): no strain, L0 = L, taper of Eq. (3.21) with ε0 = 0.
    pub fn rigid(earth: Earth, params: RibbonParams) -> Result<Self, DesignError> {
        Self::validate(&earth, &params)?;
        Self::with_strain(earth, params, 0.0).holding_itself()
    }

    /// Refuses a design whose taper ratio A_m/A0 = exp(−F(0)) overflows or whose base section
    /// A0 underflows: the ribbon cannot hold its own weight at any representable section.
    fn holding_itself(self) -> Result<Self, DesignError> {
        let f0 = self.taper_exponent(0.0);
        let p = &self.params;
        if !self.characteristic_height_m.is_finite() {
            return Err(err(
                "ribbon.density_kg_m3",
                format!(
                    "= {} kg/m³ with ribbon.stress_pa = {} Pa gives a characteristic height \
                     h̄ = σ0/(γ g0) = {} m (Eq. 2.14), not a finite number",
                    show(p.density_kg_m3),
                    show(p.stress_pa),
                    calc(self.characteristic_height_m)
                ),
            ));
        }
        let taper = format!(
            "h̄ = σ0/(γ g0) = {} m and a taper ratio A_m/A0 = exp({}) (Eqs. 2.14, 2.22)",
            calc(self.characteristic_height_m),
            calc(-f0)
        );
        if !(self.taper_ratio().is_finite() && self.taper_ratio_pearson().is_finite()) {
            return Err(err(
                "ribbon.stress_pa",
                format!(
                    "= {} Pa with ribbon.density_kg_m3 = {} kg/m³ gives {taper}, which \
                     overflows: σ0/γ is too small for this planet, the ribbon cannot hold its \
                     own weight; raise ribbon.stress_pa or lower ribbon.density_kg_m3",
                    show(p.stress_pa),
                    show(p.density_kg_m3)
                ),
            ));
        }
        if self.base_area_m2() < f64::MIN_POSITIVE {
            return Err(err(
                "ribbon.max_area_m2",
                format!(
                    "= {} m² with ribbon.stress_pa = {} Pa gives {taper}: the base \
                     cross-section A0 = A_m/taper underflows to 0 m²; raise ribbon.max_area_m2 \
                     or ribbon.stress_pa",
                    show(p.max_area_m2),
                    show(p.stress_pa)
                ),
            ));
        }
        // Eq. (2.29) with ν = 1: the heaviest mass the whole nominal base tension σ0 A0 holds
        // against the net load at the surface. A design below MIN_CARRIED_MASS_KG holds less
        // than a kilogram: a steel-like ribbon (σ0 = 1 GPa, γ = 7800 kg/m³: h̄ = 13 km, taper
        // exp(335)) holds 1e-143 kg, and its models would report overstress factors of 1e162
        // and negative pendulum frequencies.
        let carried = self.max_climber_mass_kg(1.0);
        if carried.is_nan() || carried < MIN_CARRIED_MASS_KG {
            return Err(err(
                "ribbon.stress_pa",
                format!(
                    "= {} Pa with ribbon.density_kg_m3 = {} kg/m³ and ribbon.max_area_m2 = {} m² \
                     gives {taper}: the base section A0 = {} m² holds m_e,max/ν = σ0 A0/(μ/R² − \
                     Ω²R) = {} kg (Eq. 2.29 with ν = 1), less than {} kg, so the ribbon cannot \
                     carry a climber; raise ribbon.stress_pa or ribbon.max_area_m2, or lower \
                     ribbon.density_kg_m3 (σ0/γ sets the taper: Pearson's steel needs exp(99))",
                    show(p.stress_pa),
                    show(p.density_kg_m3),
                    show(p.max_area_m2),
                    calc(self.base_area_m2()),
                    calc(carried),
                    show(MIN_CARRIED_MASS_KG)
                ),
            ));
        }
        Ok(self)
    }

    fn with_strain(earth: Earth, params: RibbonParams, strain: f64) -> Self {
        let characteristic_height_m =
            params.stress_pa / (params.density_kg_m3 * earth.surface_gravity_m_s2());
        let geosynchronous_radius_m = earth.geosynchronous_radius_m();
        Self {
            earth,
            params,
            strain,
            unstretched_length_m: params.length_m / (1.0 + strain),
            characteristic_height_m,
            geosynchronous_radius_m,
            taper_coefficient: earth.radius_m.powi(2)
                / (characteristic_height_m * geosynchronous_radius_m * (1.0 + strain)),
        }
    }

    fn validate(earth: &Earth, p: &RibbonParams) -> Result<(), DesignError> {
        validate_earth(earth)?;
        positive("ribbon.length_m", p.length_m, "m, stretched length L")?;
        positive("ribbon.stress_pa", p.stress_pa, "Pa, nominal stress σ0")?;
        positive(
            "ribbon.density_kg_m3",
            p.density_kg_m3,
            "kg/m³, bulk density γ",
        )?;
        positive(
            "ribbon.modulus_pa",
            p.modulus_pa,
            "Pa, modulus of elasticity E",
        )?;
        positive(
            "ribbon.max_area_m2",
            p.max_area_m2,
            "m², maximum cross-section A_m",
        )?;
        let strain = p.stress_pa / p.modulus_pa;
        if strain > MAX_NOMINAL_STRAIN {
            return Err(err(
                "ribbon.stress_pa",
                format!(
                    "= {} Pa with ribbon.modulus_pa = {} Pa gives a nominal strain \
                     σ0/E = {} (dimensionless); the models are small-strain and accept at most {}",
                    show(p.stress_pa),
                    show(p.modulus_pa),
                    calc(strain),
                    show(MAX_NOMINAL_STRAIN)
                ),
            ));
        }
        let rg = earth.geosynchronous_radius_m();
        if p.length_m + earth.radius_m <= rg {
            return Err(err(
                "ribbon.length_m",
                format!(
                    "= {} km is too short: the ribbon must reach beyond the geosynchronous \
                     radius (L + R > R_G, i.e. L > {} km), or no counterweight can balance it",
                    show(p.length_m / 1e3),
                    show((rg - earth.radius_m) / 1e3)
                ),
            ));
        }
        Ok(())
    }

    /// r(s) = R + s(1 + ε0): radius of the element at unstretched coordinate s, Eqs. (2.6), (2.10).
    pub fn radius_at(&self, s: f64) -> f64 {
        self.earth.radius_m + s * (1.0 + self.strain)
    }

    /// F(r), Eq. (2.20): the taper exponent at radius r (zero at R_G, negative elsewhere).
    pub fn taper_exponent_at_radius(&self, r: f64) -> f64 {
        let rg = self.geosynchronous_radius_m;
        self.taper_coefficient * (1.5 - rg / r - r * r / (2.0 * rg * rg))
    }

    /// F(s) = F(r(s)), Eq. (2.26) with the OCR's `R + s + ε0` read as R + s(1 + ε0).
    pub fn taper_exponent(&self, s: f64) -> f64 {
        self.taper_exponent_at_radius(self.radius_at(s))
    }

    /// A(s) = A_m exp F(s), Eq. (2.19) (m²).
    pub fn area_m2(&self, s: f64) -> f64 {
        self.params.max_area_m2 * self.taper_exponent(s).exp()
    }

    /// ρ(s) = γ A(s), lineal density (kg/m).
    pub fn lineal_density_kg_m(&self, s: f64) -> f64 {
        self.params.density_kg_m3 * self.area_m2(s)
    }

    /// A0, cross-section at the base (m²).
    pub fn base_area_m2(&self) -> f64 {
        self.area_m2(0.0)
    }

    /// A_m/A0, Eq. (2.22) (with the design's (1 + ε0)).
    pub fn taper_ratio(&self) -> f64 {
        (-self.taper_exponent(0.0)).exp()
    }

    /// Pearson's taper ratio, Eq. (2.22) without the (1 + ε0).
    pub fn taper_ratio_pearson(&self) -> f64 {
        self.taper_ratio().powf(1.0 + self.strain)
    }

    /// m_t = γ A_m ∫₀^L0 exp F(s) ds, Eq. (2.25) (kg): 20-point Gauss–Legendre on 64 panels
    /// (converged to round-off; see the tests).
    pub fn ribbon_mass_kg(&self) -> f64 {
        self.ribbon_mass_with(&GaussLegendre::new(20), 64)
    }

    ///
    /// F is concave with its maximum 0 at R_G, so exp F is negligible outside the interval
    /// where F > −60 (e^−60 ≈ 1e-26): the panels cover that interval only. Over the whole
    /// span, a ribbon many times longer than R_G would put all its mass inside one panel and
    /// the rule would miss it (L = 1e12 m gave 1.6e6 kg, 1e14 m gave 0).
    fn ribbon_mass_with(&self, rule: &GaussLegendre, panels: usize) -> f64 {
        let (s0, s1) = self.significant_span();
        self.params.density_kg_m3
            * self.params.max_area_m2
            * rule.integrate(s0, s1, panels, |s| self.taper_exponent(s).exp())
    }

    /// [s0, s1] ⊂ [0, L0]: where F(s) > −60 (F is concave with F = 0 at R_G).
    fn significant_span(&self) -> (f64, f64) {
        let l0 = self.unstretched_length_m;
        let s_g = (self.geosynchronous_radius_m - self.earth.radius_m) / (1.0 + self.strain);
        let level = NEGLIGIBLE_TAPER_EXPONENT;
        // Bisection for F(s) = level on [a, b], F(a) < level ≤ F(b) or the reverse.
        let crossing = |mut below: f64, mut above: f64| {
            for _ in 0..200 {
                let mid = 0.5 * (below + above);
                if mid == below || mid == above {
                    break;
                }
                if self.taper_exponent(mid) > level {
                    above = mid;
                } else {
                    below = mid;
                }
            }
            below
        };
        let s0 = if self.taper_exponent(0.0) > level {
            0.0
        } else {
            crossing(0.0, s_g)
        };
        let s1 = if self.taper_exponent(l0) > level {
            l0
        } else {
            crossing(l0, s_g)
        };
        (s0, s1)
    }

    /// m_c, Eq. (2.27) (kg): the tip mass whose net outward load equals the tip tension σ0 A(L0).
    pub fn counterweight_mass_kg(&self) -> f64 {
        let rg = self.geosynchronous_radius_m;
        let r_tip = self.params.length_m + self.earth.radius_m;
        let p = &self.params;
        p.density_kg_m3
            * p.max_area_m2
            * self.characteristic_height_m
            * self.taper_exponent(self.unstretched_length_m).exp()
            / ((self.earth.radius_m / rg).powi(2) * (r_tip / rg - (rg / r_tip).powi(2)))
    }

    /// m_e,max = ν A0 σ0 / (μ/R² − Ω²R), Eq. (2.29) (kg).
    pub fn max_climber_mass_kg(&self, nu: f64) -> f64 {
        nu * self.base_area_m2() * self.params.stress_pa
            / self.earth.net_load_per_mass(self.earth.radius_m)
    }

    /// σ_e(R)/σ0: the stress increase at the base due to a climber of mass m at the base,
    /// Eq. (2.28), as a fraction of the nominal stress.
    pub fn climber_stress_fraction(&self, climber_mass_kg: f64) -> f64 {
        climber_mass_kg * self.earth.net_load_per_mass(self.earth.radius_m)
            / (self.base_area_m2() * self.params.stress_pa)
    }
}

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
                design_keys,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::SOLAR_DAY_RATE_RAD_S;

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
