//! The rigid model built from its scenario, and what it says to a run ([`Model`]).

use super::closed_form::{wind_coefficient, ConstantSpeedTransit};
use super::RigidModel;
use crate::climber::{Climber, Leg};
use crate::design::Ribbon;
use crate::model::{Extrema, LibrationMode, Model, PanelSpec, PayloadState};
use crate::run::Table;
use crate::scenario::RunParams;
use crate::scenario::{Scenario, ScenarioError};
use crate::solver::ModelError;
use serde_json::{json, Map, Value};

/// A single constant-speed leg and the free oscillation before it: Eq. (4.24) beside the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleTransit {
    leg: Leg,
    transit: ConstantSpeedTransit,
    alpha0: f64,
    alpha0_prime: f64,
}

impl SingleTransit {
    /// α of the closed form at τ.
    fn alpha(&self, w: f64, tau: f64) -> f64 {
        if tau < self.leg.start {
            self.alpha0 * (w * tau).cos() + self.alpha0_prime / w * (w * tau).sin()
        } else {
            self.transit.alpha(self.leg.to, tau - self.leg.start)
        }
    }
}

impl RigidModel {
    /// The rigid model of a scenario (Ch. 3: ε0 = 0, L0 = L), with every climber checked
    /// against the ribbon and against m_e,max of Eq. (2.29), and its initial state.
    pub fn from_scenario(s: &Scenario) -> Result<Self, ScenarioError> {
        s.base
            .validate()
            .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        let ribbon = Ribbon::rigid(s.earth, s.ribbon)?;
        let omega = s.earth.rotation_rate_rad_s;
        let mut warnings = Vec::new();
        let climbers = s.climbers_within_limit(&ribbon, &mut warnings)?;
        let i = &s.initial;
        let mut y0 = vec![i.alpha_rad, i.alpha_rate_rad_s / omega];
        if !s.base.fixed {
            y0.push(i.base_displacement_m / s.base.displacement_scale_m);
            y0.push(i.base_velocity_m_s / (s.base.displacement_scale_m * omega));
        } else if i.base_displacement_m != 0.0 || i.base_velocity_m_s != 0.0 {
            return Err(ScenarioError::Key {
                key: "initial.base_displacement_m".into(),
                message: "must be 0 with base.fixed = true".into(),
            });
        }
        let mut model = RigidModel::new(ribbon, s.base, climbers, s.aerodynamics.clone());
        model.closed_form = model.single_transit(y0[0], y0[1]);
        model.base_mode = model.base_mode_frequency();
        model.y0 = y0;
        model.warnings = warnings;
        Ok(model)
    }

    /// Eq. (4.24) for a run of one climber on one leg, from the initial libration (α0, α0').
    fn single_transit(&self, a0: f64, a0p: f64) -> Option<SingleTransit> {
        let [c] = self.climbers.as_slice() else {
            return None;
        };
        let [leg] = c.legs.as_slice() else {
            return None;
        };
        let w = self.libration_frequency();
        // Free oscillation until departure, then Eq. (4.24).
        let (s, co) = (w * leg.start).sin_cos();
        Some(SingleTransit {
            leg: *leg,
            transit: ConstantSpeedTransit {
                w,
                mass_ratio_bar: self.mass_ratio_bar(c.mass_kg),
                speed: if leg.to >= leg.from {
                    leg.cruise_speed
                } else {
                    -leg.cruise_speed
                },
                from: leg.from,
                alpha0: a0 * co + a0p / w * s,
                alpha0_prime: -a0 * w * s + a0p * co,
            },
            alpha0: a0,
            alpha0_prime: a0p,
        })
    }

    /// Eq. (4.42)'s peak 2 k b_eff v_w² for a constant wind.
    fn wind_peak(&self) -> Option<f64> {
        let a = self.aero_params()?;
        let v = a.wind_eastward_m_s?;
        let k = wind_coefficient(
            self,
            a.drag_coefficient,
            a.sea_level_density_kg_m3,
            a.scale_height_m,
        );
        Some(2.0 * k * a.effective_width_m * v * v)
    }
}

