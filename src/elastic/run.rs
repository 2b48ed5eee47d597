//! The elastic model built from its scenario, and what it says to a run ([`Model`]): modal
//! coordinates, tip extension, lateral displacements and tensions as outputs, the rigid
//! fixed-base model of the same scenario as its companion, and the residual libration of
//! Eq. (4.23) with the coupled pendulum frequency about the parked state.

use super::modes::{generalized_eigen, TensionFactor};
use super::{ElasticModel, ModeSet};
use crate::aero::AeroParams;
use crate::climber::Climber;
use crate::design::Ribbon;
use crate::model::{Extrema, LibrationMode, Model, PanelSpec, PayloadState};
use crate::rigid::RigidModel;
use crate::run::Table;
use crate::scenario::{ModelKind, RunParams};
use crate::scenario::{Scenario, ScenarioError};
use crate::solver::ModelError;
use serde_json::{Map, Value};

/// What a run of the elastic model needs besides its equations (set once when it is built).
#[derive(Debug, Clone, Default)]
pub struct RunInputs {
    /// Initial state [q, q'] (the equilibrium of Eq. 5.36 with the scenario's α).
    pub(super) y0: Vec<f64>,
    pub(super) warnings: Vec<String>,
    /// ζ of the first longitudinal mode.
    pub(super) damping_ratio: f64,
    /// Altitudes (m along the ribbon) whose lateral displacement is written out.
    pub(super) output_altitudes_m: Vec<f64>,
    /// The rigid fixed-base model of the same scenario, for comparison.
    pub(super) companion: Option<Box<RigidModel>>,
    /// The design's linearisations, computed once (a run's summary needs them; a benchmark's
    /// copies of one model share them): the libration mode, the libration frequency and the
    /// pendulum frequency of (5.43).
    pub(super) cache: DesignCache,
}

/// What depends on the design alone, not on the integration, computed on first use.
#[derive(Debug, Clone, Default)]
pub(super) struct DesignCache {
    mode: Option<Option<LibrationMode>>,
    frequency: Option<(f64, String)>,
    pendulum: Option<f64>,
}

fn key(k: &str, m: String) -> ScenarioError {
    ScenarioError::Key {
        key: format!("elastic.{k}"),
        message: m,
    }
}

/// Range checks of the `[elastic]` section that need no model.
/// The mode counts the elastic model accepts: N in [1, 60] (N = 0 cannot represent the
/// equilibrium), at most 10 monomials (ill-conditioned beyond), M in [0, 400]; the error as
/// (key, message). Shared by runs and the `modes` command.
pub fn check_mode_counts(
    longitudinal: usize,
    lateral: usize,
    basis: super::basis::LongitudinalBasis,
) -> Result<(), (String, String)> {
    let max = super::basis::MAX_LONGITUDINAL_MODES;
    let err = |k: &str, m: String| Err((format!("elastic.{k}"), m));
    if !(1..=max).contains(&longitudinal) {
        return err(
            "longitudinal_modes",
            format!(
                "must be in [1, {max}], found {longitudinal}: the basis needs φ_1 = ξ to represent the equilibrium U = ε0 ξ (Eq. 5.36)"
            ),
        );
    }
    let monomial = super::modes::MAX_MONOMIAL_MODES;
    if basis == super::basis::LongitudinalBasis::Monomial && longitudinal > monomial {
        return err(
            "longitudinal_modes",
            format!(
                "= {longitudinal} with elastic.basis = \"monomial\": the thesis's monomials ξ^k are ill-conditioned beyond N = {monomial} (the mass matrix stops being numerically positive definite); use elastic.basis = \"legendre\" (the same space, well conditioned to N = {max})"
            ),
        );
    }
    if lateral > 400 {
        return err(
            "lateral_modes",
            format!("must be in [0, 400], found {lateral}"),
        );
    }
    Ok(())
}

