//! The mass matrix Σ m Jᵀ J (assembly and factorisation) and the Jacobi integral.

use super::structured::lateral;
use super::{ElasticModel, ModalWork, Point, PointBasis};
use crate::solver::ModelError;
use nalgebra::{Cholesky, DMatrix};

impl ElasticModel {
    /// The mass matrix Σ m Jᵀ J at q (time last set) into `m`: the constant A and B blocks,
    /// the climbers' terms in them, and the α row and column ([`Self::alpha_column`]).
    fn mass_into(&self, w: &mut ModalWork, q: &[f64], col: &mut [f64], m: &mut DMatrix<f64>) {
        let na = self.modes.longitudinal;
        let nl = self.nl();
        m.copy_from(&self.mass_const);
        for (k, &me) in self.me.iter().enumerate() {
            let b = &self.work.climbers[k];
            for i in 0..na {
                for j in 0..na {
                    m[(1 + i, 1 + j)] += me * b.phi[i] * b.phi[j];
                }
            }
            let lat = |i: usize| lateral(b, i).0;
            for i in 0..nl {
                for j in 0..nl {
                    m[(1 + na + i, 1 + na + j)] += me * lat(i) * lat(j);
                }
            }
        }
        self.alpha_column(w, q, col);
        for (i, &v) in col.iter().enumerate() {
            m[(0, i)] = v;
            m[(i, 0)] = v;
        }
    }

    /// The mass matrix's α column [m_αα, c] at q (time last set) into `col` (length n): the
    /// ribbon's and counterweight's from the constant modal integrals, then each climber's
    /// m_e Jᵀ J terms with its α column (−y, x).
    pub(super) fn alpha_column(&self, w: &mut ModalWork, q: &[f64], col: &mut [f64]) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        self.ribbon_alpha_column(w, q, col);
        for (k, &me) in self.me.iter().enumerate() {
            let xi = self.work.kin[k][0];
            let b = &self.work.climbers[k];
            let u: f64 = (0..na).map(|i| q[1 + i] * b.phi[i]).sum();
            let v: f64 = (0..nl).map(|j| q[1 + na + j] * lateral(b, j).0).sum();
            let (x, y) = (xi + u, v);
            col[0] += me * (x * x + y * y);
            for i in 0..na {
                col[1 + i] += -me * y * b.phi[i];
            }
            for j in 0..nl {
                col[1 + na + j] += me * x * lateral(b, j).0;
            }
        }
    }

    /// The mass matrix at q and time τ (for tests and modal analysis).
    pub fn mass_matrix(&mut self, tau: f64, q: &[f64]) -> DMatrix<f64> {
        self.set_time(tau);
        let mut m = DMatrix::zeros(self.n, self.n);
        let mut w = std::mem::take(&mut self.modal_work);
        let mut col = std::mem::take(&mut self.work.alpha_col);
        self.mass_into(&mut w, q, &mut col, &mut m);
        self.work.alpha_col = col;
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
        let mut col = std::mem::take(&mut self.work.alpha_col);
        self.mass_into(&mut w, q, &mut col, &mut m);
        self.work.alpha_col = col;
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
