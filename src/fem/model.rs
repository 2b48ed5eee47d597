//! Right-hand side, exact banded Jacobian and Jacobi integral of the finite-element ribbon
//! (equations in the module doc of [`super`]).

use super::{potential, potential_gradient, BaseMotion, FemModel, GAUSS_POINTS};
use crate::solver::{Jacobian, JacobianMatrix, JacobianStructure, ModelError};
use crate::solver::{NewtonSolver, OdeSystem};

/// Ω× in the rotating frame: Ω×v = (−v_y, v_x, 0).
const OMEGA_CROSS: [[f64; 3]; 3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]];

type Mat3 = [[f64; 3]; 3];

#[inline]
fn vec3(y: &[f64], at: usize, d: usize) -> [f64; 3] {
    let mut v = [0.0; 3];
    v[..d].copy_from_slice(&y[at..at + d]);
    v
}

/// Tension (model units) of an element of stiffness `ea`, unstretched length `l0` and
/// Kelvin–Voigt time `eta`, whose end-to-end vector is `dr` with rate `dv`: (T, l, ε, ε̇).
#[inline]
pub(super) fn element_tension(
    ea: f64,
    l0: f64,
    eta: f64,
    dr: [f64; 3],
    dv: [f64; 3],
) -> (f64, f64, f64, f64) {
    let l = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
    let eps = l / l0 - 1.0;
    let epsd = (dr[0] * dv[0] + dr[1] * dv[1] + dr[2] * dv[2]) / (l * l0);
    let t = if eps > 0.0 {
        (ea * (eps + eta * epsd)).max(0.0)
    } else {
        0.0
    };
    (t, l, eps, epsd)
}

