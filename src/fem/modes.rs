//! Linearised modes of the finite-element ribbon about its static equilibrium (no climbers):
//! M q̈ + G q̇ + K q = 0 over the free node coordinates, M the lumped masses, K the exact
//! stiffness −∂f/∂r of the equilibrium (elastic, geometric and the potential's Hessian), G the
//! Coriolis matrix 2 M Ω× (in plane only). Solved by [`crate::linear_modes`]: dense to its
//! limits, shift-invert Lanczos / Arnoldi on the band matrices beyond.

use super::FemModel;
use crate::linear_modes::{gyroscopic_modes, undamped_modes, BandMatrix, ModesError, ModesOptions};
use crate::model::LibrationMode;
use nalgebra::Complex;

/// Which coordinates a modal analysis keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModePlane {
    /// x and y (e_v, e_h) of every free node: longitudinal, lateral and pendulum modes.
    InPlane,
    /// z (along Earth's axis) of every free node: needs a 3-D model.
    OutOfPlane,
}

/// Frequencies (per τ, ascending) of the lowest `nev` modes, each with its shape over the
/// kept coordinates (node-major) and the solver's residual.
#[derive(Debug, Clone)]
pub struct FemModes {
    pub frequencies: Vec<f64>,
    pub residuals: Vec<f64>,
    /// Per mode: (node index, component) of each kept coordinate and the (real part of the)
    /// shape there.
    pub coordinates: Vec<(usize, usize)>,
    pub shapes: Vec<Vec<f64>>,
    /// The complex shapes of a gyroscopic (Coriolis) problem, per mode; empty otherwise.
    pub complex_shapes: Vec<Vec<Complex<f64>>>,
    pub method: &'static str,
}

impl FemModel {
    /// The lowest `nev` modes about the equilibrium state `eq` in `plane`, with the Coriolis
    /// coupling when `coriolis` (in plane only).
    pub fn modes(
        &mut self,
        eq: &[f64],
        plane: ModePlane,
        coriolis: bool,
        nev: usize,
    ) -> Result<FemModes, ModesError> {
        let opts = ModesOptions {
            nev,
            ..ModesOptions::default()
        };
        self.modes_with(eq, plane, coriolis, &opts)
    }

    /// As [`FemModel::modes`] with the eigensolver's settings (number of modes, method,
    /// shift: a negative shift finds a mobile base's rigid-body mode).
    pub fn modes_with(
        &mut self,
        eq: &[f64],
        plane: ModePlane,
        coriolis: bool,
        opts: &ModesOptions,
    ) -> Result<FemModes, ModesError> {
        let d = self.d;
        let comps: &[usize] = match plane {
            ModePlane::InPlane => &[0, 1],
            ModePlane::OutOfPlane if d == 3 => &[2],
            ModePlane::OutOfPlane => {
                return Err(ModesError::Input(
                    "out-of-plane modes need finite_element.out_of_plane = true".into(),
                ))
            }
        };
        // Parked climbers do not enter: the bare ribbon's modes.
        let climbers = std::mem::take(&mut self.work.cl);
        let sb = self.stiffness_band();
        let mut full = BandMatrix::zeros(self.nodes() * d, sb, sb);
        self.stiffness(eq, &mut full);
        self.work.cl = climbers;
        let coords: Vec<(usize, usize)> = (0..self.nodes())
            .flat_map(|i| comps.iter().map(move |&c| (i, c)))
            .filter(|&(i, c)| self.is_free(i, c))
            .collect();
        let n = coords.len();
        let bw = 2 * comps.len() - 1;
        let mut k = BandMatrix::zeros(n, bw, bw);
        for p in 0..n {
            for q in p.saturating_sub(bw)..(p + bw + 1).min(n) {
                let (i, a) = coords[p];
                let (j, b) = coords[q];
                let (r, c) = (i * d + a, j * d + b);
                if full.in_band(r, c) {
                    k.set(p, q, full.get(r, c));
                }
            }
        }
        let m_diag: Vec<f64> = coords.iter().map(|&(i, _)| self.mass[i]).collect();
        let m = BandMatrix::diagonal(&m_diag);
        let out = if coriolis && plane == ModePlane::InPlane {
            // G q̇ = 2 m Ω×q̇ = 2m (−ẏ, ẋ): G_xy = −2m, G_yx = 2m.
            let mut g = BandMatrix::zeros(n, bw, bw);
            for p in 0..n {
                let (i, a) = coords[p];
                if a == 0 && p + 1 < n && coords[p + 1] == (i, 1) {
                    g.set(p, p + 1, -2.0 * self.mass[i]);
                    g.set(p + 1, p, 2.0 * self.mass[i]);
                }
            }
            let r = gyroscopic_modes(&m, &g, &k, opts)?;
            FemModes {
                frequencies: r.modes.iter().map(|x| x.omega).collect(),
                residuals: r.modes.iter().map(|x| x.residual).collect(),
                shapes: r
                    .modes
                    .iter()
                    .map(|x| x.shape.iter().map(|c| c.re).collect())
                    .collect(),
                complex_shapes: r.modes.iter().map(|x| x.shape.clone()).collect(),
                coordinates: coords,
                method: r.method,
            }
        } else {
            let r = undamped_modes(&m, &k, opts)?;
            FemModes {
                frequencies: r.modes.iter().map(|x| x.omega).collect(),
                residuals: r.modes.iter().map(|x| x.residual).collect(),
                shapes: r.modes.iter().map(|x| x.shape.clone()).collect(),
                complex_shapes: Vec::new(),
                coordinates: coords,
                method: r.method,
            }
        };
        Ok(out)
    }
}

