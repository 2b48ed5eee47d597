//! Assumed modes of the elastic ribbon (thesis §5.1–5.2): longitudinal U(ξ) = Σ A_k φ_k(ξ),
//! lateral V(ξ) = Σ B_k sin(kπξ) + C V_a(ξ).

use serde::{Deserialize, Serialize};

/// Longitudinal basis; both span the polynomials of degree ≤ N vanishing at ξ = 0, so they
/// represent the same motions (and the equilibrium U = ε0 ξ with A = (ε0, 0, …)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LongitudinalBasis {
    /// φ_k = ξ^k, Eq. (5.1)/(5.22): the thesis's (ill-conditioned for large N).
    Monomial,
    /// φ_k = ∫₀^ξ P_{k−1}(2t − 1) dt (integrated Legendre polynomials): φ_1 = ξ, and the
    /// derivatives φ_k' = P_{k−1}(2ξ − 1) are orthogonal, so the stiffness matrix stays well
    /// conditioned as N grows.
    #[default]
    Legendre,
}

/// Values of P_0..P_{n} at x (n + 1 entries written).
fn legendre_all(x: f64, out: &mut [f64]) {
    if out.is_empty() {
        return;
    }
    out[0] = 1.0;
    if out.len() > 1 {
        out[1] = x;
    }
    for k in 2..out.len() {
        let kf = k as f64;
        out[k] = ((2.0 * kf - 1.0) * x * out[k - 1] - (kf - 1.0) * out[k - 2]) / kf;
    }
}

impl LongitudinalBasis {
    /// φ_k(ξ), φ_k'(ξ), φ_k''(ξ) for k = 1..=n, written into the three slices.
    pub fn eval(self, n: usize, xi: f64, phi: &mut [f64], dphi: &mut [f64], ddphi: &mut [f64]) {
        match self {
            LongitudinalBasis::Monomial => {
                for k in 1..=n {
                    let kf = k as f64;
                    phi[k - 1] = xi.powi(k as i32);
                    dphi[k - 1] = kf * xi.powi(k as i32 - 1);
                    ddphi[k - 1] = if k >= 2 {
                        kf * (kf - 1.0) * xi.powi(k as i32 - 2)
                    } else {
                        0.0
                    };
                }
            }
            LongitudinalBasis::Legendre => {
                // P_0..P_n at x = 2ξ − 1 and their x-derivatives.
                let x = 2.0 * xi - 1.0;
                let mut p = [0.0; 64];
                let mut dp = [0.0; 64];
                legendre_all(x, &mut p[..=n]);
                // P_m'(x) by the recurrence (2m+1) P_m = P_{m+1}' − P_{m−1}'.
                dp[0] = 0.0;
                if n >= 1 {
                    dp[1] = 1.0;
                }
                for m in 1..n {
                    dp[m + 1] = dp[m - 1] + (2.0 * m as f64 + 1.0) * p[m];
                }
                for k in 1..=n {
                    // φ_k = ∫₀^ξ P_{k−1}(2t−1) dt = (P_k(x) − P_{k−2}(x))/(2(2k−1)), φ_1 = ξ.
                    phi[k - 1] = if k == 1 {
                        xi
                    } else {
                        (p[k] - p[k - 2]) / (2.0 * (2.0 * k as f64 - 1.0))
                    };
                    dphi[k - 1] = p[k - 1];
                    ddphi[k - 1] = 2.0 * dp[k - 1];
                }
            }
        }
    }
}

/// Largest N the Legendre evaluation supports.
pub const MAX_LONGITUDINAL_MODES: usize = 60;

/// V_a = exp(−ξ L0/H) − 1 + ξ, Eq. (5.26), and its first two derivatives in ξ.
pub fn aero_basis(xi: f64, l0_over_h: f64) -> [f64; 3] {
    let e = (-xi * l0_over_h).exp();
    [e - 1.0 + xi, 1.0 - l0_over_h * e, l0_over_h * l0_over_h * e]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bases_vanish_at_the_base_and_derivatives_match() {
        for basis in [LongitudinalBasis::Monomial, LongitudinalBasis::Legendre] {
            let n = 8;
            let (mut a, mut b, mut c) = ([0.0; 8], [0.0; 8], [0.0; 8]);
            basis.eval(n, 0.0, &mut a, &mut b, &mut c);
            assert!(a.iter().all(|v| v.abs() < 1e-15), "{basis:?}");
            let h = 1e-6;
            for xi in [0.1, 0.37, 0.9] {
                let (mut p0, mut d0, mut e0) = ([0.0; 8], [0.0; 8], [0.0; 8]);
                let (mut p1, mut d1, mut e1) = ([0.0; 8], [0.0; 8], [0.0; 8]);
                basis.eval(n, xi - h, &mut p0, &mut d0, &mut e0);
                basis.eval(n, xi + h, &mut p1, &mut d1, &mut e1);
                basis.eval(n, xi, &mut a, &mut b, &mut c);
                for k in 0..n {
                    assert!(((p1[k] - p0[k]) / (2.0 * h) - b[k]).abs() < 1e-8);
                    assert!(((d1[k] - d0[k]) / (2.0 * h) - c[k]).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn legendre_derivatives_are_orthogonal() {
        let g = crate::quadrature::GaussLegendre::new(30);
        let n = 10;
        for i in 0..n {
            for j in 0..n {
                let v = g.integrate(0.0, 1.0, 1, |x| {
                    let (mut a, mut b, mut c) = ([0.0; 10], [0.0; 10], [0.0; 10]);
                    LongitudinalBasis::Legendre.eval(n, x, &mut a, &mut b, &mut c);
                    b[i] * b[j]
                });
                let expected = if i == j {
                    1.0 / (2.0 * i as f64 + 1.0)
                } else {
                    0.0
                };
                assert!((v - expected).abs() < 1e-14, "({i}, {j}): {v}");
            }
        }
    }

    #[test]
    fn aero_basis_bubble_position_is_eq_5_7() {
        let l0_over_h: f64 = 1.0e8 / 7074.0;
        let s_star = (1.0 / l0_over_h) * (l0_over_h).ln(); // −(H/L0) ln(H/L0)
        let [_, d, _] = aero_basis(s_star, l0_over_h);
        assert!(d.abs() < 1e-12);
        let [v, _, _] = aero_basis(s_star, l0_over_h);
        let expected = (1.0 / l0_over_h) * (1.0 + l0_over_h.ln()) - 1.0;
        assert!(
            (v - expected).abs() < 1e-12,
            "Eq. (5.8) with its sign: {v} vs {expected}"
        );
    }
}
