//! The ribbon of a design (Ch. 2): radius, taper, section, masses and the climber limit.

use super::{
    calc, err, positive, validate_earth, DesignError, RibbonParams, MAX_AREA_M2,
    MAX_NOMINAL_STRAIN, MIN_CARRIED_MASS_KG, NEGLIGIBLE_TAPER_EXPONENT,
};
use crate::check::{self, show};
use crate::earth::Earth;
use crate::quadrature::GaussLegendre;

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
        check::above_within(
            "ribbon.max_area_m2",
            p.max_area_m2,
            0.0,
            MAX_AREA_M2,
            "m², maximum cross-section A_m",
        )
        .map_err(|(key, message)| DesignError { key, message })?;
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
                    calc((rg - earth.radius_m) / 1e3)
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
    pub(super) fn ribbon_mass_with(&self, rule: &GaussLegendre, panels: usize) -> f64 {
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
