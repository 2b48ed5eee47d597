//! Equations of the elastic ribbon (thesis §5.3), derived, not transcribed.
//!
//! Every mass element (ribbon quadrature nodes, counterweight, climbers) sits at
//! r = R_L e_v + x i + y j with x = ξ + U(ξ), y = V(ξ) (non-dimensional, Eq. 5.10). Lagrange's
//! equations of the energies (5.10)–(5.14) are written as Newton's law in the Earth's frame
//! projected on the virtual displacements ∂r/∂q (Kane's form, identical to Lagrange's for these
//! holonomic coordinates):
//!
//!   R(q, q', q'') = Σ m Jᵀ A + ∂P_el/∂q + K_t α e_α − Q = 0,
//!
//! with, in the ribbon's (i, j) basis and τ = Ωt,
//!   A_i = ẍ − α''y − 2(1+α')ẏ − (1+α')²x − R_L cos α + G (R_L cos α + x),
//!   A_j = ÿ + α''x + 2(1+α')ẋ − (1+α')²y + R_L sin α + G (y − R_L sin α),
//! G = λR_L³/|r|³, and J's columns (−y, x) for α, (φ_k, 0) for A_k, (0, sin kπξ) for B_k,
//! (0, V_a) for C. The mass matrix is Σ m Jᵀ J: symmetric positive definite, its A, B and C
//! blocks constant except for the climbers' terms.
//!
//! Strain energy. The OCR'd Eq. (5.14) is a fourth-order truncation (after Min et al.) whose
//! v_s⁴ coefficient (½) is not the expansion of any axial strain (¼ for both the engineering
//! strain and Green–Lagrange). The model uses the exact engineering strain of the element,
//! ε = sqrt((1 + U_ξ)² + V_ξ²) − 1, with σ = E(ε + η ε̇) (Kelvin–Voigt when η > 0):
//! P_el = ½ Ω̄a² ∫ e^F ε² dξ (Ω̄a of Eq. 5.34). Its lateral tension about equilibrium is
//! ε0/(1 + ε0) where the thesis's (5.44) has ε0 − ε0²: they differ by O(ε0³) (≈ 4e-5 of ε0).
//!
//! The thrust acts between climber and ribbon (internal, as in the rigid model): it loads no
//! ribbon coordinate. Table 5.1's F_t v_de and F_t d_e^k treat it as external.

use super::basis::{aero_basis, LongitudinalBasis};
use crate::aero::AeroParams;
use crate::climber::Climber;
use crate::design::Ribbon;
use crate::quadrature::GaussLegendre;
use crate::solver::{ModelError, OdeSystem};
use nalgebra::{DMatrix, DVector};
use num_dual::DualSVec64;

mod dae;
mod mass;
mod mass_solve;
mod ode;
mod residual;
mod structured;
use structured::{Modal, ModalWork, Part};

/// Gauss points per panel of the ribbon quadrature (converged to ~1e-12: see the tests; with
/// six the equilibrium's residual at N = 5, M = 10 with the aerodynamic mode rose to 1.2e-9).
const DEFAULT_POINTS: usize = 8;

/// Size of the dual-number chunks of the Jacobian.
const CHUNK: usize = 8;
type Dual8 = DualSVec64<CHUNK>;
/// A residual-like function of (q, q') in dual numbers at fixed q''.
type DualResidual = fn(&ElasticModel, &[Dual8], &[Dual8], &[f64], &mut [Dual8]);

/// The elastic model's choices of modes (scenario table `[elastic]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeSet {
    pub longitudinal: usize,
    pub lateral: usize,
    pub aerodynamic: bool,
    pub basis: LongitudinalBasis,
}

/// Basis values at one material point.
#[derive(Debug, Clone)]
struct PointBasis {
    phi: Vec<f64>,
    dphi: Vec<f64>,
    ddphi: Vec<f64>,
    s: Vec<f64>,
    ds: Vec<f64>,
    dds: Vec<f64>,
    va: [f64; 3],
}

impl PointBasis {
    fn new(set: &ModeSet) -> Self {
        Self {
            phi: vec![0.0; set.longitudinal],
            dphi: vec![0.0; set.longitudinal],
            ddphi: vec![0.0; set.longitudinal],
            s: vec![0.0; set.lateral],
            ds: vec![0.0; set.lateral],
            dds: vec![0.0; set.lateral],
            va: [0.0; 3],
        }
    }

