//! The structured evaluation of the elastic equations (issue 10, item 3): the residual and its
//! exact Jacobian assembled from quadrature-node products instead of per-node scalar sums.
//!
//! The ribbon's mass points (quadrature nodes and the counterweight at ξ = 1) carry basis
//! matrices Φ, Φ' (points × N) and Ψ, Ψ' (points × lateral modes, Ψ = [sin kπξ, V_a]). Per call:
//!
//! - the displacements and strains at every point are GEMVs (U = Φ A, V = Ψ B, U_ξ = Φ' A, …);
//! - the inertial terms that are linear in the coordinates (Coriolis, the mass matrix's α row and
//!   the q''-terms M(q) q'') are constant modal integrals Σ m φ φᵀ, Σ m φ ψᵀ, Σ m ψ ψᵀ, Σ m ξ φ, …
//!   computed once;
//! - gravity and centrifugal loads (a 3×3 local derivative in x, y, α) and the strain with
//!   Kelvin–Voigt damping (2×2 in U_ξ, V_ξ and their rates) are per-point scalars, projected back
//!   by GEMV (residual) or weighted products Xᵀ diag(d) Y (Jacobian);
//! - the lateral–lateral blocks Σ d sin jπξ sin kπξ and Σ d j k π² cos jπξ cos kπξ come from the
//!   2M + 1 sums C(m) = Σ d cos mπξ by the product-to-sum identities (exact at every node), so
//!   they cost O(points × M), not O(points × M²);
//! - each climber adds rank-1 terms (its basis vector times the gradient of its acceleration).
//!
//! R is affine in q'': R(q, q', q'') = R(q, q', 0) + M(q) q'', so ∂R/∂y at q'' is
//! ∂R(q, q', 0)/∂y + ∂(M(q) z)/∂q at z = q''. The aerodynamic loads (few nodes near the base)
//! keep their dual-number derivative.

use super::{ElasticModel, PointBasis};
use nalgebra::{DMatrix, DVector, DVectorView};

/// Which part of R a Jacobian or residual assembles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Part {
    /// Everything (the full model).
    All,
    /// The stiff elastic terms alone (strain and Kelvin–Voigt): IMEX's implicit part.
    Stiff,
    /// Everything but the stiff elastic terms: IMEX's explicit part.
    Explicit,
}

/// Constant modal data of the ribbon's mass points (nodes, then the counterweight).
#[derive(Debug, Clone, Default)]
pub(super) struct Modal {
    xi: DVector<f64>,
    mass: DVector<f64>,
    stiffness: DVector<f64>,
    phi: DMatrix<f64>,
    dphi: DMatrix<f64>,
    psi: DMatrix<f64>,
    dpsi: DMatrix<f64>,
    /// Transposes of Φ, Φ', Ψ and Ψ' (mode × point: each point's basis values contiguous).
    phi_t: DMatrix<f64>,
    dphi_t: DMatrix<f64>,
    psi_t: DMatrix<f64>,
    dpsi_t: DMatrix<f64>,
    /// cos(mπξ_p), m = 0..=2M, as points × (2M + 1).
    cos: DMatrix<f64>,
    /// Σ m φ φᵀ, Σ m φ ψᵀ, its transpose, Σ m ψ ψᵀ.
    pub(super) m_pp: DMatrix<f64>,
    m_ps: DMatrix<f64>,
    m_sp: DMatrix<f64>,
    pub(super) m_ss: DMatrix<f64>,
    /// Σ m ξ φ, Σ m ξ ψ, Σ m ξ².
    m_pxi: DVector<f64>,
    m_sxi: DVector<f64>,
    m_xixi: f64,
}

