//! The rigid ribbon's differentiable parameters ([`Parameters`]), in SI units under their
//! scenario keys ([`RigidModel::parameter_keys`]):
//!
//! * the base's mass, anchor stiffness and damping and torsional stiffness, and each
//!   climber's mass. They enter the equations only through the mass-normalised coefficients
//!   ([`Coefficients`]): m_tot = m_b + m_c + Σ m_e + I_1 ρ_m L0 (Eq. 3.10) divides every mass,
//!   stiffness and force;
//! * the motion of each climber of one leg with ramps (T_R > 0): its speed, time ratio,
//!   departure time and from/to fractions, which move its kinematics (Eq. 3.36). A leg of
//!   constant speed (T_R = 0) jumps in speed at instants these parameters move, and a later
//!   leg starts where an earlier one ends: neither is offered (their jump conditions are not
//!   built).
//!
//! ∂f/∂p is exact: the sensitivity right-hand side `(∂f/∂y) s + ∂f/∂p_i` is one directional
//! derivative of the accelerations by dual numbers, with y's tangent s and the
//! coefficients' or the climber's kinematics' tangents.

use super::model::{Coefficients, RigidModel};
use crate::climber::{leg_kinematics, Leg};
use crate::solver::{ModelError, Parameters, SensitivityRhs};
use num_dual::Dual64;

/// One differentiable parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Param {
    BaseMass,
    AnchorStiffness,
    AnchorDamping,
    TorsionalStiffness,
    ClimberMass(usize),
    /// The fields of climber k's one leg: speed (km/h), time ratio, departure (s), from and
    /// to fractions.
    Motion(usize, Motion),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Motion {
    Speed,
    TimeRatio,
    Start,
    From,
    To,
}

const MOTIONS: [(Motion, &str); 5] = [
    (Motion::Speed, "speed_km_h"),
    (Motion::TimeRatio, "time_ratio"),
    (Motion::Start, "start_s"),
    (Motion::From, "from_fraction"),
    (Motion::To, "to_fraction"),
];

impl RigidModel {
    /// The parameters, in [`Parameters`]' order: the base's four, then per climber its mass
    /// and, for a climber of one leg with ramps, its motion's five.
    pub(super) fn param_layout(&self) -> Vec<Param> {
        let mut v = vec![
            Param::BaseMass,
            Param::AnchorStiffness,
            Param::AnchorDamping,
            Param::TorsionalStiffness,
        ];
        for (k, c) in self.climbers.iter().enumerate() {
            v.push(Param::ClimberMass(k));
            if c.legs.len() == 1 && c.legs[0].time_ratio > 0.0 {
                v.extend(MOTIONS.iter().map(|(m, _)| Param::Motion(k, *m)));
            }
        }
        v
    }

    /// Parameter `i` of [`param_layout`](Self::param_layout), without building the list
    /// (the sensitivity right-hand side allocates nothing).
    fn param_at(&self, i: usize) -> Option<Param> {
        const BASE: [Param; 4] = [
            Param::BaseMass,
            Param::AnchorStiffness,
            Param::AnchorDamping,
            Param::TorsionalStiffness,
        ];
        if let Some(p) = BASE.get(i) {
            return Some(*p);
        }
        let mut at = BASE.len();
        for (k, c) in self.climbers.iter().enumerate() {
            if i == at {
                return Some(Param::ClimberMass(k));
            }
            at += 1;
            if c.legs.len() == 1 && c.legs[0].time_ratio > 0.0 {
                if let Some((m, _)) = MOTIONS.get(i - at) {
                    return Some(Param::Motion(k, *m));
                }
                at += MOTIONS.len();
            }
        }
        None
    }

    /// The scenario keys of the model's parameters, in [`Parameters`]' order.
    pub fn parameter_keys(&self) -> Vec<String> {
        self.param_layout()
            .iter()
            .map(|p| match p {
                Param::BaseMass => "base.mass_kg".into(),
                Param::AnchorStiffness => "base.anchor_stiffness_n_m".into(),
                Param::AnchorDamping => "base.anchor_damping_n_s_m".into(),
                Param::TorsionalStiffness => "base.torsional_stiffness_n_m_rad".into(),
                Param::ClimberMass(k) => format!("climbers[{k}].mass_kg"),
                Param::Motion(k, m) => {
                    let name = MOTIONS.iter().find(|(q, _)| q == m).map_or("", |q| q.1);
                    format!("climbers[{k}].{name}")
                }
            })
            .collect()
    }

