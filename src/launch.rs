//! Launch dynamics (thesis Ch. 6): the orbit of a payload released from the ribbon.
//!
//! Orbit elements come from the inertial state at release (Eqs. 6.1–6.2, checked against the
//! energy and angular momentum in the tests). A static ribbon releases at r0 = R + d0 with
//! v0 = Ω r0 and flight-path angle 0 (§6.1); a moving ribbon adds its libration and base
//! motion (§6.2), taken from the model's state ([`LibratingRibbon`]; the rigid ribbon's
//! Eq. 3.2).

use crate::earth::Earth;
use serde::Serialize;

/// Largest libration amplitude |α_res| (rad) the tools accept: the rigid model's closed forms
/// of Ch. 4 and the release of §6.2 are linearised in α (sin α ≈ α to 0.2 % at 0.1 rad).
pub const MAX_LIBRATION_AMPLITUDE_RAD: f64 = 0.1;

/// Kind of conic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrbitKind {
    Circular,
    Elliptic,
    Parabolic,
    Hyperbolic,
}

/// Where on its orbit the release happens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReleasePoint {
    Apogee,
    Perigee,
    /// β0 ≠ 0: between the apsides.
    Neither,
    /// Circular orbit: every point is both.
    Circular,
}

/// Orbit of a released payload, SI.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Orbit {
    pub release_radius_m: f64,
    pub release_speed_m_s: f64,
    /// β0, angle of the velocity above the local horizontal (rad).
    pub flight_path_angle_rad: f64,
    /// a, Eq. (6.1) (m); negative for a hyperbola, infinite for a parabola.
    pub semi_major_axis_m: f64,
    /// e, Eq. (6.2).
    pub eccentricity: f64,
    pub perigee_radius_m: f64,
    pub perigee_altitude_m: f64,
    /// Infinite for open orbits.
    pub apogee_radius_m: f64,
    pub apogee_altitude_m: f64,
    /// Period (s), infinite for open orbits.
    pub period_s: f64,
    pub kind: OrbitKind,
    pub release_point: ReleasePoint,
    /// Hyperbolic excess speed sqrt(−μ/a) (m/s), 0 for closed orbits.
    pub excess_speed_m_s: f64,
    /// Specific orbital energy v²/2 − μ/r (J/kg).
    pub specific_energy_j_kg: f64,
    /// Specific angular momentum r v cos β0 (m²/s).
    pub specific_angular_momentum_m2_s: f64,
}

const KIND_TOL: f64 = 1e-10;

/// The orbit of a body at inertial position `r` with inertial velocity `v` (planar, m and m/s).
pub fn orbit_from_state(earth: &Earth, r: [f64; 2], v: [f64; 2]) -> Orbit {
    let mu = earth.gravitational_parameter_m3_s2;
    let r0 = (r[0] * r[0] + r[1] * r[1]).sqrt();
    let v0 = (v[0] * v[0] + v[1] * v[1]).sqrt();
    let radial = (r[0] * v[0] + r[1] * v[1]) / r0;
    let h = r[0] * v[1] - r[1] * v[0];
    let beta = (radial / v0).asin();
    // Eq. (6.1) and Eq. (6.2).
    let inv_a = 2.0 / r0 - v0 * v0 / mu;
    let a = 1.0 / inv_a;
    let q = r0 * v0 * v0 / mu;
    let e = ((q - 1.0).powi(2) * beta.cos().powi(2) + beta.sin().powi(2)).sqrt();
    let p = h * h / mu;
    let rp = p / (1.0 + e);
    let (kind, ra, period, vinf) = if (inv_a * r0).abs() < KIND_TOL {
        (OrbitKind::Parabolic, f64::INFINITY, f64::INFINITY, 0.0)
    } else if inv_a < 0.0 {
        (
            OrbitKind::Hyperbolic,
            f64::INFINITY,
            f64::INFINITY,
            (-mu * inv_a).sqrt(),
        )
    } else {
        let kind = if e < KIND_TOL {
            OrbitKind::Circular
        } else {
            OrbitKind::Elliptic
        };
        (
            kind,
            p / (1.0 - e),
            2.0 * std::f64::consts::PI * (a.powi(3) / mu).sqrt(),
            0.0,
        )
    };
    let release_point = if kind == OrbitKind::Circular {
        ReleasePoint::Circular
    } else if beta.abs() > 1e-12 {
        ReleasePoint::Neither
    } else if q > 1.0 {
        ReleasePoint::Perigee
    } else {
        ReleasePoint::Apogee
    };
    Orbit {
        release_radius_m: r0,
        release_speed_m_s: v0,
        flight_path_angle_rad: beta,
        semi_major_axis_m: a,
        eccentricity: e,
        perigee_radius_m: rp,
        perigee_altitude_m: rp - earth.radius_m,
        apogee_radius_m: ra,
        apogee_altitude_m: ra - earth.radius_m,
        period_s: period,
        kind,
        release_point,
        excess_speed_m_s: vinf,
        specific_energy_j_kg: 0.5 * v0 * v0 - mu / r0,
        specific_angular_momentum_m2_s: h,
    }
}

