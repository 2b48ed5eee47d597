//! The tethered pendulum's equations ([`OdeSystem`]) and what it says to a run ([`Model`]).

use crate::ad::Real;
use crate::climber::Climber;
use crate::design::Ribbon;
use crate::earth::Earth;
use crate::launch::LibratingRibbon;
use crate::model::{LibrationMode, Model, PanelSpec, PayloadState};
use crate::run::Table;
use crate::scenario::{RunParams, Scenario, ScenarioError};
use crate::solver::{Jacobian, JacobianMatrix, ModelError, OdeSystem};
use num_dual::DualSVec64;
use serde_json::{Map, Value};

/// The pendulum of one design and one set of climbers, with every constant built once.
#[derive(Debug, Clone)]
pub struct PendulumModel {
    pub earth: Earth,
    /// Ω (rad/s): τ = Ωt.
    pub omega: f64,
    /// L, the tether length (m).
    pub l0: f64,
    /// m_c, the tip mass (kg): the mass scale.
    pub tip_mass_kg: f64,
    /// r_L = R/L and λ = μ/(Ω²R³).
    pub r_l: f64,
    pub lambda: f64,
    /// ζ and W_0, the bare tether's damping ratio and libration frequency (per τ).
    pub damping_ratio: f64,
    pub w0: f64,
    pub climbers: Vec<Climber>,
    /// M_k = m_k/m_c of each climber.
    pub mass_ratios: Vec<f64>,
    /// Workspace: (ξ_k, ξ_k', ξ_k'') of each climber at the current τ.
    kin: Vec<[f64; 3]>,
    y0: Vec<f64>,
    warnings: Vec<String>,
}

impl PendulumModel {
    /// The pendulum of a design: tether length L = `ribbon.length_m`, tip mass `tip_mass_kg`.
    pub fn new(earth: Earth, length_m: f64, tip_mass_kg: f64, damping_ratio: f64) -> Self {
        let omega = earth.rotation_rate_rad_s;
        let r_l = earth.radius_m / length_m;
        let lambda = earth.gravitational_parameter_m3_s2 / (omega * omega * earth.radius_m.powi(3));
        let mut m = Self {
            earth,
            omega,
            l0: length_m,
            tip_mass_kg,
            r_l,
            lambda,
            damping_ratio,
            w0: 0.0,
            climbers: Vec::new(),
            mass_ratios: Vec::new(),
            kin: Vec::new(),
            y0: vec![0.0; 2],
            warnings: Vec::new(),
        };
        m.w0 = m.parked_frequency(&[]);
        m
    }

    /// The pendulum of a scenario: the rigid design's length and (unless `[pendulum]` sets
    /// one) counterweight, every climber checked against the ribbon's m_e,max of Eq. (2.29),
    /// the base fixed.
    pub fn from_scenario(s: &Scenario) -> Result<Self, ScenarioError> {
        let key = |(k, m): (String, String)| ScenarioError::Key { key: k, message: m };
        s.pendulum.validate().map_err(key)?;
        let ribbon = Ribbon::rigid(s.earth, s.ribbon)?;
        let mut warnings = Vec::new();
        let climbers = s.climbers_within_limit(&ribbon, &mut warnings)?;
        let i = &s.initial;
        if i.base_displacement_m != 0.0 || i.base_velocity_m_s != 0.0 {
            return Err(ScenarioError::Key {
                key: "initial.base_displacement_m".into(),
                message: "must be 0 (m, and the base velocity 0 m/s): the pendulum's base is fixed"
                    .into(),
            });
        }
        let tip = s
            .pendulum
            .tip_mass_kg
            .unwrap_or_else(|| ribbon.counterweight_mass_kg());
        let mut m = Self::new(s.earth, s.ribbon.length_m, tip, s.pendulum.damping_ratio);
        m.y0 = vec![i.alpha_rad, i.alpha_rate_rad_s / m.omega];
        m.mass_ratios = climbers.iter().map(|c| c.mass_kg / tip).collect();
        m.kin = vec![[0.0; 3]; climbers.len()];
        m.climbers = climbers;
        m.warnings = warnings;
        Ok(m)
    }