/// Per-call buffers of the structured evaluation (allocated once).
#[derive(Debug, Clone, Default)]
pub(super) struct ModalWork {
    u: DVector<f64>,
    v: DVector<f64>,
    us: DVector<f64>,
    vs: DVector<f64>,
    usd: DVector<f64>,
    vsd: DVector<f64>,
    gi: DVector<f64>,
    gj: DVector<f64>,
    fi: DVector<f64>,
    fj: DVector<f64>,
    /// Per-point local derivatives for the Jacobian.
    d_xx: DVector<f64>,
    d_xy: DVector<f64>,
    /// Per-point loads projected on Φ (columns: ∂/∂α of the x load, its ∂/∂α', the x part
    /// of the α row) and on Ψ (the same for y), and their projections (N × 3, lateral × 3).
    loads_x: DMatrix<f64>,
    loads_y: DMatrix<f64>,
    proj_x: DMatrix<f64>,
    proj_y: DMatrix<f64>,
    s11: DVector<f64>,
    /// Weighted Φ, Φ' columns (points × 7N) and their products with Ψ or Ψ' (lateral × 4N).
    scaled: DMatrix<f64>,
    mixed: DMatrix<f64>,
    /// Longitudinal blocks (N × 3N).
    long: DMatrix<f64>,
    /// Weights of the trigonometric sums (points × 3) and the sums ((2M + 1) × 3).
    weights: DMatrix<f64>,
    trig: DMatrix<f64>,
    t_na: DVector<f64>,
    t_nl: DVector<f64>,
    row_i: Vec<f64>,
    row_j: Vec<f64>,
}

impl Modal {
    /// Builds the modal data from the model's nodes and tip (its other fields set).
    pub(super) fn new(m: &ElasticModel) -> Self {
        let (na, nl) = (m.modes.longitudinal, m.nl());
        let p = m.nodes.len() + 1;
        let mut md = Modal {
            xi: DVector::zeros(p),
            mass: DVector::zeros(p),
            stiffness: DVector::zeros(p),
            phi: DMatrix::zeros(p, na),
            dphi: DMatrix::zeros(p, na),
            psi: DMatrix::zeros(p, nl),
            dpsi: DMatrix::zeros(p, nl),
            ..Default::default()
        };
        let mut put = |i: usize, xi: f64, mass: f64, k: f64, b: &PointBasis| {
            md.xi[i] = xi;
            md.mass[i] = mass;
            md.stiffness[i] = k;
            for j in 0..na {
                md.phi[(i, j)] = b.phi[j];
                md.dphi[(i, j)] = b.dphi[j];
            }
            for j in 0..nl {
                let (s, ds) = lateral(b, j);
                md.psi[(i, j)] = s;
                md.dpsi[(i, j)] = ds;
            }
        };
        for (i, node) in m.nodes.iter().enumerate() {
            put(i, node.xi, node.mass, node.stiffness, &node.basis);
        }
        put(p - 1, 1.0, m.mc, 0.0, &m.tip);
        md.phi_t = md.phi.transpose();
        md.dphi_t = md.dphi.transpose();
        md.psi_t = md.psi.transpose();
        md.dpsi_t = md.dpsi.transpose();
        let nm = 2 * m.modes.lateral + 1;
        md.cos = DMatrix::from_fn(p, nm, |i, k| {
            (k as f64 * std::f64::consts::PI * md.xi[i]).cos()
        });
        let mphi = DMatrix::from_fn(p, na, |i, j| md.mass[i] * md.phi[(i, j)]);
        let mpsi = DMatrix::from_fn(p, nl, |i, j| md.mass[i] * md.psi[(i, j)]);
        md.m_pp = md.phi.transpose() * &mphi;
        md.m_ps = mphi.transpose() * &md.psi;
        md.m_sp = md.m_ps.transpose();
        md.m_ss = md.psi.transpose() * &mpsi;
        md.m_pxi = mphi.transpose() * &md.xi;
        md.m_sxi = mpsi.transpose() * &md.xi;
        md.m_xixi = (0..p).map(|i| md.mass[i] * md.xi[i] * md.xi[i]).sum();
        md
    }
}

/// a·b with eight accumulators (vectorises without target features; independent chains
/// hide the add latency).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (ca, cb) = (a[..n].chunks_exact(8), b[..n].chunks_exact(8));
    let mut s = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum::<f64>();
    let mut acc = [0.0; 8];
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    s += ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
    s
}

