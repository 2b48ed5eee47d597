//! IDA through `solve_dae`: Debian's `idaRoberts_dns.out` reproduced to every printed digit
//! and counter, a DAE with a known solution (with and without IDACalcIC), and callback
//! failures that come back as errors with every SUNDIALS object freed.

use space_elevator::solver::goldens::*;
use space_elevator::solver::{
    solve_dae, DaeJacobian, DaeOptions, DaeRoots, DaeSystem, JacobianMatrix, JacobianMode,
    ModelError, SolverError,
};
use space_elevator::sundials::live_objects;

fn assert_printed(value: f64, printed: f64, digits: i32, what: &str) {
    assert!(
        agrees_to_printed_digits(value, printed, digits),
        "{what}: computed {value:.16e}, golden {printed:.16e}"
    );
}

#[test]
fn ida_roberts_dns_matches_sundials_output() {
    let sol = run_ida_roberts(IDA_ROBERTS_OUTPUT.len()).expect("the DAE integrates");
    assert_eq!(sol.t.len(), IDA_ROBERTS_OUTPUT.len());
    for (k, (t, y, ..)) in IDA_ROBERTS_OUTPUT.iter().enumerate() {
        assert_printed(sol.t[k], *t, 5, "output time");
        for c in 0..3 {
            assert_printed(sol.y[k][c], y[c], 5, &format!("y{} at t = {t}", c + 1));
        }
    }
    assert_eq!(sol.events.len(), IDA_ROBERTS_ROOTS.len());
    for (ev, (t, y, fired)) in sol.events.iter().zip(IDA_ROBERTS_ROOTS) {
        assert_printed(ev.t, t, 5, "root time");
        assert_eq!(ev.fired, fired.to_vec());
        for c in 0..3 {
            assert_printed(ev.y[c], y[c], 5, &format!("y{} at root t = {t}", c + 1));
        }
    }
    let s = &sol.stats;
    assert_eq!(ida_roberts_counts(s), IDA_ROBERTS_COUNTS);
    let times = [s.current_time, s.initial_step, s.last_step];
    for (value, (name, golden)) in times.into_iter().zip(IDA_ROBERTS_TIMES) {
        assert!(
            prints_as(value, golden, 16),
            "{name}: {value:e} vs {golden:e}"
        );
    }
    assert_eq!(s.last_order, 2);
}

#[test]
fn ida_roberts_dns_steps_order_and_step_at_every_output_match() {
    // IDA's steps do not depend on later output times (normal mode interpolates), so the
    // run stopped at the k-th output time ends with the counters printed on that row.
    for (k, (t, _, nst, order, h)) in IDA_ROBERTS_OUTPUT.iter().enumerate() {
        let s = run_ida_roberts(k + 1).unwrap().stats;
        assert_eq!((s.steps, s.last_order), (*nst, *order), "at t = {t}");
        assert_printed(s.last_step, *h, 5, &format!("h at t = {t}"));
    }
}

/// y1' = −y1 (differential), 0 = y2 − y1² (algebraic): y1 = y1(0) e^(−t), y2 = y1².
struct Decay {
    fail_after: Option<f64>,
    panic_jacobian: bool,
}

impl DaeSystem for Decay {
    fn dim(&self) -> usize {
        2
    }
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), ModelError> {
        if self.fail_after.is_some_and(|t1| t > t1) {
            return Err(ModelError::fatal("pressure went negative"));
        }
        r[0] = yp[0] + y[0];
        r[1] = y[1] - y[0] * y[0];
        Ok(())
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn DaeJacobian> {
        Some(self)
    }
    fn roots(&mut self) -> Option<&mut dyn DaeRoots> {
        Some(self)
    }
    fn differential_components(&self) -> Option<Vec<bool>> {
        Some(vec![true, false])
    }
}

impl DaeJacobian for Decay {
    fn iteration_matrix(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        _yp: &[f64],
        _r: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        if self.panic_jacobian && t > 1.0 {
            panic!("Jacobian bug");
        }
        j.set(0, 0, 1.0 + cj);
        j.set(1, 0, -2.0 * y[0]);
        j.set(1, 1, 1.0);
        Ok(())
    }
}

