//! The residual R(q, q', q'') of the elastic equations: climber kinematics, each mass
//! point's position and acceleration, their projection on the coordinates (generic over
//! f64 and dual numbers), the structured residual and the aerodynamic loads.

use super::{ElasticModel, Part, Point, PointBasis};
use crate::ad::Real;
use crate::aero::AeroParams;

impl ElasticModel {
    /// Fills the climbers' kinematics at τ (the workspace every evaluation reads).
    pub(in crate::elastic) fn set_time(&mut self, tau: f64) {
        self.work_time = tau / self.omega;
        for (k, c) in self.climbers.iter().enumerate() {
            let kin = c.kinematics(tau);
            self.work.kin[k] = kin;
            self.work.climbers[k].fill(&self.modes, kin[0], self.l0_over_h);
        }
    }

    pub(super) fn point<D: Real>(
        &self,
        b: &PointBasis,
        q: &[D],
        qp: &[D],
        qpp: &[f64],
        xi: f64,
        xi_rate: f64,
        xi_acc: f64,
    ) -> (Point<D>, D, D, D, D) {
        let (na, nb) = (self.modes.longitudinal, self.modes.lateral);
        let zero = D::from(0.0);
        let (mut u, mut ud, mut udd, mut us, mut usd, mut uss) =
            (zero, zero, 0.0, zero, zero, zero);
        for k in 0..na {
            let (a, ap) = (q[1 + k], qp[1 + k]);
            u += a * b.phi[k];
            ud += ap * b.phi[k];
            udd += qpp[1 + k] * b.phi[k];
            us += a * b.dphi[k];
            usd += ap * b.dphi[k];
            uss += a * b.ddphi[k];
        }
        let (mut v, mut vd, mut vdd, mut vs, mut vsd, mut vss) =
            (zero, zero, 0.0, zero, zero, zero);
        for k in 0..nb {
            let j = 1 + na + k;
            v += q[j] * b.s[k];
            vd += qp[j] * b.s[k];
            vdd += qpp[j] * b.s[k];
            vs += q[j] * b.ds[k];
            vsd += qp[j] * b.ds[k];
            vss += q[j] * b.dds[k];
        }
        if self.modes.aerodynamic {
            let j = 1 + na + nb;
            v += q[j] * b.va[0];
            vd += qp[j] * b.va[0];
            vdd += qpp[j] * b.va[0];
            vs += q[j] * b.va[1];
            vsd += qp[j] * b.va[1];
            vss += q[j] * b.va[2];
        }
        let p = Point {
            x: u + xi,
            y: v,
            xd: (us + 1.0) * xi_rate + ud,
            yd: vs * xi_rate + vd,
            xdd: (us + 1.0) * xi_acc + uss * (xi_rate * xi_rate) + usd * (2.0 * xi_rate) + udd,
            ydd: vs * xi_acc + vss * (xi_rate * xi_rate) + vsd * (2.0 * xi_rate) + vdd,
        };
        (p, us, vs, usd, vsd)
    }

    /// A = r̈ + 2Ω×ṙ − Ω²r + μr/|r|³ in (i, j), for α'' given.
    pub(super) fn accel<D: Real>(&self, p: &Point<D>, ca: D, sa: D, w1: D, app: f64) -> (D, D) {
        let rx = ca * self.r_l + p.x;
        let ry = p.y - sa * self.r_l;
        let r2 = rx * rx + ry * ry;
        let g = (r2 * r2.sqrt()).recip() * (self.lambda * self.r_l.powi(3));
        let ai = p.xdd - p.y * app - w1 * p.yd * 2.0 - w1 * w1 * p.x - ca * self.r_l + g * rx;
        let aj = p.ydd + p.x * app + w1 * p.xd * 2.0 - w1 * w1 * p.y + sa * self.r_l + g * ry;
        (ai, aj)
    }

    /// Adds `x` times the longitudinal values `phi` to the A rows and `y` times the lateral
    /// values `s` (and `va` for C) to the B (and C) rows of `out`.
    fn scatter<D: Real>(&self, out: &mut [D], x: D, y: D, phi: &[f64], s: &[f64], va: f64) {
        let (na, nb) = (self.modes.longitudinal, self.modes.lateral);
        for k in 0..na {
            out[1 + k] += x * phi[k];
        }
        for k in 0..nb {
            out[1 + na + k] += y * s[k];
        }
        if self.modes.aerodynamic {
            out[1 + na + nb] += y * va;
        }
    }

    /// Adds m Jᵀ A of one point to `out`.
    fn project<D: Real>(&self, b: &PointBasis, p: &Point<D>, ai: D, aj: D, m: f64, out: &mut [D]) {
        out[0] += (aj * p.x - ai * p.y) * m;
        self.scatter(out, ai * m, aj * m, &b.phi, &b.s, b.va[0]);
    }

