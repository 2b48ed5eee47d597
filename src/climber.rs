//! Prescribed climber motion (thesis §3.5): legs of half-sine acceleration, cruise and
//! half-sine deceleration (Eqs. 3.36–3.37), constant speed (T_R = 0), ascent or descent,
//! dwell times between legs. Positions are fractions of the ribbon length L0, time is
//! τ = Ωt: the non-dimensional form the models use.

use crate::ad::Real;
use std::f64::consts::PI;

/// One move from `from` to `to` (fractions of L0) starting at `start` (τ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    pub start: f64,
    pub from: f64,
    pub to: f64,
    /// V_c > 0, cruise speed over L0 Ω.
    pub cruise_speed: f64,
    /// T_R = T_a/T_c ≥ 0.
    pub time_ratio: f64,
}

impl Leg {
    /// T_c, Eq. (3.37).
    pub fn cruise_time(&self) -> f64 {
        (self.to - self.from).abs() / (self.cruise_speed * (1.0 + self.time_ratio))
    }

    /// T_a = T_d = T_R T_c.
    pub fn ramp_time(&self) -> f64 {
        self.time_ratio * self.cruise_time()
    }

    /// 2 T_a + T_c.
    pub fn duration(&self) -> f64 {
        2.0 * self.ramp_time() + self.cruise_time()
    }

    pub fn arrival(&self) -> f64 {
        self.start + self.duration()
    }

    /// (D_e, D_e', D_e'') at τ within or around the leg, Eq. (3.36).
    pub fn kinematics(&self, tau: f64) -> [f64; 3] {
        let fields = [
            self.start,
            self.from,
            self.to,
            self.cruise_speed,
            self.time_ratio,
        ];
        leg_kinematics(fields, tau)
    }

    /// Times where the acceleration is not smooth (ends of the ramps).
    pub fn breakpoints(&self) -> [f64; 4] {
        let (ta, tc) = (self.ramp_time(), self.cruise_time());
        [
            self.start,
            self.start + ta,
            self.start + ta + tc,
            self.arrival(),
        ]
    }
}

/// (D_e, D_e', D_e'') at τ of the leg whose (start, from, to, V_c, T_R) are `fields`, for
/// any scalar type: f64, or dual numbers for the derivatives with respect to the leg's own
/// parameters (the rigid model's sensitivities). The branch is chosen on the values.
pub fn leg_kinematics<D: Real>(fields: [D; 5], tau: f64) -> [D; 3] {
    let [start, from, to, cruise_speed, time_ratio] = fields;
    let dir = if to.re() >= from.re() { 1.0 } else { -1.0 };
    let v = cruise_speed * dir;
    let tc = (to - from).abs() / (cruise_speed * (time_ratio + 1.0));
    let ta = time_ratio * tc;
    let zero = D::from(0.0);
    let u = D::from(tau) - start;
    if u.re() <= 0.0 {
        return [from, zero, zero];
    }
    if u.re() >= (ta * 2.0 + tc).re() {
        return [to, zero, zero];
    }
    if u.re() < ta.re() {
        let w = D::from(PI) / ta;
        [
            from + v * 0.5 * (u - (w * u).sin() / w),
            v * 0.5 * (-(w * u).cos() + 1.0),
            v * 0.5 * w * (w * u).sin(),
        ]
    } else if u.re() <= (ta + tc).re() {
        [from + v * (u - ta * 0.5), v, zero]
    } else {
        let w = D::from(PI) / ta;
        let x = w * (u - tc);
        [
            from + v * 0.5 * (u + tc - x.sin() / w),
            v * 0.5 * (-x.cos() + 1.0),
            v * 0.5 * w * x.sin(),
        ]
    }
}

/// A climber: its mass and its legs, in time order without overlap.
#[derive(Debug, Clone, PartialEq)]
pub struct Climber {
    /// m_e (kg).
    pub mass_kg: f64,
    pub legs: Vec<Leg>,
}

impl Climber {
    /// (D_e, D_e', D_e'') at τ.
    pub fn kinematics(&self, tau: f64) -> [f64; 3] {
        // The last leg that has started; before the first, the first leg's start point.
        let leg = self
            .legs
            .iter()
            .rev()
            .find(|l| tau >= l.start)
            .unwrap_or(&self.legs[0]);
        leg.kinematics(tau)
    }

    pub fn departure(&self) -> f64 {
        self.legs[0].start
    }

    pub fn final_arrival(&self) -> f64 {
        self.legs.last().map(Leg::arrival).unwrap_or(0.0)
    }

    /// Every time the motion is not smooth.
    pub fn breakpoints(&self) -> Vec<f64> {
        self.legs.iter().flat_map(|l| l.breakpoints()).collect()
    }
}

/// Top of the atmosphere for the climbers' speed warning (m along the ribbon): the Kármán
/// line, where the exponential atmosphere of Eq. (3.34) is down to e^−14 of sea level.
pub const ATMOSPHERE_TOP_M: f64 = 100.0e3;

/// Fastest speed in the atmosphere without a warning (m/s): the speed of sound at sea level.
/// The models put no aerodynamic load on a climber; above it one would be a hypersonic body
/// in dense air (drag and heating none of the models has).
pub const MAX_ATMOSPHERE_SPEED_M_S: f64 = 340.0;