impl FemModel {
    /// Nodal forces (model units) of state `y` at the time last set into `work.force`, element
    /// tensions into `work.tension`.
    pub(super) fn forces(&mut self, y: &[f64]) {
        let d = self.d;
        let b = 2 * d;
        let ne = self.elements();
        let f = &mut self.work.force;
        f.fill(0.0);
        for e in 0..ne {
            let (ia, ib) = (e * b, (e + 1) * b);
            let (ra, rb) = (vec3(y, ia, d), vec3(y, ib, d));
            let (va, vb) = (vec3(y, ia + d, d), vec3(y, ib + d, d));
            let dr = [rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]];
            let dv = [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]];
            let (t, l, _, _) = element_tension(self.ea[e], self.l0e[e], self.eta, dr, dv);
            self.work.tension[e] = t;
            for c in 0..d {
                let fc = t * dr[c] / l;
                f[e * d + c] += fc;
                f[(e + 1) * d + c] -= fc;
            }
            for q in 0..GAUSS_POINTS {
                let na = self.gp_na[e * GAUSS_POINTS + q];
                let w = self.gp_w[e * GAUSS_POINTS + q];
                let nb = 1.0 - na;
                let r = super::lerp(na, nb, &ra, &rb);
                let g = gradient(self.mu, r);
                for c in 0..d {
                    f[e * d + c] -= w * na * g[c];
                    f[(e + 1) * d + c] -= w * nb * g[c];
                }
            }
        }
        // Point masses: counterweight at the tip, base at node 0.
        let tip = ne;
        let g = gradient(self.mu, vec3(y, tip * b, d));
        for c in 0..d {
            f[tip * d + c] -= self.mc * g[c];
        }
        if self.mb > 0.0 {
            let g = gradient(self.mu, vec3(y, 0, d));
            for c in 0..d {
                f[c] -= self.mb * g[c];
            }
        }
        // Coriolis of the lumped masses: −2 m Ω×v.
        for i in 0..=ne {
            let m2 = 2.0 * self.mass[i];
            let (vx, vy) = (y[i * b + d], y[i * b + d + 1]);
            f[i * d] += m2 * vy;
            f[i * d + 1] -= m2 * vx;
        }
        if let BaseMotion::Mobile { kb, cb } = self.base {
            f[1] -= kb * y[1] + cb * y[d + 1];
        }
        // Climbers: −m_c (Σ 2w_j' v_j + w_j'' r_j + 2Ω×v_c + ∇φ(r_c)), distributed by w_j.
        for (k, at) in self.work.cl.iter().enumerate() {
            let me = self.me[k];
            let mut rc = [0.0; 3];
            let mut vc = [0.0; 3];
            let mut ax = [0.0; 3];
            for (n, w, wp, wpp) in at.nodes() {
                let (r, v) = (vec3(y, n * b, d), vec3(y, n * b + d, d));
                for c in 0..3 {
                    rc[c] += w * r[c];
                    vc[c] += w * v[c] + wp * r[c];
                    ax[c] += 2.0 * wp * v[c] + wpp * r[c];
                }
            }
            let g = gradient(self.mu, rc);
            let cor = [-2.0 * vc[1], 2.0 * vc[0], 0.0];
            for c in 0..d {
                let fc = -me * (ax[c] + cor[c] + g[c]);
                for (n, w, _, _) in at.nodes() {
                    f[n * d + c] += w * fc;
                }
            }
        }
    }

    /// Woodbury capacitance matrix C = I + √S Wᵀ D⁻¹ W √S of direction `c` into `work.cap`.
    fn capacitance(&mut self, c: usize) {
        let k = self.climbers.len();
        let d = self.d;
        for p in 0..k {
            for q in 0..k {
                let (a, b) = (&self.work.cl[p], &self.work.cl[q]);
                let s = (self.me[p] * self.me[q]).sqrt();
                let mut v = if p == q { 1.0 } else { 0.0 };
                for (np, wp, _, _) in a.nodes() {
                    for (nq, wq, _, _) in b.nodes() {
                        if np == nq {
                            v += s * wp * wq * self.inv_mass[np * d + c];
                        }
                    }
                }
                self.work.cap[p * k + q] = v;
            }
        }
    }

    /// Solves C x = work.p in place (C from [`capacitance`](Self::capacitance); SPD, k small).
    fn solve_capacitance(&mut self) {
        let k = self.climbers.len();
        let (lu, p) = (&mut self.work.lu, &mut self.work.p);
        lu.copy_from_slice(&self.work.cap);
        for i in 0..k {
            let piv = lu[i * k + i];
            for r in i + 1..k {
                let l = lu[r * k + i] / piv;
                for j in i..k {
                    lu[r * k + j] -= l * lu[i * k + j];
                }
                p[r] -= l * p[i];
            }
        }
        for i in (0..k).rev() {
            let s: f64 = (i + 1..k).map(|j| lu[i * k + j] * p[j]).sum();
            p[i] = (p[i] - s) / lu[i * k + i];
        }
    }

    /// Accelerations M⁻¹ f of the forces in `work.force`, into `ydot`'s velocity slots.
    fn accelerations(&mut self, ydot: &mut [f64]) {
        let d = self.d;
        let b = 2 * d;
        let nn = self.nodes();
        for i in 0..nn {
            for c in 0..d {
                ydot[i * b + d + c] = self.inv_mass[i * d + c] * self.work.force[i * d + c];
            }
        }
        let k = self.climbers.len();
        if k == 0 {
            return;
        }
        for c in 0..d {
            self.capacitance(c);
            for (p, at) in self.work.cl.iter().enumerate() {
                let s = self.me[p].sqrt();
                self.work.p[p] = s * at
                    .nodes()
                    .map(|(n, w, _, _)| w * ydot[n * b + d + c])
                    .sum::<f64>();
            }
            self.solve_capacitance();
            for p in 0..k {
                let at = self.work.cl[p];
                let s = self.me[p].sqrt() * self.work.p[p];
                for (n, w, _, _) in at.nodes() {
                    ydot[n * b + d + c] -= self.inv_mass[n * d + c] * w * s;
                }
            }
        }
    }

    /// Element tensions (model units) of state `y` (no Kelvin–Voigt rate term when
    /// `static_only`).
    pub fn tensions(&self, y: &[f64], out: &mut [f64]) {
        let d = self.d;
        let b = 2 * d;
        for (e, t) in out.iter_mut().enumerate().take(self.elements()) {
            let (ia, ib) = (e * b, (e + 1) * b);
            let (ra, rb) = (vec3(y, ia, d), vec3(y, ib, d));
            let (va, vb) = (vec3(y, ia + d, d), vec3(y, ib + d, d));
            let dr = [rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]];
            let dv = [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]];
            *t = element_tension(self.ea[e], self.l0e[e], self.eta, dr, dv).0;
        }
    }

    /// d/dτ of element `e`'s stress (Pa per τ) at `y` without Kelvin–Voigt damping (η = 0:
    /// the tension is EA ε, so its rate is EA ε̇), where the element is taut.
    pub fn undamped_stress_rate(&self, e: usize, y: &[f64]) -> f64 {
        let (d, b) = (self.d, 2 * self.d);
        let (ia, ib) = (e * b, (e + 1) * b);
        let (ra, rb) = (vec3(y, ia, d), vec3(y, ib, d));
        let (va, vb) = (vec3(y, ia + d, d), vec3(y, ib + d, d));
        let dr = [rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]];
        let dv = [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]];
        let (_, _, eps, epsd) = element_tension(self.ea[e], self.l0e[e], 0.0, dr, dv);
        if eps > 0.0 {
            self.ea[e] * epsd * self.tension_scale_n() / self.area_e[e]
        } else {
            0.0
        }
    }

    /// Tension scale: model tension × this = N.
    pub fn tension_scale_n(&self) -> f64 {
        self.m_s * self.omega * self.omega * self.l0
    }

    /// The Jacobi integral E = ½ q̇ᵀ M q̇ + V (model units: over m_s Ω² L0²) at (τ, y):
    /// conserved when the climbers are parked and nothing does work.
    pub fn jacobi_integral(&mut self, tau: f64, y: &[f64]) -> f64 {
        self.set_time(tau);
        let d = self.d;
        let b = 2 * d;
        let ne = self.elements();
        let mut e_kin = 0.0;
        for i in 0..=ne {
            let v = vec3(y, i * b + d, d);
            e_kin += 0.5 * self.mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        }
        let mut e_pot = 0.0;
        for e in 0..ne {
            let (ra, rb) = (vec3(y, e * b, d), vec3(y, (e + 1) * b, d));
            for q in 0..GAUSS_POINTS {
                let na = self.gp_na[e * GAUSS_POINTS + q];
                let nb = 1.0 - na;
                let r = super::lerp(na, nb, &ra, &rb);
                e_pot += self.gp_w[e * GAUSS_POINTS + q] * potential(self.mu, r);
            }
            let dr = [rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]];
            let l = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
            let eps = l / self.l0e[e] - 1.0;
            if eps > 0.0 {
                e_pot += 0.5 * self.ea[e] * self.l0e[e] * eps * eps;
            }
        }
        e_pot += self.mc * potential(self.mu, vec3(y, ne * b, d));
        e_pot += self.mb * potential(self.mu, vec3(y, 0, d));
        if let BaseMotion::Mobile { kb, .. } = self.base {
            e_pot += 0.5 * kb * y[1] * y[1];
        }
        for (k, at) in self.work.cl.iter().enumerate() {
            let mut rc = [0.0; 3];
            let mut vc = [0.0; 3];
            for (n, w, wp, _) in at.nodes() {
                let (r, v) = (vec3(y, n * b, d), vec3(y, n * b + d, d));
                for c in 0..3 {
                    rc[c] += w * r[c];
                    vc[c] += w * v[c] + wp * r[c];
                }
            }
            e_kin += 0.5 * self.me[k] * (vc[0] * vc[0] + vc[1] * vc[1] + vc[2] * vc[2]);
            e_pot += self.me[k] * potential(self.mu, rc);
        }
        e_kin + e_pot
    }

    /// ∂(T u)/∂Δr and ∂(T u)/∂Δv of element `e` at state `y` (zero when slack).
    pub(super) fn element_blocks(&self, e: usize, y: &[f64]) -> (Mat3, Mat3) {
        let d = self.d;
        let b = 2 * d;
        let (ia, ib) = (e * b, (e + 1) * b);
        let (ra, rb) = (vec3(y, ia, d), vec3(y, ib, d));
        let (va, vb) = (vec3(y, ia + d, d), vec3(y, ib + d, d));
        let dr = [rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]];
        let dv = [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]];
        let (ea, l0, eta) = (self.ea[e], self.l0e[e], self.eta);
        let (t, l, eps, epsd) = element_tension(ea, l0, eta, dr, dv);
        let mut kk = [[0.0; 3]; 3];
        let mut cc = [[0.0; 3]; 3];
        if !(eps > 0.0 && ea * (eps + eta * epsd) > 0.0) {
            return (kk, cc);
        }
        let u = [dr[0] / l, dr[1] / l, dr[2] / l];
        let udv = u[0] * dv[0] + u[1] * dv[1] + u[2] * dv[2];
        // w = (I − uuᵀ) Δv / l.
        let w = [
            (dv[0] - u[0] * udv) / l,
            (dv[1] - u[1] * udv) / l,
            (dv[2] - u[2] * udv) / l,
        ];
        for i in 0..3 {
            for j in 0..3 {
                let proj = if i == j { 1.0 } else { 0.0 } - u[i] * u[j];
                kk[i][j] = ea / l0 * u[i] * (u[j] + eta * w[j]) + t / l * proj;
                cc[i][j] = ea * eta / l0 * u[i] * u[j];
            }
        }
        (kk, cc)
    }
}