/// (a·b, a·c) in one pass over a.
#[inline]
fn dot2(a: &[f64], b: &[f64], c: &[f64]) -> (f64, f64) {
    let n = a.len().min(b.len()).min(c.len());
    let (ca, cb, cc) = (
        a[..n].chunks_exact(8),
        b[..n].chunks_exact(8),
        c[..n].chunks_exact(8),
    );
    let (mut tb, mut tc) = (0.0, 0.0);
    for ((x, y), z) in ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .zip(cc.remainder())
    {
        tb += x * y;
        tc += x * z;
    }
    let (mut sb, mut sc) = ([0.0; 8], [0.0; 8]);
    for ((x, y), z) in ca.zip(cb).zip(cc) {
        for k in 0..8 {
            sb[k] += x[k] * y[k];
            sc[k] += x[k] * z[k];
        }
    }
    let sum = |v: [f64; 8]| ((v[0] + v[4]) + (v[2] + v[6])) + ((v[1] + v[5]) + (v[3] + v[7]));
    (tb + sum(sb), tc + sum(sc))
}

/// Four dot products a·b_k in one pass over a (16 independent accumulators in registers, a
/// loaded once for the four). Lanes (0, 1) and (2, 3) of every chunk of four are summed
/// apart and each product is (s₀ + s₂) + (s₁ + s₃) plus the tail: no fused multiply–add, the
/// same result on every target.
#[inline(always)]
fn dots4(a: &[f64], b: [&[f64]; 4]) -> [f64; 4] {
    let n = a.len();
    let whole = n - n % 4;
    let [b0, b1, b2, b3] = b;
    let (b0, b1, b2, b3) = (&b0[..n], &b1[..n], &b2[..n], &b3[..n]);
    let [l0, l1, l2, l3] = crate::sundials::simd::dots4_lanes(
        &a[..whole],
        [&b0[..whole], &b1[..whole], &b2[..whole], &b3[..whole]],
    );
    let total = |s: [f64; 4], y: &[f64]| {
        let mut t = (s[0] + s[2]) + (s[1] + s[3]);
        for i in whole..n {
            t += a[i] * y[i];
        }
        t
    };
    [total(l0, b0), total(l1, b1), total(l2, b2), total(l3, b3)]
}

/// out[:, c0 + j] = aᵀ b[:, b0 + j] for j < ncols: column dot products (a, b column-major
/// with the same number of rows), four columns of b per pass over a.
fn tn(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    b0: usize,
    ncols: usize,
    out: &mut DMatrix<f64>,
    c0: usize,
) {
    fn col(m: &DMatrix<f64>, j: usize) -> &[f64] {
        let np = m.nrows();
        &m.as_slice()[j * np..(j + 1) * np]
    }
    // a's column outer: it is read once (Ψ' has 51 columns of ~900 points, more than the L2
    // cache), the few columns of b stay in cache.
    for i in 0..a.ncols() {
        let ai = col(a, i);
        // A last group of fewer than four repeats its last column (one pass either way).
        for j in (0..ncols).step_by(4) {
            let bj = |k: usize| col(b, b0 + (j + k).min(ncols - 1));
            let r = dots4(ai, [bj(0), bj(1), bj(2), bj(3)]);
            for (k, v) in r.into_iter().enumerate().take(ncols - j) {
                out[(i, c0 + j + k)] = v;
            }
        }
    }
}

