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

mod jacobian;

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

/// A view of the modal tables for the modal analyses (points: the quadrature nodes, then
/// the counterweight).
pub(in crate::elastic) struct ModalTables<'a> {
    pub xi: &'a DVector<f64>,
    /// Mass over m_tot and axial stiffness Ω̄a² w e^F of each point.
    pub mass: &'a DVector<f64>,
    pub stiffness: &'a DVector<f64>,
    /// The lateral basis (sin kπξ, then V_a), points × lateral coordinates.
    pub psi: &'a DMatrix<f64>,
    /// cos mπξ, m = 0..=2M, points × (2M + 1).
    pub cos: &'a DMatrix<f64>,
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
        // One scratch basis filled node by node (the nodes keep no basis of their own).
        let mut b = PointBasis::new(&m.modes);
        for (i, node) in m.nodes.iter().enumerate() {
            b.fill(&m.modes, node.xi, m.l0_over_h);
            put(i, node.xi, node.mass, node.stiffness, &b);
        }
        put(p - 1, 1.0, m.mc, 0.0, &m.tip);
        // cos(kπξ) by the angle-addition recurrence from cos πξ, sin πξ (rounding grows ~k ε).
        let nm = 2 * m.modes.lateral + 1;
        md.cos = DMatrix::zeros(p, nm);
        for i in 0..p {
            let (s1, c1) = (std::f64::consts::PI * md.xi[i]).sin_cos();
            let (mut c, mut s) = (1.0, 0.0);
            for k in 0..nm {
                md.cos[(i, k)] = c;
                (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
            }
        }
        let mphi = DMatrix::from_fn(p, na, |i, j| md.mass[i] * md.phi[(i, j)]);
        let mpsi = DMatrix::from_fn(p, nl, |i, j| md.mass[i] * md.psi[(i, j)]);
        // Symmetric to the last bit (the products' rounding is not): the mass matrix's.
        let sym = |a: DMatrix<f64>| (&a + a.transpose()) * 0.5;
        // Transposed copies, then GEMM (nalgebra's tr_mul is a dot product per entry).
        let mphi_t = mphi.transpose();
        md.m_pp = sym(md.phi.transpose() * &mphi);
        md.m_ps = &mphi_t * &md.psi;
        md.m_sp = md.m_ps.transpose();
        md.m_ss = sym(md.psi.transpose() * &mpsi);
        md.m_pxi = &mphi_t * &md.xi;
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
    let [l0, l1, l2, l3] = crate::native::simd::dots4_lanes(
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
    crate::native::simd::axpy(out, x, alpha);
}

/// Column k of a column-major matrix with np rows.
#[inline]
fn column(m: &DMatrix<f64>, np: usize, k: usize) -> &[f64] {
    &m.as_slice()[k * np..(k + 1) * np]
}

use crate::native::simd::{axpy2_to, dot_pair};

/// Lateral basis function j (sines, then V_a) and its ξ-derivative at a point.
pub(super) fn lateral(b: &PointBasis, j: usize) -> (f64, f64) {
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
    /// The modal tables of the ribbon's mass points (its quadrature nodes, then the
    /// counterweight).
    pub(in crate::elastic) fn modal_tables(&self) -> ModalTables<'_> {
        let md = &self.modal;
        ModalTables {
            xi: &md.xi,
            mass: &md.mass,
            stiffness: &md.stiffness,
            psi: &md.psi,
            cos: &md.cos,
        }
    }

    /// Number of the ribbon's quadrature nodes.
    pub(in crate::elastic) fn ribbon_nodes_len(&self) -> usize {
        self.nodes.len()
    }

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

    /// U, V, U_ξ, V_ξ (and their rates when damped) at every mass point, column by column of
    /// the (column-major) bases, U_ξ += A_k φ'_k and so on: long contiguous streams that
    /// vectorise, each basis column read once for its two or three fields.
    fn fields(&self, w: &mut ModalWork, q: &[f64], qp: &[f64], geometry: bool) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let md = &self.modal;
        let np = md.xi.len();
        let damped = self.eta != 0.0;
        let (a, b) = (&q[1..1 + na], &q[1 + na..1 + na + nl]);
        let (ap, bp) = (&qp[1..1 + na], &qp[1 + na..1 + na + nl]);
        // slope += c_k t'_k (and its rate += c'_k t'_k when damped), value += c_k t_k when
        // `geometry`, over the columns of one basis (t, t').
        let sum = |slope: &mut [f64],
                   rate: &mut [f64],
                   value: &mut [f64],
                   t,
                   dt,
                   c: &[f64],
                   cp: &[f64]| {
            slope.fill(0.0);
            if damped {
                rate.fill(0.0);
            }
            if geometry {
                value.fill(0.0);
            }
            for k in 0..c.len() {
                let d = column(dt, np, k);
                if damped {
                    axpy2_to(slope, rate, d, c[k], cp[k]);
                } else {
                    axpy(slope, d, c[k]);
                }
                if geometry {
                    axpy(value, column(t, np, k), c[k]);
                }
            }
        };
        let (us, usd, u) = (
            w.us.as_mut_slice(),
            w.usd.as_mut_slice(),
            w.u.as_mut_slice(),
        );
        sum(us, usd, u, &md.phi, &md.dphi, a, ap);
        let (vs, vsd, v) = (
            w.vs.as_mut_slice(),
            w.vsd.as_mut_slice(),
            w.v.as_mut_slice(),
        );
        sum(vs, vsd, v, &md.psi, &md.dpsi, b, bp);
    }

    /// Adds R(q, q', 0) of the ribbon and counterweight (`Part::All`), or its stiff elastic
    /// terms alone (`Part::Stiff`), to `out`: the fields at every point, the local loads,
    /// their projections back on the bases, each a long stream over one basis column (blocks
    /// of 64 to 512 points, to keep a column in cache between the fields and the projection,
    /// were slower at N = 5, M = 50: 62–68 µs against 56 µs, per-call overhead).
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
        let w1 = qp[0] + 1.0;
        let (a, b) = (&q[1..1 + na], &q[1 + na..1 + na + nl]);
        let (ap, bp) = (&qp[1..1 + na], &qp[1 + na..1 + na + nl]);
        w.t_na.fill(0.0);
        w.t_nl.fill(0.0);
        self.fields(w, q, qp, all);
        let mom = self.point_loads(w, q, qp, part);
        self.project_loads(w, all);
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

    /// The local loads at every point (elementwise, branch-free: vectorises): the strain
    /// force (fi, fj) with Kelvin–Voigt damping, and with `Part::All` or `Part::Explicit`
    /// gravity and centrifugal loads (gi, gj); returns the points' moment about the base.
    fn point_loads(&self, w: &mut ModalWork, q: &[f64], qp: &[f64], part: Part) -> f64 {
        let md = &self.modal;
        let (all, elastic) = (part != Part::Stiff, part != Part::Explicit);
        let damped = self.eta != 0.0;
        let (fi, fj) = (w.fi.as_mut_slice(), w.fj.as_mut_slice());
        if elastic {
            let eta = self.eta;
            let (us, vs) = (w.us.as_slice(), w.vs.as_slice());
            let (usd, vsd) = (w.usd.as_slice(), w.vsd.as_slice());
            let k = md.stiffness.as_slice();
            for p in 0..k.len() {
                let e1 = 1.0 + us[p];
                let len = (e1 * e1 + vs[p] * vs[p]).sqrt();
                let (ud, vd) = if damped { (usd[p], vsd[p]) } else { (0.0, 0.0) };
                let epsd = (e1 * ud + vs[p] * vd) / len;
                let c = (len - 1.0 + eta * epsd) * k[p] / len;
                fi[p] = c * e1;
                fj[p] = c * vs[p];
            }
        } else {
            fi.fill(0.0);
            fj.fill(0.0);
        }
        if !all {
            return 0.0;
        }
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        let rl = self.r_l;
        let (lr3, w2) = (self.lambda * rl.powi(3), w1 * w1);
        let (xi, m) = (md.xi.as_slice(), md.mass.as_slice());
        let (u, v) = (w.u.as_slice(), w.v.as_slice());
        let (gi, gj) = (w.gi.as_mut_slice(), w.gj.as_mut_slice());
        let d_xx = w.d_xx.as_mut_slice();
        for p in 0..m.len() {
            let x = xi[p] + u[p];
            let y = v[p];
            let rx = ca * rl + x;
            let ry = y - sa * rl;
            let r2 = rx * rx + ry * ry;
            let g = lr3 / (r2 * r2.sqrt());
            gi[p] = m[p] * (-w2 * x - ca * rl + g * rx);
            gj[p] = m[p] * (-w2 * y + sa * rl + g * ry);
            d_xx[p] = m[p] * rl * (1.0 - g) * (sa * x + ca * y);
        }
        d_xx.iter().sum()
    }

    /// Adds the loads projected on the bases into `w.t_na` and `w.t_nl`: Σ (g φ_k + f φ'_k)
    /// and Σ (g ψ_k + f ψ'_k) over the points, one dot product per basis column.
    fn project_loads(&self, w: &mut ModalWork, all: bool) {
        let md = &self.modal;
        let np = md.xi.len();
        // out_k += Σ (g b_k + f b'_k) (Σ f b'_k alone without `all`).
        let project = |out: &mut DVector<f64>, g: &DVector<f64>, f: &DVector<f64>, b, db| {
            let (g, f) = (g.as_slice(), f.as_slice());
            for k in 0..out.len() {
                let d = column(db, np, k);
                out[k] += if all {
                    dot_pair(g, column(b, np, k), f, d)
                } else {
                    dot(f, d)
                };
            }
        };
        project(&mut w.t_na, &w.gi, &w.fi, &md.phi, &md.dphi);
        project(&mut w.t_nl, &w.gj, &w.fj, &md.psi, &md.dpsi);
    }

    /// The α column of the mass matrix from the constant integrals (ribbon and
    /// counterweight): [m_αα, m_αA, m_αB] into `col` (set, not added).
    pub(super) fn ribbon_alpha_column(&self, w: &mut ModalWork, q: &[f64], col: &mut [f64]) {
        let (na, nl) = (self.modes.longitudinal, self.nl());
        let md = &self.modal;
        let a = DVectorView::from_slice(&q[1..1 + na], na);
        let b = DVectorView::from_slice(&q[1 + na..1 + na + nl], nl);
        w.t_na.gemv(1.0, &md.m_pp, &a, 0.0);
        w.t_nl.gemv(1.0, &md.m_ss, &b, 0.0);
        col[0] = md.m_xixi + 2.0 * md.m_pxi.dot(&a) + a.dot(&w.t_na) + b.dot(&w.t_nl);
        w.t_na.gemv(-1.0, &md.m_ps, &b, 0.0);
        col[1..1 + na].copy_from_slice(w.t_na.as_slice());
        w.t_nl.copy_from(&md.m_sxi);
        w.t_nl.gemv(1.0, &md.m_sp, &a, 1.0);
        col[1 + na..1 + na + nl].copy_from_slice(w.t_nl.as_slice());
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