/// Hands block `m · s` of ∂f/∂r (`vel` false) or ∂f/∂v (`vel` true), force of node
/// `row_node` against node `col_node`, entry by entry to `sink(row, col, vel, value)` with
/// rows and columns numbered `node · d + component` (zero entries skipped).
#[inline]
fn emit_block<S: FnMut(usize, usize, bool, f64)>(
    sink: &mut S,
    d: usize,
    row_node: usize,
    col_node: usize,
    vel: bool,
    m: &Mat3,
    s: f64,
) {
    for (r, row) in m.iter().enumerate().take(d) {
        for (c, v) in row.iter().enumerate().take(d) {
            let v = v * s;
            if v != 0.0 {
                sink(row_node * d + r, col_node * d + c, vel, v);
            }
        }
    }
}

/// ∇φ alone (model units).
#[inline]
fn gradient(mu: f64, r: [f64; 3]) -> [f64; 3] {
    let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let ir = 1.0 / r2.sqrt();
    let k = mu * ir * ir * ir;
    [k * r[0] - r[0], k * r[1] - r[1], k * r[2]]
}

impl OdeSystem for FemModel {
    fn dim(&self) -> usize {
        self.nodes() * self.block()
    }

    fn rhs(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.set_time(tau);
        self.forces(y);
        self.add_aero_forces(tau, y, false);
        let d = self.d;
        let b = 2 * d;
        for i in 0..self.nodes() {
            for c in 0..d {
                ydot[i * b + c] = if self.inv_mass[i * d + c] != 0.0 {
                    y[i * b + d + c]
                } else {
                    0.0
                };
            }
        }
        self.accelerations(ydot);
        if !ydot.iter().all(|v| v.is_finite()) {
            return Err(ModelError::recoverable(format!(
                "non-finite acceleration of the finite-element ribbon at τ = {}",
                crate::check::show(tau)
            )));
        }
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }

