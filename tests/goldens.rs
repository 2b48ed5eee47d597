//! The solver layer against SUNDIALS's own example outputs.
//!
//! Goldens: Debian libsundials-dev 6.4.1, /usr/share/doc/libsundials-dev/examples/
//! (`cvode/serial/cvRoberts_dns.out`, `arkode/C_serial/ark_analytic_nonlin.out`,
//! `cvode/serial/cvAdvDiff_bnd.out`, `arkode/C_serial/ark_robertson.out`,
//! `ida/serial/idaRoberts_dns.out`, `kinsol/serial/kinLaplace_bnd.out`,
//! `kinsol/serial/kinFerTron_dns.out`), copied into
//! `space_elevator::solver::goldens` so that the tests do not depend on the doc package.
//! SUNDIALS's own test runner compares floats to 4 significant digits and counters within
//! 10 %; here the printed digits must all agree and the counters are exact (the same SUNDIALS
//! build). The exception is `ark_robertson.out`, which the C example itself, built against
//! Debian's library, does not reproduce: there the run matches that C build digit for digit
//! and Debian's file within the run's tolerances.

use space_elevator::solver::goldens::*;
use space_elevator::solver::problems::{AnalyticNonlinear, Robertson};
use space_elevator::solver::{solve, JacobianMode};

fn assert_printed(value: f64, printed: f64, digits: i32, what: &str) {
    assert!(
        agrees_to_printed_digits(value, printed, digits),
        "{what}: computed {value:.9e}, golden {printed:.6e}"
    );
}

fn within_ten_percent(value: u64, golden: u64, what: &str) {
    let diff = (value as f64 - golden as f64).abs();
    assert!(
        diff <= 0.1 * golden as f64,
        "{what}: {value} vs golden {golden}"
    );
}

#[test]
fn cv_roberts_dns_matches_sundials_output() {
    let sol = run_roberts().expect("Robertson integrates");
    assert_eq!(sol.t.len(), ROBERTS_OUTPUT.len());
    for (k, (t, y)) in ROBERTS_OUTPUT.iter().enumerate() {
        assert_eq!(sol.t[k], *t, "CV_NORMAL returns exactly at tout");
        for c in 0..3 {
            assert_printed(sol.y[k][c], y[c], 7, &format!("y{} at t = {t}", c + 1));
        }
    }
    // Roots: g2 (y3 = 0.01) rising, then g1 (y1 = 1e-4) falling.
    assert_eq!(sol.events.len(), ROBERTS_ROOTS.len());
    for (ev, (t, y, fired)) in sol.events.iter().zip(ROBERTS_ROOTS) {
        assert_printed(ev.t, t, 5, "root time");
        assert_eq!(ev.fired, fired.to_vec());
        for c in 0..3 {
            assert_printed(ev.y[c], y[c], 7, &format!("y{} at root t = {t}", c + 1));
        }
    }
    let s = &sol.stats;
    let (steps, rhs, jac) = ROBERTS_COUNTS;
    within_ten_percent(s.steps, steps, "steps");
    within_ten_percent(s.rhs_evals, rhs, "RHS evaluations");
    within_ten_percent(s.jac_evals, jac, "Jacobian evaluations");
    // The same build gives them exactly, and the rest of the .out's statistics too.
    assert_eq!((s.steps, s.rhs_evals, s.jac_evals), ROBERTS_COUNTS);
    assert_eq!(
        (s.lin_setups, s.nonlin_iters, s.nonlin_conv_fails),
        (107, 751, 3)
    );
    assert_eq!(
        (s.err_test_fails, s.rhs_evals_jacobian, s.root_evals),
        (22, 0, 570)
    );
    assert_eq!(s.last_order, 4);
    assert_printed(s.initial_step, 8.236259832589498e-14, 12, "initial step");
    assert_printed(s.last_step, 4747036977.219155, 12, "last step");
}

#[test]
fn cv_roberts_with_difference_quotients_agrees_and_counts_rhs_for_the_jacobian() {
    let mut options = roberts_options();
    options.jacobian = JacobianMode::DifferenceQuotient;
    let sol = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[4.0e1], &options).unwrap();
    // Within the run's own tolerance of the golden at t = 40.
    assert!((sol.y[0][0] - ROBERTS_OUTPUT[2].1[0]).abs() < 1e-3);
    assert!(sol.stats.rhs_evals_jacobian > 0);
    assert_eq!(sol.stats.rhs_evals_jacobian, 3 * sol.stats.jac_evals);
}

