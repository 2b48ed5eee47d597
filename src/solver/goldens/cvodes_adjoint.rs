//! CVODES's adjoint sensitivity example `cvsRoberts_ASAi_dns` (Robertson's kinetics, the
//! gradient of `G = ∫_0^{t_B0} y3 dt` to the three rate constants), as printed in
//! `cvodes/serial/cvsRoberts_ASAi_dns.out`: the forward run with checkpoints and the
//! quadrature G, then the backward problem from t_B0 = 4e7 and, re-initialised, from 50.
//!
//! The C example built against this library (Debian's 6.4.1, `gcc cvsRoberts_ASAi_dns.c
//! -lsundials_cvodes -lsundials_nvecserial -lm`) prints that `.out` byte for byte, so every
//! number here is the `.out`'s, and the run must print each one.

use super::cvodes::{cvode_counts, roberts_fsa_times};
use crate::solver::problems::RobertsonParams;
use crate::solver::*;

/// One backward output block: the returned t, `lambda(t)` and `y(t)` (`%12.4e`, 5 digits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AsaOutput {
    pub t: f64,
    pub lambda: [f64; 3],
    pub y: [f64; 3],
}

/// One backward run of the example: its start, the blocks at t = 40 and t = 0, `dG/dp`
/// (printed as −μ(t0)), and the backward memory's final statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AsaBackward {
    pub t_start: f64,
    pub outputs: [AsaOutput; 2],
    pub dg_dp: [f64; 3],
    pub counts: &'static [(&'static str, u64)],
    pub times: &'static [(&'static str, f64)],
}

/// `G: 3.9983e+07`, the forward quadrature at t = 4e7.
pub const ROBERTS_ASA_G: f64 = 3.9983e+07;
/// `ncheck = 5`.
pub const ROBERTS_ASA_CHECKPOINTS: usize = 5;

/// The forward run's final statistics, by the names `CVodePrintAllStats` gives them (the
/// preconditioner and Krylov counters, all 0 with a direct solver, are not read).
pub const ROBERTS_ASA_FORWARD_COUNTS: [(&str, u64); 14] = [
    ("Steps", 766),
    ("Error test fails", 37),
    ("NLS step fails", 0),
    ("Last method order", 5),
    ("RHS fn evals", 1057),
    ("NLS iters", 1056),
    ("NLS fails", 0),
    ("LS setups", 125),
    ("Jac fn evals", 16),
    ("LS RHS fn evals", 0),
    ("Stab. lim. order reductions", 0),
    ("Current method order", 5),
    ("Quad fn evals", 767),
    ("Quad error test fails", 0),
];
/// The forward run's times and ratios (printed `%.16g`).
pub const ROBERTS_ASA_FORWARD_TIMES: [(&str, f64); 6] = [
    ("Current time", 40090396.38262068),
    ("Initial step size", 4.712160915387242e-10),
    ("Last step size", 2056516.139492778),
    ("Current step size", 2056516.139492778),
    ("NLS iters per step", 1.378590078328982),
    ("Jac evals per NLS iter", 0.01515151515151515),
];