/// M, G, K of the in-plane problem over the free coordinates (node-major) with the
/// climbers parked where `work.cl` holds them: what [`FemModel::libration_mode_banded`]
/// solves.
struct InPlaneMatrices {
    coords: Vec<(usize, usize)>,
    m: BandMatrix,
    g: BandMatrix,
    k: BandMatrix,
}

impl FemModel {
    /// [`InPlaneMatrices`] at the equilibrium `eq`: K = −∂f/∂r with the climbers' terms
    /// ([`FemModel::stiffness`]), M the lumped node masses plus each climber's
    /// m_e w_i w_j over its kernel nodes (as the right-hand side couples them), G = 2 M Ω×.
    fn in_plane_matrices(&self, eq: &[f64]) -> InPlaneMatrices {
        let d = self.d;
        let sb = self.stiffness_band();
        let mut full = BandMatrix::zeros(self.nodes() * d, sb, sb);
        self.stiffness(eq, &mut full);
        let coords: Vec<(usize, usize)> = (0..self.nodes())
            .flat_map(|i| [0, 1].into_iter().map(move |c| (i, c)))
            .filter(|&(i, c)| self.is_free(i, c))
            .collect();
        let n = coords.len();
        let mut index = vec![None; self.nodes() * d];
        for (p, &(i, a)) in coords.iter().enumerate() {
            index[i * d + a] = Some(p);
        }
        let span = if self.work.cl.is_empty() {
            2
        } else {
            self.kernel_nodes().max(2)
        };
        let bw = 2 * span - 1;
        let mut k = BandMatrix::zeros(n, bw, bw);
        for p in 0..n {
            for q in p.saturating_sub(bw)..(p + bw + 1).min(n) {
                let ((i, a), (j, b)) = (coords[p], coords[q]);
                let (r, c) = (i * d + a, j * d + b);
                if full.in_band(r, c) {
                    k.set(p, q, full.get(r, c));
                }
            }
        }
        // The scalar mass coupling of nodes (i, j), then M and G = 2 M Ω× per component.
        let mut pairs: Vec<(usize, usize, f64)> =
            (0..self.nodes()).map(|i| (i, i, self.mass[i])).collect();
        for (kk, at) in self.work.cl.iter().enumerate() {
            for (ni, wi, _, _) in at.nodes() {
                for (nj, wj, _, _) in at.nodes() {
                    pairs.push((ni, nj, self.me[kk] * wi * wj));
                }
            }
        }
        let mut m = BandMatrix::zeros(n, bw, bw);
        let mut g = BandMatrix::zeros(n, bw, bw);
        for (i, j, mass) in pairs {
            for a in 0..2 {
                if let (Some(p), Some(q)) = (index[i * d + a], index[j * d + a]) {
                    m.add(p, q, mass);
                }
            }
            // G_xy = −2m, G_yx = 2m: (G q̇)_x = −2m ẏ, (G q̇)_y = 2m ẋ.
            if let (Some(px), Some(qy)) = (index[i * d], index[j * d + 1]) {
                g.add(px, qy, -2.0 * mass);
            }
            if let (Some(py), Some(qx)) = (index[i * d + 1], index[j * d]) {
                g.add(py, qx, 2.0 * mass);
            }
        }
        InPlaneMatrices { coords, m, g, k }
    }

