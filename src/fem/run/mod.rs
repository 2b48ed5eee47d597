//! The finite-element model built from its scenario, and what it says to a run ([`Model`]).

use super::equilibrium::EquilibriumReport;
use super::{BaseMotion, FemModel};
use crate::climber::Climber;
use crate::design::Ribbon;
use crate::model::{EventRoots, Extrema, LibrationMode, Model, PanelSpec, PayloadState};
use crate::run::Table;
use crate::scenario::{RunParams, Scenario, ScenarioError};
use crate::solver::{ModelError, OdeSystem};
use serde_json::{Map, Value};

mod events;
mod files;

/// Largest state (100 elements in 2-D) whose libration mode is the dense linearisation of the
/// whole first-order system; larger meshes use [`FemModel::libration_mode_banded`].
const DENSE_LIBRATION_MODE_MAX_DIM: usize = 404;

/// What a run of the finite-element model needs besides its equations.
#[derive(Debug, Clone, Default)]
pub struct RunInputs {
    pub(crate) y0: Vec<f64>,
    /// The equilibrium at rest (the reference of displacements).
    pub(crate) equilibrium: Vec<f64>,
    pub(crate) report: EquilibriumReport,
    pub(crate) warnings: Vec<String>,
    pub(crate) damping_ratio: f64,
    /// tension.csv being gathered row by row as the output table is written.
    pub(crate) tension_csv: String,
    pub(crate) last_row_tau: f64,
    /// The state derivative of `climber_outputs` (kept: no allocation per output row).
    pub(crate) ydot: Vec<f64>,
    /// `run.accept_overstress`: a rupture is recorded and the run goes on; otherwise the run
    /// stops there (exit 1 on the command line).
    pub(crate) accept_overstress: bool,
    /// Shape snapshots (`finite_element.snapshots`): the planned times (τ, equally spaced
    /// over the run), the next one due, shapes.csv being gathered, and per snapshot (t_s,
    /// per node (altitude_m, lateral_m, out_of_plane_m)) for the plot.
    pub(crate) snapshot_taus: Vec<f64>,
    pub(crate) next_snapshot: usize,
    pub(crate) shapes_csv: String,
    pub(crate) snapshots: Vec<(f64, Vec<[f64; 3]>)>,
    /// Tension envelope over the output rows, per element (N): min, max, last.
    pub(crate) envelope: Vec<[f64; 3]>,
    /// The run's largest stress from the solution (Pa; [`Extrema`]), where it has one.
    pub(crate) solution_max_stress_pa: Option<f64>,
}

fn key(k: &str, m: String) -> ScenarioError {
    ScenarioError::Key {
        key: format!("finite_element.{k}"),
        message: m,
    }
}

