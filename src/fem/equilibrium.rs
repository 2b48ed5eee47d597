//! Static equilibrium of the discretised ribbon in the rotating frame (Newton on the exact
//! banded stiffness), the stiffness and mass matrices of the linearisation about it, and the
//! first longitudinal frequency (inverse iteration on the radial chain).

use super::{potential_gradient, FemModel, GAUSS_POINTS};
use crate::linear_modes::BandMatrix;
use serde::Serialize;

/// What the equilibrium solve found.
#[derive(Debug, Clone, Default, Serialize)]
pub struct EquilibriumReport {
    pub newton_iterations: usize,
    /// max |F| over the free components at the solution (model units).
    pub final_residual: f64,
    /// max over elements of |T_e − σ0 Ā_e| / (σ0 Ā_e): Ā_e the element mean of the design A(s).
    pub max_rel_error_vs_element_mean: f64,
    /// max over elements of |T_e − σ0 A(s_mid)| / (σ0 A(s_mid)): the O(h²) midpoint difference.
    pub max_rel_error_vs_midpoint: f64,
    /// Tip tension (N) (the last element's), the counterweight's net outward force
    /// m_c (Ω² r − μ/r²) (N), and the outward load of the ribbon mass lumped on the tip node
    /// by its hat function (N): the tip node balances T = counterweight + that load.
    pub tip_tension_n: f64,
    pub counterweight_net_force_n: f64,
    pub tip_node_ribbon_load_n: f64,
    /// |T − counterweight − tip-node load| / counterweight.
    pub tip_balance_rel_error: f64,
    /// σ0 A(L0) (N), equal to the counterweight's net force by the design (Eq. 2.27); the
    /// last element's tension is the element mean, O(h) from it.
    pub design_tip_tension_n: f64,
    /// Base tension (N) and σ0 A(0) (N).
    pub base_tension_n: f64,
    pub design_base_tension_n: f64,
}

impl FemModel {
    /// Half-bandwidth of [`stiffness`](Self::stiffness): 2d − 1 (neighbours), K d − 1 with
    /// climbers (each climber's kernel spans K = [`kernel_nodes`](Self::kernel_nodes) nodes).
    pub fn stiffness_band(&self) -> usize {
        if self.work.cl.is_empty() {
            2 * self.d - 1
        } else {
            self.kernel_nodes() * self.d - 1
        }
    }

    /// K = −∂f/∂r at rest at state `y` (positions of every node, `nodes × d` unknowns, half
    /// band [`stiffness_band`](Self::stiffness_band)), climbers parked where `work.cl` holds them; rows and columns of held
    /// components are replaced by the identity.
    pub fn stiffness(&self, y: &[f64], k: &mut BandMatrix) {
        let d = self.d;
        let b = 2 * d;
        let ne = self.elements();
        k.fill_zero();
        let add = |k: &mut BandMatrix, i: usize, j: usize, m: &[[f64; 3]; 3], s: f64| {
            for r in 0..d {
                for c in 0..d {
                    k.add(i * d + r, j * d + c, s * m[r][c]);
                }
            }
        };
        let vec3 = |at: usize| {
            let mut v = [0.0; 3];
            v[..d].copy_from_slice(&y[at..at + d]);
            v
        };
        for e in 0..ne {
            let (kk, _) = self.element_blocks(e, y);
            add(k, e, e, &kk, 1.0);
            add(k, e, e + 1, &kk, -1.0);
            add(k, e + 1, e, &kk, -1.0);
            add(k, e + 1, e + 1, &kk, 1.0);
            let (ra, rb) = (vec3(e * b), vec3((e + 1) * b));
            for q in 0..GAUSS_POINTS {
                let na = self.gp_na[e * GAUSS_POINTS + q];
                let w = self.gp_w[e * GAUSS_POINTS + q];
                let nb = 1.0 - na;
                let r = super::lerp(na, nb, &ra, &rb);
                let (_, h) = potential_gradient(self.mu, r);
                add(k, e, e, &h, w * na * na);
                add(k, e, e + 1, &h, w * na * nb);
                add(k, e + 1, e, &h, w * na * nb);
                add(k, e + 1, e + 1, &h, w * nb * nb);
            }
        }
        let (_, h) = potential_gradient(self.mu, vec3(ne * b));
        add(k, ne, ne, &h, self.mc);
        if self.mb > 0.0 {
            let (_, h) = potential_gradient(self.mu, vec3(0));
            add(k, 0, 0, &h, self.mb);
        }
        if let super::BaseMotion::Mobile { kb, .. } = self.base {
            k.add(1, 1, kb);
        }
        for (p, at) in self.work.cl.iter().enumerate() {
            let mut rc = [0.0; 3];
            for (n, w, _, _) in at.nodes() {
                let r = vec3(n * b);
                for c in 0..3 {
                    rc[c] += w * r[c];
                }
            }
            let (_, h) = potential_gradient(self.mu, rc);
            let me = self.me[p];
            for (i, wi, _, _) in at.nodes() {
                for (j, wj, _, _) in at.nodes() {
                    if wi * wj != 0.0 {
                        add(k, i, j, &h, me * wi * wj);
                    }
                }
            }
        }
        for i in 0..self.nodes() {
            for c in 0..d {
                if !self.is_free(i, c) {
                    let row = i * d + c;
                    let lo = row.saturating_sub(k.lower());
                    let hi = (row + k.upper()).min(k.dim() - 1);
                    for j in lo..=hi {
                        k.set(row, j, 0.0);
                        k.set(j, row, 0.0);
                    }
                    k.set(row, row, 1.0);
                }
            }
        }
    }