    /// W (per τ) about α = 0 with the climbers parked at tether fractions `parked`
    /// (M_k = `mass_ratios[k]`): W² = Σ M ξ r_L (1 − λ r_L³/ρ0³) / Σ M ξ², the tip included.
    pub fn parked_frequency(&self, parked: &[f64]) -> f64 {
        let (mut stiffness, mut inertia) = (0.0, 0.0);
        let tip = std::iter::once((1.0, 1.0));
        for (m, xi) in tip.chain(self.mass_ratios.iter().copied().zip(parked.iter().copied())) {
            let rho = self.r_l + xi;
            stiffness += m * xi * self.r_l * (1.0 - self.lambda * (self.r_l / rho).powi(3));
            inertia += m * xi * xi;
        }
        (stiffness / inertia).sqrt()
    }

    /// Where the climbers park after their last leg (fractions of L).
    pub fn final_positions(&self) -> Vec<f64> {
        self.climbers
            .iter()
            .map(|c| c.kinematics(c.final_arrival())[0])
            .collect()
    }

    /// Sets the climbers' (ξ, ξ', ξ'') at τ.
    pub fn set_time(&mut self, tau: f64) {
        for (k, c) in self.climbers.iter().enumerate() {
            self.kin[k] = c.kinematics(tau);
        }
    }

    /// α'' at (α, α') with the climbers at `self.kin`: the equation of the module docs.
    fn acceleration<T: Real>(&self, alpha: T, ap: T) -> T {
        let (sa, ca) = (alpha.sin(), alpha.cos());
        let one = T::from(1.0);
        let r3 = self.r_l.powi(3);
        // Σ M ξ [2 ξ'(1 + α') + r_L sin α (1 − λ r_L³/ρ³)] over the tip and the climbers.
        let mut torque = T::from(0.0);
        let mut inertia = 0.0;
        let tip = std::iter::once((1.0, [1.0, 0.0, 0.0]));
        for (m, [xi, xip, _]) in tip.chain(
            self.mass_ratios
                .iter()
                .copied()
                .zip(self.kin.iter().copied()),
        ) {
            let rho2 = ca * (2.0 * self.r_l * xi) + self.r_l * self.r_l + xi * xi;
            let rho3 = rho2 * rho2.sqrt();
            let gravity = one - rho3.recip() * (self.lambda * r3);
            torque += ((ap + 1.0) * (2.0 * xip) + sa * gravity * self.r_l) * (m * xi);
            inertia += m * xi * xi;
        }
        -torque / inertia - ap * (2.0 * self.damping_ratio * self.w0)
    }

    /// E (model units, × m_c L² Ω² in J): the Jacobi integral relative to the vertical rest
    /// state with the climbers where they are at τ (module docs). Conserved with ζ = 0 while
    /// the climbers are parked.
    pub fn libration_energy(&mut self, tau: f64, y: &[f64]) -> f64 {
        self.set_time(tau);
        let (alpha, ap) = (y[0], y[1]);
        let s2 = (0.5 * alpha).sin().powi(2);
        let r3 = self.r_l.powi(3);
        let tip = std::iter::once((1.0, 1.0));
        let xis: Vec<f64> = self.kin.iter().map(|k| k[0]).collect();
        tip.chain(self.mass_ratios.iter().copied().zip(xis))
            .map(|(m, xi)| {
                let rho0 = self.r_l + xi;
                let rho =
                    (self.r_l * self.r_l + xi * xi + 2.0 * self.r_l * xi * alpha.cos()).sqrt();
                m * (0.5 * xi * xi * ap * ap
                    + 2.0
                        * self.r_l
                        * xi
                        * s2
                        * (1.0 - 2.0 * self.lambda * r3 / (rho * rho0 * (rho + rho0))))
            })
            .sum()
    }