    fn fill(&mut self, set: &ModeSet, xi: f64, l0_over_h: f64) {
        set.basis.eval(
            set.longitudinal,
            xi,
            &mut self.phi,
            &mut self.dphi,
            &mut self.ddphi,
        );
        // sin kπξ, cos kπξ by the angle-addition recurrence (rounding grows ~k ε, 1e-14 at
        // k = 100) instead of a sin_cos per mode.
        let (s1, c1) = (std::f64::consts::PI * xi).sin_cos();
        let (mut sn, mut cs) = (s1, c1);
        for k in 0..set.lateral {
            let w = (k + 1) as f64 * std::f64::consts::PI;
            self.s[k] = sn;
            self.ds[k] = w * cs;
            self.dds[k] = -w * w * sn;
            (sn, cs) = (sn * c1 + cs * s1, cs * c1 - sn * s1);
        }
        self.va = if set.aerodynamic {
            aero_basis(xi, l0_over_h)
        } else {
            [0.0; 3]
        };
    }
}

/// A quadrature node of the ribbon.
#[derive(Debug, Clone)]
struct Node {
    xi: f64,
    /// M_p w e^F: the node's mass over m_tot.
    mass: f64,
    /// Ω̄a² w e^F: its axial stiffness.
    stiffness: f64,
}

/// A quadrature node of the aerodynamic loads (lowest `top_altitude_m` of the ribbon).
#[derive(Debug, Clone)]
struct AeroNode {
    xi: f64,
    /// w (material length over L0).
    weight: f64,
    basis: PointBasis,
}

/// Reusable buffers (the right-hand side allocates nothing).
#[derive(Debug, Clone)]
struct Work {
    mass: Option<DMatrix<f64>>,
    /// The mass matrix's α column (scratch of its assembly).
    alpha_col: Vec<f64>,
    rhs: DVector<f64>,
    res: Vec<f64>,
    /// Basis values at each climber's material point, filled by `set_time`.
    climbers: Vec<PointBasis>,
    kin: Vec<[f64; 3]>,
    zeros: Vec<f64>,
    dq: Vec<Dual8>,
    dres: Vec<Dual8>,
    cols: DMatrix<f64>,
    /// Lᵀ of the mass matrix's Cholesky factor (scratch of the Jacobian's solve).
    chol_t: DMatrix<f64>,
    /// The aerodynamic loads' ∂R/∂y (allocated with aerodynamics only).
    aero_cols: DMatrix<f64>,
}

/// The elastic model of one design, mode set and set of climbers.
#[derive(Debug, Clone)]
pub struct ElasticModel {
    pub ribbon: Ribbon,
    pub modes: ModeSet,
    pub climbers: Vec<Climber>,
    pub aero: Option<AeroParams>,
    /// Number of generalized coordinates n = 1 + N + M (+ 1).
    pub n: usize,
    pub omega: f64,
    /// L0 = L/(1 + ε0) (m).
    pub l0: f64,
    pub eps0: f64,
    pub m_tot_kg: f64,
    pub rho_m: f64,
    pub r_l: f64,
    pub lambda: f64,
    pub mc: f64,
    pub mp: f64,
    pub me: Vec<f64>,
    /// Ω̄a², Eq. (5.34).
    pub omega_a2: f64,
    pub kt: f64,
    /// η, the Kelvin–Voigt time constant over 1/Ω (0: undamped).
    pub eta: f64,
    /// L0/H of the aerodynamic basis.
    pub l0_over_h: f64,
    nodes: Vec<Node>,
    aero_nodes: Vec<AeroNode>,
    tip: PointBasis,
    /// Mass-matrix blocks of ribbon and counterweight in the A, B, C coordinates.
    mass_const: DMatrix<f64>,
    /// The accelerations' mass solve by constant factors (None: a factorisation per call).
    mass_solver: Option<mass_solve::MassSolver>,
    /// Time (s) of the last `set_time`, for the wind table.
    work_time: f64,
    work: Work,
    /// Constant modal data of the structured evaluation, and its buffers.
    modal: Modal,
    modal_work: ModalWork,
    /// The run's inputs, set once by [`ElasticModel::from_scenario`].
    pub(super) run: super::run::RunInputs,
}