/// Solves L Lᵀ X = B in place for every column of `b` (n × m); L is lower-triangular (its
/// strictly upper part is ignored; `lt` receives Lᵀ). Four right-hand sides at a time in
/// dot-product form, both substitutions reading contiguous memory: the forward one rows of
/// L (columns of Lᵀ), the backward one columns of L. The multi-column solve of the elastic
/// Jacobian, −M⁻¹ ∂R/∂y (n × 2n).
pub(super) fn cholesky_solve_columns(
    l: &DMatrix<f64>,
    lt: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
) {
    // Four columns: x_i = (b_i − L[i, ..i]·x[..i]) / L_ii, then y_i = (x_i − L[i+1.., i]·y[i+1..]) / L_ii.
    fn four(l: &[f64], lt: &[f64], n: usize, cols: &mut [f64]) {
        let (x0, rest) = cols.split_at_mut(n);
        let (x1, rest) = rest.split_at_mut(n);
        let (x2, x3) = rest.split_at_mut(n);
        for i in 0..n {
            let s = dots4(
                &lt[i * n..i * n + i],
                [&x0[..i], &x1[..i], &x2[..i], &x3[..i]],
            );
            let d = lt[i * n + i];
            x0[i] = (x0[i] - s[0]) / d;
            x1[i] = (x1[i] - s[1]) / d;
            x2[i] = (x2[i] - s[2]) / d;
            x3[i] = (x3[i] - s[3]) / d;
        }
        for i in (0..n).rev() {
            let (li, r) = (&l[i * n + i + 1..(i + 1) * n], i + 1..n);
            let s = dots4(li, [&x0[r.clone()], &x1[r.clone()], &x2[r.clone()], &x3[r]]);
            let d = l[i * n + i];
            x0[i] = (x0[i] - s[0]) / d;
            x1[i] = (x1[i] - s[1]) / d;
            x2[i] = (x2[i] - s[2]) / d;
            x3[i] = (x3[i] - s[3]) / d;
        }
    }
    // The last one to three columns one at a time.
    fn one(l: &[f64], lt: &[f64], n: usize, x: &mut [f64]) {
        for i in 0..n {
            x[i] = (x[i] - dot(&lt[i * n..i * n + i], &x[..i])) / lt[i * n + i];
        }
        for i in (0..n).rev() {
            x[i] = (x[i] - dot(&l[i * n + i + 1..(i + 1) * n], &x[i + 1..])) / l[i * n + i];
        }
    }
    let n = l.nrows();
    debug_assert!(l.ncols() == n && lt.shape() == (n, n) && b.nrows() == n);
    for j in 0..n {
        for i in j..n {
            lt[(j, i)] = l[(i, j)];
        }
    }
    let m = b.ncols();
    let (ls, lts) = (l.as_slice(), lt.as_slice());
    let bs = b.as_mut_slice();
    let whole = m - m % 4;
    for cols in bs[..whole * n].chunks_exact_mut(4 * n) {
        four(ls, lts, n, cols);
    }
    for x in bs[whole * n..].chunks_exact_mut(n) {
        one(ls, lts, n, x);
    }
}

/// out += α x.
#[inline]
fn axpy(out: &mut [f64], x: &[f64], alpha: f64) {
    for (o, v) in out.iter_mut().zip(x) {
        *o += alpha * v;
    }
}

/// out += α x + β y.
#[inline]
fn axpy2(out: &mut [f64], x: &[f64], alpha: f64, y: &[f64], beta: f64) {
    for ((o, u), v) in out.iter_mut().zip(x).zip(y) {
        *o += alpha * u + beta * v;
    }
}

impl Modal {
    /// Point p's basis rows φ, φ', ψ, ψ' (contiguous slices).
    fn rows(&self, p: usize, na: usize, nl: usize) -> (&[f64], &[f64], &[f64], &[f64]) {
        (
            &self.phi_t.as_slice()[p * na..(p + 1) * na],
            &self.dphi_t.as_slice()[p * na..(p + 1) * na],
            &self.psi_t.as_slice()[p * nl..(p + 1) * nl],
            &self.dpsi_t.as_slice()[p * nl..(p + 1) * nl],
        )
    }
}

/// Lateral basis function j (sines, then V_a) and its ξ-derivative at a point.
fn lateral(b: &PointBasis, j: usize) -> (f64, f64) {
    if j < b.s.len() {
        (b.s[j], b.ds[j])
    } else {
        (b.va[0], b.va[1])
    }
}

/// Lateral basis function j's second ξ-derivative.
fn lateral2(b: &PointBasis, j: usize) -> f64 {
    if j < b.s.len() {
        b.dds[j]
    } else {
        b.va[2]
    }
}

