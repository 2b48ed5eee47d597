//! The finite-element ribbon (`model = "finite-element"`): the ribbon resolved node by node.
//!
//! Frame and units. Earth-fixed frame rotating at Ω about e_z, origin at Earth's centre,
//! e_x = e_v the local vertical at the base, e_y = e_h eastward, e_z along the axis (3-D only).
//! Non-dimensional inside as the elastic model: lengths over L0 (the unstretched length), time
//! τ = Ωt, masses over m_s = ribbon + counterweight.
//!
//! Discretisation (derived from a Lagrangian, so that the Jacobi integral
//! E = ½ q̇ᵀ M q̇ + V is conserved exactly when nothing does work):
//! - nodes at material coordinates ξ_0 = 0 < … < ξ_n = 1 (fractions of L0), uniform or graded;
//!   positions r_i interpolated linearly in each element, r(ξ) = N_a r_a + N_b r_b;
//! - kinetic energy with lumped nodal masses m_i = ∫ N_i γA ds (+ the counterweight at the
//!   tip node, + the base mass at node 0 with a mobile base), Coriolis −2 m_i Ω×ṙ_i from it;
//! - potential V = ∫ γA(s) φ(r(s)) ds, φ = −μ/|r| − ½Ω²|r_⊥|², by Gauss quadrature in each
//!   element: a consistent load vector f_a = −∫ N_a γA ∇φ ds (inside the band), point masses
//!   (counterweight, base, climbers) at their own positions;
//! - elastic energy ½ EA_e l0_e ε² per element, engineering strain ε = l/l0_e − 1,
//!   tension-only (ε ≤ 0: no force), Kelvin–Voigt T = EA_e (ε + η ε̇) (clamped at 0), the
//!   elastic model's meaning of `damping_ratio` (ζ of the first longitudinal mode, η = 2ζ/ω1)
//!   and `kelvin_voigt_time_s` (η = t Ω);
//! - EA_e = E Ā_e with Ā_e the element mean of the design's A(s), and l0_e its material
//!   length: in the design geometry (stretched uniformly by ε0 = σ0/E) every element carries
//!   σ0 Ā_e, which is exactly the tension the consistent loads need (the mean of σ0 A(s)
//!   obeys the hat-weighted nodal balance); so the design is the discrete equilibrium up to
//!   quadrature error.
//! - climbers: point masses at material coordinate ξ_c(τ), r_c = Σ w_j(ξ_c) r_j with a C¹
//!   kernel over three nodes (`FemModel::kernel`: the hats plus a quadratic-B-spline
//!   smoothing about the nearest node), so their loads vary smoothly across node crossings;
//!   their kinetic energy ½ m_c |ṙ_c|² gives a rank-1 consistent mass on those nodes,
//!   inverted by the Woodbury (Sherman–Morrison) formula; their gravity, centrifugal and
//!   Coriolis terms, and the reaction of their prescribed motion along the ribbon (the
//!   thrust), are distributed by w_j.
//! - the base node fixed, or moving along e_h (the rigid model's mobile base: mass m_b, anchor
//!   spring k_b and damper c_b); x of the base is held.
//!
//! State: interleaved node by node, [x, y, (z), ẋ, ẏ, (ż)] of node 0, then node 1, …; the
//! components a node cannot move in have zero derivatives. The Jacobian is banded
//! (`FemModel::band_nodes`: one node either side without climbers, 2k + 1 with k climbers,
//! whose consistent mass couples their kernels) and assembled analytically element by
//! element; every entry lies in the band.

mod aero;
mod equilibrium;
mod model;
pub mod modes;
mod modes_report;
mod newton;
pub use aero::FemAero;
pub mod policy;
mod run;
pub mod scenario;

use crate::climber::Climber;
use crate::design::Ribbon;
use crate::quadrature::GaussLegendre;
use scenario::{FiniteElementParams, MeshKind};

/// Gauss points per element of the potential's quadrature.
pub const GAUSS_POINTS: usize = 4;

/// How the base node moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseMotion {
    Fixed,
    /// Along e_h with anchor stiffness `kb` and damping `cb` (model units).
    Mobile {
        kb: f64,
        cb: f64,
    },
}