fn check_section(s: &Scenario, length: f64) -> Result<(), ScenarioError> {
    let e = &s.elastic;
    check_mode_counts(e.longitudinal_modes, e.lateral_modes, e.basis)
        .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
    if !(e.damping_ratio.is_finite() && (0.0..1.0).contains(&e.damping_ratio)) {
        return Err(key(
            "damping_ratio",
            format!(
                "must be in [0, 1) (fraction of critical, first longitudinal mode), found {}",
                crate::check::show(e.damping_ratio)
            ),
        ));
    }
    if let Some(t) = e.kelvin_voigt_time_s {
        crate::check::non_negative("elastic.kelvin_voigt_time_s", t, "s")
            .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        if e.damping_ratio > 0.0 {
            return Err(key(
                "kelvin_voigt_time_s",
                "give damping_ratio or kelvin_voigt_time_s, not both".into(),
            ));
        }
    }
    if e.aerodynamic_mode && s.aerodynamics.is_none() {
        return Err(key(
            "aerodynamic_mode",
            "needs an [aerodynamics] table with wind data (wind_eastward_m_s or wind_table)".into(),
        ));
    }
    for (i, a) in e.output_altitudes_m.iter().enumerate() {
        if !(a.is_finite() && *a >= 0.0 && *a <= length) {
            return Err(key(
                &format!("output_altitudes_m[{i}]"),
                format!(
                    "= {} m is outside the ribbon, [0, {}] m",
                    crate::check::show(*a),
                    crate::check::show(length)
                ),
            ));
        }
    }
    Ok(())
}

impl ElasticModel {
    /// The elastic model of a scenario (Ch. 5: fixed base, ε0 = σ0/E, L0 = L/(1 + ε0)), its
    /// initial state (the equilibrium of Eq. 5.36 with the scenario's α) and the rigid
    /// fixed-base model of the same scenario beside it.
    pub fn from_scenario(s: &Scenario) -> Result<Self, ScenarioError> {
        let ribbon = Ribbon::new(s.earth, s.ribbon)?;
        let length = ribbon.params.length_m;
        check_section(s, length)?;
        let rigid = {
            let mut r = s.clone();
            r.model = ModelKind::Rigid;
            r.base.fixed = true;
            r.releases.clear();
            RigidModel::from_scenario(&r)?
        };
        let mut warnings = Vec::new();
        // Fractions of the material coordinate; speeds over the stretched length L.
        let climbers = s.climbers_within_limit(&ribbon, &mut warnings)?;
        let e = &s.elastic;
        let modes = ModeSet {
            longitudinal: e.longitudinal_modes,
            lateral: e.lateral_modes,
            aerodynamic: e.aerodynamic_mode,
            basis: e.basis,
        };
        let h = s
            .aerodynamics
            .as_ref()
            .map_or(AeroParams::default().scale_height_m, |a| a.scale_height_m);
        let omega = s.earth.rotation_rate_rad_s;
        let kt = s.base.torsional_stiffness_n_m_rad;
        let undamped =
            ElasticModel::new(ribbon, modes, climbers, s.aerodynamics.clone(), kt, 0.0, h);
        let eta = if e.damping_ratio > 0.0 {
            let (m, k) = undamped.longitudinal_matrices();
            let first = generalized_eigen(&m, &k)
                .and_then(|md| md.frequencies.first().copied())
                .filter(|w| *w > 0.0)
                .ok_or_else(|| {
                    key(
                        "longitudinal_modes",
                        "the longitudinal modal problem has no positive first frequency with this basis (use basis = \"legendre\")".into(),
                    )
                })?;
            // Kelvin–Voigt: ζ_1 = η ω_1 / 2.
            2.0 * e.damping_ratio / first
        } else {
            e.kelvin_voigt_time_s.map_or(0.0, |t| t * omega)
        };
        let mut model = undamped.with_damping(eta);
        let n = model.n;
        let mut y0 = model.equilibrium();
        y0[0] = s.initial.alpha_rad;
        y0.extend(vec![0.0; n]);
        y0[n] = s.initial.alpha_rate_rad_s / omega;
        model.run = RunInputs {
            y0,
            warnings,
            damping_ratio: e.damping_ratio,
            output_altitudes_m: e.output_altitudes_m.clone(),
            companion: Some(Box::new(rigid)),
            cache: DesignCache::default(),
        };
        Ok(model)
    }

