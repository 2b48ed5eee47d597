use super::params::{BaseParams, ThrustReaction};
use crate::ad::Real;
use crate::aero::{AeroFrame, AeroParams, AeroTable};
use crate::climber::Climber;
use crate::design::Ribbon;
use crate::quadrature::GaussLegendre;
use crate::solver::{Jacobian, JacobianMatrix, ModelError, OdeSystem};
use num_dual::DualSVec64;

/// States of the mobile-base model: [α, α', D_b, D_b'] (τ-derivatives, D_b = d_b/h).
/// With a fixed base only the first two.
pub const RIGID_STATE_NAMES: [&str; 4] = ["alpha", "alpha_prime", "base_d", "base_d_prime"];

/// The model of one design and one set of climbers, with every constant built once.
#[derive(Debug, Clone)]
pub struct RigidModel {
    pub ribbon: Ribbon,
    pub base: BaseParams,
    pub climbers: Vec<Climber>,
    aero: Option<AeroTable>,
    /// Ω (rad/s), the time scale: τ = Ωt.
    pub omega: f64,
    /// L0 = L (m): no strain in the rigid ribbon (Ch. 3).
    pub l0: f64,
    /// h (m), the base displacement scale.
    pub h: f64,
    /// m_tot = m_b + m_c + Σ m_e + I_1 (kg), Eq. (3.10).
    pub m_tot_kg: f64,
    /// ρ_m = γ A_m (kg/m).
    pub rho_m: f64,
    /// R_L = R/L0, h_L = h/L0, λ = μ/(Ω²R³), Eqs. (3.13), (3.19).
    pub r_l: f64,
    pub h_l: f64,
    pub lambda: f64,
    /// M_b, M_c, M_p, Eq. (3.11), and M_e of each climber.
    pub mb: f64,
    pub mc: f64,
    pub mp: f64,
    pub me: Vec<f64>,
    /// Î_1, Î_2, Î_3, Eq. (3.20).
    pub i_hat: [f64; 3],
    /// K_b, C_b, K_t, Eq. (3.18).
    pub kb: f64,
    pub cb: f64,
    pub kt: f64,
    /// Ribbon quadrature: ξ_k and W_k = w_k exp F(ξ_k), so ∫₀¹ e^F φ dξ ≈ Σ W_k φ(ξ_k).
    nodes: Vec<f64>,
    weights: Vec<f64>,
    /// Workspace: (D_e, D_e', D_e'') of each climber at the current τ.
    kin: Vec<[f64; 3]>,
    /// Each climber's first leg as built: what setting its parameters back restores.
    pub(super) built_legs: Vec<Option<crate::climber::Leg>>,
    /// The run's inputs, set once by [`RigidModel::from_scenario`]: initial state (model
    /// units), set-up warnings, and the single-leg closed form of Eq. (4.24).
    pub(super) y0: Vec<f64>,
    pub(super) warnings: Vec<String>,
    pub(super) closed_form: Option<super::build::SingleTransit>,
    /// ω_b (per τ), the base mode of the free base at rest ([`RigidModel::base_mode_frequency`]),
    /// set by [`RigidModel::from_scenario`].
    pub(super) base_mode: Option<f64>,
}

/// The mass-normalised coefficients of the equations (M_b, M_c, M_p, M_e, K_b, C_b, K_t, and
/// the aerodynamic forces' scales), which the differentiable parameters move: the model's own
/// as constants, or dual numbers for ∂f/∂p ([`super::sensitivity`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Coefficients<D> {
    pub(super) mb: D,
    pub(super) mc: D,
    pub(super) mp: D,
    pub(super) kb: D,
    pub(super) cb: D,
    pub(super) kt: D,
    /// 1/(m_tot Ω² L0²) and 1/(m_tot Ω² h).
    pub(super) aero_alpha: D,
    pub(super) aero_base: D,
    /// M_e of climber k is the model's M_e · `me_scale` (m_tot's change), plus the tangent
    /// `me_own.1` of the one climber `me_own.0` whose mass is the parameter ([`NONE`] for
    /// none: plain fields, not options, whose unused payload would be uninitialised memory
    /// that optimised code may compare before the discriminant).
    pub(super) me_scale: D,
    pub(super) me_own: (usize, D),
    /// (D_e, D_e', D_e'') of the one climber `kin_own.0` whose motion the parameter moves, in
    /// place of the model's kinematics at the time last set ([`NONE`] for none).
    pub(super) kin_own: (usize, [D; 3]),
}

