//! The accelerations' mass solve M(q) x = r without factorising M at every right-hand side.
//!
//! M = [[m_αα, cᵀ], [c, K]]: the α row (m_αα, c) depends on q, and K = K₀ + U Uᵀ is the
//! constant block-diagonal (A, B) part of the ribbon and counterweight, K₀ = diag(K_A, K_B),
//! plus two rank-1 terms per climber, √m_e [φ(ξ_e); 0] and √m_e [0; ψ(ξ_e)] (the climbers' A–B
//! cross terms are zero: a climber moves with the ribbon's point it is on). With K_A and K_B
//! factorised once per model, K⁻¹ v = K₀⁻¹ v − Z S⁻¹ Uᵀ K₀⁻¹ v (Woodbury; Z = K₀⁻¹ U,
//! S = I + Uᵀ Z, 2c × 2c for c climbers), and the α row is eliminated by its Schur complement
//! s = m_αα − cᵀ K⁻¹ c. Per right-hand side: 2 + 2c pairs of triangular solves, O(n²), where
//! a Cholesky factorisation of M is O(n³/3) (at N = 5, M = 100, n = 106: the largest single
//! cost of the right-hand side).

use super::structured::lateral;
use super::ElasticModel;
use crate::solver::ModelError;
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// The constant factors, and the solve's buffers (allocated once).
#[derive(Debug, Clone)]
pub(super) struct MassSolver {
    /// Cholesky factors of K_A (N × N) and K_B (lateral × lateral).
    ka: Cholesky<f64, Dyn>,
    kb: Cholesky<f64, Dyn>,
    /// U (n − 1 × 2c), Z = K₀⁻¹ U, and S's storage.
    u: DMatrix<f64>,
    z: DMatrix<f64>,
    s: Option<DMatrix<f64>>,
    /// The α column [m_αα, c], K⁻¹ y, K⁻¹ c, and a 2c-vector.
    col: Vec<f64>,
    ky: DVector<f64>,
    kc: DVector<f64>,
    g: DVector<f64>,
}

impl MassSolver {
    /// The factors of `mass_const`'s A and B blocks (None if either is not numerically
    /// positive definite: the full factorisation then serves).
    pub(super) fn new(m: &ElasticModel) -> Option<Self> {
        let (na, nl, n) = (m.modes.longitudinal, m.nl(), m.n);
        if na == 0 || nl == 0 {
            return None;
        }
        let ka = Cholesky::new(m.mass_const.view((1, 1), (na, na)).into_owned())?;
        let kb = Cholesky::new(m.mass_const.view((1 + na, 1 + na), (nl, nl)).into_owned())?;
        let c2 = 2 * m.climbers.len();
        Some(Self {
            ka,
            kb,
            u: DMatrix::zeros(n - 1, c2),
            z: DMatrix::zeros(n - 1, c2),
            s: Some(DMatrix::zeros(c2, c2)),
            col: vec![0.0; n],
            ky: DVector::zeros(n - 1),
            kc: DVector::zeros(n - 1),
            g: DVector::zeros(c2),
        })
    }
}

/// K₀⁻¹ v in place (v of length n − 1: A, then the lateral coordinates).
fn k0_solve(ka: &Cholesky<f64, Dyn>, kb: &Cholesky<f64, Dyn>, v: &mut [f64]) {
    let na = ka.l_dirty().nrows();
    let (a, b) = v.split_at_mut(na);
    let mut a = nalgebra::DVectorViewMut::from_slice(a, na);
    ka.solve_mut(&mut a);
    let nb = b.len();
    let mut b = nalgebra::DVectorViewMut::from_slice(b, nb);
    kb.solve_mut(&mut b);
}

impl ElasticModel {
    /// Solves M(q) x = r in place (time last set) by the constant factors where the model has
    /// them, else by a Cholesky factorisation of the assembled M.
    pub(super) fn solve_mass(&mut self, q: &[f64], r: &mut [f64]) -> Result<(), ModelError> {
        let Some(mut ms) = self.mass_solver.take() else {
            let chol = self.factor_mass(q)?;
            let mut v = nalgebra::DVectorViewMut::from_slice(r, r.len());
            chol.solve_mut(&mut v);
            self.work.mass = Some(chol.unpack());
            return Ok(());
        };
        let out = self.solve_with(&mut ms, q, r);
        self.mass_solver = Some(ms);
        out
    }

