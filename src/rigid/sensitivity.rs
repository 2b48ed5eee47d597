//! The rigid ribbon's differentiable parameters ([`Parameters`]): the base's mass, anchor
//! stiffness and damping and torsional stiffness, and each climber's mass, in SI units (the
//! scenario keys [`RigidModel::parameter_keys`] names). They enter the equations only through
//! the mass-normalised coefficients ([`Coefficients`]): m_tot = m_b + m_c + Σ m_e + I_1 ρ_m L0
//! (Eq. 3.10) divides every mass, stiffness and force. ∂f/∂p is exact: the sensitivity
//! right-hand side `(∂f/∂y) s + ∂f/∂p_i` is one directional derivative of the accelerations
//! by dual numbers, with y's tangent s and the coefficients' tangents d c/d p_i.

use super::model::{Coefficients, RigidModel};
use crate::solver::{ModelError, Parameters, SensitivityRhs};
use num_dual::Dual64;

/// The base's parameters, in the order of [`RigidModel::parameter_keys`]; the climbers'
/// masses follow.
const BASE_KEYS: [&str; 4] = [
    "base.mass_kg",
    "base.anchor_stiffness_n_m",
    "base.anchor_damping_n_s_m",
    "base.torsional_stiffness_n_m_rad",
];

impl RigidModel {
    /// The scenario keys of the model's parameters, in [`Parameters`]' order.
    pub fn parameter_keys(&self) -> Vec<String> {
        BASE_KEYS
            .iter()
            .map(|k| k.to_string())
            .chain((0..self.climbers.len()).map(|k| format!("climbers[{k}].mass_kg")))
            .collect()
    }

    /// The coefficients as dual numbers whose derivative is d c/d p_i.
    fn coefficient_tangents(&self, i: usize) -> Coefficients<Dual64> {
        let m_tot = self.m_tot_kg;
        // Masses move m_tot; the stiffnesses and the damping do not.
        let dm_tot = if i == 0 || i >= BASE_KEYS.len() {
            1.0
        } else {
            0.0
        };
        let dr = -dm_tot / m_tot;
        let tangent = |c: f64, own: f64| Dual64::new(c, c * dr + own);
        let w2 = self.omega * self.omega;
        let free = !self.base.fixed;
        let on = |k: usize| if k == i { 1.0 } else { 0.0 };
        let mut c: Coefficients<Dual64> = self.coefficients();
        c.mb = tangent(self.mb, on(0) / m_tot);
        c.mc = tangent(self.mc, 0.0);
        c.mp = tangent(self.mp, 0.0);
        c.kb = tangent(self.kb, if free { on(1) / (m_tot * w2) } else { 0.0 });
        c.cb = tangent(
            self.cb,
            if free {
                on(2) / (m_tot * self.omega)
            } else {
                0.0
            },
        );
        c.kt = tangent(self.kt, on(3) / (m_tot * w2 * self.l0 * self.l0));
        c.aero_alpha = tangent(c.aero_alpha.re, 0.0);
        c.aero_base = tangent(c.aero_base.re, 0.0);
        c.me_scale = Some(Dual64::new(1.0, dr));
        c.me_own = i
            .checked_sub(BASE_KEYS.len())
            .map(|k| (k, Dual64::new(0.0, 1.0 / m_tot)));
        c
    }
}

impl Parameters for RigidModel {
    fn param_count(&self) -> usize {
        BASE_KEYS.len() + self.climbers.len()
    }

    fn param_values(&self, p: &mut [f64]) {
        let b = &self.base;
        p[..4].copy_from_slice(&[
            b.mass_kg,
            b.anchor_stiffness_n_m,
            b.anchor_damping_n_s_m,
            b.torsional_stiffness_n_m_rad,
        ]);
        for (v, c) in p[4..].iter_mut().zip(&self.climbers) {
            *v = c.mass_kg;
        }
    }

    fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError> {
        if p.len() != self.param_count() || p.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::fatal(format!(
                "the rigid model takes {} finite parameter values, found {p:?}",
                self.param_count()
            )));
        }
        self.base.mass_kg = p[0];
        self.base.anchor_stiffness_n_m = p[1];
        self.base.anchor_damping_n_s_m = p[2];
        self.base.torsional_stiffness_n_m_rad = p[3];
        for (c, v) in self.climbers.iter_mut().zip(&p[4..]) {
            c.mass_kg = *v;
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
        self.set_time(tau);
        let n = self.state_dim();
        let mut d = [Dual64::from(0.0); 4];
        for k in 0..n {
            d[k] = Dual64::new(y[k], s[k]);
        }
        let (app, dbpp) = self.accelerations_with(tau, d, &self.coefficient_tangents(i));
        sdot[0] = s[1];
        sdot[1] = app.eps;
        if n == 4 {
            sdot[2] = s[3];
            sdot[3] = dbpp.eps;
        }
        Ok(())
    }
}