/// The free base's displacement, whose maximum comes from the roots of its velocity.
impl Extrema for RigidModel {
    fn extremum_keys(&self) -> &'static [&'static str] {
        &["max_abs_base_displacement_m"]
    }

    fn extremum_values(&mut self, _tau: f64, y: &[f64], q: &mut [f64]) {
        q[0] = y[2] * self.h;
    }

    fn extremum_rates(&mut self, _tau: f64, y: &[f64], rate: &mut [f64]) {
        rate[0] = y[3];
    }
}

impl Model for RigidModel {
    fn parameter_keys(&self) -> Vec<String> {
        RigidModel::parameter_keys(self)
    }

    fn name(&self) -> &'static str {
        "rigid"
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
        &self.y0
    }

    fn absolute_tolerances(&self, run: &RunParams) -> Vec<f64> {
        let mut atol = vec![run.atol_alpha_rad, run.atol_alpha_rate_rad_s / self.omega];
        if !self.base.fixed {
            let base = run.atol_base_m / self.h;
            let mut velocity = run.atol_base_velocity_m_s / (self.h * self.omega);
            // For ARKODE's one-step implicit methods the base velocity is weighted like the
            // displacement at the base mode: an oscillation of amplitude atol_base_m at ω_b
            // has the velocity ω_b·atol_base_m (1.24e-9 m/s for 1 µm), while the default
            // 1e-11 m/s asks for that mode to 8 nm and makes every method follow its 84-minute
            // period for the whole run (Fig. 4.2: 3,319 ESDIRK steps instead of 347, equally
            // accurate in d_b; docs/benchmarks.md "rigid-fig4-2"). CVODE's BDF keeps the tight
            // weight: its orders 3–5 are unstable on the imaginary axis for |h ω_b| below
            // 1.9, 4.7 and 9.4, and the tight velocity weight is what keeps the base mode from
            // growing (with 1.24e-9 m/s its d_b error grows from 67 µm to 14 mm).
            if crate::run::resolved_method_for(self, false, run)
                .method()
                .is_arkstep()
            {
                if let Some(w) = self.base_mode {
                    velocity = velocity.max(w * base);
                }
            }
            atol.push(base);
            atol.push(velocity);
        }
        atol
    }

    fn libration(&self, y: &[f64]) -> [f64; 2] {
        [y[0], y[1]]
    }

    fn extrema(&mut self) -> Option<&mut dyn Extrema> {
        if self.base.fixed {
            None
        } else {
            Some(self)
        }
    }

    fn validity(&self, y: &[f64]) -> Option<String> {
        let base = (!self.base.fixed).then(|| y[2] * self.h);
        crate::model::libration_validity("rigid", y[0]).or_else(|| {
            base.and_then(|d| super::params::base_validity(d, self.ribbon.earth.radius_m))
        })
    }

    /// |α| ≤ 0.5 rad, and |d_b| ≤ 0.01 R with a free base.
    fn validity_count(&self) -> usize {
        if self.base.fixed {
            1
        } else {
            2
        }
    }

    fn validity_margins(&self, y: &[f64], g: &mut [f64]) {
        g[0] = crate::model::libration_margin(y[0]);
        if !self.base.fixed {
            g[1] = super::params::base_margin(y[2] * self.h, self.ribbon.earth.radius_m);
        }
    }

    fn validity_message(&self, k: usize, y: &[f64]) -> String {
        if k == 0 {
            crate::model::libration_validity_message("rigid", y[0])
        } else {
            super::params::base_validity_message(y[2] * self.h, self.ribbon.earth.radius_m)
        }
    }

    fn libration_frequency(&mut self) -> (f64, String) {
        (
            RigidModel::libration_frequency(self),
            "W of Eq. (4.16): the rigid ribbon without climbers".into(),
        )
    }

    /// W of Eq. (4.16) on (α, α'): the projection is Eq. (4.23) ([`LibrationMode::rigid`]).
    fn libration_mode(&mut self) -> Option<LibrationMode> {
        let (w, source) = Model::libration_frequency(self);
        Some(LibrationMode::rigid(w, self.y0.len(), source))
    }

    fn payload_state(&mut self, k: usize, tau: f64, y: &[f64]) -> PayloadState {
        let [xi, xip, _] = self.climber_kinematics(k, tau);
        let (position_m, velocity_m_s) = super::rigid_point_state(self, y, xi, xip);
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
        let mut thrust = vec![0.0; out.len()];
        self.thrust_n(tau, y, &mut thrust);
        for (k, o) in out.iter_mut().enumerate() {
            let [de, dep, _] = self.climber_kinematics(k, tau);
            *o = [
                de * self.l0,
                self.altitude_m(de, y),
                dep * self.l0 * self.omega,
                thrust[k],
            ];
        }
        Ok(())
    }

    fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = [
            "alpha_rad",
            "alpha_rate_rad_s",
            "base_displacement_m",
            "base_velocity_m_s",
        ]
        .map(String::from)
        .to_vec();
        if self.closed_form.is_some() {
            c.push("alpha_closed_form_rad".into());
        }
        c
    }

    fn write_row(&mut self, tau: f64, y: &[f64], row: &mut [f64]) -> Result<(), ModelError> {
        let (db, dbp) = if self.base.fixed {
            (0.0, 0.0)
        } else {
            (y[2] * self.h, y[3] * self.h * self.omega)
        };
        row[..4].copy_from_slice(&[y[0], y[1] * self.omega, db, dbp]);
        if let Some(cf) = &self.closed_form {
            row[4] = cf.alpha(cf.transit.w, tau);
        }
        Ok(())
    }

    fn summary(&mut self, table: &Table) -> Map<String, Value> {
        let heaviest = self
            .climbers
            .iter()
            .map(|c| c.mass_kg)
            .reduce(f64::max)
            .unwrap_or(800.0);
        let closed = self.closed_form.map(|cf| {
            let (a, p) = cf.transit.residual(cf.leg.to);
            json!({
                "residual_libration_rad": a,
                "residual_phase_rad": p,
                "transit_days": cf.transit.transit_time(cf.leg.to) / self.omega / 86_400.0,
            })
        });
        let mut m = Map::new();
        m.insert(
            "libration_frequency_w".into(),
            RigidModel::libration_frequency(self).into(),
        );
        m.insert(
            "stability".into(),
            serde_json::to_value(self.stability(heaviest)).unwrap_or(Value::Null),
        );
        m.insert("wind_closed_form_peak_rad".into(), self.wind_peak().into());
        m.insert(
            "max_abs_base_displacement_m".into(),
            table.max_abs("base_displacement_m").unwrap_or(0.0).into(),
        );
        m.insert("closed_form".into(), closed.unwrap_or(Value::Null));
        m
    }

    fn plot_panels(&self) -> Vec<PanelSpec> {
        let speed = (0..self.climbers.len())
            .map(|k| (format!("climber {k}"), format!("climber{k}_speed_m_s"), 3.6))
            .collect();
        let mut libration = vec![("numerical".to_string(), "alpha_rad".to_string(), 1e3)];
        if self.closed_form.is_some() {
            libration.push((
                "closed form, Eq. (4.24)".into(),
                "alpha_closed_form_rad".into(),
                1e3,
            ));
        }
        vec![
            PanelSpec::new("(a) climber speed", "speed (km/h)", speed),
            PanelSpec::new("(b) libration angle", "alpha (mrad)", libration),
            PanelSpec::new(
                "(c) base position",
                "d_b (m)",
                vec![("base".into(), "base_displacement_m".into(), 1.0)],
            ),
        ]
    }

    fn warnings(&self) -> &[String] {
        &self.warnings
    }

    fn climber_mass_ratio(&self, k: usize) -> Option<f64> {
        Some(self.mass_ratio_bar(self.climbers[k].mass_kg))
    }
}