    fn newton_solver(&mut self) -> Option<&mut dyn NewtonSolver> {
        Some(self)
    }

    fn jacobian_structure(&self) -> JacobianStructure {
        let (b, d) = (self.band_nodes(), self.d);
        let cap = self.dim().saturating_sub(1);
        JacobianStructure::Band {
            upper: ((2 * b + 1) * d - 1).min(cap),
            lower: ((2 * b + 2) * d - 1).min(cap),
        }
    }
}

impl NewtonSolver for FemModel {
    fn newton_setup(&mut self, tau: f64, y: &[f64], gamma: f64) -> Result<(), ModelError> {
        self.setup_newton(tau, y, gamma)
    }

    fn newton_solve(&mut self, b: &mut [f64]) -> Result<(), ModelError> {
        self.solve_newton(b)
    }
}

impl Jacobian for FemModel {
    fn jacobian(
        &mut self,
        tau: f64,
        y: &[f64],
        _fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let d = self.d;
        let b = 2 * d;
        for i in 0..self.nodes() {
            for c in 0..d {
                if self.inv_mass[i * d + c] != 0.0 {
                    jac.set(i * b + c, i * b + d + c, 1.0);
                }
            }
        }
        let inv_mass = &self.inv_mass;
        self.force_jacobian(tau, y, true, &mut |row, col, vel, v| {
            let im = inv_mass[row];
            if im != 0.0 {
                let (rn, r, cn, c) = (row / d, row % d, col / d, col % d);
                jac.add(rn * b + d + r, cn * b + c + if vel { d } else { 0 }, im * v);
            }
        });
        self.woodbury_jacobian(jac);
        Ok(())
    }
}