impl DaeRoots for Decay {
    fn dae_root_count(&self) -> usize {
        1
    }
    fn dae_root_values(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ModelError> {
        g[0] = y[1] - 0.25; // y2 = 1/4 at t = ln 2
        Ok(())
    }
}

fn decay() -> Decay {
    Decay {
        fail_after: None,
        panic_jacobian: false,
    }
}

#[test]
fn a_dae_with_a_known_solution_is_solved_with_consistent_initial_conditions() {
    let before = live_objects();
    let times: Vec<f64> = (0..=5).map(f64::from).collect();
    for (calc_ic, jacobian) in [
        (false, JacobianMode::Analytic),
        (true, JacobianMode::Analytic),
        (true, JacobianMode::DifferenceQuotient),
    ] {
        let options = DaeOptions {
            consistent_initial_conditions: calc_ic,
            jacobian,
            ..DaeOptions::new(1e-8, 1e-10)
        };
        // Consistent: y2 = 1, y1' = −1. With IDACalcIC, y2 and y1' start wrong.
        let (y0, yp0) = if calc_ic {
            ([1.0, 0.3], [0.0, 0.0])
        } else {
            ([1.0, 1.0], [-1.0, -2.0])
        };
        let sol = solve_dae(&mut decay(), 0.0, &y0, &yp0, &times, &options).unwrap();
        assert_eq!(sol.yp.len(), sol.t.len());
        for ((t, y), yp) in sol.t.iter().zip(&sol.y).zip(&sol.yp) {
            let e = (-t).exp();
            assert!((y[0] - e).abs() < 1e-6, "{calc_ic}: y1({t}) = {}", y[0]);
            assert!((y[1] - e * e).abs() < 1e-6, "{calc_ic}: y2({t}) = {}", y[1]);
            assert!((yp[0] + e).abs() < 1e-5, "{calc_ic}: y1'({t}) = {}", yp[0]);
        }
        assert_eq!(sol.events.len(), 1);
        assert!((sol.events[0].t - 2f64.ln()).abs() < 1e-6);
        assert_eq!(sol.events[0].fired, [-1]);
        let s = &sol.stats;
        assert!(s.steps > 0 && s.nonlin_iters > 0 && s.jac_evals > 0);
        match jacobian {
            JacobianMode::Analytic => assert_eq!(s.rhs_evals_jacobian, 0),
            JacobianMode::DifferenceQuotient => {
                assert_eq!(s.rhs_evals_jacobian, 2 * s.jac_evals)
            }
        }
    }
    assert_eq!(live_objects(), before);
}

#[test]
fn dae_callback_failures_become_errors_and_everything_is_freed() {
    let before = live_objects();
    let options = DaeOptions::new(1e-6, 1e-10);
    let (y0, yp0) = ([1.0, 1.0], [-1.0, -2.0]);
    let mut failing = Decay {
        fail_after: Some(1.0),
        ..decay()
    };
    let err = solve_dae(&mut failing, 0.0, &y0, &yp0, &[0.5, 2.0], &options).unwrap_err();
    match &err {
        SolverError::Callback {
            callback,
            function,
            t,
            cause,
            panicked,
            ..
        } => {
            assert_eq!((*callback, *function), ("residual", "IDASolve"));
            assert_eq!(cause, "pressure went negative");
            assert!(!panicked && *t > 1.0 && *t < 2.0, "{err}");
        }
        other => panic!("expected a callback error, got {other:?}"),
    }
    assert_eq!(live_objects(), before);
    let mut panicking = Decay {
        panic_jacobian: true,
        ..decay()
    };
    let err = solve_dae(&mut panicking, 0.0, &y0, &yp0, &[0.5, 4.0], &options).unwrap_err();
    assert!(
        matches!(
            &err,
            SolverError::Callback {
                callback: "Jacobian",
                panicked: true,
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(live_objects(), before);
    // Too much work: IDA's own failure, flag and message.
    let few = DaeOptions {
        max_steps: 5,
        ..options.clone()
    };
    let err = solve_dae(&mut decay(), 0.0, &y0, &yp0, &[100.0], &few).unwrap_err();
    match &err {
        SolverError::Sundials {
            function,
            flag_name,
            ..
        } => assert_eq!(
            (*function, flag_name.as_str()),
            ("IDASolve", "IDA_TOO_MUCH_WORK")
        ),
        other => panic!("expected IDA_TOO_MUCH_WORK, got {other:?}"),
    }
    assert_eq!(live_objects(), before);
    // Bad input is refused before SUNDIALS is called.
    let e = solve_dae(&mut decay(), 0.0, &y0, &[0.0], &[1.0], &options).unwrap_err();
    assert!(e.to_string().contains("y'"), "{e}");
    let bad_order = DaeOptions {
        max_order: Some(6),
        ..options.clone()
    };
    let e = solve_dae(&mut decay(), 0.0, &y0, &yp0, &[1.0], &bad_order).unwrap_err();
    assert!(e.to_string().contains("max_order"), "{e}");
    assert_eq!(live_objects(), before);
}