/// The two backward runs.
pub const ROBERTS_ASA_BACKWARD: [AsaBackward; 2] = [
    AsaBackward {
        t_start: 4.0e7,
        outputs: [
            AsaOutput {
                t: 4.0000e+01,
                lambda: [3.9967e+07, 3.9967e+07, 3.9967e+07],
                y: [7.1583e-01, 9.1855e-06, 2.8416e-01],
            },
            AsaOutput {
                t: 0.0,
                lambda: [3.9967e+07, 3.9967e+07, 3.9967e+07],
                y: [1.0000e+00, 0.0, 0.0],
            },
        ],
        dg_dp: [7.6842e+05, -3.0691e+00, 5.1144e-04],
        counts: &[
            ("Steps", 212),
            ("Error test fails", 1),
            ("NLS step fails", 0),
            ("Last method order", 4),
            ("RHS fn evals", 252),
            ("NLS iters", 251),
            ("NLS fails", 0),
            ("LS setups", 76),
            ("Jac fn evals", 4),
            ("LS RHS fn evals", 0),
            ("Stab. lim. order reductions", 0),
            ("Current method order", 4),
            ("Quad fn evals", 245),
            ("Quad error test fails", 32),
        ],
        times: &[
            ("Current time", 0.0),
            ("Initial step size", -9.424321830774485e-08),
            ("Last step size", -3.814693791377326),
            ("Current step size", -3.814693791377326),
            ("NLS iters per step", 1.183962264150943),
            ("Jac evals per NLS iter", 0.01593625498007968),
        ],
    },
    AsaBackward {
        t_start: 50.0,
        outputs: [
            AsaOutput {
                t: 4.0000e+01,
                lambda: [2.8959e-01, 1.7624e+00, 9.3567e+00],
                y: [7.1583e-01, 9.1855e-06, 2.8416e-01],
            },
            AsaOutput {
                t: 0.0,
                lambda: [8.4190e+00, 1.6097e+01, 1.6097e+01],
                y: [1.0000e+00, 0.0, 0.0],
            },
        ],
        dg_dp: [1.7341e+02, -5.0590e-04, 8.4321e-08],
        counts: &[
            ("Steps", 186),
            ("Error test fails", 13),
            ("NLS step fails", 0),
            ("Last method order", 4),
            ("RHS fn evals", 261),
            ("NLS iters", 258),
            ("NLS fails", 4),
            ("LS setups", 44),
            ("Jac fn evals", 8),
            ("LS RHS fn evals", 0),
            ("Stab. lim. order reductions", 0),
            ("Current method order", 4),
            ("Quad fn evals", 189),
            ("Quad error test fails", 0),
        ],
        times: &[
            ("Current time", 0.0),
            ("Initial step size", -5.132424409507535e-10),
            ("Last step size", -0.0002691205025119647),
            ("Current step size", -0.0002691205025119647),
            ("NLS iters per step", 1.387096774193548),
            ("Jac evals per NLS iter", 0.0310077519379845),
        ],
    },
];

/// The settings of `cvsRoberts_ASAi_dns.c`: BDF, rtol 1e-6 with the example's absolute
/// tolerances (its `ewt` computes SUNDIALS's own weights), 2500 steps, dense Newton with the
/// user Jacobian; the quadrature in the error test (1e-6, 1e-6); a checkpoint every 150
/// steps, Hermite interpolation; backward BDF, rtol 1e-6, atol 1e-8, dense with `JacB`, its
/// quadrature in the error test (1e-6, 1e-6).
pub fn roberts_asa_options() -> (SolverOptions, AdjointOptions) {
    let forward = SolverOptions {
        method: Method::Bdf,
        rtol: 1.0e-6,
        atol: Tolerance::PerComponent(vec![1.0e-8, 1.0e-14, 1.0e-6]),
        max_steps: 2500,
        jacobian: JacobianMode::Analytic,
        ..SolverOptions::default()
    };
    let tolerances = QuadratureTolerances {
        rtol: 1.0e-6,
        atol: 1.0e-6,
    };
    let adjoint = AdjointOptions {
        checkpoint_steps: 150,
        interpolation: AdjointInterpolation::Hermite,
        quadrature: Some(tolerances),
        backward: BackwardOptions {
            method: Method::Bdf,
            rtol: 1.0e-6,
            atol: Tolerance::Scalar(1.0e-8),
            max_steps: 500,
            jacobian: JacobianMode::Analytic,
            quadrature: Some(tolerances),
        },
    };
    (forward, adjoint)
}

/// `cvsRoberts_ASAi_dns`: forward to 4e7, then backward from 4e7 and from 50, each
/// through t = 40 and t = 0, from λ = 0 and μ = 0.
pub fn run_roberts_asa() -> Result<AdjointSolution, SolverError> {
    let (forward, adjoint) = roberts_asa_options();
    let runs: Vec<BackwardRun> = ROBERTS_ASA_BACKWARD
        .iter()
        .map(|b| BackwardRun {
            t_start: b.t_start,
            lambda: vec![0.0; 3],
            mu: None,
            output_times: b.outputs.iter().map(|o| o.t).collect(),
        })
        .collect();
    let mut problem = RobertsonParams::default();
    let y0 = [1.0, 0.0, 0.0];
    solve_adjoint(&mut problem, 0.0, &y0, &[4.0e7], &forward, &adjoint, &runs)
}

/// The counters of a forward or backward run by the names of
/// [`ROBERTS_ASA_FORWARD_COUNTS`].
pub fn asa_counts(s: &SolverStats, extra: &AdjointStats) -> Vec<(&'static str, u64)> {
    let mut v = cvode_counts(s);
    v.extend([
        (
            "Current method order",
            u64::try_from(extra.current_order).unwrap_or(0),
        ),
        ("Quad fn evals", extra.quad_rhs_evals),
        ("Quad error test fails", extra.quad_err_test_fails),
    ]);
    v
}

