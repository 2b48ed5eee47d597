//! Aerodynamic loads on the finite-element ribbon (thesis §3.4, the `[aerodynamics]` table the
//! rigid and elastic models read): the one force law of the crate
//! ([`AeroForceModel::element_force`]) on every material point of the elements inside the
//! atmosphere, with the element's own tangent and the relative wind from the nodes' velocities,
//! distributed to the element's two nodes by its linear shape functions (a consistent load
//! vector, inside the band).
//!
//! Quadrature. The density e^{−h/H} varies on the scale height H ≈ 7 km while an element of a
//! uniform 1,000-element mesh is 100 km long, so the element's own 4 Gauss points would miss it.
//! The loads are integrated instead over material panels of a quarter scale height from the
//! base to the atmosphere's top (8 Gauss points each, the elastic model's rule, converged to
//! ~1e-13 in `aero::tests`), each panel split at the mesh nodes so that every point lies in one
//! element: ~57 panels, ~460 points whatever the mesh. The material range is h_atm/L0 (above
//! the design's h_atm/(1 + ε0) L0, with margin for a tilted ribbon); points whose deformed
//! altitude exceeds h_atm carry nothing (e^{−h_atm/H} ≈ 7e−7 of ρ0 there).
//!
//! Relative wind. The frame is Earth-fixed, so the atmosphere is at rest in it and
//! v_rel = v_w e_h − ṙ (Eq. 3.25 with v_atm cancelling the frame's rotation), e_h = e_y the
//! base's eastward direction (the rigid and elastic models' wind direction).
//!
//! Direction. In the plane the ribbon's normal is n = e_z × t (t the element's unit tangent),
//! as in the elastic model. In 3-D the ribbon's width is taken along e_z: n = e_z × t/|e_z × t|
//! and the load (normal and tangential parts of the force law) acts in the plane of n and t;
//! the spanwise component of v_rel (along the width) carries no load, as for a flat plate.
//!
//! Jacobian. The law is written once, generic over [`Real`]: on `f64` for the right-hand side
//! and on forward-mode dual numbers (over the element's 4d positions and velocities) for its
//! exact Jacobian, assembled element by element into the band (nodes a and b of each element).
//!
//! Power. With no wind v_rel = −ṙ and every force law of [`AeroForceModel`] does negative
//! work: F·ṙ = −(f_n v_n + f_t v_t) = −½ C_D ρ v_n² |v_rel| da for the thesis's law and the
//! drag-only one, −½ C_D ρ |v_n|³ da for the cross-flow one, so the Jacobi integral decreases
//! (tested in tests/fem_physics.rs).

use super::FemModel;
use crate::ad::Real;
use crate::aero::AeroParams;
use crate::quadrature::GaussLegendre;
use num_dual::DualSVec64;

/// One quadrature point of the aerodynamic loads: element, N_a there, material weight (over L0).
#[derive(Debug, Clone, Copy)]
struct AeroPoint {
    e: usize,
    na: f64,
    w: f64,
}

/// The aerodynamic loads of a finite-element ribbon: parameters and quadrature points (sorted by
/// element).
#[derive(Debug, Clone)]
pub struct FemAero {
    pub params: AeroParams,
    points: Vec<AeroPoint>,
}

/// Gauss points per panel and panels per scale height of the loads' quadrature.
const POINTS_PER_PANEL: usize = 8;
const PANELS_PER_SCALE_HEIGHT: f64 = 4.0;

impl FemAero {
    /// The quadrature of `params` on the mesh `xi` (fractions of L0) of a ribbon of unstretched
    /// length `l0` (m).
    pub fn new(params: AeroParams, xi: &[f64], l0: f64) -> Self {
        let top = (params.top_altitude_m / l0).min(1.0);
        let panels = (params.top_altitude_m * PANELS_PER_SCALE_HEIGHT / params.scale_height_m)
            .ceil()
            .max(1.0) as usize;
        let mut edges: Vec<f64> = (0..=panels)
            .map(|p| top * p as f64 / panels as f64)
            .collect();
        edges.extend(xi.iter().copied().filter(|&x| x > 0.0 && x < top));
        edges.sort_by(f64::total_cmp);
        edges.dedup_by(|a, b| (*a - *b).abs() <= 1e-15);
        let rule = GaussLegendre::new(POINTS_PER_PANEL);
        let mut points = Vec::new();
        let mut e = 0;
        for pair in edges.windows(2) {
            let mid = 0.5 * (pair[0] + pair[1]);
            while e + 2 < xi.len() && xi[e + 1] <= mid {
                e += 1;
            }
            let h = xi[e + 1] - xi[e];
            for (x, w) in rule.composite(pair, 1) {
                points.push(AeroPoint {
                    e,
                    na: (xi[e + 1] - x) / h,
                    w,
                });
            }
        }
        Self { params, points }
    }

    /// Number of quadrature points.
    pub fn points(&self) -> usize {
        self.points.len()
    }
}