    /// The equations of motion's residual R(q, q', q'') (see the module docs), for the time
    /// last set; `qpp` is given (f64). Generic so that dual numbers give ∂R/∂(q, q'): the
    /// independent route the structured evaluation is tested against.
    #[cfg(test)]
    pub(super) fn residual<D: Real>(&self, q: &[D], qp: &[D], qpp: &[f64], out: &mut [D]) {
        for o in out.iter_mut() {
            *o = D::from(0.0);
        }
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        let app = qpp[0];
        let mut b = PointBasis::new(&self.modes);
        for node in &self.nodes {
            b.fill(&self.modes, node.xi, self.l0_over_h);
            let (p, us, vs, usd, vsd) = self.point(&b, q, qp, qpp, node.xi, 0.0, 0.0);
            let (ai, aj) = self.accel(&p, ca, sa, w1, app);
            self.project(&b, &p, ai, aj, node.mass, out);
            // Strain, ε = |∂r/∂ξ| − 1, and its rate.
            let e1 = us + 1.0;
            let len = (e1 * e1 + vs * vs).sqrt();
            let eps = len - 1.0;
            let epsd = (e1 * usd + vs * vsd) / len;
            let c = (eps + epsd * self.eta) * node.stiffness / len;
            self.scatter(out, c * e1, c * vs, &b.dphi, &b.ds, b.va[1]);
        }
        let (p, ..) = self.point(&self.tip, q, qp, qpp, 1.0, 0.0, 0.0);
        let (ai, aj) = self.accel(&p, ca, sa, w1, app);
        self.project(&self.tip, &p, ai, aj, self.mc, out);
        self.add_climbers(q, qp, qpp, out);
        out[0] += q[0] * self.kt;
        if let Some(a) = &self.aero {
            self.subtract_aero(a, q, qp, out);
        }
    }

    /// Adds the climbers' m Jᵀ A to `out`.
    fn add_climbers<D: Real>(&self, q: &[D], qp: &[D], qpp: &[f64], out: &mut [D]) {
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        for (k, &me) in self.me.iter().enumerate() {
            let [xi, xr, xa] = self.work.kin[k];
            let b = &self.work.climbers[k];
            let (p, ..) = self.point(b, q, qp, qpp, xi, xr, xa);
            let (ai, aj) = self.accel(&p, ca, sa, w1, qpp[0]);
            self.project(b, &p, ai, aj, me, out);
        }
    }

    /// The aerodynamic part of the residual alone (for its dual-number derivative).
    pub(super) fn aero_residual<D: Real>(&self, q: &[D], qp: &[D], _qpp: &[f64], out: &mut [D]) {
        for o in out.iter_mut() {
            *o = D::from(0.0);
        }
        if let Some(a) = &self.aero {
            self.subtract_aero(a, q, qp, out);
        }
    }

    /// R(q, q', 0) by the structured evaluation ([`structured`]): all of it, or the stiff
    /// elastic terms alone.
    pub(super) fn residual_structured(
        &mut self,
        q: &[f64],
        qp: &[f64],
        part: Part,
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let mut w = std::mem::take(&mut self.modal_work);
        self.add_ribbon_residual(&mut w, q, qp, part, out);
        self.modal_work = w;
        if part != Part::Stiff {
            self.add_climbers(q, qp, &self.work.zeros, out);
            if let Some(a) = &self.aero {
                self.subtract_aero(a, q, qp, out);
            }
        }
    }

    /// Subtracts the aerodynamic generalized forces (§3.4 on the deformed ribbon: local
    /// normal and tangent from ∂r/∂ξ; Table 5.1's projections) from `out`.
    fn subtract_aero<D: Real>(&self, a: &AeroParams, q: &[D], qp: &[D], out: &mut [D]) {
        let (sa, ca) = q[0].sin_cos();
        let v0 = self.l0 * self.omega;
        let wind = a.wind_at(self.work_time);
        // Force over m_tot Ω² L0 per unit of the generalized coordinates' L0-scaled motion.
        let scale = 1.0 / (self.m_tot_kg * self.omega * self.omega * self.l0);
        for node in &self.aero_nodes {
            let zeros = &self.work.zeros;
            let (p, us, vs, _, _) = self.point(&node.basis, q, qp, zeros, node.xi, 0.0, 0.0);
            // Altitude from the position in the Earth's frame.
            let rv = ca * p.x - sa * p.y + self.r_l;
            let rh = sa * p.x + ca * p.y;
            let alt = ((rv * rv + rh * rh).sqrt() - self.r_l) * self.l0;
            if alt.re() > a.top_altitude_m {
                continue;
            }
            let rho = (alt * (-1.0 / a.scale_height_m)).exp() * a.sea_level_density_kg_m3;
            // Relative air velocity in the ribbon's (i, j) basis (m/s): wind e_h minus the
            // element's velocity (ẋ − α'y) i + (ẏ + α'x) j relative to the Earth.
            let vi = sa * wind - (p.xd - qp[0] * p.y) * v0;
            let vj = ca * wind - (p.yd + qp[0] * p.x) * v0;
            let e1 = us + 1.0;
            let len = (e1 * e1 + vs * vs).sqrt();
            let (ti, tj) = (e1 / len, vs / len);
            let (ni, nj) = (-tj, ti);
            let vn = vi * ni + vj * nj;
            let vt = vi * ti + vj * tj;
            let v2 = vn * vn + vt * vt;
            if v2.re() == 0.0 {
                continue;
            }
            // Exposed area b_eff × stretched length.
            let da = len * (node.weight * self.l0 * a.effective_width_m);
            let (fnorm, ftan) = a
                .force_model
                .element_force(rho, a.drag_coefficient, da, vn, vt);
            let fi = (fnorm * ni + ftan * ti) * scale;
            let fj = (fnorm * nj + ftan * tj) * scale;
            let b = &node.basis;
            out[0] -= fj * p.x - fi * p.y;
            self.scatter(out, -fi, -fj, &b.phi, &b.s, b.va[0]);
        }
    }
}