/// Quadrature of the elastic ribbon: panels graded geometrically towards the base (the
/// gravity scale R_L and, with the aerodynamic mode, the boundary layer H/L0 of V_a), then
/// uniform panels short enough for sin(Mπξ)² and degree-2N polynomials; `points` Gauss nodes each.
fn elastic_rule(
    r_l: f64,
    longitudinal: usize,
    lateral: usize,
    layer: Option<f64>,
    points: usize,
    refine: usize,
) -> Vec<(f64, f64)> {
    let mut edges = vec![0.0];
    let mut e = match layer {
        Some(h) => 0.05 * h,
        None => 0.25 * r_l,
    };
    // Panels short enough for sin(Mπξ)² and for the degree-2N polynomial products.
    let uniform = 1.0 / (2 * lateral).max(longitudinal).max(8) as f64;
    while e < uniform.min(r_l) {
        edges.push(e);
        e *= 2.0;
    }
    let mut x = *edges.last().unwrap_or(&0.0);
    let panels = ((1.0 - x) / uniform).ceil() as usize;
    let step = (1.0 - x) / panels as f64;
    for _ in 0..panels {
        x += step;
        edges.push(x);
    }
    *edges.last_mut().expect("edges") = 1.0;
    GaussLegendre::new(points).composite(&edges, refine)
}

/// Aerodynamic nodes: the lowest `top_altitude_m` of the ribbon in panels of a quarter scale
/// height, 8 Gauss points each.
fn aero_nodes(
    aero: Option<&AeroParams>,
    modes: &ModeSet,
    l0: f64,
    l0_over_h: f64,
) -> Vec<AeroNode> {
    let Some(a) = aero else {
        return Vec::new();
    };
    let panels = (a.top_altitude_m / (0.25 * a.scale_height_m))
        .ceil()
        .max(1.0) as usize;
    GaussLegendre::new(8)
        .uniform(0.0, a.top_altitude_m / l0, panels)
        .into_iter()
        .map(|(xi, weight)| {
            let mut basis = PointBasis::new(modes);
            basis.fill(modes, xi, l0_over_h);
            AeroNode { xi, weight, basis }
        })
        .collect()
}

impl Work {
    fn new(n: usize, modes: &ModeSet, climbers: usize) -> Self {
        Self {
            mass: Some(DMatrix::zeros(n, n)),
            alpha_col: vec![0.0; n],
            rhs: DVector::zeros(n),
            res: vec![0.0; n],
            climbers: vec![PointBasis::new(modes); climbers],
            kin: vec![[0.0; 3]; climbers],
            zeros: vec![0.0; n],
            dq: vec![Dual8::from(0.0); 2 * n],
            dres: vec![Dual8::from(0.0); n],
            cols: DMatrix::zeros(n, 2 * n),
            chol_t: DMatrix::zeros(n, n),
            aero_cols: DMatrix::zeros(0, 0),
        }
    }
}

/// Local kinematics of one material point (non-dimensional), generic for AD.
struct Point<D> {
    x: D,
    y: D,
    xd: D,
    yd: D,
    xdd: D,
    ydd: D,
}