/// Node coordinates ξ_i (fractions of L0) of a mesh of `elements` elements; `s_geo` the
/// material coordinate of GEO (fraction of L0), `w` the refinement length (fraction).
pub fn mesh_nodes(elements: usize, kind: MeshKind, ratio: f64, w: f64, s_geo: f64) -> Vec<f64> {
    match kind {
        MeshKind::Uniform => (0..=elements).map(|i| i as f64 / elements as f64).collect(),
        MeshKind::Graded => {
            // Node density ρ(s) = 1 + (ratio − 1) max(e^{−s/w}, e^{−|s − s_G|/w}); nodes at equal
            // increments of ∫ρ (trapezoids on a fine grid, inverted linearly).
            let rho = |s: f64| {
                1.0 + (ratio - 1.0) * f64::max((-s / w).exp(), (-(s - s_geo).abs() / w).exp())
            };
            let k = (40 * elements).max(20_000);
            let mut cum = vec![0.0; k + 1];
            for j in 1..=k {
                let (a, b) = ((j - 1) as f64 / k as f64, j as f64 / k as f64);
                cum[j] = cum[j - 1] + 0.5 * (rho(a) + rho(b)) * (b - a);
            }
            let total = cum[k];
            let mut out = Vec::with_capacity(elements + 1);
            let mut j = 0;
            for i in 0..=elements {
                let target = total * i as f64 / elements as f64;
                while j + 1 < k && cum[j + 1] < target {
                    j += 1;
                }
                let (c0, c1) = (cum[j], cum[j + 1]);
                let f = if c1 > c0 {
                    ((target - c0) / (c1 - c0)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                out.push((j as f64 + f) / k as f64);
            }
            out[0] = 0.0;
            out[elements] = 1.0;
            out
        }
    }
}

/// Reusable buffers: the right-hand side and the Jacobian allocate nothing.
#[derive(Debug, Clone)]
struct Work {
    /// Nodal forces (model units), `nodes × d`.
    force: Vec<f64>,
    /// Element tensions of the last evaluation (model units).
    tension: Vec<f64>,
    /// Per climber: element, N_a, N_b, θ', θ'' at the current τ.
    cl: Vec<ClimberAt>,
    /// Woodbury capacitance matrix per direction (k × k) and its solve buffers.
    cap: Vec<f64>,
    p: Vec<f64>,
    lu: Vec<f64>,
}

/// Most nodes a climber's kernel spans ([`FemModel::kernel_nodes`]: 4 m for the cubic
/// B-spline of knot spacing m elements; 3 for the C¹ kernel of a graded mesh).
pub const MAX_KERNEL_NODES: usize = 4 * scenario::MAX_KERNEL_SPACING;

/// Kernel weights (or their derivatives) on a climber's nodes (the first
/// [`FemModel::kernel_nodes`] entries).
pub type Kernel = [f64; MAX_KERNEL_NODES];

#[derive(Debug, Clone, Copy)]
struct ClimberAt {
    /// The first of the kernel's nodes, and their number.
    n0: usize,
    len: usize,
    /// Kernel weights w_j on nodes n0 + j, r_c = Σ w_j r_j, and their rates w_j' and w_j''
    /// (per τ, per τ²).
    w: Kernel,
    wp: Kernel,
    wpp: Kernel,
    /// dw_j/dξ (the tangent dr_c/dξ = Σ dw_j/dξ r_j).
    wx: Kernel,
    /// ξ and ξ' of the climber.
    xi: f64,
    xip: f64,
}

impl Default for ClimberAt {
    fn default() -> Self {
        let z = [0.0; MAX_KERNEL_NODES];
        Self {
            n0: 0,
            len: 0,
            w: z,
            wp: z,
            wpp: z,
            wx: z,
            xi: 0.0,
            xip: 0.0,
        }
    }
}

impl ClimberAt {
    /// (node, w, w', w'') of the kernel's nodes.
    #[inline]
    fn nodes(&self) -> impl Iterator<Item = (usize, f64, f64, f64)> + '_ {
        (0..self.len).map(move |j| (self.n0 + j, self.w[j], self.wp[j], self.wpp[j]))
    }
}

/// The finite-element ribbon of one design, mesh, base and set of climbers.
#[derive(Debug, Clone)]
pub struct FemModel {
    pub ribbon: Ribbon,
    pub params: FiniteElementParams,
    /// Spatial dimension: 2 (equatorial plane) or 3.
    pub d: usize,
    /// Nodal material coordinates ξ_i (fractions of L0).
    pub xi: Vec<f64>,
    /// Element unstretched lengths (over L0).
    pub l0e: Vec<f64>,
    /// Element mean areas Ā_e (m²).
    pub area_e: Vec<f64>,
    /// E Ā_e over m_s Ω² L0.
    pub ea: Vec<f64>,
    /// Lumped nodal masses (over m_s), counterweight and base included.
    pub mass: Vec<f64>,
    /// Counterweight and base masses (over m_s); the base's 0 with a fixed base.
    pub mc: f64,
    pub mb: f64,
    /// Gauss points: N_a and mass weight ∫ γA ds (over m_s) of each, `elements × GAUSS_POINTS`.
    gp_na: Vec<f64>,
    gp_w: Vec<f64>,
    /// μ/(Ω² L0³), R/L0.
    pub mu: f64,
    pub r_l: f64,
    /// η, the Kelvin–Voigt time over 1/Ω.
    pub eta: f64,
    pub base: BaseMotion,
    pub climbers: Vec<Climber>,
    /// Climber masses (over m_s).
    pub me: Vec<f64>,
    pub omega: f64,
    pub l0: f64,
    pub m_s: f64,
    /// 1/m of every position component (0 where the node cannot move), `nodes × d`.
    inv_mass: Vec<f64>,
    /// Aerodynamic loads (`[aerodynamics]`), none without.
    pub aero: Option<aero::FemAero>,
    work: Work,
    /// The climber kernel's knot spacing in elements (1 on a graded mesh).
    pub kernel_spacing: usize,
    /// The reduced Newton system ([`newton`]), made at the first setup.
    newton: Option<Box<newton::NewtonWork>>,
    pub(crate) run: run::RunInputs,
}

impl FemModel {
    /// Builds the model (no equilibrium yet): `eta` the Kelvin–Voigt time over 1/Ω.
    pub fn new(
        ribbon: Ribbon,
        params: FiniteElementParams,
        base: BaseMotion,
        base_mass_kg: f64,
        climbers: Vec<Climber>,
        eta: f64,
    ) -> Self {
        let earth = ribbon.earth;
        let omega = earth.rotation_rate_rad_s;
        let l0 = ribbon.unstretched_length_m;
        let d = if params.out_of_plane { 3 } else { 2 };
        let s_geo = (ribbon.geosynchronous_radius_m - earth.radius_m) / (1.0 + ribbon.strain) / l0;
        let xi = mesh_nodes(
            params.elements,
            params.mesh,
            params.grading_ratio,
            params.refinement_length_m / l0,
            s_geo,
        );
        let ne = xi.len() - 1;
        let rule = GaussLegendre::new(GAUSS_POINTS).composite(&xi, 1);
        let rho_m = ribbon.params.density_kg_m3;
        let m_c = ribbon.counterweight_mass_kg();
        let ribbon_mass: f64 = rule
            .iter()
            .map(|(x, w)| w * ribbon.area_m2(x * l0))
            .sum::<f64>()
            * rho_m
            * l0;
        let m_s = ribbon_mass + m_c;
        let mut gp_na = Vec::with_capacity(rule.len());
        let mut gp_w = Vec::with_capacity(rule.len());
        let mut mass = vec![0.0; ne + 1];
        let mut area_e = vec![0.0; ne];
        let mut l0e = vec![0.0; ne];
        for e in 0..ne {
            let (a, b) = (xi[e], xi[e + 1]);
            l0e[e] = b - a;
            let mut area = 0.0;
            for &(x, w) in &rule[e * GAUSS_POINTS..(e + 1) * GAUSS_POINTS] {
                let na = (b - x) / (b - a);
                let ar = ribbon.area_m2(x * l0);
                let mw = w * rho_m * ar * l0 / m_s;
                gp_na.push(na);
                gp_w.push(mw);
                mass[e] += na * mw;
                mass[e + 1] += (1.0 - na) * mw;
                area += w * ar;
            }
            area_e[e] = area / (b - a);
        }
        let scale = 1.0 / (m_s * omega * omega * l0);
        let ea = area_e
            .iter()
            .map(|a| ribbon.params.modulus_pa * a * scale)
            .collect();
        let mc = m_c / m_s;
        mass[ne] += mc;
        let mb = match base {
            BaseMotion::Fixed => 0.0,
            BaseMotion::Mobile { .. } => base_mass_kg / m_s,
        };
        mass[0] += mb;
        let nn = ne + 1;
        let mut inv_mass = vec![0.0; nn * d];
        for i in 0..nn {
            for c in 0..d {
                let free = i > 0 || (matches!(base, BaseMotion::Mobile { .. }) && c == 1);
                inv_mass[i * d + c] = if free { 1.0 / mass[i] } else { 0.0 };
            }
        }
        let k = climbers.len();
        Self {
            me: climbers.iter().map(|c| c.mass_kg / m_s).collect(),
            work: Work {
                force: vec![0.0; nn * d],
                tension: vec![0.0; ne],
                cl: vec![ClimberAt::default(); k],
                cap: vec![0.0; k * k],
                p: vec![0.0; k],
                lu: vec![0.0; k * k],
            },
            climbers,
            d,
            xi,
            l0e,
            area_e,
            ea,
            mass,
            mc,
            mb,
            gp_na,
            gp_w,
            mu: earth.gravitational_parameter_m3_s2 / (omega * omega * l0.powi(3)),
            r_l: earth.radius_m / l0,
            eta,
            base,
            omega,
            l0,
            m_s,
            inv_mass,
            aero: None,
            kernel_spacing: params.kernel_spacing(l0),
            newton: None,
            params,
            ribbon,
            run: Default::default(),
        }
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.xi.len()
    }

    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.xi.len() - 1
    }

    /// States per node (2d).
    pub fn block(&self) -> usize {
        2 * self.d
    }

    /// Whether position component `c` of node `i` moves.
    pub fn is_free(&self, i: usize, c: usize) -> bool {
        self.inv_mass[i * self.d + c] != 0.0
    }

    /// The design geometry (uniform strain ε0, straight up e_v) at rest: a state vector.
    pub fn design_state(&self) -> Vec<f64> {
        let b = self.block();
        let mut y = vec![0.0; self.nodes() * b];
        for (i, x) in self.xi.iter().enumerate() {
            y[i * b] = self.r_l + x * (1.0 + self.ribbon.strain);
        }
        y
    }

    /// Element containing material coordinate ξ (the last one for ξ = 1).
    pub fn element_of(&self, xi: f64) -> usize {
        let ne = self.elements();
        match self.xi.binary_search_by(|x| x.total_cmp(&xi)) {
            Ok(i) => i.min(ne - 1),
            Err(i) => i.saturating_sub(1).min(ne - 1),
        }
    }

    /// Position of material point ξ (model units) in state `y` (3 components, z = 0 in plane).
    pub fn point_at(&self, xi: f64, y: &[f64]) -> [f64; 3] {
        let e = self.element_of(xi);
        let na = (self.xi[e + 1] - xi) / self.l0e[e];
        let b = self.block();
        let mut r = [0.0; 3];
        for (c, rc) in r.iter_mut().enumerate().take(self.d) {
            *rc = na * y[e * b + c] + (1.0 - na) * y[(e + 1) * b + c];
        }
        r
    }

    /// The climber kernel at material coordinate ξ: first node n0, weights w_j on nodes
    /// n0 + j (j < [`kernel_nodes`](Self::kernel_nodes)) and their first and second derivatives in ξ. Every
    /// kernel keeps Σ w_j = 1 and Σ w_j ξ_j = ξ, so a climber on a straight ribbon sits
    /// exactly at its material point.
    ///
    /// On a uniform mesh, the cubic B-spline (C²): weights (1 − t)³/6, (3t³ − 6t² + 4)/6,
    /// (−3t³ + 3t² + 3t + 1)/6, t³/6 on nodes e − 1 … e + 2 for ξ = ξ_e + t h. Beyond the
    /// ends the missing node is the reflected ghost r_{−1} = 2r_0 − r_1 (r_{n+1} = 2r_n −
    /// r_{n−1}), which keeps both sums and gives w = (1, 0, …) at the base and at the tip.
    /// C² weights make the climber's loads (which hold w'') continuous across node
    /// crossings, so the integrator need not resolve each crossing: the steps a day no
    /// longer grow with the crossings a day (docs/finite-element.md, performance).
    ///
    /// On a graded mesh, a C¹ kernel (the parametric B-spline would not keep Σ w_j ξ_j = ξ
    /// where h changes, and would kink): the linear hat weights of ξ's element plus g(ξ) s
    /// around the nearest interior node i, where s = (h₊/H, −1, h₋/H) on nodes i − 1, i,
    /// i + 1 (H = h₋ + h₊) and g = (|ξ − ξ_i|/h± − ½)². s keeps both sums; g and g' vanish at
    /// the element midpoints, where the nearest node changes, and g' jumps at ξ_i by exactly
    /// the opposite of the hats' kink, so w(ξ) is C¹ everywhere. Around the end nodes (base,
    /// tip) this kernel is the hats'.
    pub fn kernel(&self, xi: f64) -> (usize, Kernel, Kernel, Kernel) {
        let ne = self.elements();
        let e = self.element_of(xi);
        let h = self.l0e[e];
        let mut w = [0.0; MAX_KERNEL_NODES];
        let mut wx = [0.0; MAX_KERNEL_NODES];
        let mut wxx = [0.0; MAX_KERNEL_NODES];
        if self.params.mesh == MeshKind::Uniform {
            // Knot spacing m elements: nodes e − 2m + 1 … e + 2m carry the weights
            // B((ξ − ξ_j)/(m h))/m (Σ = 1 and Σ ξ_j w_j = ξ exactly for whole m).
            // h = 1/n exactly, as the nodes ξ_j = j/n (l0e differs from it by ulps).
            let m = self.kernel_spacing;
            let k = 4 * m;
            let hk = m as f64 / ne as f64;
            let jlo = e as isize - 2 * m as isize + 1;
            let n0 = (jlo.max(0) as usize).min(ne + 1 - k);
            let mut add = |node: usize, s: f64, b: [f64; 3]| {
                let j = node - n0;
                w[j] += s * b[0] / m as f64;
                wx[j] += s * b[1] / (m as f64 * hk);
                wxx[j] += s * b[2] / (m as f64 * hk * hk);
            };
            for jj in 0..k as isize {
                let j = jlo + jj;
                let b = cubic_bspline((xi - j as f64 / ne as f64) / hk);
                // Node j, or its ghost reflected at an end (r_{−j} = 2r_0 − r_j, …).
                if j < 0 {
                    add(0, 2.0, b);
                    add((-j) as usize, -1.0, b);
                } else if j as usize > ne {
                    add(ne, 2.0, b);
                    add(2 * ne - j as usize, -1.0, b);
                } else {
                    add(j as usize, 1.0, b);
                }
            }
            return (n0, w, wx, wxx);
        }
        let na = (self.xi[e + 1] - xi) / h;
        let i = if xi - self.xi[e] <= self.xi[e + 1] - xi {
            e
        } else {
            e + 1
        };
        let n0 = i.saturating_sub(1).min(ne - 2);
        w[e - n0] += na;
        w[e + 1 - n0] += 1.0 - na;
        wx[e - n0] -= 1.0 / h;
        wx[e + 1 - n0] += 1.0 / h;
        if i > 0 && i < ne {
            let (hm, hp) = (self.l0e[i - 1], self.l0e[i]);
            let hh = hm + hp;
            let s = [hp / hh, -1.0, hm / hh];
            let t = xi - self.xi[i];
            let (hs, sign) = if t >= 0.0 { (hp, 1.0) } else { (hm, -1.0) };
            let u = t.abs() / hs - 0.5;
            let (g, gx, gxx) = (u * u, 2.0 * u * sign / hs, 2.0 / (hs * hs));
            for (j, sj) in s.iter().enumerate() {
                let at = i - 1 + j - n0;
                w[at] += g * sj;
                wx[at] += gx * sj;
                wxx[at] += gxx * sj;
            }
        }
        (n0, w, wx, wxx)
    }

    /// Fills the climbers' element, kernel weights and their rates at τ.
    fn set_time(&mut self, tau: f64) {
        for k in 0..self.climbers.len() {
            let [xi, xip, xipp] = self.climbers[k].kinematics(tau);
            let xi_c = xi.clamp(0.0, 1.0);
            let (n0, w, wx, wxx) = self.kernel(xi_c);
            let mut wp = [0.0; MAX_KERNEL_NODES];
            let mut wpp = [0.0; MAX_KERNEL_NODES];
            for j in 0..self.kernel_nodes() {
                wp[j] = wx[j] * xip;
                wpp[j] = wxx[j] * xip * xip + wx[j] * xipp;
            }
            self.work.cl[k] = ClimberAt {
                n0,
                len: self.kernel_nodes(),
                w,
                wp,
                wpp,
                wx,
                xi: xi_c,
                xip,
            };
        }
    }

    /// Nodes a climber's kernel spans: 4 m (knot spacing m elements) on a uniform mesh, 3 on
    /// a graded one.
    pub fn kernel_nodes(&self) -> usize {
        if self.params.mesh == MeshKind::Uniform {
            4 * self.kernel_spacing
        } else {
            3
        }
    }

    /// Half-bandwidth in nodes of the Jacobian: the elements couple neighbours; k climbers'
    /// consistent mass (Woodbury) couples their kernels' nodes (three each, chained when
    /// kernels share nodes, as for climbers in the same or adjacent elements) and one node
    /// either side, so 2k + 1 nodes cover every entry the model can produce.
    pub fn band_nodes(&self) -> usize {
        match self.climbers.len() {
            0 => 1,
            k => k * (self.kernel_nodes() - 1) + 1,
        }
    }
}