impl FemModel {
    /// The aerodynamic force (model units) at quadrature point `p` for the element's node
    /// positions and velocities `x` = [r_a, r_b, v_a, v_b] (d components each, model units),
    /// eastward wind `wind` (m/s); `None` above the atmosphere or in still air.
    fn aero_point_force<D: Real>(
        &self,
        a: &AeroParams,
        wind: f64,
        p: &AeroPoint,
        x: &[D],
    ) -> Option<[D; 3]> {
        let d = self.d;
        let zero = D::from(0.0);
        let (na, nb) = (p.na, 1.0 - p.na);
        let mut r = [zero; 3];
        let mut v = [zero; 3];
        let mut dr = [zero; 3];
        for c in 0..d {
            r[c] = x[c] * na + x[d + c] * nb;
            v[c] = x[2 * d + c] * na + x[3 * d + c] * nb;
            dr[c] = x[d + c] - x[c];
        }
        let rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let alt = (rn - self.r_l) * self.l0;
        if alt.re() > a.top_altitude_m {
            return None;
        }
        let rho = (alt * (-1.0 / a.scale_height_m)).exp() * a.sea_level_density_kg_m3;
        let len = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
        let t = [dr[0] / len, dr[1] / len, dr[2] / len];
        let tp = (t[0] * t[0] + t[1] * t[1]).sqrt();
        if tp.re() == 0.0 {
            return None;
        }
        let n = [-t[1] / tp, t[0] / tp, zero];
        let v0 = self.l0 * self.omega;
        let vrel = [v[0] * (-v0), v[1] * (-v0) + wind, v[2] * (-v0)];
        let vn = vrel[0] * n[0] + vrel[1] * n[1];
        let vt = vrel[0] * t[0] + vrel[1] * t[1] + vrel[2] * t[2];
        if (vn * vn + vt * vt).re() == 0.0 {
            return None;
        }
        // Exposed area: b_eff × the stretched length of the material panel.
        let da = len * (p.w / self.l0e[p.e] * self.l0 * a.effective_width_m);
        let (f_n, f_t) = a
            .force_model
            .element_force(rho, a.drag_coefficient, da, vn, vt);
        let scale = 1.0 / (self.m_s * self.omega * self.omega * self.l0);
        Some([
            (f_n * n[0] + f_t * t[0]) * scale,
            (f_n * n[1] + f_t * t[1]) * scale,
            (f_n * n[2] + f_t * t[2]) * scale,
        ])
    }

    /// Eastward wind (m/s) at τ.
    fn wind_at_tau(&self, a: &AeroParams, tau: f64) -> f64 {
        a.wind_at(tau / self.omega)
    }

    /// The element's [r_a, r_b, v_a, v_b] from state `y` into `x` (4d entries), with the
    /// velocities zeroed when `at_rest`.
    fn element_inputs(&self, e: usize, y: &[f64], at_rest: bool, x: &mut [f64; 12]) {
        let (d, b) = (self.d, self.block());
        for c in 0..d {
            x[c] = y[e * b + c];
            x[d + c] = y[(e + 1) * b + c];
            x[2 * d + c] = if at_rest { 0.0 } else { y[e * b + d + c] };
            x[3 * d + c] = if at_rest { 0.0 } else { y[(e + 1) * b + d + c] };
        }
    }

    /// Adds the aerodynamic nodal loads at (τ, y) to `work.force` (nothing without
    /// `[aerodynamics]`); velocities ignored (the body at rest in the wind) when `at_rest`.
    pub(super) fn add_aero_forces(&mut self, tau: f64, y: &[f64], at_rest: bool) {
        let Some(aero) = self.aero.take() else {
            return;
        };
        let a = &aero.params;
        let wind = self.wind_at_tau(a, tau);
        let d = self.d;
        let mut x = [0.0; 12];
        let mut last = usize::MAX;
        for p in &aero.points {
            if p.e != last {
                self.element_inputs(p.e, y, at_rest, &mut x);
                last = p.e;
            }
            if let Some(f) = self.aero_point_force(a, wind, p, &x[..4 * d]) {
                for c in 0..d {
                    self.work.force[p.e * d + c] += p.na * f[c];
                    self.work.force[(p.e + 1) * d + c] += (1.0 - p.na) * f[c];
                }
            }
        }
        self.aero = Some(aero);
    }

    /// Calls `visit(e, block)` for every element with aerodynamic loads at (τ, y), `block[i][k]`
    /// the derivative of nodal load i (node a's d components, then node b's) with respect to
    /// the element's input k ([r_a, r_b, v_a, v_b], d each), model units; at rest (velocity
    /// columns zero, velocities ignored) when `at_rest`.
    pub(super) fn aero_element_jacobians(
        &self,
        tau: f64,
        y: &[f64],
        at_rest: bool,
        mut visit: impl FnMut(usize, &[[f64; 12]; 6]),
    ) {
        let Some(aero) = &self.aero else {
            return;
        };
        let a = &aero.params;
        let wind = self.wind_at_tau(a, tau);
        let d = self.d;
        let mut block = [[0.0; 12]; 6];
        let mut x = [0.0; 12];
        let mut current = usize::MAX;
        for p in &aero.points {
            if p.e != current {
                if current != usize::MAX {
                    visit(current, &block);
                }
                current = p.e;
                block = [[0.0; 12]; 6];
                self.element_inputs(p.e, y, at_rest, &mut x);
            }
            let mut g = [[0.0; 12]; 3];
            let found = if d == 2 {
                self.aero_point_gradient::<8>(a, wind, p, &x, &mut g)
            } else {
                self.aero_point_gradient::<12>(a, wind, p, &x, &mut g)
            };
            if !found {
                continue;
            }
            for c in 0..d {
                for k in 0..4 * d {
                    block[c][k] += p.na * g[c][k];
                    block[d + c][k] += (1.0 - p.na) * g[c][k];
                }
            }
        }
        if current != usize::MAX {
            visit(current, &block);
        }
    }

