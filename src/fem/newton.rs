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
//! over the `nodes × d` velocity unknowns, with the half-bandwidth of the stiffness
//! (2d − 1, 3d − 1 with climbers) instead of the full state's 5/7 (13/15 with a climber's
//! Woodbury coupling) over twice the unknowns: a band LU about 15× cheaper, cheap enough to
//! refresh the Jacobian and the factors at every Newton system. No M⁻¹ is formed. A held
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
    /// ∂f/∂r and ∂f/∂v (`nodes × d`, half band `stiffness_band`).
    fr: BandMatrix,
    fv: BandMatrix,
    /// M on the free components (held rows and columns zero).
    mass: BandMatrix,
    /// M − γ F_v − γ² F_r on the free components, identity on the held ones, and its LU.
    k: BandMatrix,
    lu: BandLu,
    gamma: f64,
    br: Vec<f64>,
    bv: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
}

impl NewtonWork {
    fn new(n: usize, band: usize) -> Self {
        let k = BandMatrix::zeros(n, band, band);
        Self {
            fr: k.clone(),
            fv: k.clone(),
            mass: k.clone(),
            lu: k.lu_storage(),
            k,
            gamma: 0.0,
            br: vec![0.0; n],
            bv: vec![0.0; n],
            t1: vec![0.0; n],
            t2: vec![0.0; n],
        }
    }
}

impl FemModel {
    /// Evaluates F_r, F_v and M at (τ, y) and factors M − γ F_v − γ² F_r.
    pub(super) fn setup_newton(
        &mut self,
        tau: f64,
        y: &[f64],
        gamma: f64,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let d = self.d;
        let n = self.nodes() * d;
        let band = self.stiffness_band().min(n.saturating_sub(1));
        let mut w = match self.newton.take() {
            Some(w) if w.k.dim() == n && w.k.lower() == band => w,
            _ => Box::new(NewtonWork::new(n, band)),
        };
        w.fr.fill_zero();
        w.fv.fill_zero();
        {
            let (fr, fv) = (&mut w.fr, &mut w.fv);
            self.force_jacobian(tau, y, &mut |row, col, vel, v| {
                if vel {
                    fv.add(row, col, v);
                } else {
                    fr.add(row, col, v);
                }
            });
        }
        let free = |i: usize| self.inv_mass[i] != 0.0;
        w.mass.fill_zero();
        for i in 0..n {
            if free(i) {
                w.mass.set(i, i, self.mass[i / d]);
            }
        }
        for (k, at) in self.work.cl.iter().enumerate() {
            for (i, wi, _, _) in at.nodes() {
                for (j, wj, _, _) in at.nodes() {
                    for c in 0..d {
                        let (ri, rj) = (i * d + c, j * d + c);
                        if wi * wj != 0.0 && free(ri) && free(rj) {
                            w.mass.add(ri, rj, self.me[k] * wi * wj);
                        }
                    }
                }
            }
        }
        w.k.set_combination(&[(1.0, &w.mass), (-gamma, &w.fv), (-gamma * gamma, &w.fr)]);
        for i in (0..n).filter(|&i| !free(i)) {
            w.k.set_identity_row_col(i);
        }
        w.gamma = gamma;
        let factored = w.k.lu_into(&mut w.lu);
        self.newton = Some(w);
        factored.map_err(|e| {
            ModelError::recoverable(format!(
                "the reduced Newton matrix M − γ∂f/∂v − γ²∂f/∂r at τ = {tau} (γ = {gamma}) is \
                 singular ({e})"
            ))
        })
    }

    /// Overwrites `b` with `(I − γJ)⁻¹ b` by the factors of the last
    /// [`setup_newton`](Self::setup_newton).
    pub(super) fn solve_newton(&mut self, b: &mut [f64]) -> Result<(), ModelError> {
        let d = self.d;
        let bl = 2 * d;
        let inv_mass = &self.inv_mass;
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
        for i in 0..n {
            let (node, c) = (i / d, i % d);
            w.br[i] = b[node * bl + c];
            w.bv[i] = b[node * bl + d + c];
        }
        let gamma = w.gamma;
        w.mass.mul_vec(&w.bv, &mut w.t1);
        w.fr.mul_vec(&w.br, &mut w.t2);
        for i in 0..n {
            if inv_mass[i] != 0.0 {
                w.t1[i] += gamma * w.t2[i];
            } else {
                w.t1[i] = w.bv[i];
            }
        }
        let band = w.k.lower();
        for j in (0..n).filter(|&j| inv_mass[j] == 0.0) {
            for i in j.saturating_sub(band)..=(j + band).min(n - 1) {
                if inv_mass[i] != 0.0 {
                    w.t1[i] += gamma * w.fv.get(i, j) * w.bv[j];
                }
            }
        }
        w.lu.solve_in_place(&mut w.t1);
        for i in 0..n {
            let (node, c) = (i / d, i % d);
            let xv = w.t1[i];
            b[node * bl + d + c] = xv;
            b[node * bl + c] = if inv_mass[i] != 0.0 {
                w.br[i] + gamma * xv
            } else {
                w.br[i]
            };
        }
        Ok(())
    }
}
