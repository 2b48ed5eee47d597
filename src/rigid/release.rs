//! The rigid ribbon's kinematics of a release (thesis Ch. 6, §6.2): the inertial state of a
//! point of the ribbon (Eqs. 3.1–3.2), and the vertical ribbon swinging freely that the
//! release tables read ([`LibratingRibbon`]).

use super::RigidModel;
use crate::earth::Earth;
use crate::launch::LibratingRibbon;

/// Inertial position and velocity of a point at ribbon fraction ξ moving along the ribbon at
/// ξ' (per τ), for the rigid model's state y at τ, in the rotating basis (e_v, e_h) at the
/// instant (the frame's own rotation included): Eqs. (3.1)–(3.2).
pub fn rigid_point_state(
    model: &RigidModel,
    y: &[f64],
    xi: f64,
    xi_rate: f64,
) -> ([f64; 2], [f64; 2]) {
    let om = model.omega;
    let r = model.ribbon.earth.radius_m;
    let (alpha, ap) = (y[0], y[1]);
    let (db, dbp) = if model.base.fixed {
        (0.0, 0.0)
    } else {
        (y[2] * model.h, y[3] * model.h * om)
    };
    let (sa, ca) = alpha.sin_cos();
    let s = xi * model.l0;
    let sdot = xi_rate * model.l0 * om;
    let adot = ap * om;
    // Position r = R e_v + d_b e_h + s i.
    let pos = [r + s * ca, db + s * sa];
    // Rotating-frame velocity ḋ_b e_h + ṡ i + s α̇ j, plus Ω × r (e_v → e_h, e_h → −e_v).
    let vel = [
        sdot * ca - s * adot * sa - om * pos[1],
        dbp + sdot * sa + s * adot * ca + om * pos[0],
    ];
    (pos, vel)
}

impl LibratingRibbon for RigidModel {
    fn earth(&self) -> Earth {
        self.ribbon.earth
    }

    fn rotation_rate_rad_s(&self) -> f64 {
        self.omega
    }

    /// W of Eq. (4.16).
    fn libration_frequency(&self) -> f64 {
        RigidModel::libration_frequency(self)
    }

    fn vertical_swing_state(&self, alpha_res: f64, altitude_m: f64) -> ([f64; 2], [f64; 2]) {
        let w = RigidModel::libration_frequency(self);
        let mut y = vec![0.0; self.state_dim()];
        y[1] = w * alpha_res;
        rigid_point_state(self, &y, altitude_m / self.l0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{Ribbon, RibbonParams};
    use crate::earth::SOLAR_DAY_RATE_RAD_S;
    use crate::launch::{libration_impulse_m_s, static_release, vertical_release_with_libration};
    use crate::rigid::BaseParams;

    fn earth() -> Earth {
        Earth {
            rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
            ..Earth::default()
        }
    }

    #[test]
    fn moving_release_tends_to_the_static_one() {
        let ribbon = Ribbon::rigid(earth(), RibbonParams::default()).unwrap();
        let model = RigidModel::new(
            ribbon,
            BaseParams {
                fixed: true,
                ..Default::default()
            },
            vec![],
            None,
        );
        let e = earth();
        let geo = e.geosynchronous_radius_m() - e.radius_m;
        let still = static_release(&e, geo);
        // Δa is linear in α_res (Δa/a ≈ 2Δv/v = 2 W α_res d0/r0), so it vanishes with it.
        let slope = |a: f64| {
            let o = vertical_release_with_libration(&model, a, geo);
            (o.semi_major_axis_m - still.semi_major_axis_m) / a
        };
        let expected = 2.0 * model.libration_frequency() * geo / e.geosynchronous_radius_m()
            * still.semi_major_axis_m;
        for a in [1e-3, 1e-4, 1e-5, 1e-6] {
            let o = vertical_release_with_libration(&model, a, geo);
            assert!(
                ((slope(a) - expected) / expected).abs() < 5e-3 * (a / 1e-3).max(1e-3),
                "α = {a}"
            );
            // The extra transverse speed is Eq. (6.3)'s Δv.
            let dv = o.release_speed_m_s - still.release_speed_m_s;
            assert!(((dv - libration_impulse_m_s(&model, a, geo)) / dv).abs() < 1e-9);
        }
        let o = vertical_release_with_libration(&model, 0.0, geo);
        assert!((o.semi_major_axis_m - still.semi_major_axis_m).abs() < 1e-6);
    }
}
