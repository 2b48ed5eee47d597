//! Kværnø–Prothero–Robinson (stiff, oscillatory, exact solution; SUNDIALS uses it in its own
//! tests): every integrator reaches errors within tolerance-scaled bounds, and BDF needs far
//! fewer steps than explicit Runge–Kutta because the stiff eigenvalue G = −1e4 bounds the
//! explicit step (|hG| ≲ 3.3 for Dormand–Prince) while BDF follows the slow solution.

use space_elevator::solver::problems::KvaernoProtheroRobinson;
use space_elevator::solver::{solve, ErkTable, JacobianMode, Method, SolverOptions, SolverStats};

const T_END: f64 = 10.0;

fn run(method: Method, rtol: f64, jacobian: JacobianMode) -> (f64, SolverStats) {
    let mut kpr = KvaernoProtheroRobinson::default();
    let times: Vec<f64> = (1..=100).map(|k| k as f64 * T_END / 100.0).collect();
    let options = SolverOptions {
        jacobian,
        ..SolverOptions::new(method, rtol, rtol * 1e-3)
    };
    let y0 = kpr.exact(0.0);
    let sol = solve(&mut kpr, 0.0, &y0, &times, &options).expect("KPR integrates");
    let mut err: f64 = 0.0;
    for (t, y) in sol.t.iter().zip(&sol.y) {
        let exact = kpr.exact(*t);
        err = err
            .max((y[0] - exact[0]).abs())
            .max((y[1] - exact[1]).abs());
    }
    (err, sol.stats)
}

#[test]
fn all_methods_meet_tolerance_scaled_error_bounds() {
    for rtol in [1e-4, 1e-6, 1e-8] {
        for method in [
            Method::Bdf,
            Method::Adams,
            Method::Erk(ErkTable::DormandPrince),
            Method::Erk(ErkTable::ArkodeDefault),
        ] {
            let (err, _) = run(method, rtol, JacobianMode::Analytic);
            // Global error of a locally controlled method: a modest multiple of rtol
            // (solution components are O(1)).
            assert!(
                err < 50.0 * rtol,
                "{method:?} rtol {rtol}: max error {err:e}"
            );
        }
    }
}

#[test]
fn bdf_takes_far_fewer_steps_than_explicit_rk_on_the_stiff_problem() {
    let (_, bdf) = run(Method::Bdf, 1e-6, JacobianMode::Analytic);
    let (_, dp) = run(
        Method::Erk(ErkTable::DormandPrince),
        1e-6,
        JacobianMode::Analytic,
    );
    // Stability bound of DP5 on the real axis: |h G| ≤ ~3.3, so at least
    // 10 * 1e4 / 3.3 ≈ 3000 steps over [0, 10], whatever the tolerance.
    assert!(dp.steps > 2500, "ERK steps {}", dp.steps);
    assert!(
        bdf.steps * 5 < dp.steps,
        "BDF {} vs ERK {}",
        bdf.steps,
        dp.steps
    );
    assert!(bdf.total_rhs_evals() * 10 < dp.rhs_evals);
    assert!(bdf.jac_evals > 0 && bdf.rhs_evals_jacobian == 0);
}

#[test]
fn difference_quotient_jacobian_gives_the_same_answer_with_extra_rhs_calls() {
    let (err_a, a) = run(Method::Bdf, 1e-7, JacobianMode::Analytic);
    let (err_d, d) = run(Method::Bdf, 1e-7, JacobianMode::DifferenceQuotient);
    assert!(err_a < 5e-6 && err_d < 5e-6);
    assert_eq!(a.rhs_evals_jacobian, 0);
    // Dense difference quotients cost one RHS per column.
    assert_eq!(d.rhs_evals_jacobian, 2 * d.jac_evals);
}

#[test]
fn outputs_at_the_initial_time_and_repeated_outputs_are_served_without_stepping() {
    for method in [
        Method::Bdf,
        Method::Adams,
        Method::Erk(ErkTable::DormandPrince),
        Method::Erk(ErkTable::ArkodeDefault),
    ] {
        let mut kpr = KvaernoProtheroRobinson::default();
        let y0 = kpr.exact(0.0);
        let options = SolverOptions::new(method, 1e-6, 1e-9);
        // SUNDIALS itself refuses to step to tout = t0 (CV_TOO_CLOSE / ARK_TOO_CLOSE).
        let only_t0 = solve(&mut kpr, 0.0, &y0, &[0.0, 0.0], &options)
            .unwrap_or_else(|e| panic!("{method:?}: {e}"));
        assert_eq!(only_t0.t, [0.0, 0.0]);
        assert_eq!(only_t0.y, [y0, y0]);
        assert_eq!(only_t0.stats.steps, 0, "{method:?}");
        let times = [0.0, 0.5, 0.5, 1.0];
        let sol = solve(&mut kpr, 0.0, &y0, &times, &options).expect("KPR integrates");
        assert_eq!(sol.t, times, "{method:?}");
        assert_eq!(sol.y[0], y0, "{method:?}: the initial state itself");
        assert_eq!(
            sol.y[1], sol.y[2],
            "{method:?}: a repeated time, the same state"
        );
        for (t, y) in sol.t.iter().zip(&sol.y) {
            let exact = kpr.exact(*t);
            assert!((y[0] - exact[0]).abs() < 1e-4, "{method:?} at {t}");
        }
    }
}
