//! Gauss–Legendre quadrature, composite over panels: the one quadrature of the crate.
//! Nodes and weights are computed once (Newton on the Legendre recurrence, accurate to
//! round-off) and reused; integrating allocates nothing.

/// An `n`-point Gauss–Legendre rule on [−1, 1].
#[derive(Debug, Clone)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The `n`-point rule (exact for polynomials of degree 2n − 1).
    pub fn new(n: usize) -> Self {
        assert!(n >= 1, "a Gauss rule needs at least one node");
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let m = n.div_ceil(2);
        for i in 0..m {
            // Tricomi's initial guess, then Newton on P_n.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            if d != 0.0 {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        Self { nodes, weights }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Nodes on [−1, 1].
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The composite rule on the panels between consecutive `edges`, each split into `refine`
    /// equal sub-panels: (node, weight) pairs on the real line, in order. The one builder of
    /// the crate's ribbon and aerodynamic quadratures.
    pub fn composite(&self, edges: &[f64], refine: usize) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(edges.len().saturating_sub(1) * refine * self.len());
        for pair in edges.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            for k in 0..refine {
                let lo = a + (b - a) * k as f64 / refine as f64;
                let hi = a + (b - a) * (k + 1) as f64 / refine as f64;
                for (x, w) in self.nodes.iter().zip(&self.weights) {
                    out.push((0.5 * (lo + hi) + 0.5 * (hi - lo) * x, 0.5 * (hi - lo) * w));
                }
            }
        }
        out
    }

    /// The composite rule on `panels` equal panels of [a, b].
    pub fn uniform(&self, a: f64, b: f64, panels: usize) -> Vec<(f64, f64)> {
        let edges: Vec<f64> = (0..=panels)
            .map(|p| a + (b - a) * p as f64 / panels as f64)
            .collect();
        self.composite(&edges, 1)
    }

    /// ∫ₐᵇ f by this rule on each of `panels` equal panels.
    pub fn integrate(&self, a: f64, b: f64, panels: usize, mut f: impl FnMut(f64) -> f64) -> f64 {
        let h = (b - a) / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            let mid = a + (p as f64 + 0.5) * h;
            let half = 0.5 * h;
            let mut panel = 0.0;
            for (x, w) in self.nodes.iter().zip(&self.weights) {
                panel += w * f(mid + half * x);
            }
            sum += panel * half;
        }
        sum
    }
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in [1, 2, 5, 16, 40] {
            let g = GaussLegendre::new(n);
            let sum_w: f64 = g.weights().iter().sum();
            assert!((sum_w - 2.0).abs() < 1e-14, "n = {n}: Σw = {sum_w}");
            let deg = 2 * n - 1;
            let value = g.integrate(0.0, 1.0, 1, |x| x.powi(deg as i32));
            assert!((value - 1.0 / (deg as f64 + 1.0)).abs() < 1e-14, "n = {n}");
        }
    }

    #[test]
    fn composite_rules_integrate_over_their_panels() {
        let g = GaussLegendre::new(8);
        let rule = g.composite(&[0.0, 0.1, 0.5, 2.0], 3);
        assert_eq!(rule.len(), 3 * 3 * 8);
        let v: f64 = rule.iter().map(|(x, w)| w * x.exp()).sum();
        assert!((v - (2f64.exp() - 1.0)).abs() < 1e-13, "{v}");
        assert!(rule.windows(2).all(|p| p[0].0 < p[1].0));
        let u: f64 = g.uniform(-1.0, 3.0, 5).iter().map(|(x, w)| w * x * x).sum();
        assert!((u - 28.0 / 3.0).abs() < 1e-13);
    }

    #[test]
    fn smooth_integrands_to_round_off() {
        let g = GaussLegendre::new(20);
        let v = g.integrate(0.0, std::f64::consts::PI, 4, f64::sin);
        assert!((v - 2.0).abs() < 1e-14);
        let v = g.integrate(-3.0, 2.0, 8, f64::exp);
        assert!((v - (2f64.exp() - (-3f64).exp())).abs() < 1e-13);
    }
}