#[test]
fn ark_analytic_nonlin_matches_sundials_output() {
    let sol = run_analytic_nonlin().unwrap();
    for (k, (t, u)) in ANALYTIC_NONLIN_OUTPUT.iter().enumerate() {
        // Printed with %10.6f: half a unit of the sixth decimal.
        assert!(
            (sol.y[k][0] - u).abs() <= 5.0e-7,
            "u({t}) = {}",
            sol.y[k][0]
        );
        assert!((sol.y[k][0] - AnalyticNonlinear::exact(*t)).abs() < 1e-5);
    }
    let s = &sol.stats;
    assert_eq!(
        (s.steps, s.step_attempts, s.rhs_evals, s.err_test_fails),
        ANALYTIC_NONLIN_COUNTS
    );
    assert_eq!(s.last_order, 4);
    assert_printed(s.current_time, 10.12157090914652, 12, "current time");
    assert_printed(s.last_step, 0.4463519264234082, 12, "last step");
}

#[test]
fn cv_adv_diff_bnd_matches_sundials_output() {
    let (u0, sol) = run_adv_diff().unwrap();
    assert_printed(max_norm(&u0), ADV_DIFF_INITIAL_MAX, 7, "max norm at t = 0");
    for (k, (umax, _)) in ADV_DIFF_OUTPUT.iter().enumerate() {
        assert_printed(
            max_norm(&sol.y[k]),
            *umax,
            7,
            &format!("max norm at t = {}", sol.t[k]),
        );
    }
    let s = &sol.stats;
    assert_eq!(s.steps, ADV_DIFF_OUTPUT[9].1);
    assert_eq!(
        (s.rhs_evals, s.lin_setups, s.rhs_evals_jacobian, s.jac_evals),
        (173, 23, 0, 3)
    );
    assert_eq!(
        (s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails),
        (170, 0, 3)
    );
}

#[test]
fn ark_robertson_matches_the_c_example_built_against_the_same_library() {
    let sol = run_ark_robertson().expect("Robertson integrates with ARKStep");
    assert_eq!(sol.t.len(), ARK_ROBERTSON_C_BUILD_OUTPUT.len());
    for (k, (t, y)) in ARK_ROBERTSON_C_BUILD_OUTPUT.iter().enumerate() {
        assert_eq!(sol.t[k], *t, "ARK_NORMAL returns exactly at tout");
        for c in 0..3 {
            assert_printed(sol.y[k][c], y[c], 6, &format!("y{} at t = {t}", c + 1));
        }
    }
    assert_eq!(
        ark_robertson_counts(&sol.stats),
        ARK_ROBERTSON_C_BUILD_COUNTS
    );
    for ((name, value), (_, golden)) in ark_robertson_times(&sol.stats)
        .into_iter()
        .zip(ARK_ROBERTSON_C_BUILD_TIMES)
    {
        assert!(
            prints_as(value, golden, 16),
            "{name}: {value:e} vs {golden:e}"
        );
    }
    assert_eq!(sol.stats.last_order, 4);
}

#[test]
fn ark_robertson_agrees_with_debians_out_file_within_the_run_tolerances() {
    let sol = run_ark_robertson().expect("Robertson integrates with ARKStep");
    let (rtol, atol) = (1.0e-4, 1.0e-11);
    for (k, (t, y)) in ARK_ROBERTSON_OUTPUT.iter().enumerate() {
        assert_eq!(sol.t[k], *t);
        for c in 0..3 {
            let err = (sol.y[k][c] - y[c]).abs();
            assert!(
                err <= rtol * y[c].abs() + atol,
                "y{} at t = {t}: {} vs {}",
                c + 1,
                sol.y[k][c],
                y[c]
            );
        }
    }
    // The large counters within SUNDIALS's own test-runner margin of 10 % (the failure
    // counts, 3 to 177, differ more between builds).
    let ours = ark_robertson_counts(&sol.stats);
    for name in [
        "Steps",
        "Step attempts",
        "Implicit RHS fn evals",
        "NLS iters",
    ] {
        let find = |list: &[(&str, u64)]| list.iter().find(|(n, _)| *n == name).unwrap().1;
        within_ten_percent(find(&ours), find(&ARK_ROBERTSON_COUNTS), name);
    }
}

