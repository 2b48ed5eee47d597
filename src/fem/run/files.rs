//! The finite element's extra files: tension.csv, the tension envelope and the shape
//! snapshots, and their figures.

use crate::fem::FemModel;

impl FemModel {
    /// At each output row: the tension envelope, and a shape snapshot (rows of shapes.csv,
    /// lateral and out-of-plane displacement from the equilibrium against altitude) at the
    /// first row at or after each planned snapshot time. A table written again from its start
    /// starts again.
    pub(super) fn gather_shapes(&mut self, tau: f64, y: &[f64], t: &[f64]) {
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
    pub(super) fn envelope_csv(&self) -> Vec<u8> {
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
    pub(super) fn envelope_figure(&self) -> crate::output::Figure {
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
    pub(super) fn shapes_figure(&self) -> crate::output::Figure {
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

    /// Appends the rows of tension.csv at (τ, y) with element tensions `t` (model units):
    /// long format, one row per element and output time (every `tension_stride`-th element).
    /// A table written again from its start starts the file again.
    pub(super) fn gather_tensions(&mut self, tau: f64, y: &[f64], t: &[f64]) {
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