impl FemModel {
    /// The finite-element model of a scenario: mesh, base (fixed or mobile, `[base]`),
    /// climbers, Kelvin–Voigt damping, and the initial state — the static equilibrium with the
    /// climbers parked where they start, turned by the scenario's α (and shifted by its base
    /// displacement).
    pub fn from_scenario(s: &Scenario) -> Result<Self, ScenarioError> {
        let fe = &s.finite_element;
        fe.validate(
            s.model,
            s.ribbon.length_m,
            s.ribbon.stress_pa,
            s.ribbon.modulus_pa,
        )
        .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        s.base
            .validate()
            .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        let ribbon = Ribbon::new(s.earth, s.ribbon)?;
        let mut warnings = Vec::new();
        let climbers = s.climbers_within_limit(&ribbon, &mut warnings)?;
        let omega = s.earth.rotation_rate_rad_s;
        let l0 = ribbon.unstretched_length_m;
        let probe = FemModel::new(
            ribbon.clone(),
            fe.clone(),
            BaseMotion::Fixed,
            0.0,
            vec![],
            0.0,
        );
        let m_s = probe.m_s;
        let base = if s.base.fixed {
            BaseMotion::Fixed
        } else {
            BaseMotion::Mobile {
                kb: s.base.anchor_stiffness_n_m / (m_s * omega * omega),
                cb: s.base.anchor_damping_n_s_m / (m_s * omega),
            }
        };
        let mut model = FemModel::new(ribbon, fe.clone(), base, s.base.mass_kg, climbers, 0.0);
        model.aero = s
            .aerodynamics
            .clone()
            .map(|a| super::FemAero::new(a, &model.xi, l0));
        let (eq, report) = model.equilibrium().map_err(|m| {
            // The mesh is not the cause (every element count of the range has one for a
            // sound ribbon): the design's ribbon cannot hang in equilibrium. The solver's
            // advice on shifts is for modal analyses, not for this.
            let m = m.replace("; for rigid-body modes give a negative shift", "");
            ScenarioError::Key {
                key: "ribbon.stress_pa".into(),
                message: format!(
                    "= {} Pa (with ribbon.density_kg_m3 = {} kg/m³) gives a ribbon with no \
                         static equilibrium on the finite-element mesh ({m}): a stronger or \
                         lighter ribbon is needed",
                    crate::check::show(s.ribbon.stress_pa),
                    crate::check::show(s.ribbon.density_kg_m3)
                ),
            }
        })?;
        let eta = if fe.damping_ratio > 0.0 {
            let w1 = model.first_longitudinal_frequency(&eq).ok_or_else(|| {
                key(
                    "damping_ratio",
                    "the radial chain has no positive first frequency to scale the damping by"
                        .into(),
                )
            })?;
            2.0 * fe.damping_ratio / w1
        } else {
            fe.kelvin_voigt_time_s.map_or(0.0, |t| t * omega)
        };
        model.eta = eta;
        let i = &s.initial;
        if s.base.fixed && (i.base_displacement_m != 0.0 || i.base_velocity_m_s != 0.0) {
            return Err(ScenarioError::Key {
                key: "initial.base_displacement_m".into(),
                message: "must be 0 with base.fixed = true".into(),
            });
        }
        let mut y0 = eq.clone();
        let (d, b) = (model.d, model.block());
        let (x0, yb0) = (eq[0], eq[1]);
        let (sa, ca) = i.alpha_rad.sin_cos();
        let ap = i.alpha_rate_rad_s / omega;
        let (db, dbp) = (
            i.base_displacement_m / l0,
            i.base_velocity_m_s / (l0 * omega),
        );
        for n in 0..model.nodes() {
            let (dx, dy) = (eq[n * b] - x0, eq[n * b + 1] - yb0);
            let (rx, ry) = (dx * ca - dy * sa, dx * sa + dy * ca);
            y0[n * b] = x0 + rx;
            y0[n * b + 1] = yb0 + ry + db;
            y0[n * b + d] = -ap * ry;
            y0[n * b + d + 1] = ap * rx + dbp;
        }
        model.run = RunInputs {
            y0,
            equilibrium: eq,
            report,
            warnings,
            damping_ratio: fe.damping_ratio,
            tension_csv: String::new(),
            last_row_tau: 0.0,
            ydot: Vec::new(),
            accept_overstress: s.run.accept_overstress,
            snapshot_taus: snapshot_times(
                fe.snapshots,
                s.run
                    .duration_s
                    .unwrap_or_else(|| crate::run::default_duration_s(&model.climbers, omega))
                    * omega,
            ),
            ..RunInputs::default()
        };
        Ok(model)
    }

    /// The equilibrium report of the initial state.
    pub fn equilibrium_report(&self) -> &EquilibriumReport {
        &self.run.report
    }

    /// The equilibrium state at rest.
    pub fn equilibrium_state(&self) -> &[f64] {
        &self.run.equilibrium
    }

