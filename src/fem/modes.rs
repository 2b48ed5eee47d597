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

impl FemModel {
    /// The libration mode for meshes too large for the dense linearisation
    /// ([`crate::model::libration::MAX_DENSE_DIM`]): the lowest in-plane mode of
    /// M q̈ + G q̇ + K q = 0 (shift-invert on the band matrices; the parked climbers' masses do
    /// not enter M, G, K, as in [`FemModel::modes`]) about the static equilibrium with the
    /// climbers parked at τ.
    ///
    /// First-order form z = (q, q̇): the right eigenvector is v = (x, λx) for
    /// (λ²M + λG + K) x = 0. With M, K symmetric and G skew, yᵀ(λ²M + λG + K) = 0 holds for
    /// y = x̄ (λ = iω), and the left eigenvector of the first-order matrix
    /// [[0, I], [−M⁻¹K, −M⁻¹G]] is w = ((λM − G) y, M y): wᵀ A = λ wᵀ, wᵀ v = yᵀ(2λM + G) x.
    pub fn libration_mode_banded(&mut self, tau: f64, source: String) -> Option<LibrationMode> {
        let (eq, _) = self.equilibrium_at(tau).ok()?;
        let modes = self.modes(&eq, ModePlane::InPlane, true, 1).ok()?;
        let (w, x) = (*modes.frequencies.first()?, modes.complex_shapes.first()?);
        if !(w > 0.0) {
            return None;
        }
        let lambda = Complex::new(0.0, w);
        let (d, b) = (self.d, self.block());
        let zero = Complex::new(0.0, 0.0);
        let dim = crate::solver::OdeSystem::dim(self);
        let (mut right, mut left) = (vec![zero; dim], vec![zero; dim]);
        let coords = &modes.coordinates;
        for (p, &(i, a)) in coords.iter().enumerate() {
            right[i * b + a] = x[p];
            right[i * b + d + a] = lambda * x[p];
            // (G y) at (i, a): G_xy = −2m, G_yx = 2m where both of the node's coordinates
            // are free (as assembled in `modes_with`).
            let m = self.mass[i];
            let gy = match a {
                0 if coords.get(p + 1) == Some(&(i, 1)) => -2.0 * m * x[p + 1].conj(),
                1 if p > 0 && coords[p - 1] == (i, 0) => 2.0 * m * x[p - 1].conj(),
                _ => zero,
            };
            left[i * b + a] = lambda * m * x[p].conj() - gy;
            left[i * b + d + a] = m * x[p].conj();
        }
        let va = crate::model::libration::alpha_component(self, &eq, &right);
        if !(va.norm() > 0.0) {
            return None;
        }
        right.iter_mut().for_each(|v| *v /= va);
        let uv: Complex<f64> = left.iter().zip(&right).map(|(u, v)| u * v).sum();
        if !(uv.norm() > 0.0) {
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
