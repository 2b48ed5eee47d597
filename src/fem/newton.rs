//! The finite-element ribbon's own Newton solver: CVODE's and ARKStep's Newton systems
//! `(I − γJ) x = b` reduced to a band system of half the size.
//!
//! The state is node by node `y = [r_i, v_i]` with `r' = v` and `M v' = f(τ, r, v)` (M the
//! lumped masses plus the climbers' rank-1 kernel masses, constant in the state), so with
//! `x = [x_r, x_v]`, `b = [b_r, b_v]`, F_r = ∂f/∂r and F_v = ∂f/∂v the system reads
//! `x_r − γ x_v = b_r`, `M x_v − γ (F_r x_r + F_v x_v) = M b_v`. Eliminating
//! `x_r = b_r + γ x_v` leaves
//!
//! ```text
//! (M − γ F_v − γ² F_r) x_v = M b_v + γ F_r b_r        (free components)
//! ```
//!
//! over the `nodes × d` velocity unknowns. Without the climbers that matrix K₀ has the
//! elements' half-band 2d − 1. Each climber adds terms w_i C_j[a][b] between its kernel
//! nodes i, j (its consistent mass m w_i w_j and the derivatives of its load, which node i
//! receives as w_i F_c): a rank-d matrix U Gᵀ (U's column a holds w_i on rows (i, a), G's
//! holds C_j[a][b] on rows (j, b)), however many nodes its kernel spans. So the system is
//! solved by the Woodbury formula on the band LU of K₀: Z = K₀⁻¹U once per setup, the small
//! capacitance S = I + GᵀZ (d per climber), and per solve x = K₀⁻¹r − Z S⁻¹ Gᵀ K₀⁻¹r. Against
//! the full state's band of 5/7 (13/15 or more with a climber's kernel) over twice the
//! unknowns, the LU is ≥ 15× cheaper, cheap enough to refresh the Jacobian and the factors at
//! every Newton system. No M⁻¹ is formed. A held
//! component (the fixed base, the mobile base's radial one) has `r' = 0` and `v' = 0`, so
//! there `x = b`, its row and column of the band system are the identity, and its `b_v`
//! enters the free rows through F_v (its `b_r` through F_r).

use super::FemModel;
use crate::linear_modes::{BandLu, BandMatrix};
use crate::solver::ModelError;

/// The band matrices, factors and buffers of the reduced Newton system (made at the first
/// setup; later setups and every solve allocate nothing).
#[derive(Debug, Clone)]
pub(super) struct NewtonWork {
    /// ∂f/∂r and ∂f/∂v without the climbers' terms (`nodes × d`, half band 2d − 1).
    fr: BandMatrix,
    fv: BandMatrix,
    /// The lumped masses on the free components (held ones zero).
    mass: Vec<f64>,
    /// K₀ = M_D − γ F_v − γ² F_r on the free components, identity on the held ones, its LU.
    k: BandMatrix,
    lu: BandLu,
    gamma: f64,
    /// Per climber p and kernel node j: node, w_j, ∂F_c/∂r_j, ∂F_c/∂v_j (row-major in p).
    cl: Vec<ClimberTerms>,
    /// Z = K₀⁻¹ U (column p·d + a, `nodes × d` each), the capacitance S = I + GᵀZ and its LU.
    z: Vec<f64>,
    cap: Vec<f64>,
    cap_piv: Vec<usize>,
    br: Vec<f64>,
    bv: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    small: Vec<f64>,
}

/// One climber's terms on one kernel node.
#[derive(Debug, Clone, Copy, Default)]
struct ClimberTerms {
    climber: usize,
    node: usize,
    w: f64,
    dr: [[f64; 3]; 3],
    dv: [[f64; 3]; 3],
    /// G's block on this node: C_j[a][b] = m w_j δ_ab − γ dv_j[a][b] − γ² dr_j[a][b], zero
    /// in the columns b of held components (set once per setup, used by the capacitance and
    /// by every solve).
    g: [[f64; 3]; 3],
}

impl NewtonWork {
    fn new(n: usize, band: usize, rank: usize, terms: usize) -> Self {
        let k = BandMatrix::zeros(n, band, band);
        Self {
            fr: k.clone(),
            fv: k.clone(),
            mass: vec![0.0; n],
            lu: k.lu_storage(),
            k,
            gamma: 0.0,
            cl: Vec::with_capacity(terms),
            z: vec![0.0; n * rank],
            cap: vec![0.0; rank * rank],
            cap_piv: vec![0; rank],
            br: vec![0.0; n],
            bv: vec![0.0; n],
            t1: vec![0.0; n],
            t2: vec![0.0; n],
            small: vec![0.0; rank],
        }
    }
}