    /// ξ of an altitude along the stretched ribbon (m), clamped to the tip.
    fn xi_of(&self, altitude_m: f64) -> f64 {
        (altitude_m / (self.l0 * (1.0 + self.eps0))).min(1.0)
    }

    /// The zeroth lateral (pendulum) mode of the modal problem (5.43), without gyroscopic
    /// coupling.
    fn pendulum_frequency(&mut self) -> f64 {
        if let Some(w) = self.run.cache.pendulum {
            return w;
        }
        let w = self.pendulum_frequency_uncached();
        self.run.cache.pendulum = Some(w);
        w
    }

    fn pendulum_frequency_uncached(&self) -> f64 {
        let (mb, kb) = self.lateral_matrices(TensionFactor::Exact);
        generalized_eigen(&mb, &kb)
            .and_then(|m| m.frequencies.first().copied())
            .unwrap_or(f64::NAN)
    }
}

impl ElasticModel {
    /// The bare ribbon of a scenario's design for the modal problems (no climbers, no
    /// damping, no aerodynamics; N, M and the basis given): what `modes` and `reproduce` solve.
    pub fn for_modes(
        s: &Scenario,
        longitudinal: usize,
        lateral: usize,
        basis: super::basis::LongitudinalBasis,
    ) -> Result<Self, crate::design::DesignError> {
        let ribbon = Ribbon::new(s.earth, s.ribbon)?;
        let modes = ModeSet {
            longitudinal,
            lateral,
            aerodynamic: false,
            basis,
        };
        Ok(ElasticModel::new(
            ribbon,
            modes,
            vec![],
            None,
            s.base.torsional_stiffness_n_m_rad,
            0.0,
            AeroParams::default().scale_height_m,
        ))
    }
}

/// The tip extension and the base tension are functions of the modal coordinates q alone:
/// their rates are their derivatives along q' (exact, by a dual number), whose roots are the
/// quantities' extrema on the integrator's solution.
impl Extrema for ElasticModel {
    fn extremum_keys(&self) -> &'static [&'static str] {
        &[
            "max_abs_tip_extension_m",
            "max_tension_base_n",
            "min_tension_base_n",
        ]
    }

    fn extremum_values(&mut self, _tau: f64, y: &[f64], q: &mut [f64]) {
        let modal = &y[..self.n];
        q[0] = (self.field_at(1.0, modal)[0] - self.eps0) * self.l0;
        q[1] = self.tension_n(0.0, modal);
        q[2] = q[1];
    }

    fn extremum_rates(&mut self, _tau: f64, y: &[f64], rate: &mut [f64]) {
        let (q, qp) = y.split_at(self.n);
        rate[0] = self.field_and_rate_at(1.0, q, qp)[0].eps * self.l0;
        rate[1] = self.tension_rate_n(0.0, q, qp);
        rate[2] = rate[1];
    }
}

