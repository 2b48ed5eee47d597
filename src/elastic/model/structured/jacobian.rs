//! The exact Jacobian of the structured evaluation: ∂R(q, q', 0)/∂(q, q') of the ribbon,
//! the counterweight and the climbers, and ∂(M(q) z)/∂q.

use super::{lateral, lateral2, tn, ModalWork, Part};
use crate::elastic::model::ElasticModel;
use nalgebra::{DMatrix, DVector, DVectorView};

impl ElasticModel {
    /// Adds ∂(M(q) z)/∂q (fixed z) to the q-columns of `d` (n × 2n): ribbon, counterweight
    /// and climbers.
    pub(in crate::elastic::model) fn add_mass_derivative(
        &self,
        w: &mut ModalWork,
        q: &[f64],
        z: &[f64],
        d: &mut DMatrix<f64>,
    ) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let md = &self.modal;
        let a = DVectorView::from_slice(&q[1..1 + na], na);
        let b = DVectorView::from_slice(&q[1 + na..1 + na + nl], nl);
        let za = DVectorView::from_slice(&z[1..1 + na], na);
        let zb = DVectorView::from_slice(&z[1 + na..1 + na + nl], nl);
        let z0 = z[0];
        // Row α, columns A: 2 z0 (Σ m ξ φ + Mφφ A) + Mφψ z_B.
        w.t_na.gemv(2.0 * z0, &md.m_pp, &a, 0.0);
        w.t_na.axpy(2.0 * z0, &md.m_pxi, 1.0);
        w.t_na.gemv(1.0, &md.m_ps, &zb, 1.0);
        for k in 0..na {
            d[(0, 1 + k)] += w.t_na[k];
        }
        // Row α, columns B: 2 z0 Mψψ B − Mψφ z_A.
        w.t_nl.gemv(2.0 * z0, &md.m_ss, &b, 0.0);
        w.t_nl.gemv(-1.0, &md.m_sp, &za, 1.0);
        for k in 0..nl {
            d[(0, 1 + na + k)] += w.t_nl[k];
        }
        // Rows A, columns B: −z0 Mφψ; rows B, columns A: z0 Mψφ.
        for i in 0..na {
            for j in 0..nl {
                d[(1 + i, 1 + na + j)] -= z0 * md.m_ps[(i, j)];
                d[(1 + na + j, 1 + i)] += z0 * md.m_ps[(i, j)];
            }
        }
        for (k, &me) in self.me.iter().enumerate() {
            let xi = self.work.kin[k][0];
            let cb = &self.work.climbers[k];
            let (mut u, mut v, mut pza, mut szb) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..na {
                u += q[1 + i] * cb.phi[i];
                pza += z[1 + i] * cb.phi[i];
            }
            for j in 0..nl {
                let s = lateral(cb, j).0;
                v += q[1 + na + j] * s;
                szb += z[1 + na + j] * s;
            }
            let x = xi + u;
            for i in 0..na {
                let phi = cb.phi[i];
                d[(0, 1 + i)] += me * (2.0 * z0 * x * phi + phi * szb);
            }
            for j in 0..nl {
                let s = lateral(cb, j).0;
                d[(0, 1 + na + j)] += me * (2.0 * z0 * v * s - s * pza);
                for i in 0..na {
                    let phi = cb.phi[i];
                    d[(1 + i, 1 + na + j)] -= me * z0 * phi * s;
                    d[(1 + na + j, 1 + i)] += me * z0 * s * phi;
                }
            }
        }
    }

    /// Adds ∂R(q, q', 0)/∂(q, q') of the ribbon and counterweight (the stiff elastic terms
    /// alone for `Part::Stiff`) to `d` (n × 2n).
    pub(in crate::elastic::model) fn add_ribbon_jacobian(
        &self,
        w: &mut ModalWork,
        q: &[f64],
        qp: &[f64],
        part: Part,
        d: &mut DMatrix<f64>,
    ) {
        let all = part == Part::All;
        self.fields(w, q, qp, all);
        let mo_a = self.ribbon_point_weights(w, q, qp, all);
        self.weighted_basis_products(w, all);
        self.add_axial_and_mixed_blocks(w, d);
        self.add_lateral_blocks(w, all, d);
        if !all {
            return;
        }
        self.add_rotation_terms(w, q, qp, mo_a, d);
    }

    /// The per-point weights of the Jacobian (gravity and rotation terms when `all`, the strain
    /// force's derivatives always) into `w`; returns the points' part of ∂R_α/∂α (gravity).
    fn ribbon_point_weights(&self, w: &mut ModalWork, q: &[f64], qp: &[f64], all: bool) -> f64 {
        let md = &self.modal;
        let damped = self.eta != 0.0;
        let eta = self.eta;
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        let rl = self.r_l;
        let mut mo_a = 0.0;
        for p in 0..md.xi.len() {
            if all {
                let m = md.mass[p];
                let x = md.xi[p] + w.u[p];
                let y = w.v[p];
                let gr = self.gravity(x, y, ca, sa);
                let (drx, dry) = (-sa * rl, -ca * rl);
                w.d_xx[p] = m * (-w1 * w1 + gr.gxx);
                w.d_xy[p] = m * gr.gxy;
                w.weights[(p, 0)] = m * (-w1 * w1 + gr.gyy);
                w.loads_x[(p, 0)] = m * (sa * rl + gr.gxx * drx + gr.gxy * dry);
                w.loads_y[(p, 0)] = m * (ca * rl + gr.gxy * drx + gr.gyy * dry);
                w.loads_x[(p, 1)] = -2.0 * w1 * m * x;
                w.loads_y[(p, 1)] = -2.0 * w1 * m * y;
                let proj = sa * x + ca * y;
                let g_a = gr.h * (gr.rx * drx + gr.ry * dry);
                w.loads_x[(p, 2)] = m * rl * (-gr.h * gr.rx * proj + (1.0 - gr.g) * sa);
                w.loads_y[(p, 2)] = m * rl * (-gr.h * gr.ry * proj + (1.0 - gr.g) * ca);
                mo_a += m * rl * (-g_a * proj + (1.0 - gr.g) * (ca * x - sa * y));
            }
            // Strain: f = c (e1, vs), c = k (ε + η ε̇)/ℓ.
            let k = md.stiffness[p];
            let e1 = 1.0 + w.us[p];
            let vs = w.vs[p];
            let len = (e1 * e1 + vs * vs).sqrt();
            let (usd, vsd) = if damped {
                (w.usd[p], w.vsd[p])
            } else {
                (0.0, 0.0)
            };
            let epsd = (e1 * usd + vs * vsd) / len;
            let sigma = len - 1.0 + eta * epsd;
            let c = k * sigma / len;
            let (l_u, l_v) = (e1 / len, vs / len);
            let sd_u = l_u + eta * (usd - epsd * l_u) / len;
            let sd_v = l_v + eta * (vsd - epsd * l_v) / len;
            let c_u = k * (sd_u / len - sigma * l_u / (len * len));
            let c_v = k * (sd_v / len - sigma * l_v / (len * len));
            let kd = k * eta / (len * len);
            w.s11[p] = c + e1 * c_u;
            // Columns of `scaled`: Φ' weighted by ∂f1/∂vs, ∂f2/∂us, ∂f/∂rates (shared).
            w.fi[p] = e1 * c_v;
            w.fj[p] = vs * c_u;
            w.gi[p] = kd * e1 * e1;
            w.gj[p] = kd * e1 * vs;
            w.weights[(p, 1)] = c + vs * c_v;
            w.weights[(p, 2)] = kd * vs * vs;
        }
        mo_a
    }

    /// The basis columns weighted by the point weights, and their column dot products with the
    /// bases (`w.mixed`, `w.long`).
    fn weighted_basis_products(&self, w: &mut ModalWork, all: bool) {
        let na = self.modes.longitudinal;
        let md = &self.modal;
        // Weighted basis columns (column-major, contiguous): [∂f2/∂us Φ', ∂f1/∂vs Φ',
        // ∂f/∂rate Φ', d_xy Φ, ∂f1/∂us Φ', ∂f1/∂u̇s Φ', d_xx Φ], then their products over the points.
        let np = md.xi.len();
        {
            let sc = w.scaled.as_mut_slice();
            let (ph, dph) = (md.phi.as_slice(), md.dphi.as_slice());
            let weight: [(&DVector<f64>, &[f64]); 7] = [
                (&w.fj, dph),
                (&w.fi, dph),
                (&w.gj, dph),
                (&w.d_xy, ph),
                (&w.s11, dph),
                (&w.gi, dph),
                (&w.d_xx, ph),
            ];
            for (blk, (f, basis)) in weight.iter().enumerate() {
                let use_it = all || !matches!(blk, 3 | 6);
                for j in 0..na {
                    let dst = &mut sc[(blk * na + j) * np..(blk * na + j + 1) * np];
                    let src = &basis[j * np..(j + 1) * np];
                    if use_it {
                        for ((o, f), b) in dst.iter_mut().zip(f.iter()).zip(src) {
                            *o = f * b;
                        }
                    } else {
                        dst.fill(0.0);
                    }
                }
            }
        }
        // Column dot products (nalgebra's GEMM takes a naive path at ≤ 5 columns, and
        // matrixmultiply's packing allocates).
        tn(&md.dpsi, &w.scaled, 0, 3 * na, &mut w.mixed, 0);
        tn(&md.psi, &w.scaled, 3 * na, na, &mut w.mixed, 3 * na);
        tn(&md.dphi, &w.scaled, 4 * na, 2 * na, &mut w.long, 0);
        tn(&md.phi, &w.scaled, 6 * na, na, &mut w.long, 2 * na);
    }

    /// Adds the longitudinal–longitudinal and longitudinal–lateral blocks from `w.long` and
    /// `w.mixed`.
    fn add_axial_and_mixed_blocks(&self, w: &ModalWork, d: &mut DMatrix<f64>) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let n = self.n;
        let damped = self.eta != 0.0;
        for i in 0..na {
            for j in 0..na {
                d[(1 + i, 1 + j)] += w.long[(i, j)] + w.long[(i, 2 * na + j)];
                if damped {
                    d[(1 + i, n + 1 + j)] += w.long[(i, na + j)];
                }
            }
        }
        for j in 0..nl {
            for i in 0..na {
                let (b_row, a_row) = (1 + na + j, 1 + i);
                let grav = w.mixed[(j, 3 * na + i)];
                // ∂R_B/∂A, ∂R_A/∂B.
                d[(b_row, 1 + i)] += w.mixed[(j, i)] + grav;
                d[(a_row, 1 + na + j)] += w.mixed[(j, na + i)] + grav;
                if damped {
                    d[(b_row, n + 1 + i)] += w.mixed[(j, 2 * na + i)];
                    d[(a_row, n + 1 + na + j)] += w.mixed[(j, 2 * na + i)];
                }
            }
        }
    }

    /// Adds the lateral–lateral blocks (and the aerodynamic mode's row and column).
    fn add_lateral_blocks(&self, w: &mut ModalWork, all: bool, d: &mut DMatrix<f64>) {
        let (na, nl, ns) = (self.modes.longitudinal, self.nl(), self.modes.lateral);
        let n = self.n;
        let md = &self.modal;
        let damped = self.eta != 0.0;
        // Lateral–lateral blocks: sines by C(m) = Σ d cos mπξ; V_a's row and column directly.
        if !all {
            w.weights.column_mut(0).fill(0.0);
        }
        if !damped {
            w.weights.column_mut(2).fill(0.0);
        }
        tn(&md.cos, &w.weights, 0, 3, &mut w.trig, 0);
        let pi2 = std::f64::consts::PI * std::f64::consts::PI;
        for j in 1..=ns {
            for k in 1..=ns {
                let (lo, hi) = (j.abs_diff(k), j + k);
                let t = &w.trig;
                let r = 1 + na + j - 1;
                let c = 1 + na + k - 1;
                let jk = (j * k) as f64 * pi2 * 0.5;
                d[(r, c)] += 0.5 * (t[(lo, 0)] - t[(hi, 0)]) + jk * (t[(lo, 1)] + t[(hi, 1)]);
                if damped {
                    d[(r, n + c)] += jk * (t[(lo, 2)] + t[(hi, 2)]);
                }
            }
        }
        if self.modes.aerodynamic {
            let ca_ = nl - 1;
            for j in 0..nl {
                let (mut kq, mut kv) = (0.0, 0.0);
                for p in 0..md.xi.len() {
                    let (s, ds) = (md.psi[(p, j)], md.dpsi[(p, j)]);
                    let (sc, dsc) = (md.psi[(p, ca_)], md.dpsi[(p, ca_)]);
                    kq += s * w.weights[(p, 0)] * sc + ds * w.weights[(p, 1)] * dsc;
                    kv += ds * w.weights[(p, 2)] * dsc;
                }
                let (r, c) = (1 + na + j, 1 + na + ca_);
                d[(r, c)] += kq;
                d[(r, n + c)] += kv;
                if j != ca_ {
                    d[(c, r)] += kq;
                    d[(c, n + r)] += kv;
                }
            }
        }
    }

    /// Adds the rotation's terms (`Part::All` only): the α and α' columns of rows A and B,
    /// Coriolis, and row α.
    fn add_rotation_terms(
        &self,
        w: &mut ModalWork,
        q: &[f64],
        qp: &[f64],
        mo_a: f64,
        d: &mut DMatrix<f64>,
    ) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let n = self.n;
        let md = &self.modal;
        let w1 = qp[0] + 1.0;
        let a = DVectorView::from_slice(&q[1..1 + na], na);
        let b = DVectorView::from_slice(&q[1 + na..1 + na + nl], nl);
        let ap = DVectorView::from_slice(&qp[1..1 + na], na);
        let bp = DVectorView::from_slice(&qp[1 + na..1 + na + nl], nl);
        // The three load projections on Φ and on Ψ, one pass each.
        tn(&md.phi, &w.loads_x, 0, 3, &mut w.proj_x, 0);
        tn(&md.psi, &w.loads_y, 0, 3, &mut w.proj_y, 0);
        // α columns of rows A and B (gravity), α' columns (centrifugal and Coriolis).
        for i in 0..na {
            d[(1 + i, 0)] += w.proj_x[(i, 0)];
        }
        for j in 0..nl {
            d[(1 + na + j, 0)] += w.proj_y[(j, 0)];
        }
        w.t_na.copy_from(&w.proj_x.column(1));
        w.t_na.gemv(-2.0, &md.m_ps, &bp, 1.0);
        w.t_nl.copy_from(&w.proj_y.column(1));
        w.t_nl.gemv(2.0, &md.m_sp, &ap, 1.0);
        for i in 0..na {
            d[(1 + i, n)] += w.t_na[i];
        }
        for j in 0..nl {
            d[(1 + na + j, n)] += w.t_nl[j];
        }
        // Coriolis: ∂R_A/∂B' = −2w1 Mφψ, ∂R_B/∂A' = 2w1 Mψφ.
        for i in 0..na {
            for j in 0..nl {
                d[(1 + i, n + 1 + na + j)] -= 2.0 * w1 * md.m_ps[(i, j)];
                d[(1 + na + j, n + 1 + i)] += 2.0 * w1 * md.m_ps[(i, j)];
            }
        }
        // Row α: gravity moments, 2w1 Σ m (x ẋ + y ẏ) and K_t.
        w.t_na.copy_from(&w.proj_x.column(2));
        w.t_na.gemv(2.0 * w1, &md.m_pp, &ap, 1.0);
        for i in 0..na {
            d[(0, 1 + i)] += w.t_na[i];
        }
        w.t_nl.copy_from(&w.proj_y.column(2));
        w.t_nl.gemv(2.0 * w1, &md.m_ss, &bp, 1.0);
        for j in 0..nl {
            d[(0, 1 + na + j)] += w.t_nl[j];
        }
        d[(0, 0)] += mo_a + self.kt;
        // ∂/∂α' = 2 Σ m (x ẋ + y ẏ); ∂/∂A' = 2w1 (Σ m ξ φ + Mφφ A); ∂/∂B' = 2w1 Mψψ B.
        w.t_na.gemv(1.0, &md.m_pp, &a, 0.0);
        w.t_na.axpy(1.0, &md.m_pxi, 1.0);
        w.t_nl.gemv(1.0, &md.m_ss, &b, 0.0);
        d[(0, n)] += 2.0 * (w.t_na.dot(&ap) + w.t_nl.dot(&bp));
        for i in 0..na {
            d[(0, n + 1 + i)] += 2.0 * w1 * w.t_na[i];
        }
        for j in 0..nl {
            d[(0, n + 1 + na + j)] += 2.0 * w1 * w.t_nl[j];
        }
    }

    /// Adds the climbers' ∂R(q, q', 0)/∂(q, q') to `d` as rank-1 terms: each climber's
    /// basis vector times the gradient of its acceleration (ai, aj), and its α row.
    pub(in crate::elastic::model) fn add_climber_jacobian(
        &self,
        w: &mut ModalWork,
        q: &[f64],
        qp: &[f64],
        d: &mut DMatrix<f64>,
    ) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let n = self.n;
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        let rl = self.r_l;
        for (k, &me) in self.me.iter().enumerate() {
            let [xi, xr, xa] = self.work.kin[k];
            let cb = &self.work.climbers[k];
            let zeros = &self.work.zeros;
            let (pt, ..) = self.point(cb, q, qp, zeros, xi, xr, xa);
            let gr = self.gravity(pt.x, pt.y, ca, sa);
            let (drx, dry) = (-sa * rl, -ca * rl);
            let ai = pt.xdd - 2.0 * w1 * pt.yd - w1 * w1 * pt.x - ca * rl + gr.g * gr.rx;
            let aj = pt.ydd + 2.0 * w1 * pt.xd - w1 * w1 * pt.y + sa * rl + gr.g * gr.ry;
            let (ai_x, ai_y) = (-w1 * w1 + gr.gxx, gr.gxy);
            let (aj_x, aj_y) = (gr.gxy, -w1 * w1 + gr.gyy);
            let (ri, rj) = (&mut w.row_i, &mut w.row_j);
            ri[0] = sa * rl + gr.gxx * drx + gr.gxy * dry;
            rj[0] = ca * rl + gr.gxy * drx + gr.gyy * dry;
            ri[n] = -2.0 * pt.yd - 2.0 * w1 * pt.x;
            rj[n] = 2.0 * pt.xd - 2.0 * w1 * pt.y;
            for i in 0..na {
                let (f, df, ddf) = (cb.phi[i], cb.dphi[i], cb.ddphi[i]);
                ri[1 + i] = ai_x * f + df * xa + ddf * xr * xr;
                ri[n + 1 + i] = 2.0 * xr * df;
                rj[1 + i] = aj_x * f + 2.0 * w1 * xr * df;
                rj[n + 1 + i] = 2.0 * w1 * f;
            }
            for j in 0..nl {
                let (s, ds) = lateral(cb, j);
                let dds = lateral2(cb, j);
                let c = 1 + na + j;
                ri[c] = ai_y * s - 2.0 * w1 * xr * ds;
                ri[n + c] = -2.0 * w1 * s;
                rj[c] = aj_y * s + ds * xa + dds * xr * xr;
                rj[n + c] = 2.0 * xr * ds;
            }
            for col in 0..2 * n {
                let mut r0 = pt.x * rj[col] - pt.y * ri[col];
                if (1..1 + na).contains(&col) {
                    r0 += aj * cb.phi[col - 1];
                } else if (1 + na..n).contains(&col) {
                    r0 -= ai * lateral(cb, col - 1 - na).0;
                }
                d[(0, col)] += me * r0;
                for i in 0..na {
                    d[(1 + i, col)] += me * cb.phi[i] * ri[col];
                }
                for j in 0..nl {
                    d[(1 + na + j, col)] += me * lateral(cb, j).0 * rj[col];
                }
            }
        }
    }
}
