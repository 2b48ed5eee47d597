//! The elastic ribbon's entry in the model registry ([`crate::model::registry`]): its digest
//! lines, its benchmark outputs and its `modes` report. `auto` takes the generic rule.

use crate::design::DesignError;
use crate::launch::LibratingRibbon;
use crate::model::registry::{ModelPolicy, ModesReport, ModesRequest, ReportError};
use crate::model::Model;
use crate::run::{RunSummary, Table};
use crate::scenario::{Scenario, ScenarioError};

/// The elastic ribbon by assumed modes, fixed base (Ch. 5).
#[derive(Debug, Clone, Copy)]
pub struct ElasticPolicy;

fn mrad(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{:.4} mrad", v * 1e3))
}

impl ModelPolicy for ElasticPolicy {
    fn own_sections(&self) -> &'static [&'static str] {
        &["elastic"]
    }

    fn name(&self) -> &'static str {
        "elastic"
    }

    fn build(&self, scenario: &Scenario) -> Result<Box<dyn Model>, ScenarioError> {
        Ok(Box::new(super::ElasticModel::from_scenario(scenario)?))
    }

    // `auto`: the generic rule ([`crate::scenario::MethodName::resolve`], CVODE BDF under 40
    // states or below rtol 1e-5, the ESDIRK 5(4) from there up), never IDA, which runs only by
    // name. Measured (docs/benchmarks.md, "IDA and `auto`"): over the 30-day transit at rtol
    // 1e-6 IDA on the residual form is 1.3–1.7× faster than CVODE BDF and as accurate or up to
    // 7× more in the modal coordinates, but 1.6–105× less accurate in α (N = 5, M = 50,
    // ζ = 1 %: 2.3e-8 rad against 2.1e-10; its error grows at order 5 from day 3, and orders
    // ≤ 4 take 2–4× the steps), so taking it would loosen the libration a run asks for; at rtol
    // 1e-4 the ESDIRK was faster than IDA over the transit in three of the four cases. (IDA
    // would also refuse the run.newton_* and run.implicit_* keys, which `auto` applies to the
    // methods they fit.)

    fn digest_lines(&self, s: &RunSummary) -> String {
        let f = |k: &str| s.detail_f64(k).unwrap_or(f64::NAN);
        let mut out = String::new();
        out.push_str(&format!(
            "  N = {}, M = {}{}, {} basis, ζ = {}: Ω̄a = {:.3}, pendulum mode of (5.43) {:.4}\n",
            f("longitudinal_modes"),
            f("lateral_modes"),
            if s.details.get("aerodynamic_mode") == Some(&true.into()) {
                " + V_a"
            } else {
                ""
            },
            s.details
                .get("basis")
                .and_then(|v| v.as_str())
                .unwrap_or("?"),
            f("damping_ratio"),
            f("axial_frequency_ratio"),
            f("pendulum_frequency"),
        ));
        out.push_str(&format!(
            "  rigid model, W = {:.4}: residual {}\n",
            f("rigid_libration_frequency"),
            mrad(s.detail_f64("rigid_residual_libration_rad"))
        ));
        out.push_str(&format!(
            "  base tension {:.1}–{:.1} N, max |tip extension| {:.3} m\n",
            f("min_tension_base_n"),
            f("max_tension_base_n"),
            f("max_abs_tip_extension_m")
        ));
        out
    }

    /// The modal coordinates A_k, B_k and C (the scaled `A…_bar` columns left out).
    fn bench_outputs(&self, t: &Table) -> Vec<Vec<f64>> {
        let first = t.index("alpha_rate_rad_s").map_or(0, |i| i + 1);
        let cols: Vec<usize> = (first..t.columns.len())
            .filter(|&i| {
                let c = &t.columns[i];
                (c.starts_with('A') && !c.ends_with("_bar")) || c.starts_with('B') || c == "C"
            })
            .collect();
        t.rows
            .iter()
            .map(|r| cols.iter().map(|&i| r[i]).collect())
            .collect()
    }

    /// The elastic ribbon has no closed form of a swinging release: the rigid ribbon of the same
    /// design (§6.2's Eq. 6.3 with W of Eq. 4.16).
    fn release_ribbon(&self, scenario: &Scenario) -> Result<Box<dyn LibratingRibbon>, DesignError> {
        crate::rigid::policy::RigidPolicy.release_ribbon(scenario)
    }

    fn modes_report(
        &self,
        scenario: &Scenario,
        request: &ModesRequest,
        warn: &mut dyn FnMut(&str),
    ) -> Result<ModesReport, ReportError> {
        super::modes_report::report(scenario, request, warn)
    }
}