    /// Climber k's position, rotating-frame velocity (model units) and tangent at (τ, y).
    fn climber_point(&mut self, k: usize, tau: f64, y: &[f64]) -> ([f64; 3], [f64; 3], f64) {
        self.set_time(tau);
        let at = self.work.cl[k];
        let (d, b) = (self.d, self.block());
        let mut r = [0.0; 3];
        let mut v = [0.0; 3];
        let mut t = [0.0; 3];
        for (j, (n, w, wp, _)) in at.nodes().enumerate() {
            for c in 0..d {
                let rn = y[n * b + c];
                r[c] += w * rn;
                v[c] += w * y[n * b + d + c] + wp * rn;
                t[c] += at.wx[j] * rn;
            }
        }
        // Speed along the ribbon: ξ' times the stretch |dr_c/dξ|.
        let speed = at.xip * (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        (r, v, speed)
    }
}

impl Model for FemModel {
    fn name(&self) -> &'static str {
        "finite-element"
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
        // Node positions (over L0) and velocities (over L0 Ω): `run.atol_modal` (the
        // non-dimensional tolerance of the elastic model's displacement coordinates) laterally,
        // `finite_element.radial_atol` radially.
        let (d, b) = (self.d, self.block());
        let mut atol = vec![run.atol_modal; self.dim()];
        for n in 0..self.nodes() {
            atol[n * b] = self.params.radial_atol;
            atol[n * b + d] = self.params.radial_atol;
        }
        atol
    }

    fn libration(&self, y: &[f64]) -> [f64; 2] {
        let (d, b) = (self.d, self.block());
        let t = self.elements() * b;
        let (dx, dy) = (y[t] - y[0], y[t + 1] - y[1]);
        let (dvx, dvy) = (y[t + d] - y[d], y[t + d + 1] - y[d + 1]);
        let r2 = dx * dx + dy * dy;
        [dy.atan2(dx), (dx * dvy - dy * dvx) / r2]
    }

    fn libration_frequency(&mut self) -> (f64, String) {
        let eq = self.run.equilibrium.clone();
        let coupled = self
            .modes(&eq, super::modes::ModePlane::InPlane, true, 1)
            .ok()
            .and_then(|m| m.frequencies.first().copied())
            .filter(|w| *w > 0.0);
        match coupled {
            Some(w) => (
                w,
                "lowest in-plane frequency of the finite-element ribbon linearised about its \
                 static equilibrium, Coriolis coupling included"
                    .into(),
            ),
            None => (
                self.pendulum_frequency(&eq).unwrap_or(f64::NAN),
                "lowest lateral (e_h) frequency of the finite-element ribbon about its static \
                 equilibrium, without Coriolis coupling (the coupled problem failed)"
                    .into(),
            ),
        }
    }

    /// The linearisation of the whole first-order state (node positions and velocities) about
    /// the equilibrium with the climbers parked (Newton's method on the right-hand side from
    /// the initial state): Coriolis coupling, the climbers' masses, the base and damping
    /// included; beyond the dense size, the band route of
    /// [`FemModel::libration_mode_banded`].
    fn libration_mode(&mut self) -> Option<LibrationMode> {
        let tau = crate::model::libration::parked_tau(&self.climbers);
        // The dense linearisation costs O(n³) (≈ 3 s at 200 elements, 10 s at 290): beyond
        // 100 elements the band route, within 0.2 % of it in frequency and amplitude.
        if self.dim() > DENSE_LIBRATION_MODE_MAX_DIM {
            return self.libration_mode_banded(
                tau,
                "lowest in-plane mode of the finite-element ribbon about its equilibrium with \
                 the climbers parked, Coriolis coupling included (band shift-invert, \
                 undamped)"
                    .into(),
            );
        }
        let guess = self.run.y0.clone();
        LibrationMode::from_linearisation(
            self,
            tau,
            &guess,
            "lowest mode of the finite-element ribbon linearised about its equilibrium with \
             the climbers parked, Coriolis coupling included"
                .into(),
        )
    }

    fn payload_state(&mut self, k: usize, tau: f64, y: &[f64]) -> PayloadState {
        let (r, v, speed) = self.climber_point(k, tau, y);
        let (l, w) = (self.l0, self.omega);
        PayloadState {
            position_m: [r[0] * l, r[1] * l],
            velocity_m_s: [(v[0] - r[1]) * l * w, (v[1] + r[0]) * l * w],
            speed_along_ribbon_m_s: speed * l * w,
        }
    }