/// No climber, in [`Coefficients`]' `me_own` and `kin_own`.
pub(super) const NONE: usize = usize::MAX;

impl<D: Real> Coefficients<D> {
    fn me(&self, model: &RigidModel, k: usize) -> D {
        let own = self.me_scale * model.me[k];
        if self.me_own.0 == k {
            own + self.me_own.1
        } else {
            own
        }
    }

    fn kin(&self, model: &RigidModel, k: usize) -> [D; 3] {
        if self.kin_own.0 == k {
            self.kin_own.1
        } else {
            model.kin[k].map(D::from)
        }
    }
}

/// Ribbon quadrature: panels graded geometrically towards the base, where the gravity
/// integrands vary on the scale R_L = R/L0, and 16 Gauss points per panel (converged to
/// round-off, see the tests).
fn ribbon_rule(r_l: f64, points: usize, refine: usize) -> Vec<(f64, f64)> {
    let mut edges = vec![0.0];
    let mut e = 0.25 * r_l;
    while e < 1.0 {
        edges.push(e);
        e *= 2.0;
    }
    edges.push(1.0);
    GaussLegendre::new(points).composite(&edges, refine)
}

impl RigidModel {
    /// Builds the model. `ribbon` should be [`Ribbon::rigid`] (ε0 = 0, L0 = L).
    pub fn new(
        ribbon: Ribbon,
        base: BaseParams,
        climbers: Vec<Climber>,
        aero: Option<AeroParams>,
    ) -> Self {
        Self::with_rule(ribbon, base, climbers, aero, 16, 1)
    }

    fn with_rule(
        ribbon: Ribbon,
        base: BaseParams,
        climbers: Vec<Climber>,
        aero: Option<AeroParams>,
        points: usize,
        refine: usize,
    ) -> Self {
        let earth = ribbon.earth;
        let omega = earth.rotation_rate_rad_s;
        let l0 = ribbon.unstretched_length_m;
        let h = base.displacement_scale_m;
        let r_l = earth.radius_m / l0;
        let rho_m = ribbon.params.density_kg_m3 * ribbon.params.max_area_m2;
        let mut nodes = Vec::new();
        let mut weights = Vec::new();
        for (xi, w) in ribbon_rule(r_l, points, refine) {
            nodes.push(xi);
            weights.push(w * ribbon.taper_exponent(xi * l0).exp());
        }
        let mut i_hat = [0.0; 3];
        for (xi, w) in nodes.iter().zip(&weights) {
            i_hat[0] += w;
            i_hat[1] += w * xi;
            i_hat[2] += w * xi * xi;
        }
        let n = climbers.len();
        let mut model = Self {
            me: vec![0.0; n],
            kin: vec![[0.0; 3]; n],
            built_legs: climbers.iter().map(|c| c.legs.first().copied()).collect(),
            climbers,
            aero: aero.map(AeroTable::new),
            omega,
            l0,
            h,
            rho_m,
            r_l,
            h_l: h / l0,
            lambda: earth.gravitational_parameter_m3_s2 / (omega * omega * earth.radius_m.powi(3)),
            m_tot_kg: 0.0,
            mb: 0.0,
            mc: 0.0,
            mp: 0.0,
            i_hat,
            kb: 0.0,
            cb: 0.0,
            kt: 0.0,
            nodes,
            weights,
            ribbon,
            base,
            y0: vec![0.0; if base.fixed { 2 } else { 4 }],
            warnings: Vec::new(),
            closed_form: None,
            base_mode: None,
        };
        model.normalise();
        model
    }

