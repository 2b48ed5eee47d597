//! The wind bubble (thesis §5.5.4): the steady lateral displacement C_ss of the aerodynamic
//! basis V_a under a uniform horizontal wind, Eqs. (5.45)–(5.52), solved numerically (the
//! equation is implicit through the wind's angle to the ribbon, cos²φ = 1/(1 + C² V_a'²)).
//!
//! Corrections: Eq. (5.49) drops the ½ of the dynamic pressure q = ½ρv² (Eq. 3.30) that the
//! drag (3.28) carries; it is kept here. The stiffness W_C² of Eq. (5.48) is taken as the
//! model's own (C, C) stiffness at equilibrium (exact tension ε0/(1 + ε0), where (5.48) has
//! ε0), so that the damped time-domain run converges to the same C_ss.

use super::basis::LongitudinalBasis;
use super::{ElasticModel, ModeSet};
use crate::aero::AeroParams;
use crate::design::Ribbon;
use crate::quadrature::GaussLegendre;
use serde::Serialize;

/// Largest |C_ss| of the bubble's range of validity, as a fraction of R_L = R/L0: Eq. (5.51)
/// is derived "assuming C_ss ≪ R_L" (first-order strain energy about the straight ribbon), and
/// the bubble's displacement C_ss V_a(s*) L0 ≈ −C_ss L0 is then below a tenth of the planet's
/// radius (640 km on Earth). The thesis's Fig. 5.4 (≤ 60 m/s, 5 cm) reaches 0.007 R_L.
pub const MAX_C_SS_OVER_R_L: f64 = 0.1;

/// The steady state for one wind speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bubble {
    /// Wind speed, positive eastward (m/s).
    pub wind_m_s: f64,
    /// C_ss, the steady coordinate of V_a (Eq. 5.52).
    pub c_ss: f64,
    /// s* = −H ln(H/L0), Eq. (5.7): where V_a peaks (m along the ribbon).
    pub bubble_position_m: f64,
    /// The lateral displacement there, C_ss V_a(s*) L0 (m; negative is westward).
    pub bubble_displacement_m: f64,
    /// The ribbon's departure angle from the vertical at the base, atan(C_ss V_a'(0)) (rad).
    pub base_departure_angle_rad: f64,
}

impl ElasticModel {
    /// The model of the bubble: the ribbon with one longitudinal mode and the aerodynamic
    /// basis V_a alone (no lateral modes), undamped, no climbers; V_a's boundary layer is the
    /// atmosphere's scale height.
    pub fn for_bubble(ribbon: Ribbon, aero: AeroParams) -> Self {
        let modes = ModeSet {
            longitudinal: 1,
            lateral: 0,
            aerodynamic: true,
            basis: LongitudinalBasis::Legendre,
        };
        let h = aero.scale_height_m;
        ElasticModel::new(ribbon, modes, vec![], Some(aero), 0.0, 0.0, h)
    }

    /// W_C², the (C, C) stiffness at equilibrium (non-dimensional).
    pub fn aero_mode_stiffness(&mut self) -> Option<f64> {
        let ic = self.ic()?;
        let q = self.equilibrium();
        let (k, _) = self.stiffness_and_gyroscopic(0.0, &q);
        Some(k[(ic, ic)])
    }