#[test]
fn arkstep_with_roots_and_the_band_solver_agrees_with_the_cvode_goldens() {
    use space_elevator::solver::problems::AdvectionDiffusion;
    use space_elevator::solver::{DirkTable, Method, SolverOptions};
    // cvRoberts_dns's problem and roots with ark_robertson's DIRK settings instead of BDF.
    let options = ark_robertson_options();
    let times: Vec<f64> = ROBERTS_OUTPUT.iter().map(|g| g.0).collect();
    let sol = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &times, &options).unwrap();
    for (k, (t, y)) in ROBERTS_OUTPUT.iter().enumerate() {
        for c in [0, 2] {
            let err = (sol.y[k][c] - y[c]).abs();
            assert!(err < 1e-3 * y[c].abs() + 1e-6, "y{} at {t}", c + 1);
        }
    }
    assert_eq!(sol.events.len(), ROBERTS_ROOTS.len());
    for (ev, (t, _, fired)) in sol.events.iter().zip(ROBERTS_ROOTS) {
        assert!((ev.t - t).abs() < 1e-3 * t, "root at {} vs {t}", ev.t);
        assert_eq!(ev.fired, fired.to_vec());
    }
    assert!(sol.stats.root_evals > 0);
    // cvAdvDiff_bnd's banded problem (band Jacobian, band solver) with ARKStep.
    let mut problem = AdvectionDiffusion::new(10, 5);
    let u0 = problem.initial_state();
    let options = SolverOptions {
        max_steps: 10_000,
        ..SolverOptions::new(Method::Dirk(DirkTable::Kvaerno534), 0.0, 1.0e-5)
    };
    let times: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
    let sol = solve(&mut problem, 0.0, &u0, &times, &options).unwrap();
    for (k, (umax, _)) in ADV_DIFF_OUTPUT.iter().enumerate() {
        let err = (max_norm(&sol.y[k]) - umax).abs();
        assert!(err < 1e-3 * umax + 1e-4, "max norm at {}", sol.t[k]);
    }
    assert!(sol.stats.jac_evals > 0 && sol.stats.rhs_evals_jacobian == 0);
}

#[test]
fn kin_laplace_bnd_matches_sundials_output() {
    let (u, stats) = run_kin_laplace().expect("kinLaplace_bnd solves");
    let printed = kin_laplace_printed(&u);
    for (r, (row, golden)) in printed.iter().zip(KIN_LAPLACE_OUTPUT.iter()).enumerate() {
        for (c, (v, g)) in row.iter().zip(golden.iter()).enumerate() {
            assert!(
                prints_fixed(*v, *g, 5),
                "u at printed row {r}, column {c}: computed {v:.9}, golden {g:.5}"
            );
        }
    }
    assert!(
        prints_as(stats.final_fnorm, KIN_LAPLACE_FNORM, 5),
        "||F|| = {:e}, golden {KIN_LAPLACE_FNORM:e}",
        stats.final_fnorm
    );
    assert_eq!(kin_laplace_counts(&stats), KIN_LAPLACE_COUNTS);
    assert_eq!(stats.linear_solver, "band");
}

#[test]
fn kin_fertron_dns_matches_sundials_output() {
    for (which, exact, globalization, x, counts) in KIN_FERTRON_OUTPUT {
        let case = format!("guess {which}, exact {exact}, {globalization:?}");
        let (u, s) = run_kin_fertron(which, exact, globalization).expect(&case);
        for c in 0..2 {
            assert!(
                prints_as(u[c], x[c], 6),
                "{case}: x{} = {:.9}, golden {}",
                c + 1,
                u[c],
                x[c]
            );
        }
        let got = [
            s.iterations,
            s.residual_evals,
            s.jacobian_evals,
            s.residual_evals_jacobian,
        ];
        assert_eq!(got, counts, "{case}: nni, nfe, nje, nfeD");
        assert_eq!(s.linear_solver, "dense");
    }
}

