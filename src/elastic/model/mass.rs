//! The mass matrix Σ m Jᵀ J (assembly and factorisation) and the Jacobi integral.

use super::{ElasticModel, ModalWork, Point, PointBasis};
use crate::solver::ModelError;
use nalgebra::{Cholesky, DMatrix};

impl ElasticModel {
    /// The mass matrix Σ m Jᵀ J at q (time last set) into `m`.
    /// The ribbon's and counterweight's α row comes from the constant modal integrals.
    fn mass_into(&self, w: &mut ModalWork, q: &[f64], m: &mut DMatrix<f64>) {
        let (na, nb) = (self.modes.longitudinal, self.modes.lateral);
        m.copy_from(&self.mass_const);
        self.mass_alpha_row(w, q, m);
        let row = |b: &PointBasis, x: f64, y: f64, mass: f64, m: &mut DMatrix<f64>| {
            m[(0, 0)] += mass * (x * x + y * y);
            for k in 0..na {
                let v = -mass * y * b.phi[k];
                m[(0, 1 + k)] += v;
                m[(1 + k, 0)] += v;
            }
            for k in 0..nb {
                let v = mass * x * b.s[k];
                m[(0, 1 + na + k)] += v;
                m[(1 + na + k, 0)] += v;
            }
            if self.modes.aerodynamic {
                let v = mass * x * b.va[0];
                m[(0, 1 + na + nb)] += v;
                m[(1 + na + nb, 0)] += v;
            }
        };
        let disp = |b: &PointBasis| {
            let mut u = 0.0;
            for k in 0..na {
                u += q[1 + k] * b.phi[k];
            }
            let mut v = 0.0;
            for k in 0..nb {
                v += q[1 + na + k] * b.s[k];
            }
            if self.modes.aerodynamic {
                v += q[1 + na + nb] * b.va[0];
            }
            (u, v)
        };
        for (k, &me) in self.me.iter().enumerate() {
            let xi = self.work.kin[k][0];
            let b = &self.work.climbers[k];
            let (u, v) = disp(b);
            row(b, xi + u, v, me, m);
            for i in 0..na {
                for j in 0..na {
                    m[(1 + i, 1 + j)] += me * b.phi[i] * b.phi[j];
                }
            }
            let nl = nb + usize::from(self.modes.aerodynamic);
            let lat = |i: usize| if i < nb { b.s[i] } else { b.va[0] };
            for i in 0..nl {
                for j in 0..nl {
                    m[(1 + na + i, 1 + na + j)] += me * lat(i) * lat(j);
                }
            }
        }
    }

    /// The mass matrix at q and time τ (for tests and modal analysis).
    pub fn mass_matrix(&mut self, tau: f64, q: &[f64]) -> DMatrix<f64> {
        self.set_time(tau);
        let mut m = DMatrix::zeros(self.n, self.n);
        let mut w = std::mem::take(&mut self.modal_work);
        self.mass_into(&mut w, q, &mut m);
        self.modal_work = w;
        m
    }

    /// The mass matrix M(q) at the time last set, in the reusable buffer (hand it back with
    /// `self.work.mass = Some(m)`).
    pub(super) fn assembled_mass(&mut self, q: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        let mut m = self
            .work
            .mass
            .take()
            .unwrap_or_else(|| DMatrix::zeros(n, n));
        let mut w = std::mem::take(&mut self.modal_work);
        self.mass_into(&mut w, q, &mut m);
        self.modal_work = w;
        m
    }

    /// Assembles the mass matrix at q into the reusable buffer and factorises it (Cholesky).
    /// Give the buffer back with `self.work.mass = Some(chol.unpack())`; if the matrix is not
    /// positive definite the buffer is lost and the next call allocates a new one.
    pub(super) fn factor_mass(
        &mut self,
        q: &[f64],
    ) -> Result<Cholesky<f64, nalgebra::Dyn>, ModelError> {
        let m = self.assembled_mass(q);
        Cholesky::new(m).ok_or_else(|| {
            ModelError::recoverable("the mass matrix is not positive definite at this state")
        })
    }

    /// The Jacobi integral over m_tot Ω² L0² (conserved with parked climbers, no damping,
    /// no wind): ½ Σ m |ṙ|² − Σ m (λR_L³/|r| + ½|r|²) + ½ Ω̄a² ∫ e^F ε² + ½ K_t α².
    pub fn jacobi_integral(&mut self, tau: f64, y: &[f64]) -> f64 {
        self.set_time(tau);
        let n = self.n;
        let (q, qp) = (&y[..n], &y[n..]);
        let zeros = vec![0.0; n];
        let (sa, ca) = q[0].sin_cos();
        let lr3 = self.lambda * self.r_l.powi(3);
        let energy = |p: &Point<f64>, m: f64| {
            // ṙ = (ẋ − α'y) i + (ẏ + α'x) j.
            let vi = p.xd - qp[0] * p.y;
            let vj = p.yd + qp[0] * p.x;
            let rx = self.r_l * ca + p.x;
            let ry = p.y - self.r_l * sa;
            let r2 = rx * rx + ry * ry;
            m * (0.5 * (vi * vi + vj * vj) - lr3 / r2.sqrt() - 0.5 * r2)
        };
        let mut e = 0.5 * self.kt * q[0] * q[0];
        let mut b = PointBasis::new(&self.modes);
        for node in &self.nodes {
            b.fill(&self.modes, node.xi, self.l0_over_h);
            let (p, us, vs, _, _) = self.point(&b, q, qp, &zeros, node.xi, 0.0, 0.0);
            e += energy(&p, node.mass);
            let eps = ((1.0 + us).powi(2) + vs * vs).sqrt() - 1.0;
            e += 0.5 * node.stiffness * eps * eps;
        }
        let (p, ..) = self.point(&self.tip, q, qp, &zeros, 1.0, 0.0, 0.0);
        e += energy(&p, self.mc);
        for (k, &me) in self.me.iter().enumerate() {
            let [xi, xr, xa] = self.work.kin[k];
            let (p, ..) = self.point(&self.work.climbers[k], q, qp, &zeros, xi, xr, xa);
            e += energy(&p, me);
        }
        e
    }
}
