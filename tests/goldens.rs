//! The solver layer against SUNDIALS's own example outputs.
//!
//! Goldens: Debian libsundials-dev 6.4.1, /usr/share/doc/libsundials-dev/examples/
//! (`cvode/serial/cvRoberts_dns.out`, `arkode/C_serial/ark_analytic_nonlin.out`,
//! `cvode/serial/cvAdvDiff_bnd.out`). The reference numbers are copied here (printed digits),
//! so the test does not depend on the doc package being installed; SUNDIALS's own test runner
//! compares floats to 4 significant digits and counters within 10 %.

use space_elevator::solver::problems::{AdvectionDiffusion, AnalyticNonlinear, Robertson};
use space_elevator::solver::{
    solve, ErkTable, JacobianMode, Method, SolverOptions, Tolerance,
};

/// Agreement to the printed significant digits of a `%e` value with 7 digits shown: half a
/// unit of the last printed digit.
fn assert_printed(value: f64, printed: f64, digits: i32, what: &str) {
    let scale = if printed == 0.0 { 1.0 } else { printed.abs() };
    let ulp = 10f64.powi((scale.log10().floor() as i32) - (digits - 1));
    assert!(
        (value - printed).abs() <= 0.5 * ulp * 1.000_001,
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

fn roberts_options() -> SolverOptions {
    SolverOptions {
        method: Method::Bdf,
        rtol: 1.0e-4,
        atol: Tolerance::PerComponent(vec![1.0e-8, 1.0e-14, 1.0e-6]),
        // cvRoberts_dns.c keeps CVODE's default of 500 steps per output interval.
        max_steps: 500,
        jacobian: JacobianMode::Analytic,
        ..SolverOptions::default()
    }
}

#[test]
fn cv_roberts_dns_matches_sundials_output() {
    // cvRoberts_dns.out: (t, y1, y2, y3) at each output time.
    let golden = [
        (4.0e-1, 9.851641e-01, 3.386242e-05, 1.480205e-02),
        (4.0e+0, 9.055097e-01, 2.240338e-05, 9.446793e-02),
        (4.0e+1, 7.158017e-01, 9.185037e-06, 2.841892e-01),
        (4.0e+2, 4.505360e-01, 3.223271e-06, 5.494608e-01),
        (4.0e+3, 1.832299e-01, 8.944378e-07, 8.167692e-01),
        (4.0e+4, 3.898902e-02, 1.622006e-07, 9.610108e-01),
        (4.0e+5, 4.936383e-03, 1.984224e-08, 9.950636e-01),
        (4.0e+6, 5.168093e-04, 2.068293e-09, 9.994832e-01),
        (4.0e+7, 5.202440e-05, 2.081083e-10, 9.999480e-01),
        (4.0e+8, 5.201061e-06, 2.080435e-11, 9.999948e-01),
        (4.0e+9, 5.258603e-07, 2.103442e-12, 9.999995e-01),
        (4.0e+10, 6.934511e-08, 2.773804e-13, 9.999999e-01),
    ];
    let times: Vec<f64> = golden.iter().map(|g| g.0).collect();
    let sol = solve(
        &mut Robertson,
        0.0,
        &[1.0, 0.0, 0.0],
        &times,
        &roberts_options(),
    )
    .expect("Robertson integrates");
    assert_eq!(sol.t.len(), golden.len());
    for (k, g) in golden.iter().enumerate() {
        assert_eq!(sol.t[k], g.0, "CV_NORMAL returns exactly at tout");
        for (c, printed) in [g.1, g.2, g.3].into_iter().enumerate() {
            assert_printed(sol.y[k][c], printed, 7, &format!("y{} at t = {}", c + 1, g.0));
        }
    }
    // Roots: g2 (y3 = 0.01) rising at t = 2.6391e-01, g1 (y1 = 1e-4) falling at 2.0790e+07.
    assert_eq!(sol.events.len(), 2);
    assert_printed(sol.events[0].t, 2.6391e-01, 5, "first root time");
    assert_eq!(sol.events[0].fired, vec![0, 1]);
    assert_printed(sol.events[0].y[0], 9.899653e-01, 7, "y1 at first root");
    assert_printed(sol.events[0].y[2], 1.000000e-02, 7, "y3 at first root");
    assert_printed(sol.events[1].t, 2.0790e+07, 5, "second root time");
    assert_eq!(sol.events[1].fired, vec![-1, 0]);
    assert_printed(sol.events[1].y[0], 1.000000e-04, 7, "y1 at second root");
    assert_printed(sol.events[1].y[1], 4.000397e-10, 7, "y2 at second root");

    // Final statistics; the same SUNDIALS build should give them exactly.
    let s = &sol.stats;
    within_ten_percent(s.steps, 542, "steps");
    within_ten_percent(s.rhs_evals, 754, "RHS evaluations");
    within_ten_percent(s.jac_evals, 11, "Jacobian evaluations");
    assert_eq!(
        (s.steps, s.rhs_evals, s.jac_evals, s.lin_setups, s.nonlin_iters),
        (542, 754, 11, 107, 751)
    );
    assert_eq!((s.err_test_fails, s.nonlin_conv_fails, s.rhs_evals_jacobian), (22, 3, 0));
    assert_eq!(s.root_evals, 570);
    assert_eq!(s.last_order, 4);
    assert_printed(s.initial_step, 8.236259832589498e-14, 12, "initial step");
}

#[test]
fn cv_roberts_with_difference_quotients_agrees_and_counts_rhs_for_the_jacobian() {
    let mut options = roberts_options();
    options.jacobian = JacobianMode::DifferenceQuotient;
    let sol = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[4.0e1], &options).unwrap();
    // Within the run's own tolerance of the golden at t = 40.
    assert!((sol.y[0][0] - 7.158017e-01).abs() < 1e-3);
    assert!(sol.stats.rhs_evals_jacobian > 0);
    assert_eq!(sol.stats.rhs_evals_jacobian, 3 * sol.stats.jac_evals);
}

#[test]
fn ark_analytic_nonlin_matches_sundials_output() {
    // ark_analytic_nonlin.out: ERKStep, ARKODE's default table, rtol 1e-6, atol 1e-10.
    let golden = [
        (1.0, 0.916291),
        (2.0, 1.609437),
        (3.0, 2.140066),
        (4.0, 2.564949),
        (5.0, 2.917770),
        (6.0, 3.218876),
        (7.0, 3.481240),
        (8.0, 3.713572),
        (9.0, 3.921973),
        (10.0, 4.110874),
    ];
    let times: Vec<f64> = golden.iter().map(|g| g.0).collect();
    let options = SolverOptions {
        max_steps: 500,
        ..SolverOptions::new(Method::Erk(ErkTable::ArkodeDefault), 1.0e-6, 1.0e-10)
    };
    let sol = solve(&mut AnalyticNonlinear, 0.0, &[0.0], &times, &options).unwrap();
    for (k, (t, u)) in golden.iter().enumerate() {
        // Printed with %10.6f: half a unit of the sixth decimal.
        assert!((sol.y[k][0] - u).abs() <= 5.0e-7, "u({t}) = {}", sol.y[k][0]);
        assert!((sol.y[k][0] - AnalyticNonlinear::exact(*t)).abs() < 1e-5);
    }
    let s = &sol.stats;
    assert_eq!((s.steps, s.step_attempts, s.rhs_evals, s.err_test_fails), (82, 83, 417, 1));
    assert_eq!(s.last_order, 4);
    assert_printed(s.current_time, 10.12157090914652, 12, "current time");
    assert_printed(s.last_step, 0.4463519264234082, 12, "last step");
}

#[test]
fn cv_adv_diff_bnd_matches_sundials_output() {
    // cvAdvDiff_bnd.out: max norm of u and cumulative steps at t = 0.1, ..., 1.0.
    let golden = [
        (4.132889e+00, 85),
        (1.039294e+00, 103),
        (2.979829e-01, 113),
        (8.765774e-02, 120),
        (2.625637e-02, 126),
        (7.830425e-03, 130),
        (2.329387e-03, 134),
        (6.953434e-04, 137),
        (2.115983e-04, 140),
        (6.556853e-05, 142),
    ];
    let mut problem = AdvectionDiffusion::new(10, 5);
    let u0 = problem.initial_state();
    let max0 = u0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert_printed(max0, 8.954716e+01, 7, "max norm at t = 0");
    // Output one at a time so that the step count after each interval can be compared.
    let options = SolverOptions {
        max_steps: 500,
        ..SolverOptions::new(Method::Bdf, 0.0, 1.0e-5)
    };
    let times: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
    let sol = solve(&mut problem, 0.0, &u0, &times, &options).unwrap();
    for (k, (umax, _)) in golden.iter().enumerate() {
        let m = sol.y[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert_printed(m, *umax, 7, &format!("max norm at t = {:.1}", times[k]));
    }
    let s = &sol.stats;
    assert_eq!(s.steps, golden[9].1);
    assert_eq!(
        (s.rhs_evals, s.lin_setups, s.rhs_evals_jacobian, s.jac_evals),
        (173, 23, 0, 3)
    );
    assert_eq!((s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails), (170, 0, 3));
}