    fn climber_outputs(
        &mut self,
        tau: f64,
        y: &[f64],
        out: &mut [[f64; 4]],
    ) -> Result<(), ModelError> {
        let mut ydot = std::mem::take(&mut self.run.ydot);
        ydot.resize(self.dim(), 0.0);
        let r = self.rhs(tau, y, &mut ydot);
        if let Err(e) = r {
            self.run.ydot = ydot;
            return Err(e);
        }
        let (d, b) = (self.d, self.block());
        let scale = self.tension_scale_n();
        for (k, o) in out.iter_mut().enumerate() {
            let (r, v, speed) = self.climber_point(k, tau, y);
            let at = self.work.cl[k];
            // Force of the ribbon on the climber: m (r̈_c + 2Ω×ṙ_c + ∇φ(r_c)), along the
            // tangent dr_c/dξ.
            let mut t = [0.0; 3];
            let mut acc = [0.0; 3];
            for (j, (n, w, wp, wpp)) in at.nodes().enumerate() {
                for c in 0..d {
                    let rn = y[n * b + c];
                    t[c] += at.wx[j] * rn;
                    acc[c] += w * ydot[n * b + d + c] + 2.0 * wp * y[n * b + d + c] + wpp * rn;
                }
            }
            let tl = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
            let (g, _) = super::potential_gradient(self.mu, r);
            let cor = [-2.0 * v[1], 2.0 * v[0], 0.0];
            let f: f64 = (0..3).map(|c| (acc[c] + cor[c] + g[c]) * t[c] / tl).sum();
            let rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
            *o = [
                at.xi * self.l0,
                rn * self.l0 - self.ribbon.earth.radius_m,
                speed * self.l0 * self.omega,
                self.me[k] * f * scale,
            ];
        }
        self.run.ydot = ydot;
        Ok(())
    }

    fn columns(&self) -> Vec<String> {
        [
            "alpha_rad",
            "alpha_rate_rad_s",
            "base_displacement_m",
            "base_velocity_m_s",
            "tip_extension_m",
            "max_lateral_displacement_m",
            "max_out_of_plane_displacement_m",
            "tension_base_n",
            "min_stress_pa",
            "max_stress_pa",
            "slack_elements",
        ]
        .map(String::from)
        .to_vec()
    }

    fn write_row(&mut self, tau: f64, y: &[f64], row: &mut [f64]) -> Result<(), ModelError> {
        let [a, ap] = self.libration(y);
        let (d, b) = (self.d, self.block());
        let (l, w) = (self.l0, self.omega);
        let eq = &self.run.equilibrium;
        let ne = self.elements();
        let norm = |p: &[f64]| p.iter().map(|v| v * v).sum::<f64>().sqrt();
        let tip_ext = (norm(&y[ne * b..ne * b + d]) - norm(&eq[ne * b..ne * b + d])) * l;
        let (mut lat, mut oop) = (0.0f64, 0.0f64);
        for n in 0..=ne {
            lat = lat.max((y[n * b + 1] - eq[n * b + 1]).abs());
            if d == 3 {
                oop = oop.max((y[n * b + 2] - eq[n * b + 2]).abs());
            }
        }
        let mut t = std::mem::take(&mut self.work.tension);
        self.tensions(y, &mut t);
        let scale = self.tension_scale_n();
        let (mut smin, mut smax, mut slack) = (f64::INFINITY, f64::NEG_INFINITY, 0usize);
        for (e, te) in t.iter().enumerate() {
            let s = te * scale / self.area_e[e];
            smin = smin.min(s);
            smax = smax.max(s);
            slack += usize::from(*te <= 0.0);
        }
        let base_t = t[0] * scale;
        self.gather_shapes(tau, y, &t);
        self.gather_tensions(tau, y, &t);
        self.work.tension = t;
        row.copy_from_slice(&[
            a,
            ap * w,
            y[1] * l,
            y[d + 1] * l * w,
            tip_ext,
            lat * l,
            oop * l,
            base_t,
            smin,
            smax,
            slack as f64,
        ]);
        Ok(())
    }

