//! The finite element's extrema from the solution (base displacement, largest stress) and
//! its state events (an element going slack or taut, rupture), with the stress measures
//! they use.

use crate::fem::FemModel;
use crate::model::{EventRoots, Extrema, ModelEvent};
use crate::solver::ModelError;

/// The base displacement, whose maximum comes from the roots of the base velocity; the tip
/// extension (|r_tip| − |r_tip,eq|), from the roots of its rate r·v/|r|; and without damping
/// the largest and the least stress, from the roots of the stress rate of the element that
/// carries it (a change of that element is a jump of the rate, found as a root too, so the
/// extremes at the crossings are among them). With damping the tension depends on the
/// strain rate, whose rate needs the accelerations: the stresses stay the rows' extremes.
/// `rupture_margin` is computed from the same largest stress.
impl Extrema for FemModel {
    fn extremum_keys(&self) -> &'static [&'static str] {
        if self.eta == 0.0 {
            &[
                "max_abs_base_displacement_m",
                "max_abs_tip_extension_m",
                "max_stress_pa",
                "min_stress_pa",
            ]
        } else {
            &["max_abs_base_displacement_m", "max_abs_tip_extension_m"]
        }
    }

    fn extremum_values(&mut self, _tau: f64, y: &[f64], q: &mut [f64]) {
        q[0] = y[1] * self.l0;
        q[1] = self.tip_extension_m(y);
        if q.len() > 2 {
            let [most, least] = self.stress_extremes(y);
            q[2] = most.0;
            q[3] = least.0;
        }
    }

    fn record_maxima(&mut self, maxima: &[f64]) {
        self.run.solution_max_stress_pa = maxima.get(2).copied();
    }

    fn extremum_rates(&mut self, _tau: f64, y: &[f64], rate: &mut [f64]) {
        rate[0] = y[self.d + 1];
        rate[1] = self.tip_extension_rate(y);
        if rate.len() > 2 {
            // A slack element's stress rate is exactly zero for as long as it stays slack; the
            // run's root functions count an exact zero as just above (run::roots::floor_roots).
            let [(_, most), (_, least)] = self.stress_extremes(y);
            rate[2] = self.undamped_stress_rate(most, y);
            rate[3] = self.undamped_stress_rate(least, y);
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
            let [(smax, _), _] = self.stress_extremes(y);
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
            (1, true) => ("rupture", self.stress_extremes(y)[0].1),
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

impl FemModel {
    /// The least of the elements' unclamped tension measure ε + η ε̇ over the design strain ε0
    /// (negative where an element is slack, 1 in the design) and its element: the slack
    /// event's root function (min over elements: continuous, so a sign change is an element
    /// going slack or, rising, the last one taut again).
    pub(super) fn least_tension(&self, y: &[f64]) -> (f64, usize) {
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
            let (_, _, eps, epsd) =
                crate::fem::model::element_tension(1.0, self.l0e[e], 0.0, dr, dv);
            let v = (eps + self.eta * epsd) / self.ribbon.strain;
            if v < best.0 {
                best = (v, e);
            }
        }
        best
    }

    /// The largest and the least element stress (Pa), each with its element: one pass over the
    /// tensions for both (the root functions of a run ask for both at every evaluation).
    pub(super) fn stress_extremes(&mut self, y: &[f64]) -> [(f64, usize); 2] {
        let mut t = std::mem::take(&mut self.work.tension);
        self.tensions(y, &mut t);
        let scale = self.tension_scale_n();
        let (mut most, mut least) = ((f64::NEG_INFINITY, 0), (f64::INFINITY, 0));
        for (e, te) in t.iter().enumerate() {
            let s = te * scale / self.area_e[e];
            if s > most.0 {
                most = (s, e);
            }
            if s < least.0 {
                least = (s, e);
            }
        }
        self.work.tension = t;
        [most, least]
    }

    /// The tip's radial extension from its equilibrium (m): |r_tip| − |r_tip,eq|, the
    /// `tip_extension_m` column.
    pub(super) fn tip_extension_m(&self, y: &[f64]) -> f64 {
        let (d, b, ne) = (self.d, self.block(), self.elements());
        let norm = |p: &[f64]| p.iter().map(|v| v * v).sum::<f64>().sqrt();
        let eq = &self.run.equilibrium;
        (norm(&y[ne * b..ne * b + d]) - norm(&eq[ne * b..ne * b + d])) * self.l0
    }

    /// d/dτ of [`tip_extension_m`](Self::tip_extension_m): r·v/|r| at the tip (m per τ).
    pub(super) fn tip_extension_rate(&self, y: &[f64]) -> f64 {
        let (d, b, ne) = (self.d, self.block(), self.elements());
        let r = &y[ne * b..ne * b + d];
        let v = &y[ne * b + d..ne * b + 2 * d];
        let rn = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        r.iter().zip(v).map(|(a, b)| a * b).sum::<f64>() / rn * self.l0
    }

    /// Altitude (m) of element `e`'s midpoint in state `y`.
    pub(super) fn mid_element_altitude_m(&self, e: usize, y: &[f64]) -> f64 {
        let (d, b) = (self.d, self.block());
        let r: f64 = (0..d)
            .map(|c| 0.5 * (y[e * b + c] + y[(e + 1) * b + c]))
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        r * self.l0 - self.ribbon.earth.radius_m
    }
}
