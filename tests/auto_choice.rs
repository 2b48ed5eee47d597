//! Issue 21 item 6, over counts: on the elastic benchmark designs (3-day window), the method
//! `auto` runs does no more work than 1.3× the least work of any implicit method at least as
//! accurate in α and in the modal coordinates (bench's cells: absolute tolerances scaled with
//! rtol). Work = RHS evaluations + 7 per Jacobian (one Jacobian costs 6.9 RHS at N = 5, M = 50:
//! `bench`'s header). Where the rule misses (docs/benchmarks.md, "Targets of issue 21", item 6)
//! the bound is the measured factor, so that a change either way shows here.

mod common;
use space_elevator::bench::{errors, trajectory, Trajectory, Variant};

const METHODS: &[&str] = &[
    "bdf",
    "bdf2",
    "ida",
    "ida2",
    "adams",
    "ARKODE_TRBDF2_3_3_2",
    "ARKODE_ESDIRK547L2SA2_7_4_5",
    "ARKODE_ARK548L2SA_DIRK_8_4_5",
    "ARKODE_ESDIRK436L2SA_6_3_4",
];

/// One of `bench`'s cells: the scenario at `rtol` (absolute tolerances scaled with it) with
/// the variant `method`.
fn run(scenario: &str, rtol: f64, method: &str) -> Trajectory {
    let base = common::load_scenario(scenario, &["run.duration_s=2.6e5"]);
    let v = Variant::parse(method).expect("a bench variant");
    trajectory(&v.configure(&base, rtol)).unwrap()
}

fn work(t: &Trajectory) -> f64 {
    (t.stats.rhs_evals + t.stats.rhs_evals_jacobian) as f64 + 7.0 * t.stats.jac_evals as f64
}

/// auto's work over the least work of the methods at least as accurate, at each rtol.
fn ratios(scenario: &str, rtols: &[f64]) -> Vec<f64> {
    let reference = run(scenario, 1e-11, "bdf");
    rtols
        .iter()
        .map(|&rtol| {
            let auto = run(scenario, rtol, "auto");
            let (ea, em) = errors(&auto, &reference);
            let mut best = work(&auto);
            for &rt in &[1e-4, 1e-6, 1e-8] {
                for m in METHODS {
                    let t = run(scenario, rt, m);
                    let (a, q) = errors(&t, &reference);
                    if a <= ea && q <= em {
                        best = best.min(work(&t));
                    }
                }
            }
            let r = work(&auto) / best;
            eprintln!(
                "{scenario} rtol {rtol:e}: auto {} over the best {best}: {r:.2}",
                work(&auto)
            );
            r
        })
        .collect()
}

#[test]
fn auto_is_within_1_3_of_the_least_work_at_equal_error_where_the_rule_holds() {
    // Bounds per rtol 1e-4, 1e-6, 1e-8: the 1.3× where the rule holds, the measured
    // factor and 10 % where it misses (2026-12-22: E × 100 1.48 at 1e-4; E × 1000 1.52, 1.42,
    // 4.36): a regression, or a better rule, shows here.
    for (scenario, bounds) in [
        ("scenarios/bench/elastic-n5-m50.toml", [1.3, 1.3, 1.3]),
        ("scenarios/bench/elastic-n5-m50-e100.toml", [1.65, 1.3, 1.3]),
        ("scenarios/bench/elastic-n5-m50-e1000.toml", [1.7, 1.6, 4.8]),
    ] {
        let r = ratios(scenario, &[1e-4, 1e-6, 1e-8]);
        for (r, b) in r.iter().zip(bounds) {
            assert!(*r <= b, "{scenario}: {r:.2} > {b} ({r:?})");
        }
    }
}