impl ElasticModel {
    /// Builds the model. `ribbon` is the elastic ribbon ([`Ribbon::new`]); `eta` the
    /// Kelvin–Voigt time constant over 1/Ω; `scale_height_m` the H of V_a.
    pub fn new(
        ribbon: Ribbon,
        modes: ModeSet,
        climbers: Vec<Climber>,
        aero: Option<AeroParams>,
        torsional_stiffness_n_m_rad: f64,
        eta: f64,
        scale_height_m: f64,
    ) -> Self {
        Self::with_rule(
            ribbon,
            modes,
            climbers,
            aero,
            torsional_stiffness_n_m_rad,
            eta,
            scale_height_m,
            DEFAULT_POINTS,
            1,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn with_rule(
        ribbon: Ribbon,
        modes: ModeSet,
        climbers: Vec<Climber>,
        aero: Option<AeroParams>,
        kt_si: f64,
        eta: f64,
        scale_height_m: f64,
        points: usize,
        refine: usize,
    ) -> Self {
        let earth = ribbon.earth;
        let omega = earth.rotation_rate_rad_s;
        let l0 = ribbon.unstretched_length_m;
        let r_l = earth.radius_m / l0;
        let rho_m = ribbon.params.density_kg_m3 * ribbon.params.max_area_m2;
        let m_c = ribbon.counterweight_mass_kg();
        let m_e: f64 = climbers.iter().map(|c| c.mass_kg).sum();
        let raw = elastic_rule(
            r_l,
            modes.longitudinal,
            modes.lateral,
            modes.aerodynamic.then_some(scale_height_m / l0),
            points,
            refine,
        );
        let i1: f64 = raw
            .iter()
            .map(|(x, w)| w * ribbon.taper_exponent(x * l0).exp())
            .sum();
        // m_tot excludes the base (§5.3).
        let m_tot = m_c + m_e + rho_m * l0 * i1;
        let mp = rho_m * l0 / m_tot;
        let omega_a2 =
            ribbon.params.modulus_pa * ribbon.params.max_area_m2 / (m_tot * l0 * omega * omega);
        let l0_over_h = l0 / scale_height_m;
        let nodes: Vec<Node> = raw
            .iter()
            .map(|&(xi, w)| {
                let ef = w * ribbon.taper_exponent(xi * l0).exp();
                Node {
                    xi,
                    mass: mp * ef,
                    stiffness: omega_a2 * ef,
                }
            })
            .collect();
        let mut tip = PointBasis::new(&modes);
        tip.fill(&modes, 1.0, l0_over_h);
        let aero_nodes = aero_nodes(aero.as_ref(), &modes, l0, l0_over_h);
        let n = 1 + modes.longitudinal + modes.lateral + usize::from(modes.aerodynamic);
        let mc = m_c / m_tot;
        let mut model = Self {
            me: climbers.iter().map(|c| c.mass_kg / m_tot).collect(),
            work: Work::new(n, &modes, climbers.len()),
            climbers,
            aero,
            n,
            omega,
            l0,
            eps0: ribbon.strain,
            m_tot_kg: m_tot,
            rho_m,
            r_l,
            lambda: earth.gravitational_parameter_m3_s2 / (omega * omega * earth.radius_m.powi(3)),
            mc,
            mp,
            omega_a2,
            kt: kt_si / (m_tot * omega * omega * l0 * l0),
            eta,
            l0_over_h,
            nodes,
            aero_nodes,
            tip,
            mass_const: DMatrix::zeros(n, n),
            mass_solver: None,
            work_time: 0.0,
            modal: Modal::default(),
            modal_work: ModalWork::default(),
            run: Default::default(),
            modes,
            ribbon,
        };
        if model.aero.is_some() {
            model.work.aero_cols = DMatrix::zeros(n, 2 * n);
        }
        model.modal = Modal::new(&model);
        model.mass_const = model.constant_mass();
        model.mass_solver = mass_solve::MassSolver::new(&model);
        model.modal_work = ModalWork::new(
            model.nodes.len() + 1,
            n,
            model.modes.longitudinal,
            model.nl(),
            model.modes.lateral,
        );
        model
    }

    /// The same model with Kelvin–Voigt time constant η (over 1/Ω): the last step of
    /// construction when η depends on the undamped model's first longitudinal frequency.
    pub(super) fn with_damping(mut self, eta: f64) -> Self {
        self.eta = eta;
        self
    }

    /// The ribbon quadrature as (ξ, w e^F) pairs.
    pub fn ribbon_nodes(&self) -> Vec<(f64, f64)> {
        self.nodes
            .iter()
            .map(|n| (n.xi, n.mass / self.mp))
            .collect()
    }

    /// (U, V, U_ξ, V_ξ) at material coordinate ξ for coordinates q.
    pub fn field_at(&self, xi: f64, q: &[f64]) -> [f64; 4] {
        let mut b = PointBasis::new(&self.modes);
        b.fill(&self.modes, xi, self.l0_over_h);
        let zeros = vec![0.0; self.n];
        let (p, us, vs, _, _) = self.point(&b, q, &zeros, &zeros, xi, 0.0, 0.0);
        [p.x - xi, p.y, us, vs]
    }

    /// (U, V, U_ξ, V_ξ) at ξ for coordinates q and their rates of change along q' (per τ),
    /// exactly, by a dual number carrying q'.
    pub fn field_and_rate_at(&self, xi: f64, q: &[f64], qp: &[f64]) -> [num_dual::Dual64; 4] {
        use num_dual::Dual64;
        let mut b = PointBasis::new(&self.modes);
        b.fill(&self.modes, xi, self.l0_over_h);
        let qd: Vec<Dual64> = q.iter().zip(qp).map(|(a, r)| Dual64::new(*a, *r)).collect();
        let zeros_d = vec![Dual64::from(0.0); self.n];
        let zeros = vec![0.0; self.n];
        let (p, us, vs, _, _) = self.point(&b, &qd, &zeros_d, &zeros, xi, 0.0, 0.0);
        [p.x - xi, p.y, us, vs]
    }

    /// The rate of change of the tension at ξ along q' (N per τ), exactly.
    pub fn tension_rate_n(&self, xi: f64, q: &[f64], qp: &[f64]) -> f64 {
        let [_, _, us, vs] = self.field_and_rate_at(xi, q, qp);
        use num_dual::DualNum;
        let one = num_dual::Dual64::from(1.0);
        let eps = ((one + us) * (one + us) + vs * vs).sqrt() - one;
        self.ribbon.params.modulus_pa * self.ribbon.area_m2(xi * self.l0) * eps.eps
    }

    /// Tension E A(s) ε at material coordinate ξ (N).
    pub fn tension_n(&self, xi: f64, q: &[f64]) -> f64 {
        let [_, _, us, vs] = self.field_at(xi, q);
        let eps = ((1.0 + us).powi(2) + vs * vs).sqrt() - 1.0;
        self.ribbon.params.modulus_pa * self.ribbon.area_m2(xi * self.l0) * eps
    }

    /// Kinematics (ξ_e, ξ_e', ξ_e'') of climber k at τ.
    pub fn climber_kinematics(&self, k: usize, tau: f64) -> [f64; 3] {
        self.climbers[k].kinematics(tau)
    }

    /// Thrust each climber needs along the local ribbon tangent (N), from its own equation
    /// of motion (5.27) at state y.
    pub fn thrust_n(&mut self, tau: f64, y: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        let n = self.n;
        let mut ydot = vec![0.0; 2 * n];
        self.rhs(tau, y, &mut ydot)?;
        let (q, qp) = y.split_at(n);
        let qpp = &ydot[n..];
        let (sa, ca) = q[0].sin_cos();
        let w1 = qp[0] + 1.0;
        for (k, c) in self.climbers.iter().enumerate() {
            let [xi, xr, xa] = self.work.kin[k];
            let (p, us, vs, _, _) = self.point(&self.work.climbers[k], q, qp, qpp, xi, xr, xa);
            let (ai, aj) = self.accel(&p, ca, sa, w1, qpp[0]);
            let t = ((1.0 + us).powi(2) + vs * vs).sqrt();
            out[k] =
                c.mass_kg * self.omega * self.omega * self.l0 * (ai * (1.0 + us) + aj * vs) / t;
        }
        Ok(())
    }

    /// Inertial position and velocity (m, m/s; Earth-centred, in the Earth-fixed (e_v, e_h)
    /// basis at the instant, the frame's rotation included) of climber k at state y.
    pub fn climber_inertial_state(
        &mut self,
        k: usize,
        tau: f64,
        y: &[f64],
    ) -> ([f64; 2], [f64; 2]) {
        self.set_time(tau);
        let n = self.n;
        let (q, qp) = y.split_at(n);
        let [xi, xr, xa] = self.work.kin[k];
        let (p, ..) = self.point(&self.work.climbers[k], q, qp, &self.work.zeros, xi, xr, xa);
        let (sa, ca) = q[0].sin_cos();
        // r = R_L e_v + x i + y j; ṙ = (ẋ − α'y) i + (ẏ + α'x) j relative to the Earth.
        let rv = self.r_l + p.x * ca - p.y * sa;
        let rh = p.x * sa + p.y * ca;
        let vi = p.xd - qp[0] * p.y;
        let vj = p.yd + qp[0] * p.x;
        let (l, w) = (self.l0, self.omega);
        let pos = [rv * l, rh * l];
        let vel = [
            (vi * ca - vj * sa) * l * w - w * pos[1],
            (vi * sa + vj * ca) * l * w + w * pos[0],
        ];
        (pos, vel)
    }

    /// Index of A_1, B_1 and C in q.
    pub fn ia(&self) -> usize {
        1
    }
    pub fn ib(&self) -> usize {
        1 + self.modes.longitudinal
    }
    pub fn ic(&self) -> Option<usize> {
        self.modes
            .aerodynamic
            .then_some(1 + self.modes.longitudinal + self.modes.lateral)
    }

    /// The equilibrium of Eq. (5.36): α = 0, U = ε0 ξ, V = 0 (as coordinates q).
    pub fn equilibrium(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.n];
        // ε0 ξ is φ_1 in both bases.
        if self.modes.longitudinal > 0 {
            q[self.ia()] = self.eps0;
        }
        q
    }

    /// Σ over nodes of f(node) (ribbon integrals with the model's quadrature).
    pub fn ribbon_integral(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.nodes.iter().map(|n| n.mass / self.mp * f(n.xi)).sum()
    }

    /// Mass-matrix blocks that do not change: ribbon and counterweight in A, B, C, the
    /// modal integrals Σ m φ φᵀ and Σ m ψ ψᵀ (GEMMs over the mass points, not a sum of
    /// outer products per node).
    fn constant_mass(&self) -> DMatrix<f64> {
        let (n, na, nl) = (self.n, self.modes.longitudinal, self.nl());
        let mut m = DMatrix::zeros(n, n);
        m.view_mut((1, 1), (na, na)).copy_from(&self.modal.m_pp);
        m.view_mut((1 + na, 1 + na), (nl, nl))
            .copy_from(&self.modal.m_ss);
        m
    }
}

/// A windy elastic test model for the unit tests of the evaluation's parts: N = `na`,
/// M = `nb`, the aerodynamic mode with 20 m/s of wind, Kelvin–Voigt damping, a 500 kg climber
/// over the whole ribbon and, with `second`, a 300 kg one descending from 0.6 to 0.2 L.
#[cfg(test)]
pub(super) fn windy_test_model(na: usize, nb: usize, second: bool) -> ElasticModel {
    let mut text = format!(
        "model = \"elastic\"\n[elastic]\nlongitudinal_modes = {na}\nlateral_modes = {nb}\n\
         aerodynamic_mode = true\ndamping_ratio = 0.05\n[aerodynamics]\n\
         wind_eastward_m_s = 20.0\n[run]\naccept_overstress = true\n[[climbers]]\n\
         mass_kg = 500.0\nfrom_fraction = 0.0\nto_fraction = 1.0\nspeed_km_h = 200.0\n\
         time_ratio = 0.1\n"
    );
    if second {
        text.push_str(
            "[[climbers]]\nmass_kg = 300.0\nfrom_fraction = 0.6\nto_fraction = 0.2\n\
             speed_km_h = 150.0\ntime_ratio = 0.1\n",
        );
    }
    let s = crate::scenario::Scenario::from_toml(&text, "windy", &[]).expect("test scenario");
    ElasticModel::from_scenario(&s).expect("test model")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::RibbonParams;
    use crate::earth::Earth;

    fn matrices(points: usize, refine: usize) -> (DMatrix<f64>, DMatrix<f64>, usize) {
        let ribbon = Ribbon::new(Earth::default(), RibbonParams::default()).unwrap();
        let modes = ModeSet {
            longitudinal: 5,
            lateral: 50,
            aerodynamic: true,
            basis: LongitudinalBasis::Legendre,
        };
        let mut m = ElasticModel::with_rule(
            ribbon,
            modes,
            vec![],
            None,
            0.0,
            0.0,
            7074.0,
            points,
            refine,
        );
        let q = m.equilibrium();
        let mass = m.mass_matrix(0.0, &q);
        let (k, _) = m.stiffness_and_gyroscopic(0.0, &q);
        (mass, k, m.nodes.len())
    }

    #[test]
    fn quadrature_is_converged() {
        // Mass and stiffness matrices (aerodynamic mode included) against a rule with four
        // times the points: the default rule is converged to ~1e-12 of their largest entries.
        let (mf, kf, _) = matrices(12, 2);
        let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / b.amax();
        let (m, k, nodes) = matrices(DEFAULT_POINTS, 1);
        let (em, ek) = (rel(&m, &mf), rel(&k, &kf));
        eprintln!("{DEFAULT_POINTS} points ({nodes} nodes): mass {em:e}, stiffness {ek:e}");
        assert!(em < 1e-12 && ek < 1e-12, "mass {em:e}, stiffness {ek:e}");
    }
}