    /// m_tot (Eq. 3.10) and the coefficients it divides (Eqs. 3.11, 3.18), from the base's,
    /// the climbers' and the ribbon's SI values.
    pub(super) fn normalise(&mut self) {
        let (base, omega, l0) = (&self.base, self.omega, self.l0);
        let m_c = self.ribbon.counterweight_mass_kg();
        let m_e_total: f64 = self.climbers.iter().map(|c| c.mass_kg).sum();
        let m_tot = base.mass_kg + m_c + m_e_total + self.rho_m * l0 * self.i_hat[0];
        let (kb, cb) = if base.fixed {
            (0.0, 0.0)
        } else {
            (
                base.anchor_stiffness_n_m / (m_tot * omega * omega),
                base.anchor_damping_n_s_m / (m_tot * omega),
            )
        };
        self.kt = base.torsional_stiffness_n_m_rad / (m_tot * omega * omega * l0 * l0);
        (self.kb, self.cb) = (kb, cb);
        self.mb = base.mass_kg / m_tot;
        self.mc = m_c / m_tot;
        self.mp = self.rho_m * l0 / m_tot;
        for (me, c) in self.me.iter_mut().zip(&self.climbers) {
            *me = c.mass_kg / m_tot;
        }
        self.m_tot_kg = m_tot;
    }

    /// The fastest mode of the free base at rest without climbers' motion (τ = 0, y = 0):
    /// the largest |λ| of the Jacobian. Without an anchor it is the floating base pulled back
    /// by gravity on the Earth's curvature, ω_b ≈ √(μ/R³)/Ω = √λ ≈ 17 per τ (Schuler's
    /// 84-minute period), undamped (tests/rigid.rs follows it along Fig. 4.2). None with a
    /// fixed base.
    pub fn base_mode_frequency(&mut self) -> Option<f64> {
        if self.base.fixed {
            return None;
        }
        let mut data = vec![0.0; 16];
        let mut jac = JacobianMatrix::dense(&mut data, 4);
        self.set_time(0.0);
        self.jacobian_n::<4>(0.0, &[0.0; 4], &mut jac);
        let j = nalgebra::Matrix4::from_fn(|r, c| jac.get(r, c));
        j.complex_eigenvalues()
            .iter()
            .map(|e| e.norm())
            .reduce(f64::max)
            .filter(|w| w.is_finite())
    }

    /// The aerodynamic parameters, if the model has aerodynamics.
    pub fn aero_params(&self) -> Option<&AeroParams> {
        self.aero.as_ref().map(|t| &t.params)
    }

    /// Number of states: 4, or 2 with a fixed base.
    pub fn state_dim(&self) -> usize {
        if self.base.fixed {
            2
        } else {
            4
        }
    }

    /// ∫₀¹ exp F(ξ) f(ξ) dξ by the model's ribbon quadrature.
    pub fn ribbon_integral(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(|(&x, &w)| w * f(x))
            .sum()
    }

    /// I_1 ρ_m L0: the ribbon's mass by this model's quadrature (kg).
    pub fn ribbon_mass_kg(&self) -> f64 {
        self.rho_m * self.l0 * self.i_hat[0]
    }

    /// m_c (kg).
    pub fn counterweight_mass_kg(&self) -> f64 {
        self.mc * self.m_tot_kg
    }

    /// Fills the climbers' kinematics at τ (the workspace every evaluation reads).
    pub(super) fn set_time(&mut self, tau: f64) {
        for (k, c) in self.climbers.iter().enumerate() {
            self.kin[k] = c.kinematics(tau);
        }
    }

    /// Kinematics (D_e, D_e', D_e'') of climber k at τ.
    pub fn climber_kinematics(&self, k: usize, tau: f64) -> [f64; 3] {
        self.climbers[k].kinematics(tau)
    }

    /// Σ m ρ⁻³ and Σ m ξ ρ⁻³ over the ribbon, counterweight, climbers and base (ρ = |r|/L0),
    /// the two sums the gravity terms need.
    fn gravity_sums<D: Real>(&self, ca: D, sa: D, hdb: D, c: &Coefficients<D>) -> (D, D) {
        let inv3 = |xi: f64| {
            let rv = ca * xi + self.r_l;
            let rh = sa * xi + hdb;
            let r2 = rv * rv + rh * rh;
            (r2 * r2.sqrt()).recip()
        };
        let mut s0 = D::from(0.0);
        let mut s1 = D::from(0.0);
        for (&xi, &w) in self.nodes.iter().zip(&self.weights) {
            let g = inv3(xi) * (c.mp * w);
            s0 += g;
            s1 += g * xi;
        }
        let gc = inv3(1.0) * c.mc;
        s0 += gc;
        s1 += gc;
        let inv3_d = |xi: D| {
            let rv = ca * xi + self.r_l;
            let rh = sa * xi + hdb;
            let r2 = rv * rv + rh * rh;
            (r2 * r2.sqrt()).recip()
        };
        for k in 0..self.me.len() {
            let de = c.kin(self, k)[0];
            let g = inv3_d(de) * c.me(self, k);
            s0 += g;
            s1 += g * de;
        }
        s0 += inv3(0.0) * c.mb;
        (s0, s1)
    }