impl ModalWork {
    pub(super) fn new(points: usize, n: usize, na: usize, nl: usize, lateral: usize) -> Self {
        let v = || DVector::zeros(points);
        Self {
            u: v(),
            v: v(),
            us: v(),
            vs: v(),
            usd: v(),
            vsd: v(),
            gi: v(),
            gj: v(),
            fi: v(),
            fj: v(),
            d_xx: v(),
            d_xy: v(),
            loads_x: DMatrix::zeros(points, 3),
            loads_y: DMatrix::zeros(points, 3),
            proj_x: DMatrix::zeros(na, 3),
            proj_y: DMatrix::zeros(nl, 3),
            s11: v(),
            scaled: DMatrix::zeros(points, 7 * na),
            mixed: DMatrix::zeros(nl, 4 * na),
            long: DMatrix::zeros(na, 3 * na),
            weights: DMatrix::zeros(points, 3),
            trig: DMatrix::zeros(2 * lateral + 1, 3),
            t_na: DVector::zeros(na),
            t_nl: DVector::zeros(nl),
            row_i: vec![0.0; 2 * n],
            row_j: vec![0.0; 2 * n],
        }
    }
}

/// Gravity and centrifugal loads of one point: G r̂ terms and their local derivatives.
struct Gravity {
    g: f64,
    rx: f64,
    ry: f64,
    /// ∂(G rx)/∂x, ∂(G rx)/∂y = ∂(G ry)/∂x, ∂(G ry)/∂y.
    gxx: f64,
    gxy: f64,
    gyy: f64,
    /// −3G/r², so ∂G/∂x = h rx, ∂G/∂y = h ry.
    h: f64,
}

impl ElasticModel {
    /// Lateral coordinates: M sines (+ V_a).
    pub(super) fn nl(&self) -> usize {
        self.modes.lateral + usize::from(self.modes.aerodynamic)
    }

    fn gravity(&self, x: f64, y: f64, ca: f64, sa: f64) -> Gravity {
        let rl = self.r_l;
        let rx = ca * rl + x;
        let ry = y - sa * rl;
        let r2 = rx * rx + ry * ry;
        let g = self.lambda * rl.powi(3) / (r2 * r2.sqrt());
        let h = -3.0 * g / r2;
        Gravity {
            g,
            rx,
            ry,
            gxx: g + h * rx * rx,
            gxy: h * rx * ry,
            gyy: g + h * ry * ry,
            h,
        }
    }

