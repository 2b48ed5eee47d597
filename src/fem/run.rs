//! The finite-element model built from its scenario, and what it says to a run ([`Model`]).

use super::equilibrium::EquilibriumReport;
use super::{BaseMotion, FemModel};
use crate::climber::Climber;
use crate::design::Ribbon;
use crate::model::{
    EventRoots, Extrema, LibrationMode, Model, ModelEvent, PanelSpec, PayloadState,
};
use crate::run::Table;
use crate::scenario::{RunParams, Scenario, ScenarioError};
use crate::solver::{ModelError, OdeSystem};
use serde_json::{Map, Value};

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

/// The base displacement, whose maximum comes from the roots of the base velocity, and
/// without damping the largest stress, from the roots of the stress rate of the element
/// that carries it (a change of that element is a jump of the rate, found as a root too, so
/// the maxima at the crossings are among them). With damping the tension depends on the
/// strain rate, whose rate needs the accelerations: `max_stress_pa` stays the rows' maximum.
/// `rupture_margin` is computed from the same largest stress.
impl Extrema for FemModel {
    fn extremum_keys(&self) -> &'static [&'static str] {
        if self.eta == 0.0 {
            &["max_abs_base_displacement_m", "max_stress_pa"]
        } else {
            &["max_abs_base_displacement_m"]
        }
    }

    fn extremum_values(&mut self, _tau: f64, y: &[f64], q: &mut [f64]) {
        q[0] = y[1] * self.l0;
        if let Some(s) = q.get_mut(1) {
            *s = self.largest_stress(y).0;
        }
    }

    fn record_maxima(&mut self, maxima: &[f64]) {
        self.run.solution_max_stress_pa = maxima.get(1).copied();
    }

    fn extremum_rates(&mut self, _tau: f64, y: &[f64], rate: &mut [f64]) {
        rate[0] = y[self.d + 1];
        if rate.len() > 1 {
            let (_, e) = self.largest_stress(y);
            rate[1] = self.undamped_stress_rate(e, y);
        }
    }
}

impl EventRoots for FemModel {
    fn event_root_count(&self) -> usize {
        // Slack always; rupture with a rupture stress.
        1 + usize::from(self.params.rupture_stress_pa.is_some())
    }

    fn event_root_values(&mut self, _tau: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        let (slack, _) = self.least_tension(y);
        g[0] = slack;
        if let Some(sr) = self.params.rupture_stress_pa {
            let (smax, _) = self.largest_stress(y);
            g[1] = smax / sr - 1.0;
        }
        Ok(())
    }

    fn event_root_stops(&self, k: usize) -> bool {
        k == 1 && !self.run.accept_overstress
    }