    /// C_ss for a uniform wind (positive eastward) by bisection on Eq. (5.52).
    ///
    /// With u = |C|, Eq. (5.52) reads g(u) = u − |k| |∫ v_a e^{−s/H} cos²φ ds| = 0, where the
    /// integral shrinks as u grows (cos²φ = 1/(1 + u² V_a'²)): g(0) < 0 and g increases, so the
    /// root is unique. Its bracket [0, 2^j] is doubled until g changes sign, for any wind; an
    /// error (never a non-root) when the coefficient k is not finite or no bracket exists.
    pub fn steady_bubble(&mut self, wind_m_s: f64) -> Result<Bubble, String> {
        let a = self
            .aero
            .clone()
            .ok_or("the model has no aerodynamic mode (no [aerodynamics])")?;
        let wc2 = self
            .aero_mode_stiffness()
            .ok_or("the model has no aerodynamic mode (no [aerodynamics])")?;
        let (h, l0) = (a.scale_height_m, self.l0);
        let k = 0.5
            * a.drag_coefficient
            * a.effective_width_m
            * a.sea_level_density_kg_m3
            * wind_m_s
            * wind_m_s.abs()
            / (self.m_tot_kg * self.omega * self.omega * l0 * wc2);
        if !k.is_finite() {
            return Err(format!(
                "the drag factor k of Eq. (5.52) is not finite for a wind of {} m/s with \
                 aerodynamics.effective_width_m = {} m, aerodynamics.drag_coefficient = {} and \
                 aerodynamics.sea_level_density_kg_m3 = {} kg/m³",
                crate::check::show(wind_m_s),
                crate::check::show(a.effective_width_m),
                crate::check::show(a.drag_coefficient),
                crate::check::show(a.sea_level_density_kg_m3)
            ));
        }
        let c = self.c_ss_of(k, &a, wind_m_s)?;
        let bound = MAX_C_SS_OVER_R_L * self.r_l;
        if c.abs() > bound {
            // |C_ss| grows with |k| ∝ b_eff v|v|: the largest k within the bound, by bisection,
            // gives the largest wind at this width and the largest width at this wind.
            let (mut lo, mut hi) = (0.0_f64, k.abs());
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                match self.c_ss_of(mid, &a, wind_m_s) {
                    Ok(c) if c.abs() <= bound => lo = mid,
                    _ => hi = mid,
                }
            }
            let show = crate::check::show;
            let fixed = crate::check::show_fixed;
            // 4 significant digits, rounded down: the limit printed is within the bound.
            let below = |v: f64| -> String {
                show(format!("{:.3e}", v * (1.0 - 5e-4)).parse().unwrap_or(v))
            };
            return Err(format!(
                "a wind of {} m/s on aerodynamics.effective_width_m = {} m gives |C_ss| = {}, \
                 outside the bubble model's range of validity |C_ss| ≤ {} R_L = {} (Eq. 5.51 \
                 assumes C_ss ≪ R_L = R/L0: a bubble displacement of about {} km against the \
                 planet's radius of {} km); at this width winds up to {} m/s are within it, at \
                 this wind widths up to {} m",
                show(wind_m_s.abs()),
                show(a.effective_width_m),
                fixed(c.abs(), 4),
                show(MAX_C_SS_OVER_R_L),
                fixed(bound, 4),
                fixed(c.abs() * self.l0 / 1e3, 0),
                fixed(self.ribbon.earth.radius_m / 1e3, 0),
                below(wind_m_s.abs() * (lo / k.abs()).sqrt()),
                below(a.effective_width_m * lo / k.abs()),
            ));
        }
        let s_star = -h * (h / l0).ln();
        let va_star = (-s_star / h).exp() - 1.0 + s_star / l0;
        Ok(Bubble {
            wind_m_s,
            c_ss: c,
            bubble_position_m: s_star,
            bubble_displacement_m: c * va_star * l0,
            base_departure_angle_rad: (c * (1.0 - l0 / h)).atan(),
        })
    }

    /// C_ss of Eq. (5.52) for the drag factor k (bisection on g(u) = u − |k ∫ …|).
    fn c_ss_of(&self, k: f64, a: &AeroParams, wind_m_s: f64) -> Result<f64, String> {
        let (h, l0) = (a.scale_height_m, self.l0);
        let rule = GaussLegendre::new(10);
        let panels = (a.top_altitude_m / (0.25 * h)).ceil() as usize;
        let integral = |u: f64| {
            rule.integrate(0.0, a.top_altitude_m, panels, |s| {
                let e = (-s / h).exp();
                let va = e - 1.0 + s / l0;
                let dva = 1.0 - (l0 / h) * e;
                va * e / (1.0 + u * u * dva * dva)
            })
        };
        // g(u) = u − |k ∫ …| (v_a < 0 in the bubble, so C = −sign(k) u: the displacement
        // C V_a has the wind's sign).
        let g = |u: f64| u - (k * integral(u)).abs();
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        loop {
            let gh = g(hi);
            if gh > 0.0 {
                break;
            }
            lo = hi;
            hi *= 2.0;
            if gh.is_nan() || hi > 1e300 {
                return Err(format!(
                    "no steady state of Eq. (5.52) for a wind of {} m/s (no sign change of the \
                     residual below |C| = 1e300)",
                    crate::check::show(wind_m_s)
                ));
            }
        }
        for _ in 0..2000 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(if k == 0.0 { 0.0 } else { -k.signum() * hi })
    }
}