    /// A leg's (start, from, to, V_c, T_R) from its SI values (s, fractions, km/h, −) as the
    /// scenario builds it ([`crate::scenario::ClimberSpec`]).
    fn leg_of(&self, si: [f64; 5]) -> Leg {
        let [start_s, from, to, speed_km_h, time_ratio] = si;
        Leg {
            start: start_s * self.omega,
            from,
            to,
            cruise_speed: speed_km_h / 3.6 / (self.l0 * self.omega),
            time_ratio,
        }
    }

    /// The SI values of a leg: the inverse of [`leg_of`](Self::leg_of).
    fn si_of(&self, leg: &Leg) -> [f64; 5] {
        [
            leg.start / self.omega,
            leg.from,
            leg.to,
            leg.cruise_speed * 3.6 * (self.l0 * self.omega),
            leg.time_ratio,
        ]
    }

    /// The coefficients as dual numbers whose derivative is d c/d p for parameter `p`, and
    /// the moved climber's kinematics at τ (the time last set).
    fn coefficient_tangents(&self, p: Param, tau: f64) -> Coefficients<Dual64> {
        let mut c: Coefficients<Dual64> = self.coefficients();
        let m_tot = self.m_tot_kg;
        let moves_mass = matches!(p, Param::BaseMass | Param::ClimberMass(_));
        let dr = if moves_mass { -1.0 / m_tot } else { 0.0 };
        let tangent = |v: f64, own: f64| Dual64::new(v, v * dr + own);
        let w2 = self.omega * self.omega;
        let free = !self.base.fixed;
        let on = |q: Param| if p == q { 1.0 } else { 0.0 };
        c.mb = tangent(self.mb, on(Param::BaseMass) / m_tot);
        c.mc = tangent(self.mc, 0.0);
        c.mp = tangent(self.mp, 0.0);
        let kb = on(Param::AnchorStiffness) / (m_tot * w2);
        c.kb = tangent(self.kb, if free { kb } else { 0.0 });
        let cb = on(Param::AnchorDamping) / (m_tot * self.omega);
        c.cb = tangent(self.cb, if free { cb } else { 0.0 });
        let kt = on(Param::TorsionalStiffness) / (m_tot * w2 * self.l0 * self.l0);
        c.kt = tangent(self.kt, kt);
        c.aero_alpha = tangent(c.aero_alpha.re, 0.0);
        c.aero_base = tangent(c.aero_base.re, 0.0);
        c.me_scale = Dual64::new(1.0, dr);
        if let Param::ClimberMass(k) = p {
            c.me_own = (k, Dual64::new(0.0, 1.0 / m_tot));
        }
        if let Param::Motion(k, m) = p {
            let leg = &self.climbers[k].legs[0];
            let [start, from, to, vc, tr] = [
                leg.start,
                leg.from,
                leg.to,
                leg.cruise_speed,
                leg.time_ratio,
            ];
            let d = |q: Motion, per: f64| if q == m { per } else { 0.0 };
            let fields = [
                Dual64::new(start, d(Motion::Start, self.omega)),
                Dual64::new(from, d(Motion::From, 1.0)),
                Dual64::new(to, d(Motion::To, 1.0)),
                Dual64::new(vc, d(Motion::Speed, 1.0 / 3.6 / (self.l0 * self.omega))),
                Dual64::new(tr, d(Motion::TimeRatio, 1.0)),
            ];
            c.kin_own = (k, leg_kinematics(fields, tau));
        }
        c
    }
}

impl Parameters for RigidModel {
    fn param_count(&self) -> usize {
        self.param_layout().len()
    }