    fn event_record(
        &mut self,
        k: usize,
        direction: i32,
        tau: f64,
        y: &[f64],
    ) -> Option<ModelEvent> {
        let t_s = tau / self.omega;
        let (kind, e) = match (k, direction > 0) {
            (0, false) => ("slack", self.least_tension(y).1),
            (0, true) => ("taut", self.least_tension(y).1),
            (1, true) => ("rupture", self.largest_stress(y).1),
            _ => return None,
        };
        let mut t = std::mem::take(&mut self.work.tension);
        self.tensions(y, &mut t);
        let stress = t[e] * self.tension_scale_n() / self.area_e[e];
        self.work.tension = t;
        let altitude = self.mid_element_altitude_m(e, y);
        let stopped = self.event_root_stops(k);
        let when = format!(
            "at t = {t_s:.1} s ({:.4} days) in element {e} (altitude {:.1} km)",
            t_s / 86_400.0,
            altitude / 1e3
        );
        let message = match kind {
            "slack" => format!("element {e} went slack {when}"),
            "taut" => format!("every element carries tension again {when} (the last slack)"),
            _ => format!(
                "the ribbon's stress reached finite_element.rupture_stress_pa = {:e} Pa {when}{}",
                self.params.rupture_stress_pa.unwrap_or(f64::NAN),
                if stopped {
                    "; the run stops there (set run.accept_overstress = true to run on)"
                } else {
                    "; run.accept_overstress = true: the run goes on"
                }
            ),
        };
        Some(ModelEvent {
            kind: kind.into(),
            t_s,
            t_days: t_s / 86_400.0,
            element: Some(e),
            altitude_m: Some(altitude),
            stress_pa: Some(stress),
            message,
            stopped_run: stopped,
        })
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

impl FemModel {
    /// At each output row: the tension envelope, and a shape snapshot (rows of shapes.csv,
    /// lateral and out-of-plane displacement from the equilibrium against altitude) at the
    /// first row at or after each planned snapshot time. A table written again from its start
    /// starts again.
    fn gather_shapes(&mut self, tau: f64, y: &[f64], t: &[f64]) {
        use std::fmt::Write;
        let scale = self.tension_scale_n();
        let (d, b) = (self.d, self.block());
        let run = &mut self.run;
        if run.envelope.is_empty() || tau < run.last_row_tau {
            run.envelope = vec![[f64::INFINITY, f64::NEG_INFINITY, 0.0]; t.len()];
            run.next_snapshot = 0;
            run.snapshots.clear();
            run.shapes_csv = "t_s,node,altitude_m,lateral_m,out_of_plane_m\n".into();
        }
        for (env, te) in run.envelope.iter_mut().zip(t) {
            let tn = te * scale;
            *env = [env[0].min(tn), env[1].max(tn), tn];
        }
        let due = run
            .snapshot_taus
            .get(run.next_snapshot)
            .is_some_and(|&ts| tau >= ts * (1.0 - 1e-12));
        if !due {
            return;
        }
        while run
            .snapshot_taus
            .get(run.next_snapshot)
            .is_some_and(|&ts| tau >= ts * (1.0 - 1e-12))
        {
            run.next_snapshot += 1;
        }
        let (l, radius) = (self.l0, self.ribbon.earth.radius_m);
        let eq = &run.equilibrium;
        let t_s = tau / self.omega;
        let mut shape = Vec::with_capacity(self.xi.len());
        for n in 0..self.xi.len() {
            let r: f64 = (0..d).map(|c| y[n * b + c].powi(2)).sum::<f64>().sqrt();
            let alt = r * l - radius;
            let lat = (y[n * b + 1] - eq[n * b + 1]) * l;
            let oop = if d == 3 {
                (y[n * b + 2] - eq[n * b + 2]) * l
            } else {
                0.0
            };
            let _ = writeln!(run.shapes_csv, "{t_s},{n},{alt},{lat:e},{oop:e}");
            shape.push([alt, lat, oop]);
        }
        run.snapshots.push((t_s, shape));
    }

    /// tension_envelope.csv: per element, its mid-element altitude at equilibrium, the least,
    /// largest and last tension over the output rows, the design's σ0 Ā_e, and the stresses.
    fn envelope_csv(&self) -> Vec<u8> {
        use std::fmt::Write;
        let mut csv = String::from(
            "element,altitude_m,min_tension_n,max_tension_n,final_tension_n,design_tension_n,\
             min_stress_pa,max_stress_pa,final_stress_pa\n",
        );
        let eq = &self.run.equilibrium;
        let s0 = self.ribbon.params.stress_pa;
        for (e, env) in self.run.envelope.iter().enumerate() {
            let a = self.area_e[e];
            let _ = writeln!(
                csv,
                "{e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                self.mid_element_altitude_m(e, eq),
                env[0],
                env[1],
                env[2],
                s0 * a,
                env[0] / a,
                env[1] / a,
                env[2] / a
            );
        }
        csv.into_bytes()
    }

    /// The tension envelope plot: tension (kN) and stress (GPa) along the ribbon against
    /// altitude, least / largest / last over the run, with the design (σ0 Ā, σ0) and the
    /// rupture stress (σ_r Ā, σ_r).
    fn envelope_figure(&self) -> crate::output::Figure {
        use crate::output::{Chart, Figure, Series};
        let eq = &self.run.equilibrium;
        let alt: Vec<f64> = (0..self.elements())
            .map(|e| self.mid_element_altitude_m(e, eq) / 1e3)
            .collect();
        let env = &self.run.envelope;
        let s0 = self.ribbon.params.stress_pa;
        let curve = |name: &str, f: &dyn Fn(usize) -> f64| {
            Series::line(
                name,
                alt.iter().enumerate().map(|(e, a)| (*a, f(e))).collect(),
            )
        };
        let mut tension = vec![
            curve("min", &|e| env[e][0] / 1e3),
            curve("max", &|e| env[e][1] / 1e3),
            curve("final", &|e| env[e][2] / 1e3),
            curve("design σ0·A", &|e| s0 * self.area_e[e] / 1e3),
        ];
        let mut stress = vec![
            curve("min", &|e| env[e][0] / self.area_e[e] * 1e-9),
            curve("max", &|e| env[e][1] / self.area_e[e] * 1e-9),
            curve("final", &|e| env[e][2] / self.area_e[e] * 1e-9),
            curve("design σ0", &|_| s0 * 1e-9),
        ];
        if let Some(sr) = self.params.rupture_stress_pa {
            tension.push(curve("rupture σr·A", &|e| sr * self.area_e[e] / 1e3));
            stress.push(curve("rupture σr", &|_| sr * 1e-9));
        }
        Figure::new(
            "Tension envelope along the ribbon (finite element)",
            vec![
                Chart::new("(a) tension", "altitude (km)", "tension (kN)", tension),
                Chart::new("(b) stress", "altitude (km)", "stress (GPa)", stress),
            ],
        )
    }

    /// The shape snapshots: lateral (and, in 3-D, out-of-plane) displacement from the
    /// equilibrium (m) against altitude (km), one line per snapshot.
    fn shapes_figure(&self) -> crate::output::Figure {
        use crate::output::{Chart, Figure, Series};
        let series = |c: usize| {
            self.run
                .snapshots
                .iter()
                .map(|(t_s, shape)| {
                    Series::line(
                        format!("t = {:.2} d", t_s / 86_400.0),
                        shape.iter().map(|p| (p[0] / 1e3, p[c])).collect(),
                    )
                })
                .collect::<Vec<_>>()
        };
        let mut charts = vec![Chart::new(
            "(a) lateral (e_h) displacement from the equilibrium",
            "altitude (km)",
            "lateral (m)",
            series(1),
        )];
        if self.d == 3 {
            charts.push(Chart::new(
                "(b) out-of-plane displacement",
                "altitude (km)",
                "out of plane (m)",
                series(2),
            ));
        }
        Figure::new("Ribbon shape snapshots (finite element)", charts)
    }

    /// The least of the elements' unclamped tension measure ε + η ε̇ over the design strain ε0
    /// (negative where an element is slack, 1 in the design) and its element: the slack
    /// event's root function (min over elements: continuous, so a sign change is an element
    /// going slack or, rising, the last one taut again).
    fn least_tension(&self, y: &[f64]) -> (f64, usize) {
        let b = 2 * self.d;
        let mut best = (f64::INFINITY, 0);
        for e in 0..self.elements() {
            let (ia, ib) = (e * b, (e + 1) * b);
            let mut dr = [0.0; 3];
            let mut dv = [0.0; 3];
            for c in 0..self.d {
                dr[c] = y[ib + c] - y[ia + c];
                dv[c] = y[ib + self.d + c] - y[ia + self.d + c];
            }
            let (_, _, eps, epsd) = super::model::element_tension(1.0, self.l0e[e], 0.0, dr, dv);
            let v = (eps + self.eta * epsd) / self.ribbon.strain;
            if v < best.0 {
                best = (v, e);
            }
        }
        best
    }

    /// The largest element stress (Pa) and its element.
    fn largest_stress(&mut self, y: &[f64]) -> (f64, usize) {
        let mut t = std::mem::take(&mut self.work.tension);
        self.tensions(y, &mut t);
        let scale = self.tension_scale_n();
        let mut best = (f64::NEG_INFINITY, 0);
        for (e, te) in t.iter().enumerate() {
            let s = te * scale / self.area_e[e];
            if s > best.0 {
                best = (s, e);
            }
        }
        self.work.tension = t;
        best
    }

    /// Altitude (m) of element `e`'s midpoint in state `y`.
    fn mid_element_altitude_m(&self, e: usize, y: &[f64]) -> f64 {
        let (d, b) = (self.d, self.block());
        let r: f64 = (0..d)
            .map(|c| 0.5 * (y[e * b + c] + y[(e + 1) * b + c]))
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        r * self.l0 - self.ribbon.earth.radius_m
    }

    /// Appends the rows of tension.csv at (τ, y) with element tensions `t` (model units):
    /// long format, one row per element and output time (every `tension_stride`-th element).
    /// A table written again from its start starts the file again.
    fn gather_tensions(&mut self, tau: f64, y: &[f64], t: &[f64]) {
        use std::fmt::Write;
        let mut csv = std::mem::take(&mut self.run.tension_csv);
        if csv.is_empty() || tau < self.run.last_row_tau {
            csv.clear();
            csv.push_str("t_s,element,s_m,altitude_m,tension_n,stress_pa\n");
        }
        self.run.last_row_tau = tau;

        let scale = self.tension_scale_n();
        // One output time's t_s, formatted once for all its rows.
        let mut t_s = String::new();
        let _ = write!(&mut t_s, "{}", tau / self.omega);
        for e in (0..self.elements()).step_by(self.params.tension_stride) {
            // Mid-element: material coordinate and altitude.
            let s_m = 0.5 * (self.xi[e] + self.xi[e + 1]) * self.l0;
            let alt = self.mid_element_altitude_m(e, y);
            let tn = t[e] * scale;
            let _ = writeln!(
                &mut csv,
                "{t_s},{e},{s_m},{alt},{tn},{}",
                tn / self.area_e[e]
            );
        }
        self.run.tension_csv = csv;
    }
}