impl FemModel {
    /// ∂f/∂r and ∂f/∂v of the nodal forces at (τ, y), climbers where `work.cl` holds them
    /// (set by `set_time`; their terms only with `climbers`, see
    /// [`climber_blocks`](Self::climber_blocks)), entry by entry into `sink(row, col, vel,
    /// value)` (rows and columns `node · d + component`; `vel`: a velocity derivative).
    /// Every entry lies within [`stiffness_band`](Self::stiffness_band) of the diagonal
    /// (within 2d − 1 without the climbers' terms).
    pub(super) fn force_jacobian<S: FnMut(usize, usize, bool, f64)>(
        &self,
        tau: f64,
        y: &[f64],
        climbers: bool,
        sink: &mut S,
    ) {
        let d = self.d;
        let b = 2 * d;
        let ne = self.elements();
        let neg = |m: &Mat3| {
            let mut o = *m;
            o.iter_mut().flatten().for_each(|v| *v = -*v);
            o
        };
        for e in 0..ne {
            let (a, bn) = (e, e + 1);
            let (kk, cc) = self.element_blocks(e, y);
            let (nk, nc) = (neg(&kk), neg(&cc));
            emit_block(sink, d, a, a, false, &nk, 1.0);
            emit_block(sink, d, a, bn, false, &kk, 1.0);
            emit_block(sink, d, bn, a, false, &kk, 1.0);
            emit_block(sink, d, bn, bn, false, &nk, 1.0);
            if self.eta > 0.0 {
                emit_block(sink, d, a, a, true, &nc, 1.0);
                emit_block(sink, d, a, bn, true, &cc, 1.0);
                emit_block(sink, d, bn, a, true, &cc, 1.0);
                emit_block(sink, d, bn, bn, true, &nc, 1.0);
            }
            // Consistent loads: −∫ N_i N_j H ds.
            let (ra, rb) = (vec3(y, a * b, d), vec3(y, bn * b, d));
            let mut blocks = [[[0.0; 3]; 3]; 3]; // aa, ab, bb
            for q in 0..GAUSS_POINTS {
                let na = self.gp_na[e * GAUSS_POINTS + q];
                let w = self.gp_w[e * GAUSS_POINTS + q];
                let nb = 1.0 - na;
                let r = super::lerp(na, nb, &ra, &rb);
                let (_, h) = potential_gradient(self.mu, r);
                for (blk, s) in blocks.iter_mut().zip([na * na, na * nb, nb * nb]) {
                    for i in 0..3 {
                        for j in 0..3 {
                            blk[i][j] -= w * s * h[i][j];
                        }
                    }
                }
            }
            emit_block(sink, d, a, a, false, &blocks[0], 1.0);
            emit_block(sink, d, a, bn, false, &blocks[1], 1.0);
            emit_block(sink, d, bn, a, false, &blocks[1], 1.0);
            emit_block(sink, d, bn, bn, false, &blocks[2], 1.0);
        }
        let (_, h) = potential_gradient(self.mu, vec3(y, ne * b, d));
        emit_block(sink, d, ne, ne, false, &h, -self.mc);
        if self.mb > 0.0 {
            let (_, h) = potential_gradient(self.mu, vec3(y, 0, d));
            emit_block(sink, d, 0, 0, false, &h, -self.mb);
        }
        for i in 0..=ne {
            // −2 m Ω× as a matrix.
            emit_block(sink, d, i, i, true, &OMEGA_CROSS, -2.0 * self.mass[i]);
        }
        if let BaseMotion::Mobile { kb, cb } = self.base {
            sink(1, 1, false, -kb);
            sink(1, 1, true, -cb);
        }
        if climbers {
            for k in 0..self.climbers.len() {
                let at = self.work.cl[k];
                self.climber_blocks(k, y, |col, _, dr, dv| {
                    for (row, w, _, _) in at.nodes() {
                        emit_block(sink, d, row, col, false, dr, w);
                        emit_block(sink, d, row, col, true, dv, w);
                    }
                });
            }
        }
        self.aero_jacobian(tau, y, sink);
    }
}