    /// (α'', D_b'') at the time last set, for any scalar type (f64, or dual numbers for the
    /// Jacobian). With a fixed base D_b ≡ 0 and D_b'' is returned as 0.
    pub fn accelerations<D: Real>(&self, tau: f64, y: [D; 4]) -> (D, D) {
        self.accelerations_with(tau, y, &self.coefficients())
    }

    /// The model's own [`Coefficients`], as constants of type `D`.
    pub(super) fn coefficients<D: Real>(&self) -> Coefficients<D> {
        let w2 = self.omega * self.omega;
        Coefficients {
            mb: D::from(self.mb),
            mc: D::from(self.mc),
            mp: D::from(self.mp),
            kb: D::from(self.kb),
            cb: D::from(self.cb),
            kt: D::from(self.kt),
            aero_alpha: D::from(1.0 / (self.m_tot_kg * w2 * self.l0 * self.l0)),
            aero_base: D::from(1.0 / (self.m_tot_kg * w2 * self.h)),
            me_scale: D::from(1.0),
            me_own: (NONE, D::from(0.0)),
            kin_own: (NONE, [D::from(0.0); 3]),
        }
    }

    /// [`accelerations`](Self::accelerations) with the mass-normalised coefficients `c`
    /// (the model's own, or dual numbers carrying their derivatives with respect to a
    /// parameter: [`super::sensitivity`]).
    pub(super) fn accelerations_with<D: Real>(
        &self,
        tau: f64,
        y: [D; 4],
        c: &Coefficients<D>,
    ) -> (D, D) {
        let [alpha, ap, db, dbp] = y;
        let (sa, ca) = alpha.sin_cos();
        let w1 = ap + 1.0;
        let lr3 = self.lambda * self.r_l.powi(3);
        // Sums over masses of ξ (S1) and ξ² (J), Coriolis and climber-acceleration sums.
        let mut s1 = c.mc + c.mp * self.i_hat[1];
        let mut j = c.mc + c.mp * self.i_hat[2];
        let zero = D::from(0.0);
        let (mut cor, mut acc, mut vel) = (zero, zero, zero);
        for k in 0..self.me.len() {
            let me = c.me(self, k);
            let [de, dep, depp] = c.kin(self, k);
            s1 += me * de;
            j += me * de * de;
            cor += me * de * dep;
            acc += me * depp;
            vel += me * dep;
        }
        let hdb = db * self.h_l;
        let (g0, g1) = self.gravity_sums(ca, sa, hdb, c);
        // Generalized forces, Table 3.1 (aerodynamics; the thrust term below).
        let (mut qa, mut qb) = (D::from(0.0), D::from(0.0));
        if let Some(table) = &self.aero {
            let t = tau / self.omega;
            let frame = AeroFrame {
                radius_m: self.ribbon.earth.radius_m,
            };
            let (fa, fb) = table.generalized_forces(
                &frame,
                table.params.wind_at(t),
                alpha,
                ap * self.omega,
                db * self.h,
                dbp * (self.h * self.omega),
            );
            qa = fa * c.aero_alpha;
            qb = fb * c.aero_base;
        }
        // α equation, Eq. (3.17): J α'' + h_L S1 cos α D_b'' = r1.
        let ga = (hdb * ca - sa * self.r_l) * g1 * lr3;
        let r1 = qa
            - alpha * c.kt
            - w1 * (cor * 2.0)
            - (dbp * sa * (2.0 * self.h_l) - hdb * ca + sa * self.r_l) * s1
            - ga;
        if self.base.fixed {
            return (r1 * j.recip(), D::from(0.0));
        }
        // D_b equation, Eq. (3.16): (S1 cos α/h_L) α'' + m22 D_b'' = r2.
        let gb = (db * g0 + sa * (g1 * (1.0 / self.h_l))) * lr3;
        let mut r2 = qb - db * c.kb - dbp * c.cb + db
            - ((sa * acc + ca * w1 * (vel * 2.0)) - w1 * w1 * sa * s1) * (1.0 / self.h_l)
            - gb;
        let mut m22 = D::from(1.0);
        if self.base.thrust_reaction == ThrustReaction::ThesisExternal {
            // Q_db = Σ F_T sin α: F_T/(m_tot Ω² h) = (M_e/h_L)(i·A)/(Ω² L0), whose D_b'' part
            // h_L D_b'' sin α moves to the left-hand side.
            for k in 0..self.me.len() {
                let me = c.me(self, k);
                let [de, _, depp] = c.kin(self, k);
                let rv = ca * de + self.r_l;
                let rh = sa * de + hdb;
                let r2e = rv * rv + rh * rh;
                let grav = (ca * self.r_l + hdb * sa + de) * (r2e * r2e.sqrt()).recip() * lr3;
                let rest = -(w1 * w1) * de - hdb * sa - ca * (dbp * (2.0 * self.h_l) + self.r_l)
                    + grav
                    + depp;
                r2 += rest * sa * (me / self.h_l);
                m22 -= sa * sa * me;
            }
        }
        let m12 = ca * (s1 * self.h_l);
        let m21 = ca * (s1 / self.h_l);
        let det = m22 * j - m12 * m21;
        let app = (r1 * m22 - m12 * r2) / det;
        let dbpp = (r2 * j - m21 * r1) / det;
        (app, dbpp)
    }

