//! Kværnø–Prothero–Robinson (stiff, oscillatory, exact solution; SUNDIALS uses it in its own
//! tests): every integrator reaches errors within tolerance-scaled bounds, and BDF, ESDIRK and
//! IMEX (stiff part implicit) need far fewer steps than explicit Runge–Kutta because the stiff
//! eigenvalue G = −1e4 bounds the explicit step (|hG| ≲ 3.3 for Dormand–Prince) while the
//! implicit methods follow the slow solution.

use space_elevator::solver::problems::{KprSplit, KvaernoProtheroRobinson};
use space_elevator::solver::{
    solve, DirkTable, ErkTable, ImexTable, JacobianMode, Method, SolverOptions, SolverStats,
};

const T_END: f64 = 10.0;

/// Every method of ARKStep (each DIRK table, each IMEX pair).
fn arkstep_methods() -> Vec<Method> {
    let dirk = DirkTable::ALL.iter().map(|t| Method::Dirk(*t));
    dirk.chain(ImexTable::ALL.iter().map(|p| Method::Imex(*p)))
        .collect()
}

fn run(method: Method, rtol: f64, jacobian: JacobianMode) -> (f64, SolverStats) {
    run_with_stiffness(method, rtol, jacobian, KvaernoProtheroRobinson::default().g)
}

/// Stiffness of SUNDIALS's own KPR examples (`ark_kpr_mri.c`: G = −100).
const G_MILD: f64 = -100.0;

/// Max error over [0, 10] of `method` on KPR with stiffness `g`, and the statistics.
fn run_with_stiffness(
    method: Method,
    rtol: f64,
    jacobian: JacobianMode,
    g: f64,
) -> (f64, SolverStats) {
    // The split problem serves every method (only IMEX uses its split).
    let mut kpr = KprSplit(KvaernoProtheroRobinson {
        g,
        ..KvaernoProtheroRobinson::default()
    });
    let times: Vec<f64> = (1..=100).map(|k| k as f64 * T_END / 100.0).collect();
    let options = SolverOptions {
        jacobian,
        ..SolverOptions::new(method, rtol, rtol * 1e-3)
    };
    let y0 = kpr.0.exact(0.0);
    let sol = solve(&mut kpr, 0.0, &y0, &times, &options)
        .unwrap_or_else(|e| panic!("{method:?} rtol {rtol}: {e}"));
    let kpr = &kpr.0;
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

/// Order of the method ARKStep propagates (the last number of ARKODE's table name).
fn order(method: Method) -> u32 {
    match method {
        Method::Dirk(t) => t.stages_and_orders().2,
        Method::Imex(p) => p.implicit().stages_and_orders().2,
        _ => unreachable!("ARKStep methods only"),
    }
}

#[test]
fn every_dirk_table_and_imex_pair_meets_tolerance_scaled_error_bounds() {
    // At G = −1e4 several tables (Kværnø 7-4-5, ARK 5(4)8, ESDIRK 5(4)7, at rtol 1e-4) leave
    // the solution branch u > 0 with ARKODE's default Newton settings, and the rest lose
    // order (stiff order reduction), so the accuracy bound is checked at SUNDIALS's own KPR
    // stiffness G = −100. A locally controlled order-q method has a global error of order
    // rtol^(q/(q+1)), which is the scale used (the explicit and BDF bound is 50 rtol).
    for rtol in [1e-4, 1e-6] {
        for method in arkstep_methods() {
            let (err, stats) = run_with_stiffness(method, rtol, JacobianMode::Analytic, G_MILD);
            let q = f64::from(order(method));
            let bound = 50.0 * rtol.powf(q / (q + 1.0));
            assert!(
                err < bound,
                "{method:?} rtol {rtol}: max error {err:e} (bound {bound:e})"
            );
            assert!(stats.jac_evals > 0 && stats.rhs_evals_jacobian == 0);
            assert!(stats.rhs_evals_implicit > 0 && stats.nonlin_iters > 0);
            let explicit = stats.rhs_evals - stats.rhs_evals_implicit;
            match method {
                Method::Imex(_) => assert!(explicit > 0, "{method:?}"),
                _ => assert_eq!(explicit, 0, "{method:?}: f is all implicit"),
            }
        }
    }
}

#[test]
fn esdirk_and_imex_take_far_fewer_steps_than_dormand_prince_on_the_stiff_problem() {
    let (_, dp) = run(
        Method::Erk(ErkTable::DormandPrince),
        1e-6,
        JacobianMode::Analytic,
    );
    assert!(dp.steps > 2500, "ERK steps {}", dp.steps);
    for method in [
        Method::Dirk(DirkTable::Esdirk547L2sa2745),
        Method::Dirk(DirkTable::Esdirk436L2sa634),
        Method::Imex(ImexTable::Ark324),
        Method::Imex(ImexTable::Ark436),
        Method::Imex(ImexTable::Ark548),
    ] {
        let (err, s) = run(method, 1e-6, JacobianMode::Analytic);
        assert!(
            s.steps * 5 < dp.steps,
            "{method:?} {} vs ERK {} steps",
            s.steps,
            dp.steps
        );
        // On the right branch and accurate to the order-reduced scale.
        assert!(err < 1e-2, "{method:?}: max error {err:e}");
    }
}

#[test]
fn arkstep_difference_quotients_give_the_same_answer_with_extra_rhs_calls() {
    for method in [
        Method::Dirk(DirkTable::Kvaerno745),
        Method::Imex(ImexTable::Ark436),
    ] {
        let jac = |mode| run_with_stiffness(method, 1e-7, mode, G_MILD);
        let ((err_a, a), (err_d, d)) = (
            jac(JacobianMode::Analytic),
            jac(JacobianMode::DifferenceQuotient),
        );
        assert!(
            err_a < 1e-5 && err_d < 1e-5,
            "{method:?}: {err_a:e} {err_d:e}"
        );
        assert_eq!(a.rhs_evals_jacobian, 0);
        // Dense difference quotients of f (or f_I) cost one evaluation per column.
        assert_eq!(d.rhs_evals_jacobian, 2 * d.jac_evals, "{method:?}");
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
    let methods = [
        Method::Bdf,
        Method::Adams,
        Method::Erk(ErkTable::DormandPrince),
        Method::Erk(ErkTable::ArkodeDefault),
        Method::Dirk(DirkTable::Esdirk547L2sa2745),
    ];
    for method in methods {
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