    /// Energy scale m_c L² Ω² (J).
    pub fn energy_scale_j(&self) -> f64 {
        self.tip_mass_kg * (self.l0 * self.omega).powi(2)
    }

    /// Earth-centred position (m) and velocity (m/s, the frame's rotation included) of a point
    /// at tether fraction ξ moving at ξ' (per τ), for state y: r = R e_v + s i.
    pub fn point_state(&self, y: &[f64], xi: f64, xi_rate: f64) -> ([f64; 2], [f64; 2]) {
        let om = self.omega;
        let (sa, ca) = y[0].sin_cos();
        let s = xi * self.l0;
        let sdot = xi_rate * self.l0 * om;
        let adot = y[1] * om;
        let pos = [self.earth.radius_m + s * ca, s * sa];
        let vel = [
            sdot * ca - s * adot * sa - om * pos[1],
            sdot * sa + s * adot * ca + om * pos[0],
        ];
        (pos, vel)
    }

    /// The thrust (N) along the tether that keeps climber k on its profile at (τ, y):
    /// F_T = m_k i·A, i·A = s̈ − s(α̇² + 2Ωα̇) − (R cos α + s)(Ω² − μ/|r|³).
    fn thrust_n(&self, k: usize, y: &[f64]) -> f64 {
        let [xi, _, xipp] = self.kin[k];
        let (alpha, ap) = (y[0], y[1]);
        let rho2 = self.r_l * self.r_l + xi * xi + 2.0 * self.r_l * xi * alpha.cos();
        let along = xipp
            - xi * (ap * ap + 2.0 * ap)
            - (self.r_l * alpha.cos() + xi)
                * (1.0 - self.lambda * self.r_l.powi(3) / rho2.powf(1.5));
        self.climbers[k].mass_kg * along * self.l0 * self.omega * self.omega
    }
}

impl OdeSystem for PendulumModel {
    fn dim(&self) -> usize {
        2
    }

    fn rhs(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.set_time(tau);
        ydot[0] = y[1];
        ydot[1] = self.acceleration(y[0], y[1]);
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }
}

impl Jacobian for PendulumModel {
    /// Exact, by dual numbers ([`crate::ad`]).
    fn jacobian(
        &mut self,
        tau: f64,
        y: &[f64],
        _fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let a = DualSVec64::<2>::from(y[0]).derivative(0);
        let ap = DualSVec64::<2>::from(y[1]).derivative(1);
        let app = self.acceleration(a, ap);
        let d = app.eps.unwrap_generic(nalgebra::Const::<2>, nalgebra::U1);
        jac.set(0, 0, 0.0);
        jac.set(0, 1, 1.0);
        jac.set(1, 0, d[0]);
        jac.set(1, 1, d[1]);
        Ok(())
    }
}