/// The centred cubic B-spline B(u) (support |u| < 2, Σ_j B(u − j) = 1) and its first and
/// second derivatives.
#[inline]
fn cubic_bspline(u: f64) -> [f64; 3] {
    let (a, s) = (u.abs(), u.signum());
    if a < 1.0 {
        [
            (4.0 - 6.0 * a * a + 3.0 * a * a * a) / 6.0,
            s * (-2.0 * a + 1.5 * a * a),
            -2.0 + 3.0 * a,
        ]
    } else if a < 2.0 {
        let b = 2.0 - a;
        [b * b * b / 6.0, -s * b * b / 2.0, b]
    } else {
        [0.0; 3]
    }
}

/// ∇φ and the Hessian of φ = −μ/|r| − ½|r_⊥|² at r (model units; r_⊥ = (x, y)).
#[inline]
fn potential_gradient(mu: f64, r: [f64; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let ir = 1.0 / r2.sqrt();
    let ir3 = ir * ir * ir;
    let g = [
        mu * r[0] * ir3 - r[0],
        mu * r[1] * ir3 - r[1],
        mu * r[2] * ir3,
    ];
    let ir5 = ir3 * ir * ir;
    let mut h = [[0.0; 3]; 3];
    for (a, row) in h.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = -3.0 * mu * r[a] * r[b] * ir5;
        }
        row[a] += mu * ir3;
    }
    h[0][0] -= 1.0;
    h[1][1] -= 1.0;
    (g, h)
}

/// N_a r_a + N_b r_b.
#[inline]
fn lerp(na: f64, nb: f64, ra: &[f64; 3], rb: &[f64; 3]) -> [f64; 3] {
    [
        na * ra[0] + nb * rb[0],
        na * ra[1] + nb * rb[1],
        na * ra[2] + nb * rb[2],
    ]
}

/// φ at r (model units).
#[inline]
fn potential(mu: f64, r: [f64; 3]) -> f64 {
    let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    -mu / r2.sqrt() - 0.5 * (r[0] * r[0] + r[1] * r[1])
}