    /// U, V, U_ξ, V_ξ (and their rates when damped) at every mass point: dot products of
    /// each point's contiguous basis rows.
    fn fields(&self, w: &mut ModalWork, q: &[f64], qp: &[f64], geometry: bool) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let md = &self.modal;
        let damped = self.eta != 0.0;
        let (a, b) = (&q[1..1 + na], &q[1 + na..1 + na + nl]);
        let (ap, bp) = (&qp[1..1 + na], &qp[1 + na..1 + na + nl]);
        for p in 0..md.xi.len() {
            let (phi, dphi, psi, dpsi) = md.rows(p, na, nl);
            w.us[p] = dot(dphi, a);
            if damped {
                (w.vs[p], w.vsd[p]) = dot2(dpsi, b, bp);
                w.usd[p] = dot(dphi, ap);
            } else {
                w.vs[p] = dot(dpsi, b);
            }
            if geometry {
                w.u[p] = dot(phi, a);
                w.v[p] = dot(psi, b);
            }
        }
    }

    /// Adds R(q, q', 0) of the ribbon and counterweight (`Part::All`), or its stiff elastic
    /// terms alone (`Part::Stiff`), to `out`.
    pub(super) fn add_ribbon_residual(
        &self,
        w: &mut ModalWork,
        q: &[f64],
        qp: &[f64],
        part: Part,
        out: &mut [f64],
    ) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let md = &self.modal;
        let all = part != Part::Stiff;
        let elastic = part != Part::Explicit;
        let damped = self.eta != 0.0;
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        let rl = self.r_l;
        let (a, b) = (&q[1..1 + na], &q[1 + na..1 + na + nl]);
        let (ap, bp) = (&qp[1..1 + na], &qp[1 + na..1 + na + nl]);
        let mut mom = 0.0;
        w.t_na.fill(0.0);
        w.t_nl.fill(0.0);
        let np = md.xi.len();
        // Pass 1: the fields at every point.
        self.fields(w, q, qp, all);
        // Pass 2: the local loads, elementwise over the points (branch-free: vectorises).
        if elastic {
            let eta = self.eta;
            let (us, vs) = (w.us.as_slice(), w.vs.as_slice());
            let (usd, vsd) = (w.usd.as_slice(), w.vsd.as_slice());
            let k = md.stiffness.as_slice();
            for p in 0..np {
                let e1 = 1.0 + us[p];
                let len = (e1 * e1 + vs[p] * vs[p]).sqrt();
                let (ud, vd) = if damped { (usd[p], vsd[p]) } else { (0.0, 0.0) };
                let epsd = (e1 * ud + vs[p] * vd) / len;
                let c = (len - 1.0 + eta * epsd) * k[p] / len;
                w.fi[p] = c * e1;
                w.fj[p] = c * vs[p];
            }
        } else {
            w.fi.fill(0.0);
            w.fj.fill(0.0);
        }
        if all {
            let (lr3, w2) = (self.lambda * rl.powi(3), w1 * w1);
            let (xi, m) = (md.xi.as_slice(), md.mass.as_slice());
            let (u, v) = (w.u.as_slice(), w.v.as_slice());
            for p in 0..np {
                let x = xi[p] + u[p];
                let y = v[p];
                let rx = ca * rl + x;
                let ry = y - sa * rl;
                let r2 = rx * rx + ry * ry;
                let g = lr3 / (r2 * r2.sqrt());
                w.gi[p] = m[p] * (-w2 * x - ca * rl + g * rx);
                w.gj[p] = m[p] * (-w2 * y + sa * rl + g * ry);
                w.d_xx[p] = m[p] * rl * (1.0 - g) * (sa * x + ca * y);
            }
            mom = w.d_xx.sum();
        }
        // Pass 3: the projections back (axpys into the L1-resident sums).
        for p in 0..np {
            let (phi, dphi, psi, dpsi) = md.rows(p, na, nl);
            if all {
                axpy2(w.t_na.as_mut_slice(), phi, w.gi[p], dphi, w.fi[p]);
                axpy2(w.t_nl.as_mut_slice(), psi, w.gj[p], dpsi, w.fj[p]);
            } else {
                axpy(w.t_na.as_mut_slice(), dphi, w.fi[p]);
                axpy(w.t_nl.as_mut_slice(), dpsi, w.fj[p]);
            }
        }
        for k in 0..na {
            out[1 + k] += w.t_na[k];
        }
        for k in 0..nl {
            out[1 + na + k] += w.t_nl[k];
        }
        if !all {
            return;
        }
        let (r0, rest) = out.split_at_mut(1);
        let (ra, rb) = rest.split_at_mut(na);
        let mut ra = nalgebra::DVectorViewMut::from_slice(ra, na);
        let mut rb = nalgebra::DVectorViewMut::from_slice(&mut rb[..nl], nl);
        let a = DVectorView::from_slice(a, na);
        let b = DVectorView::from_slice(b, nl);
        let ap = DVectorView::from_slice(ap, na);
        let bp = DVectorView::from_slice(bp, nl);
        ra.gemv(-2.0 * w1, &md.m_ps, &bp, 1.0);
        rb.gemv(2.0 * w1, &md.m_sp, &ap, 1.0);
        // Σ m (x ẋ + y ẏ) = ξφ·A' + A·Mφφ A' + B·Mψψ B'.
        w.t_na.gemv(1.0, &md.m_pp, &ap, 0.0);
        w.t_nl.gemv(1.0, &md.m_ss, &bp, 0.0);
        let xv = md.m_pxi.dot(&ap) + a.dot(&w.t_na) + b.dot(&w.t_nl);
        r0[0] += mom + 2.0 * w1 * xv + self.kt * q[0];
    }

    /// The α row of the mass matrix from the constant integrals (ribbon and counterweight):
    /// (m_αα, m_αA, m_αB) into `m`'s row and column 0.
    pub(super) fn mass_alpha_row(&self, w: &mut ModalWork, q: &[f64], m: &mut DMatrix<f64>) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let md = &self.modal;
        let a = DVectorView::from_slice(&q[1..1 + na], na);
        let b = DVectorView::from_slice(&q[1 + na..1 + na + nl], nl);
        w.t_na.gemv(1.0, &md.m_pp, &a, 0.0);
        w.t_nl.gemv(1.0, &md.m_ss, &b, 0.0);
        m[(0, 0)] += md.m_xixi + 2.0 * md.m_pxi.dot(&a) + a.dot(&w.t_na) + b.dot(&w.t_nl);
        w.t_na.gemv(-1.0, &md.m_ps, &b, 0.0);
        for k in 0..na {
            m[(0, 1 + k)] += w.t_na[k];
            m[(1 + k, 0)] += w.t_na[k];
        }
        w.t_nl.copy_from(&md.m_sxi);
        w.t_nl.gemv(1.0, &md.m_sp, &a, 1.0);
        for k in 0..nl {
            m[(0, 1 + na + k)] += w.t_nl[k];
            m[(1 + na + k, 0)] += w.t_nl[k];
        }
    }

    /// Adds ∂(M(q) z)/∂q (fixed z) to the q-columns of `d` (n × 2n): ribbon, counterweight
    /// and climbers.
    pub(super) fn add_mass_derivative(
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
    pub(super) fn add_ribbon_jacobian(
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
    pub(super) fn add_climber_jacobian(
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic, well-spread test matrix (no random crate needed).
    fn filled(rows: usize, cols: usize, seed: f64) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |i, j| {
            ((i * 7 + j * 13) as f64 * 0.37 + seed).sin() + 0.1 * (i as f64 - j as f64)
        })
    }

    #[test]
    fn blocked_column_products_match_the_plain_product() {
        // Every remainder of the four-column blocking and of the four-lane dot products.
        for (np, na, nb) in [(1, 1, 1), (3, 2, 5), (9, 4, 7), (37, 11, 13), (64, 6, 4)] {
            let a = filled(np, na, 0.3);
            let b = filled(np, nb + 2, 1.1);
            for ncols in 1..=nb {
                let mut out = DMatrix::from_element(na, ncols + 3, f64::NAN);
                tn(&a, &b, 2, ncols, &mut out, 1);
                let want = a.transpose() * b.columns(2, ncols);
                let got = out.columns(1, ncols);
                let err = (got - &want).amax();
                assert!(
                    err <= 1e-13 * want.amax().max(1.0),
                    "{np}×{na}, {ncols}: {err:e}"
                );
                let (first, after) = (out.column(0), out.columns(ncols + 1, 2));
                let untouched = first.iter().chain(after.iter()).all(|v| v.is_nan());
                assert!(untouched, "wrote outside its columns");
            }
        }
    }

    #[test]
    fn cholesky_column_solve_matches_nalgebra() {
        for (n, m) in [(1, 1), (2, 3), (5, 4), (9, 7), (56, 112)] {
            let g = filled(n, n, 0.7);
            let spd = &g * g.transpose() + DMatrix::identity(n, n) * n as f64;
            let chol = nalgebra::Cholesky::new(spd.clone()).unwrap();
            let b = filled(n, m, 2.3);
            let mut x = b.clone();
            let mut lt = DMatrix::from_element(n, n, f64::NAN);
            cholesky_solve_columns(chol.l_dirty(), &mut lt, &mut x);
            let want = chol.solve(&b);
            let err = (&x - &want).amax() / want.amax();
            assert!(err < 1e-13, "n = {n}, m = {m}: {err:e}");
            let residual = (&spd * &x - &b).amax() / b.amax();
            assert!(residual < 1e-12, "n = {n}, m = {m}: residual {residual:e}");
        }
    }
}