/// Release from the static, vertical ribbon at altitude d0 (§6.1): r0 = R + d0, v0 = Ω r0, β0 = 0.
pub fn static_release(earth: &Earth, altitude_m: f64) -> Orbit {
    let r0 = earth.radius_m + altitude_m;
    orbit_from_state(earth, [r0, 0.0], [0.0, earth.rotation_rate_rad_s * r0])
}

/// The release altitude whose free orbit is parabolic: Ω r0 = sqrt(2μ/r0), r0 = 2^(1/3) R_G.
pub fn parabolic_release_altitude_m(earth: &Earth) -> f64 {
    (2.0 * earth.gravitational_parameter_m3_s2 / earth.rotation_rate_rad_s.powi(2)).cbrt()
        - earth.radius_m
}

/// Bisection on a monotone bracket (to round-off).
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let flo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi.abs() {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The lowest static release altitude whose perigee stays `clearance_m` above the surface
/// (the thesis uses 100 km).
pub fn lowest_release_altitude_m(earth: &Earth, clearance_m: f64) -> f64 {
    let geo = earth.geosynchronous_radius_m() - earth.radius_m;
    bisect(0.0, geo, |d| {
        static_release(earth, d).perigee_altitude_m - clearance_m
    })
}

/// Circular speed sqrt(μ/r).
pub fn circular_speed(earth: &Earth, r: f64) -> f64 {
    (earth.gravitational_parameter_m3_s2 / r).sqrt()
}

/// Ways of reaching a circular orbit of radius r_c from a static release (Figs. 6.3–6.4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Circularisation {
    pub target_radius_m: f64,
    pub target_altitude_m: f64,
    /// The free orbit whose opposite apsis is r_c (released at apogee below GEO, at perigee
    /// above), and the impulse there — the thesis's method (second Hohmann impulse).
    pub release_altitude_m: f64,
    pub delta_v_opposite_apsis_m_s: f64,
    /// Release at r_c itself and circularise at once (Fig. 6.4's other method).
    pub delta_v_at_release_m_s: f64,
    /// The cheapest single impulse at radius r_c over every static release whose orbit reaches
    /// r_c (vector Δv, radial part included): a check that the opposite apsis is optimal.
    pub delta_v_best_m_s: f64,
    pub best_release_altitude_m: f64,
}

/// Δv of one impulse at radius `rc` that circularises the free orbit released at `d0`, or None
/// when that orbit does not reach rc.
fn impulse_at(earth: &Earth, d0: f64, rc: f64) -> Option<f64> {
    let o = static_release(earth, d0);
    let mu = earth.gravitational_parameter_m3_s2;
    if rc < o.perigee_radius_m * (1.0 - 1e-12) || rc > o.apogee_radius_m * (1.0 + 1e-12) {
        return None;
    }
    let v2 = mu * (2.0 / rc - 1.0 / o.semi_major_axis_m);
    let vt = o.specific_angular_momentum_m2_s / rc;
    let vr2 = (v2 - vt * vt).max(0.0);
    Some(((vt - circular_speed(earth, rc)).powi(2) + vr2).sqrt())
}