impl Model for PendulumModel {
    fn name(&self) -> &'static str {
        "pendulum"
    }

    fn omega(&self) -> f64 {
        self.omega
    }

    fn earth(&self) -> Earth {
        self.earth
    }

    fn climbers(&self) -> &[Climber] {
        &self.climbers
    }

    fn initial_state(&self) -> &[f64] {
        &self.y0
    }

    fn absolute_tolerances(&self, run: &RunParams) -> Vec<f64> {
        vec![run.atol_alpha_rad, run.atol_alpha_rate_rad_s / self.omega]
    }

    fn libration(&self, y: &[f64]) -> [f64; 2] {
        [y[0], y[1]]
    }

    fn libration_frequency(&mut self) -> (f64, String) {
        (
            self.parked_frequency(&self.final_positions()),
            "the tethered pendulum's closed form W² = Σ m s R (1 − μ/(Ω²|r|³)) / Σ m s², \
             the climbers parked where their last legs end"
                .into(),
        )
    }

    /// The one mode of [α, α'] at W with the climbers parked: the projection is Eq. (4.23)
    /// ([`LibrationMode::rigid`]; the damping's decay is left out of the amplitude).
    fn libration_mode(&mut self) -> Option<LibrationMode> {
        let (w, source) = Model::libration_frequency(self);
        Some(LibrationMode::rigid(w, 2, source))
    }

    fn payload_state(&mut self, k: usize, tau: f64, y: &[f64]) -> PayloadState {
        self.set_time(tau);
        let [xi, xip, _] = self.kin[k];
        let (position_m, velocity_m_s) = self.point_state(y, xi, xip);
        PayloadState {
            position_m,
            velocity_m_s,
            speed_along_ribbon_m_s: xip * self.l0 * self.omega,
        }
    }

    fn climber_outputs(
        &mut self,
        tau: f64,
        y: &[f64],
        out: &mut [[f64; 4]],
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        for (k, o) in out.iter_mut().enumerate() {
            let [xi, xip, _] = self.kin[k];
            let (pos, _) = self.point_state(y, xi, 0.0);
            *o = [
                xi * self.l0,
                pos[0].hypot(pos[1]) - self.earth.radius_m,
                xip * self.l0 * self.omega,
                self.thrust_n(k, y),
            ];
        }
        Ok(())
    }

    fn columns(&self) -> Vec<String> {
        ["alpha_rad", "alpha_rate_rad_s", "libration_energy_j"]
            .map(String::from)
            .to_vec()
    }

    fn write_row(&mut self, tau: f64, y: &[f64], row: &mut [f64]) -> Result<(), ModelError> {
        let e = self.libration_energy(tau, y) * self.energy_scale_j();
        row[..3].copy_from_slice(&[y[0], y[1] * self.omega, e]);
        Ok(())
    }

    fn summary(&mut self, table: &Table) -> Map<String, Value> {
        let w = self.parked_frequency(&self.final_positions());
        let energy = table.column("libration_energy_j").unwrap_or_default();
        let mut m = Map::new();
        m.insert("libration_frequency_w".into(), w.into());
        m.insert("bare_libration_frequency_w".into(), self.w0.into());
        m.insert(
            "libration_period_days".into(),
            (2.0 * std::f64::consts::PI / (w * self.omega) / 86_400.0).into(),
        );
        m.insert("tip_mass_kg".into(), self.tip_mass_kg.into());
        m.insert("tether_length_m".into(), self.l0.into());
        m.insert("damping_ratio".into(), self.damping_ratio.into());
        m.insert(
            "initial_libration_energy_j".into(),
            energy.first().copied().into(),
        );
        m.insert(
            "final_libration_energy_j".into(),
            energy.last().copied().into(),
        );
        m
    }

    fn plot_panels(&self) -> Vec<PanelSpec> {
        let speed = (0..self.climbers.len())
            .map(|k| (format!("climber {k}"), format!("climber{k}_speed_m_s"), 3.6))
            .collect();
        vec![
            PanelSpec::new("(a) climber speed", "speed (km/h)", speed),
            PanelSpec::new(
                "(b) libration angle",
                "alpha (mrad)",
                vec![("pendulum".into(), "alpha_rad".into(), 1e3)],
            ),
            PanelSpec::new(
                "(c) libration energy",
                "E (GJ)",
                vec![("Jacobi integral".into(), "libration_energy_j".into(), 1e-9)],
            ),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

impl LibratingRibbon for PendulumModel {
    fn earth(&self) -> Earth {
        self.earth
    }

    fn rotation_rate_rad_s(&self) -> f64 {
        self.omega
    }

    /// W_0, the bare tether's.
    fn libration_frequency(&self) -> f64 {
        self.w0
    }

    fn vertical_swing_state(&self, alpha_res: f64, altitude_m: f64) -> ([f64; 2], [f64; 2]) {
        self.point_state(&[0.0, self.w0 * alpha_res], altitude_m / self.l0, 0.0)
    }
}