    fn full_state(&self, y: &[f64]) -> [f64; 4] {
        if self.base.fixed {
            [y[0], y[1], 0.0, 0.0]
        } else {
            [y[0], y[1], y[2], y[3]]
        }
    }

    /// Thrust each climber's motor must give (N), F_T = m_e (i·A), Eq. (3.15), at state y.
    pub fn thrust_n(&mut self, tau: f64, y: &[f64], out: &mut [f64]) {
        self.set_time(tau);
        let s = self.full_state(y);
        let (_, dbpp) = self.accelerations(tau, s);
        let [alpha, ap, db, dbp] = s;
        let (sa, ca) = alpha.sin_cos();
        let lr3 = self.lambda * self.r_l.powi(3);
        let hdb = self.h_l * db;
        for (k, c) in self.climbers.iter().enumerate() {
            let [de, _, depp] = self.kin[k];
            let rv = self.r_l + de * ca;
            let rh = hdb + de * sa;
            let r = (rv * rv + rh * rh).sqrt();
            let nd = depp - (1.0 + ap).powi(2) * de + self.h_l * (dbpp - db) * sa
                - (2.0 * self.h_l * dbp + self.r_l) * ca
                + lr3 * (de + self.r_l * ca + hdb * sa) / r.powi(3);
            out[k] = c.mass_kg * self.omega * self.omega * self.l0 * nd;
        }
    }

    /// Altitude of a point at ribbon coordinate ξ (m), for state y.
    pub fn altitude_m(&self, xi: f64, y: &[f64]) -> f64 {
        let [alpha, _, db, _] = self.full_state(y);
        let rv = self.r_l + xi * alpha.cos();
        let rh = self.h_l * db + xi * alpha.sin();
        (rv * rv + rh * rh).sqrt() * self.l0 - self.ribbon.earth.radius_m
    }

    /// The Jacobi integral (energy in the rotating frame) over m_tot Ω² L0², conserved when
    /// the climbers are parked and nothing does work (no wind, no damping):
    /// ½ Σ m |ṙ_rel|² − Σ m (μ/|r| + ½ Ω²|r|²) + ½ k_b d_b² + ½ k_t α².
    pub fn jacobi_integral(&mut self, tau: f64, y: &[f64]) -> f64 {
        self.set_time(tau);
        let [alpha, ap, db, dbp] = self.full_state(y);
        let (sa, ca) = alpha.sin_cos();
        let lr3 = self.lambda * self.r_l.powi(3);
        let hdb = self.h_l * db;
        let hdbp = self.h_l * dbp;
        let point = |xi: f64, xip: f64, m: f64| {
            let rv = self.r_l + xi * ca;
            let rh = hdb + xi * sa;
            let r2 = rv * rv + rh * rh;
            // ṙ_rel = ḋ_b e_h + ṡ i + s α̇ j.
            let vv = xip * ca - xi * ap * sa;
            let vh = hdbp + xip * sa + xi * ap * ca;
            m * (0.5 * (vv * vv + vh * vh) - lr3 / r2.sqrt() - 0.5 * r2)
        };
        let mut e = 0.0;
        for (&xi, &w) in self.nodes.iter().zip(&self.weights) {
            e += point(xi, 0.0, w * self.mp);
        }
        e += point(1.0, 0.0, self.mc) + point(0.0, 0.0, self.mb);
        for (k, &me) in self.me.iter().enumerate() {
            e += point(self.kin[k][0], self.kin[k][1], me);
        }
        e + 0.5 * self.kb * hdb * hdb + 0.5 * self.kt * alpha * alpha
    }