impl FemModel {
    /// Climber `k`'s force F_c = −m_c (Σ 2w_j' v_j + w_j'' r_j + 2Ω×v_c + ∇φ(r_c)) (which
    /// node i receives as w_i F_c) differentiated by each kernel node's position and velocity:
    /// `f(node j, w_j, ∂F_c/∂r_j, ∂F_c/∂v_j)` with ∂F_c/∂r_j = −m(w_j'' I + 2w_j' Ω× + w_j H)
    /// and ∂F_c/∂v_j = −m(2w_j' I + 2w_j Ω×), H the Hessian of φ at r_c.
    pub(super) fn climber_blocks(
        &self,
        k: usize,
        y: &[f64],
        mut f: impl FnMut(usize, f64, &Mat3, &Mat3),
    ) {
        let (d, b) = (self.d, 2 * self.d);
        let at = &self.work.cl[k];
        let me = self.me[k];
        let mut rc = [0.0; 3];
        for (n, w, _, _) in at.nodes() {
            let r = vec3(y, n * b, d);
            for c in 0..3 {
                rc[c] += w * r[c];
            }
        }
        let (_, h) = potential_gradient(self.mu, rc);
        let eye: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for (col, wc, wpc, wppc) in at.nodes() {
            let mut dr = [[0.0; 3]; 3];
            let mut dv = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    let (e, o) = (eye[i][j], OMEGA_CROSS[i][j]);
                    dr[i][j] = -me * (wppc * e + 2.0 * wpc * o + wc * h[i][j]);
                    dv[i][j] = -me * (2.0 * wpc * e + 2.0 * wc * o);
                }
            }
            f(col, wc, &dr, &dv);
        }
    }
}

impl FemModel {
    /// Applies the climbers' Woodbury correction to the velocity rows of `jac` (which hold
    /// D⁻¹ ∂f/∂y): rows of the climbers' kernel nodes only, every entry inside the band
    /// ([`band_nodes`](FemModel::band_nodes)).
    fn woodbury_jacobian(&mut self, jac: &mut JacobianMatrix<'_>) {
        let k = self.climbers.len();
        if k == 0 {
            return;
        }
        let d = self.d;
        let b = 2 * d;
        let n = self.dim();
        let lo_node = self.work.cl.iter().map(|a| a.n0).min().unwrap_or(0);
        let hi_node = self
            .work
            .cl
            .iter()
            .map(|a| a.n0 + a.len - 1)
            .max()
            .unwrap_or(0);
        let col_lo = lo_node.saturating_sub(1) * b;
        let col_hi = ((hi_node + 2) * b).min(n);
        let get = |jac: &JacobianMatrix<'_>, r: usize, c: usize| {
            if jac.in_structure(r, c) {
                jac.get(r, c)
            } else {
                0.0
            }
        };
        for c in 0..d {
            self.capacitance(c);
            for col in col_lo..col_hi {
                for p in 0..k {
                    let at = self.work.cl[p];
                    let s = self.me[p].sqrt();
                    self.work.p[p] = s * at
                        .nodes()
                        .map(|(nd, w, _, _)| w * get(jac, nd * b + d + c, col))
                        .sum::<f64>();
                }
                if self.work.p.iter().all(|v| *v == 0.0) {
                    continue;
                }
                self.solve_capacitance();
                for p in 0..k {
                    let at = self.work.cl[p];
                    let s = self.me[p].sqrt() * self.work.p[p];
                    for (node, w, _, _) in at.nodes() {
                        let row = node * b + d + c;
                        let v = self.inv_mass[node * d + c] * w * s;
                        if v != 0.0 && jac.in_structure(row, col) {
                            jac.add(row, col, -v);
                        }
                    }
                }
            }
        }
    }
}