    fn param_values(&self, p: &mut [f64]) {
        let b = &self.base;
        for (v, q) in p.iter_mut().zip(self.param_layout()) {
            *v = match q {
                Param::BaseMass => b.mass_kg,
                Param::AnchorStiffness => b.anchor_stiffness_n_m,
                Param::AnchorDamping => b.anchor_damping_n_s_m,
                Param::TorsionalStiffness => b.torsional_stiffness_n_m_rad,
                Param::ClimberMass(k) => self.climbers[k].mass_kg,
                Param::Motion(k, m) => {
                    let si = self.si_of(&self.climbers[k].legs[0]);
                    si[match m {
                        Motion::Start => 0,
                        Motion::From => 1,
                        Motion::To => 2,
                        Motion::Speed => 3,
                        Motion::TimeRatio => 4,
                    }]
                }
            };
        }
    }

    fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError> {
        let layout = self.param_layout();
        if p.len() != layout.len() || p.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::fatal(format!(
                "the rigid model takes {} finite parameter values, found {p:?}",
                layout.len()
            )));
        }
        let mut now = vec![0.0; p.len()];
        self.param_values(&mut now);
        // A climber's leg is rebuilt from its SI values only where they changed, so that
        // setting the model's own values back leaves it bit for bit as it was.
        let mut legs: Vec<Option<[f64; 5]>> = vec![None; self.climbers.len()];
        for ((q, v), old) in layout.iter().zip(p).zip(&now) {
            match *q {
                Param::BaseMass => self.base.mass_kg = *v,
                Param::AnchorStiffness => self.base.anchor_stiffness_n_m = *v,
                Param::AnchorDamping => self.base.anchor_damping_n_s_m = *v,
                Param::TorsionalStiffness => self.base.torsional_stiffness_n_m_rad = *v,
                Param::ClimberMass(k) => self.climbers[k].mass_kg = *v,
                Param::Motion(k, m) if v != old => {
                    let si = legs[k].get_or_insert(self.si_of(&self.climbers[k].legs[0]));
                    let j = MOTIONS.iter().position(|(q, _)| *q == m).unwrap_or(0);
                    si[[3, 4, 0, 1, 2][j]] = *v;
                }
                Param::Motion(..) => {}
            }
        }
        for (k, si) in legs.into_iter().enumerate() {
            if let Some(si) = si {
                let leg = self.leg_of(si);
                if !(leg.cruise_speed > 0.0 && leg.time_ratio > 0.0 && leg.from != leg.to) {
                    return Err(ModelError::fatal(format!(
                        "climbers[{k}]: speed and time ratio must stay positive and the leg \
                         must move (from {} to {})",
                        leg.from, leg.to
                    )));
                }
                let built = self.built_legs.get(k).copied().flatten();
                self.climbers[k].legs[0] = match built {
                    Some(b) if self.si_of(&b) == si => b,
                    _ => leg,
                };
            }
        }
        self.normalise();
        Ok(())
    }

    fn exact_rhs(&mut self) -> Option<&mut dyn SensitivityRhs> {
        Some(self)
    }
}

impl SensitivityRhs for RigidModel {
    fn sensitivity_rhs(
        &mut self,
        tau: f64,
        y: &[f64],
        _fy: &[f64],
        i: usize,
        s: &[f64],
        sdot: &mut [f64],
    ) -> Result<(), ModelError> {
        let p = self
            .param_at(i)
            .ok_or_else(|| ModelError::fatal(format!("parameter {i} of {}", self.param_count())))?;
        self.set_time(tau);
        let n = self.state_dim();
        let mut d = [Dual64::from(0.0); 4];
        for k in 0..n {
            d[k] = Dual64::new(y[k], s[k]);
        }
        let (app, dbpp) = self.accelerations_with(tau, d, &self.coefficient_tangents(p, tau));
        sdot[0] = s[1];
        sdot[1] = app.eps;
        if n == 4 {
            sdot[2] = s[3];
            sdot[3] = dbpp.eps;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_at_is_the_layout() {
        let s = crate::scenario::Scenario::load(
            std::path::Path::new("scenarios/thesis-fig4-5.toml"),
            &[],
        )
        .unwrap();
        let m = RigidModel::from_scenario(&s).unwrap();
        let layout = m.param_layout();
        assert!(layout.len() > 5);
        for (i, p) in layout.iter().enumerate() {
            assert_eq!(m.param_at(i), Some(*p), "{i}");
        }
        assert_eq!(m.param_at(layout.len()), None);
    }
}