    /// ∂F/∂x of [`aero_point_force`](Self::aero_point_force) by forward-mode duals over the
    /// element's N = 4d inputs, into `g` (rows: force components); false where the point
    /// carries no load.
    fn aero_point_gradient<const N: usize>(
        &self,
        a: &AeroParams,
        wind: f64,
        p: &AeroPoint,
        x: &[f64; 12],
        g: &mut [[f64; 12]; 3],
    ) -> bool {
        let mut xd = [DualSVec64::<N>::from(0.0); N];
        for (k, v) in xd.iter_mut().enumerate() {
            *v = DualSVec64::<N>::from(x[k]).derivative(k);
        }
        let Some(f) = self.aero_point_force(a, wind, p, &xd) else {
            return false;
        };
        for c in 0..self.d {
            let eps = f[c].eps.unwrap_generic(nalgebra::Const::<N>, nalgebra::U1);
            for k in 0..N {
                g[c][k] = eps[k];
            }
        }
        true
    }

    /// The aerodynamic loads' ∂f/∂r and ∂f/∂v at (τ, y), entry by entry into
    /// `sink(row, col, vel, value)` as [`force_jacobian`](FemModel::force_jacobian) (every
    /// entry on the element's two nodes: inside the band).
    pub(super) fn aero_jacobian<S: FnMut(usize, usize, bool, f64)>(
        &self,
        tau: f64,
        y: &[f64],
        sink: &mut S,
    ) {
        let d = self.d;
        self.aero_element_jacobians(tau, y, false, |e, block| {
            for (i, row) in block.iter().enumerate().take(2 * d) {
                let (node, r) = (e + i / d, i % d);
                for (k, v) in row.iter().enumerate().take(4 * d) {
                    if *v == 0.0 {
                        continue;
                    }
                    let (part, c) = (k / d, k % d);
                    let col_node = e + part % 2;
                    sink(node * d + r, col_node * d + c, part >= 2, *v);
                }
            }
        });
    }
}

impl FemModel {
    /// The static equilibrium at rest in the wind of τ (climbers parked where they are at τ),
    /// by Newton's method on the exact stiffness K − ∂f_aero/∂r from the state `start`: the
    /// state (velocities zero) and the Newton iterations. Without `[aerodynamics]` it is the
    /// plain equilibrium.
    pub fn wind_equilibrium(
        &mut self,
        tau: f64,
        start: &[f64],
    ) -> Result<(Vec<f64>, usize), String> {
        self.set_time(tau);
        for at in &mut self.work.cl {
            at.wp = [0.0; super::MAX_KERNEL_NODES];
            at.wpp = [0.0; super::MAX_KERNEL_NODES];
        }
        let (d, b, nn) = (self.d, self.block(), self.nodes());
        let mut y = start.to_vec();
        for i in 0..nn {
            for c in 0..d {
                y[i * b + d + c] = 0.0;
            }
        }
        let bw = self.stiffness_band();
        let mut k = crate::linear_modes::BandMatrix::zeros(nn * d, bw, bw);
        let mut f = vec![0.0; nn * d];
        for it in 1..=100 {
            self.forces(&y);
            self.add_aero_forces(tau, &y, true);
            for i in 0..nn {
                for c in 0..d {
                    f[i * d + c] = if self.is_free(i, c) {
                        self.work.force[i * d + c]
                    } else {
                        0.0
                    };
                }
            }
            self.stiffness(&y, &mut k);
            self.aero_element_jacobians(tau, &y, true, |e, block| {
                for (i, row) in block.iter().enumerate().take(2 * d) {
                    let (node, r) = (e + i / d, i % d);
                    if !self.is_free(node, r) {
                        continue;
                    }
                    for (kk, v) in row.iter().enumerate().take(2 * d) {
                        let (col_node, c) = (e + kk / d, kk % d);
                        if self.is_free(col_node, c) {
                            k.add(node * d + r, col_node * d + c, -v);
                        }
                    }
                }
            });
            let lu = k
                .lu()
                .map_err(|m| format!("the stiffness in the wind is singular ({m})"))?;
            lu.solve_in_place(&mut f);
            let step = self.newton_update(&mut y, &f);
            if !step.is_finite() {
                break;
            }
            if step < 1e-14 {
                return Ok((y, it));
            }
        }
        Err("Newton's method on the equilibrium in the wind did not converge".into())
    }
}