impl FemModel {
    /// Evaluates F_r, F_v, M and the climbers' terms at (τ, y), factors K₀ and the
    /// capacitance of the climbers' rank-d corrections.
    pub(super) fn setup_newton(
        &mut self,
        tau: f64,
        y: &[f64],
        gamma: f64,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let d = self.d;
        let n = self.nodes() * d;
        let band = (2 * d - 1).min(n.saturating_sub(1));
        let ncl = self.climbers.len();
        let rank = d * ncl;
        let terms = ncl * self.kernel_nodes();
        let mut w = match self.newton.take() {
            Some(w) if w.k.dim() == n && w.k.lower() == band && w.small.len() == rank => w,
            _ => Box::new(NewtonWork::new(n, band, rank, terms)),
        };
        w.fr.fill_zero();
        w.fv.fill_zero();
        {
            let (fr, fv) = (&mut w.fr, &mut w.fv);
            self.force_jacobian(tau, y, false, &mut |row, col, vel, v| {
                if vel {
                    fv.add(row, col, v);
                } else {
                    fr.add(row, col, v);
                }
            });
        }
        let free = |i: usize| self.inv_mass[i] != 0.0;
        for i in 0..n {
            w.mass[i] = if free(i) { self.mass[i / d] } else { 0.0 };
        }
        w.cl.clear();
        let g2 = gamma * gamma;
        for p in 0..ncl {
            let (cl, me) = (&mut w.cl, self.me[p]);
            self.climber_blocks(p, y, |node, wj, dr, dv| {
                let mut g = [[0.0; 3]; 3];
                for (a, row) in g.iter_mut().enumerate().take(d) {
                    for (b, gab) in row.iter_mut().enumerate().take(d) {
                        if free(node * d + b) {
                            let mass = if a == b { me * wj } else { 0.0 };
                            *gab = mass - gamma * dv[a][b] - g2 * dr[a][b];
                        }
                    }
                }
                cl.push(ClimberTerms {
                    climber: p,
                    node,
                    w: wj,
                    dr: *dr,
                    dv: *dv,
                    g,
                })
            });
        }
        w.k.set_combination(&[(-gamma, &w.fv), (-g2, &w.fr)]);
        for i in 0..n {
            if free(i) {
                w.k.add(i, i, w.mass[i]);
            } else {
                w.k.set_identity_row_col(i);
            }
        }
        w.gamma = gamma;
        let singular = |what: &str, e: String| {
            ModelError::recoverable(format!(
                "the reduced Newton matrix ({what}) at τ = {} (γ = {}) is singular ({e})",
                crate::check::show(tau),
                crate::check::show(gamma)
            ))
        };
        if let Err(e) = w.k.lu_into(&mut w.lu) {
            self.newton = Some(w);
            return Err(singular(
                "M − γ∂f/∂v − γ²∂f/∂r without the climbers",
                e.to_string(),
            ));
        }
        // Z = K₀⁻¹ U: U's column (p, a) holds w_i on the free rows (i, a) of climber p.
        w.z.fill(0.0);
        for t in &w.cl {
            for a in 0..d {
                let row = t.node * d + a;
                if free(row) {
                    w.z[(t.climber * d + a) * n + row] += t.w;
                }
            }
        }
        for col in 0..rank {
            w.lu.solve_in_place(&mut w.z[col * n..(col + 1) * n]);
        }
        // S = I + Gᵀ Z, G's column (p, a) holding C_j[a][b] (`ClimberTerms::g`) on the rows
        // (j, b).
        w.cap.fill(0.0);
        for r in 0..rank {
            w.cap[r * rank + r] = 1.0;
        }
        for t in &w.cl {
            for a in 0..d {
                let r = t.climber * d + a;
                for b in 0..d {
                    let (col, c) = (t.node * d + b, t.g[a][b]);
                    for q in 0..rank {
                        w.cap[r * rank + q] += c * w.z[q * n + col];
                    }
                }
            }
        }
        let factored = lu_small(&mut w.cap, &mut w.cap_piv, rank);
        self.newton = Some(w);
        factored.map_err(|e| singular("the climbers' capacitance", e))
    }

