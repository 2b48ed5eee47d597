//! Modal analysis of the elastic ribbon (thesis §5.5.2–5.5.3).
//!
//! Two independent routes that must agree:
//! * the generalized eigenproblems (5.41)–(5.44), written here for any longitudinal basis φ_k
//!   (the thesis's monomials give its Eq. 5.42 exactly), K x = ω² M x;
//! * the eigenvalues of the time-domain model's Jacobian at the equilibrium (5.36), with or
//!   without its gyroscopic (Coriolis, ∂R/∂q') coupling.
//!
//! The lateral tension factor is ε0/(1 + ε0) for the model's exact strain energy and ε0 − ε0²
//! for the thesis's (5.14); [`TensionFactor`] picks one.

use super::ElasticModel;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

/// Largest N accepted with the thesis's monomial basis ξ^k: its mass matrix is a Hilbert-like
/// matrix, converged to N = 10, with wrong modes at N = 12 and not numerically positive
/// definite beyond (README, "monomials for N > 5"). The Legendre basis has no such limit.
pub const MAX_MONOMIAL_MODES: usize = 10;

/// Tension of the lateral stiffness about equilibrium, k_{k,i} of Eq. (5.44).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TensionFactor {
    /// ε0/(1 + ε0), the model's exact strain.
    Exact,
    /// ε0 − ε0², Eq. (5.44) as printed.
    Thesis,
}

/// Frequencies (non-dimensional, per τ) and mode shapes (columns, normalised).
#[derive(Debug, Clone, Serialize)]
pub struct Modes {
    pub frequencies: Vec<f64>,
    /// Eigenvalues ω² (negative ones reported, not hidden).
    pub eigenvalues: Vec<f64>,
    #[serde(skip)]
    pub shapes: DMatrix<f64>,
}