/// The times and ratios of a run by the names of [`ROBERTS_ASA_FORWARD_TIMES`].
pub fn asa_times(s: &SolverStats, extra: &AdjointStats) -> Vec<(&'static str, f64)> {
    let mut v = roberts_fsa_times(s).to_vec();
    let per = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    v.extend([
        ("Current step size", extra.current_step),
        ("NLS iters per step", per(s.nonlin_iters, s.steps)),
        ("Jac evals per NLS iter", per(s.jac_evals, s.nonlin_iters)),
    ]);
    v
}

/// Every printed number of the example that the run does not print alike: G, ncheck and
/// the 5-digit blocks (`%12.4e`), the counters exactly, the times at 16 digits (`%.16g`).
pub fn roberts_asa_mismatches(sol: &AdjointSolution) -> Vec<String> {
    use super::prints_as;
    let mut bad = Vec::new();
    let g = sol.quadrature.first().copied().unwrap_or(f64::NAN);
    if !prints_as(g, ROBERTS_ASA_G, 5) {
        bad.push(format!("G: {g} vs {ROBERTS_ASA_G}"));
    }
    if sol.checkpoints != ROBERTS_ASA_CHECKPOINTS {
        bad.push(format!("ncheck: {}", sol.checkpoints));
    }
    let (f, fx) = (&sol.forward.stats, &sol.forward_extra);
    bad.extend(stats_mismatches(
        "forward",
        f,
        fx,
        &ROBERTS_ASA_FORWARD_COUNTS,
        &ROBERTS_ASA_FORWARD_TIMES,
    ));
    if sol.backward.len() != ROBERTS_ASA_BACKWARD.len() {
        bad.push(format!("{} backward runs", sol.backward.len()));
    }
    for (k, (b, golden)) in sol.backward.iter().zip(&ROBERTS_ASA_BACKWARD).enumerate() {
        let what = format!("backward run {} (from {:e})", k + 1, golden.t_start);
        let (counts, times) = (golden.counts, golden.times);
        bad.extend(stats_mismatches(&what, &b.stats, &b.extra, counts, times));
        bad.extend(backward_mismatches(b, golden, &what));
    }
    bad
}

/// The final statistics of one run against the golden ones, by name.
fn stats_mismatches(
    what: &str,
    s: &SolverStats,
    extra: &AdjointStats,
    counts: &[(&str, u64)],
    times: &[(&str, f64)],
) -> Vec<String> {
    let (our_counts, our_times) = (asa_counts(s, extra), asa_times(s, extra));
    let mut bad = Vec::new();
    for (name, g) in counts {
        let v = our_counts.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        if v != Some(*g) {
            bad.push(format!("{what} {name}: {v:?} vs {g}"));
        }
    }
    for (name, g) in times {
        let v = our_times
            .iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |(_, v)| *v);
        if !super::prints_as(v, *g, 16) {
            bad.push(format!("{what} {name}: {v} vs {g}"));
        }
    }
    bad
}

/// The printed blocks of one backward run.
fn backward_mismatches(b: &BackwardSolution, golden: &AsaBackward, what: &str) -> Vec<String> {
    use super::prints_as;
    let mut bad = Vec::new();
    for (j, o) in golden.outputs.iter().enumerate() {
        let (Some(&t), Some(lambda), Some(y)) = (b.t.get(j), b.lambda.get(j), b.y.get(j)) else {
            bad.push(format!("{what}: output at t = {} missing", o.t));
            continue;
        };
        if !prints_as(t, o.t, 5) {
            bad.push(format!("{what}: returned t {t} vs {}", o.t));
        }
        for c in 0..3 {
            if !prints_as(lambda[c], o.lambda[c], 5) {
                bad.push(format!(
                    "{what}: lambda{} at t = {}: {} vs {}",
                    c + 1,
                    o.t,
                    lambda[c],
                    o.lambda[c]
                ));
            }
            if !prints_as(y[c], o.y[c], 5) {
                bad.push(format!(
                    "{what}: y{} at t = {}: {} vs {}",
                    c + 1,
                    o.t,
                    y[c],
                    o.y[c]
                ));
            }
        }
    }
    let mu = b.mu.last().map_or(&[][..], Vec::as_slice);
    for c in 0..3 {
        let v = mu.get(c).map_or(f64::NAN, |m| -m);
        if !prints_as(v, golden.dg_dp[c], 5) {
            bad.push(format!(
                "{what}: dG/dp{}: {v} vs {}",
                c + 1,
                golden.dg_dp[c]
            ));
        }
    }
    bad
}
