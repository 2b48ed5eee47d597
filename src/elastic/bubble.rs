//! The wind bubble (thesis §5.5.4): the steady lateral displacement C_ss of the aerodynamic
//! basis V_a under a uniform horizontal wind, Eqs. (5.45)–(5.52), solved numerically (the
//! equation is implicit through the wind's angle to the ribbon, cos²φ = 1/(1 + C² V_a'²)).
//!
//! Corrections: Eq. (5.49) drops the ½ of the dynamic pressure q = ½ρv² (Eq. 3.30) that the
//! drag (3.28) carries; it is kept here. The stiffness W_C² of Eq. (5.48) is taken as the
//! model's own (C, C) stiffness at equilibrium (exact tension ε0/(1 + ε0), where (5.48) has
//! ε0), so that the damped time-domain run converges to the same C_ss.

use super::ElasticModel;
use crate::quadrature::GaussLegendre;
use serde::Serialize;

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
    /// W_C², the (C, C) stiffness at equilibrium (non-dimensional).
    pub fn aero_mode_stiffness(&mut self) -> Option<f64> {
        let ic = self.ic()?;
        let q = self.equilibrium();
        let (k, _) = self.stiffness_and_gyroscopic(0.0, &q);
        Some(k[(ic, ic)])
    }

    /// C_ss for a uniform wind (positive eastward) by bisection on Eq. (5.52).
    pub fn steady_bubble(&mut self, wind_m_s: f64) -> Option<Bubble> {
        let a = self.aero.clone()?;
        let wc2 = self.aero_mode_stiffness()?;
        let (h, l0) = (a.scale_height_m, self.l0);
        let k = 0.5
            * a.drag_coefficient
            * a.effective_width_m
            * a.sea_level_density_kg_m3
            * wind_m_s
            * wind_m_s.abs()
            / (self.m_tot_kg * self.omega * self.omega * l0 * wc2);
        let rule = GaussLegendre::new(10);
        let panels = (a.top_altitude_m / (0.25 * h)).ceil() as usize;
        let integral = |c: f64| {
            rule.integrate(0.0, a.top_altitude_m, panels, |s| {
                let e = (-s / h).exp();
                let va = e - 1.0 + s / l0;
                let dva = 1.0 - (l0 / h) * e;
                va * e / (1.0 + c * c * dva * dva)
            })
        };
        // f(C) = C − k ∫ v_a e^{−s/H} cos²φ ds (v_a < 0 in the bubble, so C has the wind's sign).
        let f = |c: f64| c - k * integral(c);
        let (mut lo, mut hi) = if wind_m_s >= 0.0 {
            (-1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
        if wind_m_s == 0.0 {
            lo = 0.0;
            hi = 0.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) > 0.0) == (f(hi) > 0.0) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let c = 0.5 * (lo + hi);
        let s_star = -h * (h / l0).ln();
        let va_star = (-s_star / h).exp() - 1.0 + s_star / l0;
        Some(Bubble {
            wind_m_s,
            c_ss: c,
            bubble_position_m: s_star,
            bubble_displacement_m: c * va_star * l0,
            base_departure_angle_rad: (c * (1.0 - l0 / h)).atan(),
        })
    }
}