/// K x = ω² M x for symmetric K and SPD M, by Cholesky M = L Lᵀ and the symmetric
/// L⁻¹ K L⁻ᵀ; None if M is not numerically positive definite.
pub fn generalized_eigen(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Option<Modes> {
    let chol = m.clone().cholesky()?;
    let l = chol.l();
    let linv = l.clone().try_inverse()?;
    let mut c = &linv * k * linv.transpose();
    c = (&c + c.transpose()) * 0.5;
    let eig = SymmetricEigen::new(c);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let n = order.len();
    let mut shapes = DMatrix::zeros(n, n);
    let mut eigenvalues = Vec::with_capacity(n);
    for (j, &i) in order.iter().enumerate() {
        let x = linv.transpose() * eig.eigenvectors.column(i);
        let norm = x.norm();
        let sign = if x[x.iamax()] < 0.0 { -1.0 } else { 1.0 };
        shapes.set_column(j, &(x * (sign / norm)));
        eigenvalues.push(eig.eigenvalues[i]);
    }
    Some(Modes {
        frequencies: eigenvalues
            .iter()
            .map(|&l| l.signum() * l.abs().sqrt())
            .collect(),
        eigenvalues,
        shapes,
    })
}

impl ElasticModel {
    /// M^A and K^A of Eqs. (5.41)–(5.42) for the model's longitudinal basis.
    pub fn longitudinal_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let na = self.modes.longitudinal;
        let (rl, e0) = (self.r_l, self.eps0);
        let lr3 = self.lambda * rl.powi(3);
        let (mut m, mut k) = (DMatrix::zeros(na, na), DMatrix::zeros(na, na));
        let mut phi = vec![0.0; na];
        let mut dphi = vec![0.0; na];
        let mut dd = vec![0.0; na];
        let mut tip = vec![0.0; na];
        self.modes.basis.eval(na, 1.0, &mut tip, &mut dphi, &mut dd);
        for (xi, w) in self.quadrature() {
            self.modes.basis.eval(na, xi, &mut phi, &mut dphi, &mut dd);
            let r = rl + xi * (1.0 + e0);
            for i in 0..na {
                for j in 0..na {
                    let pp = w * phi[i] * phi[j];
                    m[(i, j)] += self.mp * pp;
                    k[(i, j)] += self.omega_a2 * w * dphi[i] * dphi[j]
                        - self.mp * pp
                        - 2.0 * lr3 * self.mp * pp / r.powi(3);
                }
            }
        }
        let rc = rl + 1.0 + e0;
        for i in 0..na {
            for j in 0..na {
                let tt = tip[i] * tip[j];
                m[(i, j)] += self.mc * tt;
                k[(i, j)] += -self.mc * tt - 2.0 * lr3 * self.mc * tt / rc.powi(3);
            }
        }
        (m, k)
    }

    /// M^B and K^B of Eqs. (5.43)–(5.44): coordinates (α, B_1 … B_M). The B–B blocks come
    /// from the 2M + 1 weighted sums C(m) = Σ d cos mπξ over the quadrature nodes by the
    /// product-to-sum identities (sin iπξ sin jπξ = ½[cos (i−j)πξ − cos (i+j)πξ], exact at
    /// every node): O(nodes × M), not O(nodes × M²).
    pub fn lateral_matrices(&self, tension: TensionFactor) -> (DMatrix<f64>, DMatrix<f64>) {
        let nb = self.modes.lateral;
        let (rl, e0) = (self.r_l, self.eps0);
        let lam = self.lambda;
        let t = match tension {
            TensionFactor::Exact => e0 / (1.0 + e0),
            TensionFactor::Thesis => e0 - e0 * e0,
        };
        let nn = nb + 1;
        let (mut m, mut k) = (DMatrix::zeros(nn, nn), DMatrix::zeros(nn, nn));
        // The ribbon's nodes: the modal tables' rows but the last (the counterweight).
        let tables = self.modal_tables();
        let np = self.ribbon_nodes_len();
        // Weights per node: mass (for M), mass (G − 1) and stiffness × tension (for K), and
        // the α row's mass x0 and mass (R_L − λR_L⁴/r³).
        let mut w = DMatrix::zeros(np, 3);
        let mut d_x = DVector::zeros(np);
        let mut d_g = DVector::zeros(np);
        for p in 0..np {
            let mass = tables.mass[p];
            let x0 = tables.xi[p] * (1.0 + e0);
            let r = rl + x0;
            let g = lam * rl.powi(3) / r.powi(3);
            w[(p, 0)] = mass;
            w[(p, 1)] = mass * (g - 1.0);
            w[(p, 2)] = tables.stiffness[p] * t;
            d_x[p] = mass * x0;
            d_g[p] = mass * (rl - lam * rl.powi(4) / r.powi(3));
            m[(0, 0)] += mass * x0 * x0;
            k[(0, 0)] += d_g[p] * x0;
        }
        let c = tables.cos.rows(0, np).transpose() * &w;
        let pi = std::f64::consts::PI;
        for i in 0..nb {
            for j in 0..nb {
                let (lo, hi) = (i.abs_diff(j), i + j + 2);
                let ss = |col: usize| 0.5 * (c[(lo, col)] - c[(hi, col)]);
                let cc = 0.5 * (c[(lo, 2)] + c[(hi, 2)]);
                let (wi, wj) = ((i + 1) as f64 * pi, (j + 1) as f64 * pi);
                m[(1 + i, 1 + j)] = ss(0);
                k[(1 + i, 1 + j)] = wi * wj * cc + ss(1);
            }
        }
        let s = tables.psi.view((0, 0), (np, nb));
        let (mx, kg) = (s.transpose() * &d_x, s.transpose() * &d_g);
        for i in 0..nb {
            m[(0, 1 + i)] = mx[i];
            k[(0, 1 + i)] = kg[i];
        }
        let rc = rl + 1.0 + e0;
        m[(0, 0)] += self.mc * (1.0 + e0).powi(2);
        k[(0, 0)] += self.mc * (1.0 + e0) * (rl - lam * rl.powi(4) / rc.powi(3)) + self.kt;
        for i in 0..nb {
            m[(1 + i, 0)] = m[(0, 1 + i)];
            k[(1 + i, 0)] = k[(0, 1 + i)];
        }
        (m, k)
    }

    /// Eigenvalues of the time-domain Jacobian at the equilibrium (5.36): frequencies |Im λ|
    /// (per τ), sorted. Without gyroscopic coupling the ∂R/∂q' block is dropped.
    ///
    /// # Panics
    /// If the mass matrix is not numerically positive definite (see
    /// [`ElasticModel::try_linearised_frequencies`], which returns None instead).
    pub fn linearised_frequencies(&mut self, gyroscopic: bool) -> Vec<f64> {
        self.try_linearised_frequencies(gyroscopic)
            .expect("the time-domain mass matrix is not numerically positive definite")
    }

    /// [`ElasticModel::linearised_frequencies`], or None when the time-domain mass matrix at
    /// the equilibrium is not numerically positive definite (monomial bases beyond N ≈ 10).
    pub fn try_linearised_frequencies(&mut self, gyroscopic: bool) -> Option<Vec<f64>> {
        self.linearised_frequencies_at(0.0, gyroscopic)
    }

    /// As [`ElasticModel::try_linearised_frequencies`], with the climbers where they are at τ
    /// (parked after their last arrival: the linearisation a run's residual libration needs).
    pub fn linearised_frequencies_at(&mut self, tau: f64, gyroscopic: bool) -> Option<Vec<f64>> {
        let n = self.n;
        let q = self.equilibrium();
        let (k, g) = self.stiffness_and_gyroscopic(tau, &q);
        let m = self.mass_matrix(tau, &q);
        let minv = m.clone().cholesky()?.inverse();
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        let mk = -&minv * k;
        a.view_mut((n, 0), (n, n)).copy_from(&mk);
        if gyroscopic {
            let mg = -&minv * g;
            a.view_mut((n, n), (n, n)).copy_from(&mg);
        }
        let mut f: Vec<f64> = a
            .complex_eigenvalues()
            .iter()
            .filter(|z| z.im > 0.0 || (z.im == 0.0 && z.re <= 0.0))
            .map(|z| z.im)
            .collect();
        f.sort_by(|a, b| a.total_cmp(b));
        Some(f)
    }

    /// The model's quadrature as (ξ, w e^F) pairs.
    fn quadrature(&self) -> Vec<(f64, f64)> {
        self.ribbon_nodes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::basis::LongitudinalBasis;
    use crate::scenario::Scenario;

    /// M^B and K^B summed node by node, as Eqs. (5.43)–(5.44) read: the reference of the
    /// product-to-sum assembly.
    fn lateral_by_nodes(m: &ElasticModel, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let nb = m.modes.lateral;
        let (rl, e0, lam) = (m.r_l, m.eps0, m.lambda);
        let (mut mm, mut kk) = (
            DMatrix::zeros(nb + 1, nb + 1),
            DMatrix::zeros(nb + 1, nb + 1),
        );
        let pi = std::f64::consts::PI;
        for (xi, w) in m.quadrature() {
            let x0 = xi * (1.0 + e0);
            let r = rl + x0;
            let g = lam * rl.powi(3) / r.powi(3);
            let s = |i: usize| ((i + 1) as f64 * pi * xi).sin();
            let ds = |i: usize| (i + 1) as f64 * pi * ((i + 1) as f64 * pi * xi).cos();
            let mpw = m.mp * w;
            mm[(0, 0)] += mpw * x0 * x0;
            kk[(0, 0)] += mpw * (rl * x0 - lam * rl.powi(4) * x0 / r.powi(3));
            for i in 0..nb {
                mm[(0, 1 + i)] += mpw * x0 * s(i);
                kk[(0, 1 + i)] += mpw * (rl * s(i) - lam * rl.powi(4) * s(i) / r.powi(3));
                for j in 0..nb {
                    mm[(1 + i, 1 + j)] += mpw * s(i) * s(j);
                    kk[(1 + i, 1 + j)] +=
                        m.omega_a2 * w * t * ds(i) * ds(j) + mpw * (g - 1.0) * s(i) * s(j);
                }
            }
        }
        let rc = rl + 1.0 + e0;
        mm[(0, 0)] += m.mc * (1.0 + e0).powi(2);
        kk[(0, 0)] += m.mc * (1.0 + e0) * (rl - lam * rl.powi(4) / rc.powi(3)) + m.kt;
        for i in 0..nb {
            mm[(1 + i, 0)] = mm[(0, 1 + i)];
            kk[(1 + i, 0)] = kk[(0, 1 + i)];
        }
        (mm, kk)
    }

    #[test]
    fn lateral_matrices_by_trigonometric_sums_match_the_node_sums() {
        let s = Scenario::from_toml("model = \"elastic\"\n", "bare", &[]).unwrap();
        for (na, nb) in [(3, 1), (5, 20), (5, 50)] {
            let m = ElasticModel::for_modes(&s, na, nb, LongitudinalBasis::Legendre).unwrap();
            for (tension, t) in [
                (TensionFactor::Exact, m.eps0 / (1.0 + m.eps0)),
                (TensionFactor::Thesis, m.eps0 - m.eps0 * m.eps0),
            ] {
                let (mm, kk) = m.lateral_matrices(tension);
                let (rm, rk) = lateral_by_nodes(&m, t);
                let em = (&mm - &rm).amax() / rm.amax();
                let ek = (&kk - &rk).amax() / rk.amax();
                assert!(
                    em < 1e-12 && ek < 1e-12,
                    "M = {nb}: mass {em:e}, stiffness {ek:e}"
                );
            }
        }
    }
}