/// cvsRoberts_FSA_dns, simultaneous and staggered-1 with full error control: every printed
/// number of the 12 output blocks (T, Q, H, NST, y, three sensitivities) and of the final
/// statistics, against Debian's `.out` files, where they differ from the C example built on
/// this library (the final times' 6th digits, three last sensitivities' 5th) against that
/// build, whose every printed digit we reproduce.
#[test]
fn cvs_roberts_fsa_matches_sundials_output_simultaneous_and_staggered1() {
    let cases = roberts_fsa_cases();
    for (method, rows, counts, times, c_build) in cases {
        let runs: Vec<_> = (1..=rows.len())
            .map(|k| run_roberts_fsa(method, k).expect("Robertson's sensitivities integrate"))
            .collect();
        let bad = roberts_fsa_mismatches(rows, counts, times, c_build, &runs);
        assert!(
            bad.is_empty(),
            "{method:?}: {} mismatches:\n{}",
            bad.len(),
            bad.join("\n")
        );
        // Against the .out alone, exactly the C build's differences remain, each in the last
        // printed digits (relative 1e-4).
        let bad = roberts_fsa_mismatches(rows, counts, times, &[], &runs);
        assert_eq!(bad.len(), c_build.len(), "{method:?}: {bad:?}");
        let sens = runs[11].sensitivities.as_ref().unwrap();
        for (name, _) in c_build {
            assert!(bad.iter().any(|b| b.starts_with(name)), "{name} in {bad:?}");
        }
        let last = &rows[11];
        for i in 0..3 {
            for c in 0..3 {
                let v = sens.at_outputs[11][i][c];
                assert!((v - last.s[i][c]).abs() <= 1e-4 * last.s[i][c].abs(), "{v}");
            }
        }
        for ((_, v), (_, out)) in roberts_fsa_times(&runs[11].stats).iter().zip(times) {
            assert!((v - out).abs() <= 1e-5 * out.abs(), "{v} vs {out}");
        }
        // The sensitivities' own counters add up: staggered-1's per-sensitivity iterations
        // sum to its total.
        let z = &sens.stats;
        if method == space_elevator::solver::SensitivityMethod::Staggered1 {
            assert_eq!(
                z.staggered1_nonlin_iters.iter().sum::<u64>(),
                z.nonlin_iters
            );
        }
    }
}

/// idasRoberts_FSA_dns, staggered with full error control: every printed number it
/// reproduces of `idasRoberts_FSA_dns_-sensi_stg_t.out` (the consistent initial conditions of
/// the state and the sensitivities, the 12 output blocks, the final counters and times; the
/// C example built on this library prints the same file), and the simultaneous corrector
/// against that C build (no `.out` ships for it): every number it prints but the quadrature's.
#[test]
fn idas_roberts_fsa_matches_sundials_output_staggered_and_simultaneous() {
    let cases = idas_fsa_cases();
    for (method, ic, rows, counts, times) in cases {
        let runs: Vec<_> = (1..=rows.len())
            .map(|k| run_idas_fsa(method, k).expect("the DAE integrates"))
            .collect();
        let bad = idas_fsa_mismatches(ic, rows, counts, times, &runs);
        assert!(
            bad.is_empty(),
            "{method:?}: {} mismatches:\n{}",
            bad.len(),
            bad.join("\n")
        );
    }
}

/// `cvodes/serial/cvsRoberts_ASAi_dns.out`: G, ncheck, both backward runs' blocks (returned
/// t, λ, y, dG/dp) and every run's final statistics. The C example built against this
/// library prints that file byte for byte, so nothing is taken from elsewhere.
#[test]
fn cvs_roberts_asai_dns_matches_sundials_output() {
    let sol = run_roberts_asa().expect("the adjoint example runs");
    let bad = roberts_asa_mismatches(&sol);
    assert!(bad.is_empty(), "printed numbers that differ: {bad:#?}");
    assert_eq!(sol.forward.t, vec![4.0e7]);
    for b in &sol.backward {
        assert_eq!(b.t, vec![40.0, 0.0], "CV_NORMAL returns at tout");
    }
}