    /// The libration mode for meshes too large for the dense linearisation
    /// ([`crate::model::libration::MAX_DENSE_DIM`]): the lowest in-plane mode of
    /// M q̈ + G q̇ + K q = 0 ([`gyroscopic_modes`], shift-invert on the band matrices; the
    /// parked climbers' masses and potential terms in M, G, K) about the static equilibrium
    /// with the climbers parked at τ; damping is left out.
    ///
    /// First-order form z = (q, q̇): the right eigenvector is v = (x, λx) for
    /// (λ²M + λG + K) x = 0. With M, K symmetric and G skew, yᵀ(λ²M + λG + K) = 0 holds for
    /// y = x̄ (λ = iω), and the left eigenvector of the first-order matrix
    /// [[0, I], [−M⁻¹K, −M⁻¹G]] is w = ((λM − G) y, M y): wᵀ A = λ wᵀ, wᵀ v = yᵀ(2λM + G) x.
    pub fn libration_mode_banded(&mut self, tau: f64, source: String) -> Option<LibrationMode> {
        let (eq, _) = self.equilibrium_at(tau).ok()?;
        let mats = self.in_plane_matrices(&eq);
        let opts = ModesOptions {
            nev: 1,
            ..ModesOptions::default()
        };
        let modes = gyroscopic_modes(&mats.m, &mats.g, &mats.k, &opts).ok()?;
        let mode = modes.modes.first()?;
        let (w, x) = (mode.omega, &mode.shape);
        if w.is_nan() || w <= 0.0 {
            return None;
        }
        let lambda = Complex::new(0.0, w);
        let (d, b) = (self.d, self.block());
        let zero = Complex::new(0.0, 0.0);
        let dim = crate::solver::OdeSystem::dim(self);
        let (mut right, mut left) = (vec![zero; dim], vec![zero; dim]);
        // M y and G y for y = x̄, real and imaginary parts apart.
        let n = x.len();
        let (yr, yi): (Vec<f64>, Vec<f64>) = x.iter().map(|c| (c.re, -c.im)).unzip();
        let mul = |a: &BandMatrix, v: &[f64]| {
            let mut out = vec![0.0; n];
            a.mul_vec(v, &mut out);
            out
        };
        let (my_r, my_i, gy_r, gy_i) = (
            mul(&mats.m, &yr),
            mul(&mats.m, &yi),
            mul(&mats.g, &yr),
            mul(&mats.g, &yi),
        );
        for (p, &(i, a)) in mats.coords.iter().enumerate() {
            let my = Complex::new(my_r[p], my_i[p]);
            let gy = Complex::new(gy_r[p], gy_i[p]);
            right[i * b + a] = x[p];
            right[i * b + d + a] = lambda * x[p];
            left[i * b + a] = lambda * my - gy;
            left[i * b + d + a] = my;
        }
        let va = crate::model::libration::alpha_component(self, &eq, &right);
        if !(va.norm().is_finite() && va.norm() != 0.0) {
            return None;
        }
        right.iter_mut().for_each(|v| *v /= va);
        let uv: Complex<f64> = left.iter().zip(&right).map(|(u, v)| u * v).sum();
        if !(uv.norm().is_finite() && uv.norm() != 0.0) {
            return None;
        }
        left.iter_mut().for_each(|u| *u /= uv);
        Some(LibrationMode {
            frequency: w,
            decay_rate: 0.0,
            source,
            equilibrium: eq,
            right,
            left,
        })
    }
}