impl Model for ElasticModel {
    fn name(&self) -> &'static str {
        "elastic"
    }

    fn extrema(&mut self) -> Option<&mut dyn Extrema> {
        Some(self)
    }

    fn residual_form(&mut self) -> Option<&mut dyn crate::solver::DaeSystem> {
        Some(self)
    }

    fn omega(&self) -> f64 {
        self.omega
    }

    fn earth(&self) -> crate::earth::Earth {
        self.ribbon.earth
    }

    fn climbers(&self) -> &[Climber] {
        &self.climbers
    }

    fn initial_state(&self) -> &[f64] {
        &self.run.y0
    }

    fn absolute_tolerances(&self, run: &RunParams) -> Vec<f64> {
        let n = self.n;
        // Modal coordinates are displacements over L0 (|φ_k|, |sin kπξ| ≤ 1), their rates
        // per τ = Ωt: the SI tolerances convert once.
        let q = run.atol_elastic_m.map_or(run.atol_modal, |m| m / self.l0);
        let v = run
            .atol_elastic_velocity_m_s
            .map_or(run.atol_modal, |m| m / (self.l0 * self.omega));
        let mut atol = vec![q; 2 * n];
        atol[n..].fill(v);
        atol[0] = run.atol_alpha_rad;
        atol[n] = run.atol_alpha_rate_rad_s / self.omega;
        atol
    }

    fn libration(&self, y: &[f64]) -> [f64; 2] {
        [y[0], y[self.n]]
    }

    fn libration_frequency(&mut self) -> (f64, String) {
        if let Some(f) = &self.run.cache.frequency {
            return f.clone();
        }
        let f = self.libration_frequency_uncached();
        self.run.cache.frequency = Some(f.clone());
        f
    }

    fn precompute_design(&mut self) {
        if self.libration_mode().is_none() {
            self.libration_frequency();
        }
        self.pendulum_frequency();
    }

    fn libration_mode(&mut self) -> Option<LibrationMode> {
        if let Some(m) = &self.run.cache.mode {
            return m.clone();
        }
        let m = self.libration_mode_uncached();
        self.run.cache.mode = Some(m.clone());
        m
    }

    fn payload_state(&mut self, k: usize, tau: f64, y: &[f64]) -> PayloadState {
        let (position_m, velocity_m_s) = self.climber_inertial_state(k, tau, y);
        let [xi, xr, _] = self.climber_kinematics(k, tau);
        let [_, _, us, _] = self.field_at(xi, &y[..self.n]);
        PayloadState {
            position_m,
            velocity_m_s,
            speed_along_ribbon_m_s: xr * (1.0 + us) * self.l0 * self.omega,
        }
    }

    fn climber_outputs(
        &mut self,
        tau: f64,
        y: &[f64],
        out: &mut [[f64; 4]],
    ) -> Result<(), ModelError> {
        let mut thrust = vec![0.0; out.len()];
        self.thrust_n(tau, y, &mut thrust)?;
        let (q, l0) = (&y[..self.n], self.l0);
        for (k, o) in out.iter_mut().enumerate() {
            let [xi, xr, _] = self.climber_kinematics(k, tau);
            let [u, _, us, _] = self.field_at(xi, q);
            *o = [
                xi * l0,
                (xi + u) * l0,
                xr * (1.0 + us) * l0 * self.omega,
                thrust[k],
            ];
        }
        Ok(())
    }

    fn columns(&self) -> Vec<String> {
        let (na, nb) = (self.modes.longitudinal, self.modes.lateral);
        let mut c = vec!["alpha_rad".to_string(), "alpha_rate_rad_s".to_string()];
        c.extend((1..=na).map(|k| format!("A{k}")));
        c.extend((1..=na).map(|k| format!("A{k}_bar")));
        c.extend((1..=nb).map(|k| format!("B{k}")));
        if self.modes.aerodynamic {
            c.push("C".into());
        }
        c.push("tip_extension_m".into());
        c.extend(
            self.run
                .output_altitudes_m
                .iter()
                .map(|a| format!("lateral_displacement_at_{:.0}_km_m", a / 1e3)),
        );
        c.push("tension_base_n".into());
        c.push("tension_geo_n".into());
        c
    }

    fn write_row(&mut self, _tau: f64, y: &[f64], row: &mut [f64]) -> Result<(), ModelError> {
        let n = self.n;
        let na = self.modes.longitudinal;
        let q = &y[..n];
        let eq = self.equilibrium();
        let mut out = vec![q[0], y[n] * self.omega];
        out.extend_from_slice(&q[1..1 + na]);
        out.extend((1..=na).map(|i| q[i] - eq[i]));
        out.extend_from_slice(&q[1 + na..]);
        let [u1, ..] = self.field_at(1.0, q);
        out.push((u1 - self.eps0) * self.l0);
        for a in &self.run.output_altitudes_m {
            out.push(self.field_at(self.xi_of(*a), q)[1] * self.l0);
        }
        let geo = self.ribbon.geosynchronous_radius_m - self.ribbon.earth.radius_m;
        out.push(self.tension_n(0.0, q));
        out.push(self.tension_n(self.xi_of(geo), q));
        row.copy_from_slice(&out);
        Ok(())
    }

    fn summary(&mut self, table: &Table) -> Map<String, Value> {
        let (na, nb) = (self.modes.longitudinal, self.modes.lateral);
        let max = |name: String| table.max_abs(&name).unwrap_or(f64::NAN);
        let (tmin, tmax) = table
            .min_max("tension_base_n")
            .unwrap_or((f64::NAN, f64::NAN));
        let pendulum = self.pendulum_frequency();
        let mut m = Map::new();
        let mut put = |k: &str, v: Value| {
            m.insert(k.into(), v);
        };
        put("longitudinal_modes", na.into());
        put("lateral_modes", nb.into());
        put("aerodynamic_mode", self.modes.aerodynamic.into());
        put(
            "basis",
            format!("{:?}", self.modes.basis).to_lowercase().into(),
        );
        put("damping_ratio", self.run.damping_ratio.into());
        put("axial_frequency_ratio", self.omega_a2.sqrt().into());
        put("pendulum_frequency", pendulum.into());
        put(
            "max_abs_a_bar",
            (1..=na)
                .map(|k| max(format!("A{k}_bar")))
                .collect::<Vec<_>>()
                .into(),
        );
        put(
            "max_abs_b",
            (1..=nb)
                .map(|k| max(format!("B{k}")))
                .collect::<Vec<_>>()
                .into(),
        );
        put(
            "max_abs_c",
            self.modes.aerodynamic.then(|| max("C".into())).into(),
        );
        put("nominal_strain", self.eps0.into());
        put("max_tension_base_n", tmax.into());
        put("min_tension_base_n", tmin.into());
        put(
            "max_abs_tip_extension_m",
            max("tip_extension_m".into()).into(),
        );
        m
    }

    fn plot_panels(&self) -> Vec<PanelSpec> {
        let (na, nb) = (self.modes.longitudinal, self.modes.lateral);
        vec![
            PanelSpec::new(
                "(a) libration: elastic and rigid",
                "alpha (mrad)",
                vec![
                    ("elastic".into(), "alpha_rad".into(), 1e3),
                    ("rigid".into(), "alpha_rigid_rad".into(), 1e3),
                ],
            ),
            PanelSpec::new(
                "(b) longitudinal coordinates A_k − A_k,eq",
                "A_bar",
                (1..=na)
                    .map(|k| (format!("A{k}_bar"), format!("A{k}_bar"), 1.0))
                    .collect(),
            ),
            PanelSpec::new(
                "(c) lateral coordinates B_k",
                "B",
                (1..=nb.min(6))
                    .map(|k| (format!("B{k}"), format!("B{k}"), 1.0))
                    .collect(),
            ),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.run.warnings
    }

    fn companion(&self) -> Option<Box<dyn Model>> {
        self.run
            .companion
            .as_ref()
            .map(|r| Box::new((**r).clone()) as Box<dyn Model>)
    }
}

