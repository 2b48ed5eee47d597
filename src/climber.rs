//! Prescribed climber motion (thesis §3.5): legs of half-sine acceleration, cruise and
//! half-sine deceleration (Eqs. 3.36–3.37), constant speed (T_R = 0), ascent or descent,
//! dwell times between legs. Positions are fractions of the ribbon length L0, time is
//! τ = Ωt: the non-dimensional form the models use.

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
        let dir = if self.to >= self.from { 1.0 } else { -1.0 };
        let v = dir * self.cruise_speed;
        let (ta, tc) = (self.ramp_time(), self.cruise_time());
        let u = tau - self.start;
        if u <= 0.0 {
            return [self.from, 0.0, 0.0];
        }
        if u >= 2.0 * ta + tc {
            return [self.to, 0.0, 0.0];
        }
        if u < ta {
            let w = PI / ta;
            [
                self.from + 0.5 * v * (u - (w * u).sin() / w),
                0.5 * v * (1.0 - (w * u).cos()),
                0.5 * v * w * (w * u).sin(),
            ]
        } else if u <= ta + tc {
            [self.from + v * (u - 0.5 * ta), v, 0.0]
        } else {
            let w = PI / ta;
            let x = w * (u - tc);
            [
                self.from + 0.5 * v * (u + tc - x.sin() / w),
                0.5 * v * (1.0 - x.cos()),
                0.5 * v * w * x.sin(),
            ]
        }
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
}