/// The circularisation figures for a target radius (above the surface, within the ribbon's
/// reach of free orbits up to the parabolic altitude).
pub fn circularise(earth: &Earth, rc: f64, ribbon_length_m: f64) -> Circularisation {
    let r = earth.radius_m;
    let geo = earth.geosynchronous_radius_m() - r;
    let top = parabolic_release_altitude_m(earth).min(ribbon_length_m);
    let vc = circular_speed(earth, rc);
    // Opposite apsis: below GEO the release is the apogee and r_c the perigee, and vice versa.
    let (d0, dv) = if (rc - r - geo).abs() < 1e-9 * rc {
        (geo, 0.0)
    } else if rc < r + geo {
        let d0 = bisect(0.0, geo, |d| static_release(earth, d).perigee_radius_m - rc);
        let o = static_release(earth, d0);
        let vp = o.specific_angular_momentum_m2_s / rc;
        (d0, (vp - vc).abs())
    } else {
        let d0 = bisect(geo, top * (1.0 - 1e-9), |d| {
            static_release(earth, d).apogee_radius_m - rc
        });
        let o = static_release(earth, d0);
        let va = o.specific_angular_momentum_m2_s / rc;
        (d0, (vc - va).abs())
    };
    // Every release whose orbit reaches r_c: a fine scan then golden-section refinement,
    // starting from the opposite-apsis release itself (its impulse is the tangential one).
    let n = 2000;
    let (mut best, mut best_d) = (dv, d0);
    for k in 0..=n {
        let d = top * k as f64 / n as f64;
        if let Some(v) = impulse_at(earth, d, rc) {
            if v < best {
                best = v;
                best_d = d;
            }
        }
    }
    let (mut lo, mut hi) = (
        (best_d - top / n as f64).max(0.0),
        (best_d + top / n as f64).min(top),
    );
    let g = |d: f64| impulse_at(earth, d, rc).unwrap_or(f64::INFINITY);
    for _ in 0..100 {
        let m1 = lo + 0.382 * (hi - lo);
        let m2 = lo + 0.618 * (hi - lo);
        if g(m1) < g(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let d_best = 0.5 * (lo + hi);
    if g(d_best) < best {
        best = g(d_best);
        best_d = d_best;
    }
    Circularisation {
        target_radius_m: rc,
        target_altitude_m: rc - r,
        release_altitude_m: d0,
        delta_v_opposite_apsis_m_s: dv,
        delta_v_at_release_m_s: (vc - earth.rotation_rate_rad_s * rc).abs(),
        delta_v_best_m_s: best,
        best_release_altitude_m: best_d,
    }
}

/// The radii of circular orbits reachable with an opposite-apsis impulse below `dv_max`
/// (m/s): (lowest, highest) radius.
pub fn cheap_circular_range(earth: &Earth, dv_max: f64, ribbon_length_m: f64) -> (f64, f64) {
    let rg = earth.geosynchronous_radius_m();
    let dv = |rc: f64| circularise(earth, rc, ribbon_length_m).delta_v_opposite_apsis_m_s - dv_max;
    let low = bisect(earth.radius_m + 200e3, rg * (1.0 - 1e-9), dv);
    let top = earth.radius_m + parabolic_release_altitude_m(earth);
    let high = bisect(rg * (1.0 + 1e-9), 3.0 * top, dv);
    (low, high)
}

/// A ribbon whose free libration the release tables of §6.2 read (Eq. 6.3, Fig. 6.5): a
/// model's own ([`crate::model::registry::ModelPolicy::release_ribbon`]).
pub trait LibratingRibbon {
    /// The planet.
    fn earth(&self) -> Earth;
    /// Ω (rad/s).
    fn rotation_rate_rad_s(&self) -> f64;
    /// W, the free-libration frequency per Ω.
    fn libration_frequency(&self) -> f64;
    /// Inertial position and velocity (m, m/s, in the Earth-fixed (e_v, e_h) basis at the
    /// instant, the frame's own rotation included) of the point at `altitude_m` along the
    /// ribbon, the ribbon vertical and swinging with amplitude `alpha_res` (rate
    /// +Ω W α_res, eastward).
    fn vertical_swing_state(&self, alpha_res: f64, altitude_m: f64) -> ([f64; 2], [f64; 2]);
}

/// Δv = Ω W α_res d0 (Eq. 6.3): the transverse impulse that cancels the libration rate at a
/// vertical release from altitude d0.
pub fn libration_impulse_m_s(ribbon: &dyn LibratingRibbon, alpha_res: f64, altitude_m: f64) -> f64 {
    ribbon.rotation_rate_rad_s() * ribbon.libration_frequency() * alpha_res * altitude_m
}

/// The orbit of a payload released at altitude d0 from a ribbon that is vertical and swinging
/// with amplitude α_res (rate +Ω W α_res, eastward), uncorrected (Fig. 6.5).
pub fn vertical_release_with_libration(
    ribbon: &dyn LibratingRibbon,
    alpha_res: f64,
    altitude_m: f64,
) -> Orbit {
    let (pos, vel) = ribbon.vertical_swing_state(alpha_res, altitude_m);
    orbit_from_state(&ribbon.earth(), pos, vel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::SOLAR_DAY_RATE_RAD_S;

    fn earth() -> Earth {
        Earth {
            rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
            ..Earth::default()
        }
    }

    #[test]
    fn release_at_geo_is_circular() {
        let e = earth();
        let geo = e.geosynchronous_radius_m() - e.radius_m;
        let o = static_release(&e, geo);
        assert!(o.eccentricity < 1e-12, "e = {:e}", o.eccentricity);
        assert_eq!(o.kind, OrbitKind::Circular);
        assert!(
            ((o.semi_major_axis_m - e.geosynchronous_radius_m()) / o.semi_major_axis_m).abs()
                < 1e-12
        );
        assert!(((o.period_s - 86_400.0) / 86_400.0).abs() < 1e-12);
    }

    #[test]
    fn elements_agree_with_energy_and_angular_momentum() {
        let e = earth();
        let mu = e.gravitational_parameter_m3_s2;
        for d in [5.0e6, 2.35e7, 3.0e7, 4.0e7, 4.5e7, 6.0e7, 9.0e7] {
            let o = static_release(&e, d);
            assert!(
                ((o.specific_energy_j_kg + mu / (2.0 * o.semi_major_axis_m))
                    / o.specific_energy_j_kg)
                    .abs()
                    < 1e-12
            );
            let h2 = mu * o.semi_major_axis_m * (1.0 - o.eccentricity.powi(2));
            assert!(
                ((o.specific_angular_momentum_m2_s.powi(2) - h2) / h2).abs() < 1e-10,
                "d = {d}"
            );
        }
        // A tilted release (β0 ≠ 0) through the vector route.
        let o = orbit_from_state(&e, [4.0e7, 1.0e6], [-200.0, 3100.0]);
        let h2 = mu * o.semi_major_axis_m * (1.0 - o.eccentricity.powi(2));
        assert!(((o.specific_angular_momentum_m2_s.powi(2) - h2) / h2).abs() < 1e-10);
        assert_eq!(o.release_point, ReleasePoint::Neither);
    }

    #[test]
    fn parabolic_altitude_gives_escape_speed() {
        let e = earth();
        let d = parabolic_release_altitude_m(&e);
        let r = e.radius_m + d;
        let v = e.rotation_rate_rad_s * r;
        assert!(((v - (2.0 * e.gravitational_parameter_m3_s2 / r).sqrt()) / v).abs() < 1e-15);
        assert_eq!(static_release(&e, d).kind, OrbitKind::Parabolic);
        assert_eq!(static_release(&e, d * 1.01).kind, OrbitKind::Hyperbolic);
        assert!(static_release(&e, d * 1.01).excess_speed_m_s > 0.0);
        // Below GEO releases are at apogee, above at perigee.
        assert_eq!(
            static_release(&e, 2.5e7).release_point,
            ReleasePoint::Apogee
        );
        assert_eq!(
            static_release(&e, 4.0e7).release_point,
            ReleasePoint::Perigee
        );
    }

    #[test]
    fn opposite_apsis_is_the_cheapest_single_impulse() {
        let e = earth();
        for rc in [1.5e7, 3.0e7, 4.0e7, 4.3e7, 5.0e7] {
            let c = circularise(&e, rc, 1.0e8);
            assert!(
                c.delta_v_best_m_s >= c.delta_v_opposite_apsis_m_s - 1e-6,
                "{c:?}"
            );
            assert!(
                (c.delta_v_best_m_s - c.delta_v_opposite_apsis_m_s).abs()
                    < 1e-3 * c.delta_v_opposite_apsis_m_s.max(1.0)
            );
            assert!(c.delta_v_at_release_m_s >= c.delta_v_opposite_apsis_m_s);
        }
    }
}