#[cfg(test)]
mod tests {
    use crate::aero::AeroParams;
    use crate::design::{Ribbon, RibbonParams};
    use crate::earth::Earth;
    use crate::elastic::ElasticModel;

    fn model() -> ElasticModel {
        let ribbon = Ribbon::new(Earth::default(), RibbonParams::default()).unwrap();
        ElasticModel::for_bubble(ribbon, AeroParams::default())
    }

    #[test]
    fn steady_bubble_is_a_root_of_eq_5_52_for_any_wind() {
        // Winds whose |C_ss| is far beyond 1 used to be clamped to the old bracket |C| ≤ 1
        // (1e5 m/s gave 3e-61). Check the root independently: C = k ∫ v_a e^{-s/H} cos²φ.
        let mut m = model();
        let a = m.aero.clone().unwrap();
        let wc2 = m.aero_mode_stiffness().unwrap();
        let (h, l0) = (a.scale_height_m, m.l0);
        let rule = crate::quadrature::GaussLegendre::new(20);
        let mut last = 0.0;
        for wind in [0.0, -0.5, -60.0, -7e4, -1e5, 30.0, 1e5] {
            // Far beyond the bubble's range of validity for the larger winds: the root itself.
            let k0 = 0.5
                * a.drag_coefficient
                * a.effective_width_m
                * a.sea_level_density_kg_m3
                * wind
                * f64::abs(wind)
                / (m.m_tot_kg * m.omega * m.omega * l0 * wc2);
            let c = m.c_ss_of(k0, &a, wind).unwrap();
            let k = 0.5
                * a.drag_coefficient
                * a.effective_width_m
                * a.sea_level_density_kg_m3
                * wind
                * f64::abs(wind)
                / (m.m_tot_kg * m.omega * m.omega * l0 * wc2);
            let rhs = k * rule.integrate(0.0, a.top_altitude_m, 200, |s| {
                let e = (-s / h).exp();
                let dva = 1.0 - (l0 / h) * e;
                (e - 1.0 + s / l0) * e / (1.0 + c * c * dva * dva)
            });
            assert!(
                (c - rhs).abs() <= 1e-9 * c.abs().max(1e-300),
                "wind {wind}: C = {c:e}, rhs {rhs:e}"
            );
            if wind < 0.0 {
                assert!(
                    c > last,
                    "C grows with the westward wind: {c:e} after {last:e}"
                );
                last = c;
            }
        }
        assert_eq!(m.steady_bubble(0.0).unwrap().c_ss, 0.0);
        assert!(m.steady_bubble(1e200).is_err());
    }

    #[test]
    fn bubbles_beyond_small_displacement_are_refused_with_the_limits() {
        let mut m = model();
        // Fig. 5.4's range is well inside; 340 m/s on 5 cm too (|C_ss| = 0.0029 < 0.0066).
        assert!(m.steady_bubble(-60.0).is_ok() && m.steady_bubble(-340.0).is_ok());
        let ribbon = Ribbon::new(Earth::default(), RibbonParams::default()).unwrap();
        let wide = AeroParams {
            effective_width_m: 1000.0,
            ..AeroParams::default()
        };
        let mut m = ElasticModel::for_bubble(ribbon, wide);
        let e = m.steady_bubble(-340.0).unwrap_err();
        assert!(
            e.contains("range of validity") && e.contains("effective_width_m = 1000 m"),
            "{e}"
        );
        assert!(
            e.contains("winds up to") && e.contains("widths up to"),
            "{e}"
        );
        // The limits it names are within the bound, and just so.
        let up_to = |key: &str| -> f64 {
            let tail = &e[e.find(key).unwrap() + key.len()..];
            tail.split_whitespace().next().unwrap().parse().unwrap()
        };
        let wind = up_to("winds up to ");
        let c = m.steady_bubble(-wind * 0.999).unwrap().c_ss;
        assert!(
            c.abs() > 0.99 * 0.1 * m.r_l && c.abs() <= 0.1 * m.r_l,
            "{c}"
        );
        assert!(m.steady_bubble(-wind * 1.01).is_err());
        assert!(up_to("widths up to ") < 1000.0);
    }
}