    fn summary(&mut self, table: &Table) -> Map<String, Value> {
        let mut m = Map::new();
        let mut put = |k: &str, v: Value| {
            m.insert(k.into(), v);
        };
        let p = &self.params;
        put("elements", p.elements.into());
        put("mesh", serde_json::to_value(p.mesh).unwrap_or(Value::Null));
        put("out_of_plane", p.out_of_plane.into());
        put(
            "base",
            match self.base {
                BaseMotion::Fixed => "fixed",
                BaseMotion::Mobile { .. } => "mobile",
            }
            .into(),
        );
        put("damping_ratio", self.run.damping_ratio.into());
        put("kelvin_voigt_time_s", (self.eta / self.omega).into());
        put("nominal_strain", self.ribbon.strain.into());
        put(
            "equilibrium",
            serde_json::to_value(&self.run.report).unwrap_or(Value::Null),
        );
        let (smin, _) = table
            .min_max("min_stress_pa")
            .unwrap_or((f64::NAN, f64::NAN));
        let smax = self.run.solution_max_stress_pa.unwrap_or_else(|| {
            table
                .min_max("max_stress_pa")
                .map_or(f64::NAN, |(_, hi)| hi)
        });
        put("min_stress_pa", smin.into());
        put("max_stress_pa", smax.into());
        put(
            "rupture_stress_pa",
            self.params
                .rupture_stress_pa
                .map_or(Value::Null, Value::from),
        );
        put(
            "rupture_margin",
            self.params
                .rupture_stress_pa
                .map_or(Value::Null, |r| Value::from(r / smax - 1.0)),
        );
        put(
            "max_slack_elements",
            table.max_abs("slack_elements").unwrap_or(0.0).into(),
        );
        put(
            "max_abs_base_displacement_m",
            table.max_abs("base_displacement_m").unwrap_or(0.0).into(),
        );
        put(
            "max_abs_tip_extension_m",
            table.max_abs("tip_extension_m").unwrap_or(0.0).into(),
        );
        m
    }

    fn plot_panels(&self) -> Vec<PanelSpec> {
        vec![
            PanelSpec::new(
                "(a) libration angle",
                "alpha (mrad)",
                vec![("finite element".into(), "alpha_rad".into(), 1e3)],
            ),
            PanelSpec::new(
                "(b) base position and tip extension",
                "m",
                vec![
                    ("base d_b".into(), "base_displacement_m".into(), 1.0),
                    ("tip extension".into(), "tip_extension_m".into(), 1.0),
                ],
            ),
            PanelSpec::new(
                "(c) stress along the ribbon",
                "stress (GPa)",
                vec![
                    ("min".into(), "min_stress_pa".into(), 1e-9),
                    ("max".into(), "max_stress_pa".into(), 1e-9),
                ],
            ),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.run.warnings
    }

    fn event_roots(&mut self) -> Option<&mut dyn EventRoots> {
        Some(self)
    }

    fn extrema(&mut self) -> Option<&mut dyn Extrema> {
        Some(self)
    }

    fn extra_files(&mut self) -> Vec<(String, Vec<u8>)> {
        let mut files = vec![(
            "tension.csv".into(),
            std::mem::take(&mut self.run.tension_csv).into_bytes(),
        )];
        if !self.run.envelope.is_empty() {
            files.push(("tension_envelope.csv".into(), self.envelope_csv()));
            // A figure that cannot be drawn (no finite point) is left out, not a failure.
            if let Ok(svg) = self.envelope_figure().to_svg() {
                files.push(("tension_envelope.svg".into(), svg.into_bytes()));
            }
        }
        if !self.run.snapshot_taus.is_empty() && !self.run.shapes_csv.is_empty() {
            files.push((
                "shapes.csv".into(),
                self.run.shapes_csv.clone().into_bytes(),
            ));
            if let Ok(svg) = self.shapes_figure().to_svg() {
                files.push(("shapes.svg".into(), svg.into_bytes()));
            }
        }
        files
    }
}

/// `n` snapshot times equally spaced over [0, τ_end] (0 and τ_end included; one: τ_end).
fn snapshot_times(n: usize, tau_end: f64) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![tau_end],
        _ => (0..n)
            .map(|k| tau_end * k as f64 / (n - 1) as f64)
            .collect(),
    }
}
