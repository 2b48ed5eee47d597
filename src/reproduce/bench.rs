//! The work–precision diagram of every integrator on the Fig. 4.2 case.

use super::{fail, scenario, Check, Item, ReproduceError, BENCH_RIGID};
use crate::bench::{run_bench, Variant};
use crate::output::{Chart, Figure, Series};

/// The work–precision diagram of a bench report: error against wall time per method, log–log.
pub fn work_precision_figure(report: &crate::bench::BenchReport, title: &str) -> Figure {
    let mut methods: Vec<&str> = Vec::new();
    for r in &report.rows {
        if !methods.contains(&r.method) {
            methods.push(r.method);
        }
    }
    let series = methods
        .into_iter()
        .filter_map(|name| {
            let pts: Vec<(f64, f64)> = report
                .rows
                .iter()
                .filter(|x| x.method == name)
                .map(|x| (x.wall_median_s, x.error_alpha_rad))
                .collect();
            (!pts.is_empty()).then(|| Series::marked(name, pts))
        })
        .collect();
    Figure::new(
        &format!("Work–precision: {title}"),
        vec![Chart::new(
            "max |α error| against median wall time (log–log)",
            "wall time (s)",
            "max |alpha error| (rad)",
            series,
        )
        .log(true, true)],
    )
}

/// The integrators of the reproduced work–precision diagram: CVODE's (exact and
/// difference-quotient Jacobians, order ≤ 2 with stability-limit detection, Adams), the two
/// explicit Runge–Kutta tables and two of ARKODE's L-stable DIRKs (`bench --methods` runs
/// any other).
fn work_precision_methods() -> Vec<Variant> {
    [
        "bdf",
        "bdf-dq",
        "bdf2-sld",
        "adams",
        "erk-dp",
        "erk-default",
        "ARKODE_ESDIRK547L2SA2_7_4_5",
        "ARKODE_TRBDF2_3_3_2",
    ]
    .into_iter()
    .filter_map(Variant::parse)
    .collect()
}

pub(super) fn work_precision() -> Result<Item, ReproduceError> {
    let id = "work-precision";
    let mut it = Item::new(
        id,
        "bench",
        "Work–precision of every integrator on the Fig. 4.2 case",
        "space-elevator bench scenarios/bench/rigid-fig4-2.toml --rtol 1e-4,1e-6,1e-8 --repeat 1",
    );
    let s = scenario(id, BENCH_RIGID, &[])?;
    let rtols = [1e-4, 1e-6, 1e-8];
    let report = run_bench(&s, &work_precision_methods(), &rtols, 1, 1e-11, &mut |_| {})
        .map_err(|e| fail(id)(e.to_string()))?;
    for row in report.rows.iter().filter(|r| r.rtol == 1e-6) {
        it.q(
            "work–precision",
            &format!("{} error at rtol 1e-6", row.method),
            "rad",
            "—",
            None,
            row.error_alpha_rad,
            Check::None,
            &format!("{} steps, {} RHS", row.steps, row.rhs_evals),
        );
    }
    it.plot(
        "work-precision",
        work_precision_figure(&report, &s.description.clone().unwrap_or_default()),
    );
    Ok(it)
}