    /// Overwrites `b` with `(I − γJ)⁻¹ b` by the factors of the last
    /// [`setup_newton`](Self::setup_newton).
    pub(super) fn solve_newton(&mut self, b: &mut [f64]) -> Result<(), ModelError> {
        let d = self.d;
        let bl = 2 * d;
        let inv_mass = &self.inv_mass;
        let me = &self.me;
        let Some(w) = self.newton.as_deref_mut() else {
            return Err(ModelError::fatal(
                "the finite-element Newton solve ran before its setup",
            ));
        };
        let n = w.k.dim();
        if b.len() != 2 * n {
            return Err(ModelError::fatal(format!(
                "the Newton right-hand side has {} components, the ribbon {}",
                b.len(),
                2 * n
            )));
        }
        let free = |i: usize| inv_mass[i] != 0.0;
        for i in 0..n {
            let (node, c) = (i / d, i % d);
            w.br[i] = b[node * bl + c];
            w.bv[i] = b[node * bl + d + c];
        }
        let gamma = w.gamma;
        // r = M b_v + γ F_r b_r + γ F_v[:, held] b_v[held] on the free rows, b_v on the held.
        w.fr.mul_vec(&w.br, &mut w.t2);
        for i in 0..n {
            w.t1[i] = if free(i) {
                w.mass[i] * w.bv[i] + gamma * w.t2[i]
            } else {
                w.bv[i]
            };
        }
        let band = w.k.lower();
        for j in (0..n).filter(|&j| !free(j)) {
            for i in j.saturating_sub(band)..=(j + band).min(n - 1) {
                if free(i) {
                    w.t1[i] += gamma * w.fv.get(i, j) * w.bv[j];
                }
            }
        }
        // The climbers' part of r: node i gets w_i (m Σ_j w_j b_v,j + γ Σ_j (dr_j b_r,j +
        // [j held] dv_j b_v,j)), per climber and direction a (small holds it).
        w.small.fill(0.0);
        for t in &w.cl {
            for a in 0..d {
                let mut s = 0.0;
                for c in 0..d {
                    let col = t.node * d + c;
                    if free(col) && a == c {
                        s += me[t.climber] * t.w * w.bv[col];
                    }
                    s += gamma * t.dr[a][c] * w.br[col];
                    if !free(col) {
                        s += gamma * t.dv[a][c] * w.bv[col];
                    }
                }
                w.small[t.climber * d + a] += s;
            }
        }
        for t in &w.cl {
            for a in 0..d {
                let row = t.node * d + a;
                if free(row) {
                    w.t1[row] += t.w * w.small[t.climber * d + a];
                }
            }
        }
        // x_v = K₀⁻¹r − Z S⁻¹ Gᵀ K₀⁻¹r.
        w.lu.solve_in_place(&mut w.t1);
        let rank = w.small.len();
        if rank > 0 {
            w.small.fill(0.0);
            for t in &w.cl {
                for a in 0..d {
                    for c in 0..d {
                        w.small[t.climber * d + a] += t.g[a][c] * w.t1[t.node * d + c];
                    }
                }
            }
            solve_small(&w.cap, &w.cap_piv, rank, &mut w.small);
            for q in 0..rank {
                let s = w.small[q];
                if s != 0.0 {
                    for i in 0..n {
                        w.t1[i] -= w.z[q * n + i] * s;
                    }
                }
            }
        }
        for i in 0..n {
            let (node, c) = (i / d, i % d);
            let xv = w.t1[i];
            b[node * bl + d + c] = xv;
            b[node * bl + c] = if free(i) {
                w.br[i] + gamma * xv
            } else {
                w.br[i]
            };
        }
        Ok(())
    }
}

/// LU with partial pivoting of the row-major k × k `a` in place (k small).
fn lu_small(a: &mut [f64], piv: &mut [usize], k: usize) -> Result<(), String> {
    for c in 0..k {
        let p = (c..k)
            .max_by(|&i, &j| a[i * k + c].abs().total_cmp(&a[j * k + c].abs()))
            .unwrap_or(c);
        piv[c] = p;
        let pivot = a[p * k + c].abs();
        if pivot == 0.0 || pivot.is_nan() {
            return Err(format!("zero pivot in column {c}"));
        }
        if p != c {
            for j in 0..k {
                a.swap(c * k + j, p * k + j);
            }
        }
        for r in c + 1..k {
            let l = a[r * k + c] / a[c * k + c];
            a[r * k + c] = l;
            for j in c + 1..k {
                a[r * k + j] -= l * a[c * k + j];
            }
        }
    }
    Ok(())
}

/// Solves with the factors of [`lu_small`] in place. `lu_small` swaps whole rows, so the
/// multipliers moved with them: every swap is applied to `x` before the forward
/// substitution (as LAPACK's getrs does).
fn solve_small(a: &[f64], piv: &[usize], k: usize, x: &mut [f64]) {
    for c in 0..k {
        x.swap(c, piv[c]);
    }
    for c in 0..k {
        for r in c + 1..k {
            x[r] -= a[r * k + c] * x[c];
        }
    }
    for c in (0..k).rev() {
        for j in c + 1..k {
            x[c] -= a[c * k + j] * x[j];
        }
        x[c] /= a[c * k + c];
    }
}