    fn jacobian_n<const N: usize>(&self, tau: f64, y: &[f64], jac: &mut JacobianMatrix<'_>) {
        let mut d: [DualSVec64<N>; 4] = [DualSVec64::from(0.0); 4];
        for i in 0..N {
            d[i] = DualSVec64::from(y[i]).derivative(i);
        }
        let (app, dbpp) = self.accelerations(tau, d);
        let rows: [&DualSVec64<N>; 2] = [&app, &dbpp];
        // ydot = [α', α'', D_b', D_b''].
        for c in 0..N {
            let e = |v: &DualSVec64<N>| v.eps.unwrap_generic(nalgebra::Const::<N>, nalgebra::U1)[c];
            jac.set(0, c, if c == 1 { 1.0 } else { 0.0 });
            jac.set(1, c, e(rows[0]));
            if N == 4 {
                jac.set(2, c, if c == 3 { 1.0 } else { 0.0 });
                jac.set(3, c, e(rows[1]));
            }
        }
    }
}

impl OdeSystem for RigidModel {
    fn dim(&self) -> usize {
        self.state_dim()
    }

    fn rhs(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.set_time(tau);
        let s = self.full_state(y);
        let (app, dbpp) = self.accelerations(tau, s);
        ydot[0] = y[1];
        ydot[1] = app;
        if !self.base.fixed {
            ydot[2] = y[3];
            ydot[3] = dbpp;
        }
        if !(app.is_finite() && dbpp.is_finite()) {
            return Err(ModelError::recoverable(format!(
                "non-finite acceleration at τ = {} (α = {}, D_b = {})",
                crate::check::show(tau),
                crate::check::show(s[0]),
                crate::check::show(s[2])
            )));
        }
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }

    fn parameters(&mut self) -> Option<&mut dyn crate::solver::Parameters> {
        Some(self)
    }
}

impl Jacobian for RigidModel {
    fn jacobian(
        &mut self,
        tau: f64,
        y: &[f64],
        _fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        if self.base.fixed {
            self.jacobian_n::<2>(tau, y, jac);
        } else {
            self.jacobian_n::<4>(tau, y, jac);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::RibbonParams;
    use crate::earth::Earth;

    fn model(rule: (usize, usize)) -> RigidModel {
        let ribbon = Ribbon::rigid(Earth::default(), RibbonParams::default()).unwrap();
        RigidModel::with_rule(ribbon, BaseParams::default(), vec![], None, rule.0, rule.1)
    }

    #[test]
    fn ribbon_integrals_are_converged_and_match_the_design() {
        let a = model((16, 1));
        let b = model((24, 4));
        for i in 0..3 {
            assert!(((a.i_hat[i] - b.i_hat[i]) / b.i_hat[i]).abs() < 1e-14);
        }
        let design = a.ribbon.ribbon_mass_kg();
        assert!(((a.ribbon_mass_kg() - design) / design).abs() < 1e-12);
        // Gravity sums at a tilted, displaced state.
        let (ca, sa) = (0.01f64.cos(), 0.01f64.sin());
        let ga = a.gravity_sums(ca, sa, 3e-6, &a.coefficients());
        let gb = b.gravity_sums(ca, sa, 3e-6, &b.coefficients());
        assert!(((ga.0 - gb.0) / gb.0).abs() < 1e-13 && ((ga.1 - gb.1) / gb.1).abs() < 1e-13);
    }
}