impl ElasticModel {
    /// The libration frequency (see [`Model::libration_frequency`]), computed anew.
    fn libration_frequency_uncached(&mut self) -> (f64, String) {
        // Parked: after every climber's last arrival.
        let parked = self
            .climbers
            .iter()
            .map(|c| c.final_arrival())
            .fold(0.0, f64::max)
            + 1.0;
        let coupled = self
            .linearised_frequencies_at(parked, true)
            .and_then(|f| f.into_iter().find(|w| *w > 0.0));
        match coupled {
            Some(w) => (
                w,
                "lowest frequency of the linearisation about the equilibrium (5.36) with the \
                 climbers parked at their final positions, gyroscopic (Coriolis) coupling \
                 included"
                    .into(),
            ),
            None => (
                self.pendulum_frequency(),
                "pendulum mode of the modal problem (5.43) without gyroscopic coupling (the \
                 coupled linearisation failed)"
                    .into(),
            ),
        }
    }

    /// The linearisation of the whole first-order state [q, q'] about the equilibrium with the
    /// climbers parked (Newton's method on the right-hand side from the initial state):
    /// gyroscopic (Coriolis) coupling, the climbers' masses and damping included.
    fn libration_mode_uncached(&mut self) -> Option<LibrationMode> {
        let tau = crate::model::libration::parked_tau(&self.climbers);
        let guess = self.run.y0.clone();
        LibrationMode::from_linearisation(
            self,
            tau,
            &guess,
            "lowest mode of the elastic model linearised about its equilibrium with the \
             climbers parked, gyroscopic (Coriolis) coupling included"
                .into(),
        )
    }
}