    fn solve_with(
        &mut self,
        ms: &mut MassSolver,
        q: &[f64],
        r: &mut [f64],
    ) -> Result<(), ModelError> {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let mut w = std::mem::take(&mut self.modal_work);
        self.alpha_column(&mut w, q, &mut ms.col);
        self.modal_work = w;
        // U and Z = K₀⁻¹ U, S = I + Uᵀ Z.
        let c2 = ms.u.ncols();
        ms.u.fill(0.0);
        for (k, &me) in self.me.iter().enumerate() {
            let b = &self.work.climbers[k];
            let sq = me.sqrt();
            for i in 0..na {
                ms.u[(i, 2 * k)] = sq * b.phi[i];
            }
            for j in 0..nl {
                ms.u[(na + j, 2 * k + 1)] = sq * lateral(b, j).0;
            }
        }
        // Z = K₀⁻¹ U: each climber's φ column lives in the A block, its ψ column in the B
        // block, so each is one block's solve.
        ms.z.copy_from(&ms.u);
        for j in 0..c2 {
            let col = &mut ms.z.as_mut_slice()[j * (na + nl)..(j + 1) * (na + nl)];
            let (a, b) = col.split_at_mut(na);
            if j % 2 == 0 {
                ms.ka
                    .solve_mut(&mut nalgebra::DVectorViewMut::from_slice(a, na));
            } else {
                ms.kb
                    .solve_mut(&mut nalgebra::DVectorViewMut::from_slice(b, nl));
            }
        }
        let mut s = ms.s.take().unwrap_or_else(|| DMatrix::zeros(c2, c2));
        s.gemm_tr(1.0, &ms.u, &ms.z, 0.0);
        for i in 0..c2 {
            s[(i, i)] += 1.0;
        }
        let Some(sc) = Cholesky::new(s) else {
            return Err(ModelError::recoverable(
                "the mass matrix is not positive definite at this state",
            ));
        };
        // K⁻¹ v for v = the lateral rows of r, and for c.
        ms.ky.copy_from_slice(&r[1..]);
        ms.kc.copy_from_slice(&ms.col[1..]);
        let MassSolver {
            ka,
            kb,
            u,
            z,
            ky,
            kc,
            g,
            ..
        } = ms;
        for v in [ky, kc] {
            k0_solve(ka, kb, v.as_mut_slice());
            if c2 > 0 {
                g.gemv_tr(1.0, u, v, 0.0);
                sc.solve_mut(g);
                v.gemv(-1.0, z, g, 1.0);
            }
        }
        ms.s = Some(sc.unpack());
        let c = &ms.col[1..];
        let dot = |x: &DVector<f64>| c.iter().zip(x.iter()).map(|(a, b)| a * b).sum::<f64>();
        let schur = ms.col[0] - dot(&ms.kc);
        if !(schur.is_finite() && schur > 0.0) {
            return Err(ModelError::recoverable(
                "the mass matrix is not positive definite at this state",
            ));
        }
        let x0 = (r[0] - dot(&ms.ky)) / schur;
        r[0] = x0;
        for i in 0..na + nl {
            r[1 + i] = ms.ky[i] - ms.kc[i] * x0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn structured_mass_solve_matches_the_factorised_mass_matrix() {
        // Two climbers on the ribbon, the aerodynamic mode, a state off equilibrium: the
        // Woodbury and Schur-complement solve against a Cholesky factorisation of M(q).
        let mut m = super::super::windy_test_model(5, 12, true);
        assert!(m.mass_solver.is_some());
        let n = m.n;
        for (tau, scale) in [(0.0, 0.0), (4.0, 3e-4), (17.0, 2e-3)] {
            m.set_time(tau);
            let mut q = m.equilibrium();
            for (k, v) in q.iter_mut().enumerate() {
                *v += scale * ((k as f64) * 1.3 + 0.2).sin();
            }
            let r: Vec<f64> = (0..n).map(|k| ((k as f64) * 0.7).cos()).collect();
            let mut x = r.clone();
            m.solve_mass(&q, &mut x).unwrap();
            let mass = m.mass_matrix(tau, &q);
            let want = mass
                .clone()
                .cholesky()
                .unwrap()
                .solve(&nalgebra::DVector::from_vec(r));
            let err = (nalgebra::DVector::from_vec(x) - &want).amax() / want.amax();
            assert!(err < 1e-11, "τ = {tau}: {err:e}");
        }
    }
}