    /// Static forces at rest at positions of `y` (velocities ignored), free components only
    /// (held ones 0), into `out` (`nodes × d`).
    fn static_forces(&mut self, y: &[f64], out: &mut [f64]) {
        let mut rest = y.to_vec();
        let (d, b) = (self.d, 2 * self.d);
        for i in 0..self.nodes() {
            for c in 0..d {
                rest[i * b + d + c] = 0.0;
            }
        }
        self.forces(&rest);
        for i in 0..self.nodes() {
            for c in 0..d {
                out[i * d + c] = if self.is_free(i, c) {
                    self.work.force[i * d + c]
                } else {
                    0.0
                };
            }
        }
    }

    /// Adds the Newton correction `dx` (`nodes × d`) to the positions of `y`: the largest |dx|.
    pub(super) fn newton_update(&self, y: &mut [f64], dx: &[f64]) -> f64 {
        let (d, b) = (self.d, 2 * self.d);
        let mut step: f64 = 0.0;
        for i in 0..self.nodes() {
            for c in 0..d {
                y[i * b + c] += dx[i * d + c];
                step = step.max(dx[i * d + c].abs());
            }
        }
        step
    }

    /// The static equilibrium at rest with the climbers parked at their positions at τ = 0,
    /// by Newton's method on the exact stiffness from a perturbed guess (strain 0.8 ε0 and a
    /// lateral bow): the state and what the solve found.
    pub fn equilibrium(&mut self) -> Result<(Vec<f64>, EquilibriumReport), String> {
        self.equilibrium_at(0.0)
    }

    /// As [`FemModel::equilibrium`], with the climbers parked where they are at τ (after
    /// their last arrival: the reference of a run's residual libration).
    pub fn equilibrium_at(&mut self, tau: f64) -> Result<(Vec<f64>, EquilibriumReport), String> {
        self.set_time(tau);
        for at in &mut self.work.cl {
            at.wp = [0.0; super::MAX_KERNEL_NODES];
            at.wpp = [0.0; super::MAX_KERNEL_NODES];
        }
        let d = self.d;
        let b = 2 * d;
        let nn = self.nodes();
        let eps0 = self.ribbon.strain;
        let mut y = vec![0.0; nn * b];
        for (i, x) in self.xi.iter().enumerate() {
            y[i * b] = self.r_l + x * (1.0 + 0.8 * eps0);
            if self.is_free(i, 1) {
                y[i * b + 1] = 1e-4 * x * (1.0 - x);
            }
        }
        let bw = self.stiffness_band();
        let mut k = BandMatrix::zeros(nn * d, bw, bw);
        let mut f = vec![0.0; nn * d];
        let mut report = EquilibriumReport::default();
        let mut converged = false;
        for it in 1..=50 {
            self.static_forces(&y, &mut f);
            self.stiffness(&y, &mut k);
            let lu = k.lu().map_err(|m| {
                format!("the stiffness matrix of the equilibrium is singular ({m})")
            })?;
            lu.solve_in_place(&mut f);
            let step = self.newton_update(&mut y, &f);
            report.newton_iterations = it;
            if !step.is_finite() {
                break;
            }
            if step < 1e-14 {
                converged = true;
                break;
            }
        }
        self.static_forces(&y, &mut f);
        report.final_residual = f.iter().fold(0.0, |m, v| m.max(v.abs()));
        if !converged {
            return Err(format!(
                "Newton's method on the static equilibrium did not converge in {} iterations (residual {:e})",
                report.newton_iterations, report.final_residual
            ));
        }
        let mut t = vec![0.0; self.elements()];
        self.tensions(&y, &mut t);
        let scale = self.tension_scale_n();
        let sigma0 = self.ribbon.params.stress_pa;
        for (e, te) in t.iter().enumerate() {
            let tn = te * scale;
            let mean = sigma0 * self.area_e[e];
            let mid = sigma0
                * self
                    .ribbon
                    .area_m2(0.5 * (self.xi[e] + self.xi[e + 1]) * self.l0);
            report.max_rel_error_vs_element_mean = report
                .max_rel_error_vs_element_mean
                .max(((tn - mean) / mean).abs());
            report.max_rel_error_vs_midpoint = report
                .max_rel_error_vs_midpoint
                .max(((tn - mid) / mid).abs());
        }
        let ne = self.elements();
        let earth = self.ribbon.earth;
        let r_tip = {
            let p = &y[ne * b..ne * b + d];
            p.iter().map(|v| v * v).sum::<f64>().sqrt() * self.l0
        };
        let om2 = self.omega * self.omega;
        report.tip_tension_n = t[ne - 1] * scale;
        report.counterweight_net_force_n = self.mc
            * self.m_s
            * (om2 * r_tip - earth.gravitational_parameter_m3_s2 / (r_tip * r_tip));
        let mut load = 0.0;
        let e = ne - 1;
        for q in 0..GAUSS_POINTS {
            let na = self.gp_na[e * GAUSS_POINTS + q];
            let r: Vec<f64> = (0..3)
                .map(|c| {
                    if c < d {
                        na * y[e * b + c] + (1.0 - na) * y[ne * b + c]
                    } else {
                        0.0
                    }
                })
                .collect();
            let (g, _) = potential_gradient(self.mu, [r[0], r[1], r[2]]);
            let rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
            // Outward (along r) component of −∇φ.
            load -= self.gp_w[e * GAUSS_POINTS + q] * (1.0 - na) * (g[0] * r[0] + g[1] * r[1]) / rn;
        }
        report.tip_node_ribbon_load_n = load * scale;
        report.tip_balance_rel_error = (report.tip_tension_n
            - report.counterweight_net_force_n
            - report.tip_node_ribbon_load_n)
            .abs()
            / report.counterweight_net_force_n;
        report.design_tip_tension_n = sigma0 * self.ribbon.area_m2(self.l0);
        report.base_tension_n = t[0] * scale;
        report.design_base_tension_n = sigma0 * self.ribbon.base_area_m2();
        Ok((y, report))
    }