/// Warnings for climbers moving faster than [`MAX_ATMOSPHERE_SPEED_M_S`] below
/// [`ATMOSPHERE_TOP_M`] (a constant-speed leg, `time_ratio = 0`, starts at full speed at the
/// ground): the climber's fastest speed there and where. `length_m` is the ribbon length the
/// positions are fractions of; `omega` Ω (rad/s).
pub fn atmosphere_speed_warnings(climbers: &[Climber], length_m: f64, omega: f64) -> Vec<String> {
    let top = ATMOSPHERE_TOP_M / length_m;
    let to_m_s = length_m * omega;
    let mut out = Vec::new();
    for (i, c) in climbers.iter().enumerate() {
        let mut fastest: Option<(f64, f64)> = None;
        for leg in c.legs.iter().filter(|l| l.from.min(l.to) < top) {
            // Sampled over the leg (speed is monotone on each ramp, constant in the cruise):
            // the cruise's speed is reached within one sample of a ramp's end.
            let n = 4096;
            for k in 0..=n {
                let tau = leg.start + leg.duration() * k as f64 / n as f64;
                let [d, v, _] = leg.kinematics(tau);
                let speed = v.abs() * to_m_s;
                if d < top && fastest.is_none_or(|(s, _)| speed > s) {
                    fastest = Some((speed, d * length_m));
                }
            }
            if leg.time_ratio == 0.0 && leg.from < top {
                // The jump to full speed at the leg's start (where it happens, not a sample).
                let speed = leg.cruise_speed * to_m_s;
                if fastest.is_none_or(|(s, _)| speed >= s) {
                    fastest = Some((speed, leg.from * length_m));
                }
            }
        }
        if let Some((speed, at)) = fastest.filter(|(s, _)| *s > MAX_ATMOSPHERE_SPEED_M_S) {
            out.push(format!(
                "climbers[{i}] moves at {} km/h ({} m/s) at {} km along the ribbon, inside the \
                 atmosphere (below {} km), faster than sound ({} m/s): the models put no drag \
                 or heating on a climber; give the leg a time_ratio > 0 or a lower speed_km_h",
                crate::check::show_fixed(speed * 3.6, 0),
                crate::check::show_fixed(speed, 0),
                crate::check::show_fixed(at / 1e3, 1),
                crate::check::show(ATMOSPHERE_TOP_M / 1e3),
                crate::check::show(MAX_ATMOSPHERE_SPEED_M_S)
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg(tr: f64, from: f64, to: f64) -> Leg {
        Leg {
            start: 2.0,
            from,
            to,
            cruise_speed: 0.0107,
            time_ratio: tr,
        }
    }

    #[test]
    fn profile_is_continuous_and_reaches_its_end_at_rest() {
        for (tr, from, to) in [(0.1, 0.0, 1.0), (1.5, 1.0, 0.0), (0.0, 0.2, 0.7)] {
            let l = leg(tr, from, to);
            let end = l.kinematics(l.arrival());
            assert!((end[0] - to).abs() < 1e-12 && end[1] == 0.0);
            for b in l.breakpoints() {
                let (a, c) = (l.kinematics(b - 1e-9), l.kinematics(b + 1e-9));
                assert!((a[0] - c[0]).abs() < 1e-9, "position jumps at {b}");
                if tr > 0.0 {
                    assert!((a[1] - c[1]).abs() < 1e-8, "speed jumps at {b}");
                    assert!((a[2] - c[2]).abs() < 1e-6, "acceleration jumps at {b}");
                }
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let l = leg(0.3, 0.1, 0.9);
        let h = 1e-5;
        for k in 1..200 {
            let t = l.start + l.duration() * k as f64 / 200.0;
            let (m, c, p) = (l.kinematics(t - h), l.kinematics(t), l.kinematics(t + h));
            assert!(((p[0] - m[0]) / (2.0 * h) - c[1]).abs() < 1e-8);
            assert!(((p[1] - m[1]) / (2.0 * h) - c[2]).abs() < 1e-6);
        }
    }

    #[test]
    fn ramp_and_cruise_times_follow_eq_3_37() {
        let l = leg(0.1, 0.0, 1.0);
        assert!((l.cruise_time() - 1.0 / (0.0107 * 1.1)).abs() < 1e-12);
        assert!((l.ramp_time() - 0.1 * l.cruise_time()).abs() < 1e-12);
    }

    #[test]
    fn fast_climbers_in_the_atmosphere_get_a_warning() {
        // 36,000 km/h from the ground at constant speed (T_R = 0): full speed at once.
        let (length, omega) = (1.0e8, 7.292e-5);
        let climber = |speed_km_h: f64, tr: f64| Climber {
            mass_kg: 500.0,
            legs: vec![Leg {
                start: 0.0,
                from: 0.0,
                to: 1.0,
                cruise_speed: speed_km_h / 3.6 / (length * omega),
                time_ratio: tr,
            }],
        };
        let w = atmosphere_speed_warnings(&[climber(36_000.0, 0.0)], length, omega);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("36000 km/h") && w[0].contains("10000 m/s"),
            "{}",
            w[0]
        );
        assert!(
            w[0].contains("climbers[0]") && w[0].contains("atmosphere"),
            "{}",
            w[0]
        );
        // The thesis's 200 km/h climber; a 2,000 km/h one at once (warned) and after a ramp
        // of T_R = 0.1 over 100,000 km (77 m/s at 100 km: not warned).
        assert!(atmosphere_speed_warnings(&[climber(200.0, 0.0)], length, omega).is_empty());
        assert_eq!(
            atmosphere_speed_warnings(&[climber(2_000.0, 0.0)], length, omega).len(),
            1
        );
        assert!(atmosphere_speed_warnings(&[climber(2_000.0, 0.1)], length, omega).is_empty());
    }
}