    /// The lowest frequency (per τ) of the radial (longitudinal) chain about state `y`,
    /// K_rr φ = ω² M φ, by inverse iteration: the first longitudinal mode, which sets η from
    /// `damping_ratio` as the elastic model does (ζ1 = η ω1 / 2).
    pub fn first_longitudinal_frequency(&self, y: &[f64]) -> Option<f64> {
        self.lowest_frequency_of_component(y, 0)
    }

    /// The lowest frequency (per τ) of the lateral (e_h) chain about `y`, without Coriolis:
    /// the pendulum mode.
    pub fn pendulum_frequency(&self, y: &[f64]) -> Option<f64> {
        self.lowest_frequency_of_component(y, 1)
    }

    /// Lowest ω of K_cc φ = ω² M φ over position component `c` of the free nodes (the in-plane
    /// components decouple about a radial equilibrium).
    fn lowest_frequency_of_component(&self, y: &[f64], c: usize) -> Option<f64> {
        let d = self.d;
        let nn = self.nodes();
        let bw = self.stiffness_band();
        let mut full = BandMatrix::zeros(nn * d, bw, bw);
        self.stiffness(y, &mut full);
        let idx: Vec<usize> = (0..nn).filter(|&i| self.is_free(i, c)).collect();
        let n = idx.len();
        let mut k = BandMatrix::zeros(n, 1, 1);
        for (p, &i) in idx.iter().enumerate() {
            for (q, &j) in idx.iter().enumerate().skip(p.saturating_sub(1)).take(3) {
                if p.abs_diff(q) <= 1 && full.in_band(i * d + c, j * d + c) {
                    k.set(p, q, full.get(i * d + c, j * d + c));
                }
            }
        }
        let kf = k.lu().ok()?;
        let m: Vec<f64> = idx.iter().map(|&i| self.mass[i]).collect();
        let mut x = vec![1.0; n];
        let mut w2 = f64::NAN;
        let mut kx = vec![0.0; n];
        for _ in 0..500 {
            for (xi, mi) in x.iter_mut().zip(&m) {
                *xi *= mi;
            }
            kf.solve_in_place(&mut x);
            let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            x.iter_mut().for_each(|v| *v /= norm);
            k.mul_vec(&x, &mut kx);
            let num: f64 = x.iter().zip(&kx).map(|(a, b)| a * b).sum();
            let den: f64 = x.iter().zip(&m).map(|(a, b)| a * a * b).sum();
            let next = num / den;
            if (next - w2).abs() <= 1e-14 * next.abs() {
                w2 = next;
                break;
            }
            w2 = next;
        }
        (w2 > 0.0).then(|| w2.sqrt())
    }
}
