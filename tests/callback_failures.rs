//! A model error or a panic inside a callback comes back as an `Err` naming the callback, the
//! time and SUNDIALS's flag; the process goes on and every SUNDIALS object is freed (the
//! counter of live SUNDIALS objects is per thread, so the tests may run in parallel; `DROPS`
//! counts the `Faulty` models of the first test only).

mod common;

use common::assert_sundials_error;
use space_elevator::solver::problems::Robertson;
use space_elevator::solver::{
    solve, DirkTable, ErkTable, ImexTable, ImplicitJacobian, ImplicitOptions, Jacobian,
    JacobianMatrix, Method, ModelError, NewtonSolver, OdeSystem, Roots, SolverError, SolverOptions,
    SplitRhs,
};
use space_elevator::sundials::live_objects;
use std::sync::atomic::{AtomicUsize, Ordering};

static DROPS: AtomicUsize = AtomicUsize::new(0);

#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    RhsError,
    RhsPanic,
    JacobianPanic,
    RootPanic,
    RecoverableOnce,
}

/// Exponential decay that fails as told once t passes 1.
struct Faulty {
    fault: Fault,
    recovered: bool,
}

impl Drop for Faulty {
    fn drop(&mut self) {
        DROPS.fetch_add(1, Ordering::SeqCst);
    }
}

impl Faulty {
    /// The right-hand side's fault, if it is due at `t`.
    fn rhs_fault(&mut self, t: f64) -> Result<(), ModelError> {
        if t > 1.0 {
            match self.fault {
                Fault::RhsError => return Err(ModelError::fatal("density went negative")),
                Fault::RhsPanic => panic!("index out of range in the model"),
                Fault::RecoverableOnce if !self.recovered => {
                    self.recovered = true;
                    return Err(ModelError::recoverable("step too large"));
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn jacobian_fault(&self, t: f64) {
        if self.fault == Fault::JacobianPanic && t > 1.0 {
            panic!("Jacobian bug");
        }
    }
}

/// For IMEX the first component's decay is explicit, the second's implicit; the faults sit
/// in the implicit part (and its Jacobian).
impl OdeSystem for Faulty {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.rhs_fault(t)?;
        ydot[0] = -y[0];
        ydot[1] = -2.0 * y[1];
        Ok(())
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }
    fn split(&mut self) -> Option<&mut dyn SplitRhs> {
        Some(self)
    }
    fn roots(&mut self) -> Option<&mut dyn Roots> {
        Some(self)
    }
}

impl Jacobian for Faulty {
    fn jacobian(
        &mut self,
        t: f64,
        _y: &[f64],
        _fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.jacobian_fault(t);
        j.set(0, 0, -1.0);
        j.set(1, 1, -2.0);
        Ok(())
    }
}

impl SplitRhs for Faulty {
    fn rhs_explicit(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        ydot[0] = -y[0];
        ydot[1] = 0.0;
        Ok(())
    }
    fn rhs_implicit(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.rhs_fault(t)?;
        ydot[0] = 0.0;
        ydot[1] = -2.0 * y[1];
        Ok(())
    }
    fn implicit_jacobian(&mut self) -> Option<&mut dyn ImplicitJacobian> {
        Some(self)
    }
}

impl ImplicitJacobian for Faulty {
    fn jacobian_implicit(
        &mut self,
        t: f64,
        _y: &[f64],
        _fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.jacobian_fault(t);
        j.set(1, 1, -2.0);
        Ok(())
    }
}

impl Roots for Faulty {
    fn root_count(&self) -> usize {
        1
    }
    fn root_values(&mut self, t: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        if self.fault == Fault::RootPanic && t > 1.0 {
            panic!("root bug");
        }
        g[0] = y[0] - 1e-9;
        Ok(())
    }
}

fn run(fault: Fault, method: Method) -> Result<(), SolverError> {
    let mut model = Faulty {
        fault,
        recovered: false,
    };
    let options = SolverOptions::new(method, 1e-6, 1e-10);
    solve(&mut model, 0.0, &[1.0, 1.0], &[0.5, 2.0, 4.0], &options).map(|_| ())
}

#[test]
fn failures_become_errors_and_everything_is_freed() {
    let before = live_objects();
    let drops_before = DROPS.load(Ordering::SeqCst);
    let methods = [
        Method::Bdf,
        Method::Erk(ErkTable::DormandPrince),
        Method::Dirk(DirkTable::Esdirk547L2sa2745),
        Method::Imex(ImexTable::Ark436),
    ];
    let mut runs = 0;
    for method in methods {
        for fault in [Fault::RhsError, Fault::RhsPanic, Fault::RootPanic] {
            let err = run(fault, method).expect_err("the fault must surface");
            runs += 1;
            let rhs_name = match method {
                Method::Imex(_) => "implicit right-hand side",
                _ => "right-hand side",
            };
            match &err {
                SolverError::Callback {
                    callback,
                    t,
                    cause,
                    panicked,
                    flag,
                    flag_name,
                    ..
                } => {
                    assert!(*t > 1.0 && *t < 4.0, "time reached {t}");
                    assert!(*flag < 0);
                    assert!(!flag_name.is_empty());
                    match fault {
                        Fault::RhsError => {
                            assert_eq!(*callback, rhs_name);
                            assert_eq!(cause, "density went negative");
                            assert!(!panicked);
                        }
                        Fault::RhsPanic => {
                            assert_eq!(*callback, rhs_name);
                            assert!(cause.contains("index out of range"));
                            assert!(*panicked);
                        }
                        Fault::RootPanic => {
                            assert_eq!(*callback, "root functions");
                            assert!(*panicked);
                        }
                        _ => unreachable!(),
                    }
                    let text = err.to_string();
                    assert!(text.contains("at t = "), "{text}");
                }
                other => panic!("expected a callback error, got {other:?}"),
            }
            assert_eq!(live_objects(), before, "objects leaked after {fault:?}");
        }
    }
    // The Jacobians: CVODE's and ARKStep's (of f, or of f_I for IMEX); ERKStep has none.
    for (method, callback, function) in [
        (Method::Bdf, "Jacobian", "CVode"),
        (
            Method::Dirk(DirkTable::Sdirk534),
            "Jacobian",
            "ARKStepEvolve",
        ),
        (
            Method::Imex(ImexTable::Ark324),
            "implicit Jacobian",
            "ARKStepEvolve",
        ),
    ] {
        let err = run(Fault::JacobianPanic, method).expect_err("Jacobian panic surfaces");
        runs += 1;
        assert!(
            matches!(
                &err,
                SolverError::Callback { callback: c, panicked: true, .. } if *c == callback
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains(function), "{err}");
        assert_eq!(live_objects(), before);
    }

    // A recoverable failure that the integrator recovers from is no error at all.
    for method in [
        Method::Bdf,
        Method::Dirk(DirkTable::Kvaerno745),
        Method::Imex(ImexTable::Ark548),
    ] {
        run(Fault::RecoverableOnce, method)
            .unwrap_or_else(|e| panic!("{method:?} retries a recoverable failure: {e}"));
        runs += 1;
        assert_eq!(live_objects(), before);
    }
    assert_eq!(DROPS.load(Ordering::SeqCst) - drops_before, runs);

    // A SUNDIALS failure of its own (too much work) reports the flag, time and message.
    let options = SolverOptions {
        max_steps: 10,
        ..SolverOptions::new(Method::Bdf, 1e-4, 1e-8)
    };
    let err = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[4.0e10], &options)
        .expect_err("10 steps cannot reach 4e10");
    let t = assert_sundials_error(&err, "CVode", "CV_TOO_MUCH_WORK", "mxstep");
    assert!(t > 0.0 && t < 4.0e10, "time reached {t}");
    assert_eq!(err.flag(), Some(-1));
    assert_eq!(live_objects(), before);
    let options = SolverOptions {
        method: Method::Dirk(DirkTable::Esdirk436L2sa634),
        ..options
    };
    let err = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[4.0e10], &options)
        .expect_err("10 steps cannot reach 4e10");
    let t = assert_sundials_error(&err, "ARKStepEvolve", "ARK_TOO_MUCH_WORK", "mxstep");
    assert!(t > 0.0 && t < 4.0e10, "time reached {t}");
    assert_eq!(live_objects(), before);
}

#[test]
fn bad_inputs_are_refused_before_sundials_is_called() {
    let options = SolverOptions::new(Method::Bdf, 1e-6, 1e-10);
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0], &[1.0], &options).unwrap_err();
    assert!(e.to_string().contains("3"), "{e}");
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[2.0, 1.0], &options).unwrap_err();
    assert!(e.to_string().contains("increasing"), "{e}");
    let bad = SolverOptions {
        max_order: Some(9),
        ..options.clone()
    };
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &bad).unwrap_err();
    assert!(e.to_string().contains("max_order"), "{e}");
    // Runge–Kutta tables have a fixed order; IMEX needs a split; the stage predictor is
    // ARKStep's (CVODE shares the Newton settings), and explicit methods have no Newton.
    let dirk = SolverOptions {
        max_order: Some(3),
        ..SolverOptions::new(Method::Dirk(DirkTable::Sdirk212), 1e-6, 1e-10)
    };
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &dirk).unwrap_err();
    assert!(e.to_string().contains("max_order"), "{e}");
    let imex = SolverOptions::new(Method::Imex(ImexTable::Ark324), 1e-6, 1e-10);
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &imex).unwrap_err();
    assert!(matches!(e, SolverError::Input(_)), "{e:?}");
    assert!(e.to_string().contains("Imex(Ark324)"), "{e}");
    assert!(e.to_string().contains("OdeSystem::split"), "{e}");
    let predictor = SolverOptions {
        implicit: ImplicitOptions {
            predictor: Some(1),
            ..ImplicitOptions::default()
        },
        ..options.clone()
    };
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &predictor).unwrap_err();
    assert!(e.to_string().contains("ARKStep"), "{e}");
    let newton = SolverOptions {
        implicit: ImplicitOptions {
            max_nonlin_iters: Some(8),
            ..ImplicitOptions::default()
        },
        ..SolverOptions::new(Method::Erk(ErkTable::DormandPrince), 1e-6, 1e-10)
    };
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &newton).unwrap_err();
    assert!(e.to_string().contains("Newton"), "{e}");
    // CVODE takes the Newton settings it shares with ARKStep.
    let cvode = SolverOptions {
        implicit: ImplicitOptions {
            max_nonlin_iters: Some(8),
            nonlin_conv_coef: Some(0.05),
            lsetup_frequency: Some(5),
            jac_eval_frequency: Some(10),
            delta_gamma_max: Some(0.1),
            ..ImplicitOptions::default()
        },
        ..options.clone()
    };
    let sol = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &cvode).unwrap();
    assert!(sol.stats.steps > 0);
}

/// The harmonic oscillator y0' = y1, y1' = −y0 (it never decays, so the step count grows with
/// the time span), whose right-hand side fails recoverably once, the first time t passes 1.
struct Oscillator {
    failed_once: bool,
}

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        if t > 1.0 && !self.failed_once {
            self.failed_once = true;
            return Err(ModelError::recoverable("step too large"));
        }
        ydot[0] = y[1];
        ydot[1] = -y[0];
        Ok(())
    }
}

#[test]
fn a_recovered_callback_failure_is_not_blamed_for_a_later_sundials_failure() {
    let before = live_objects();
    let mut model = Oscillator { failed_once: false };
    // One output interval: the recoverable failure (t > 1) and the too-much-work failure
    // (well before t = 100 at rtol 1e-10) happen inside the same CVode call.
    let options = SolverOptions {
        max_steps: 300,
        ..SolverOptions::new(Method::Bdf, 1e-10, 1e-12)
    };
    let err = solve(&mut model, 0.0, &[1.0, 0.0], &[100.0], &options)
        .expect_err("300 steps cannot reach t = 100 at rtol 1e-10");
    assert!(
        model.failed_once,
        "the recoverable failure must have happened"
    );
    // The max-steps failure with SUNDIALS's message, not the old callback cause.
    let t = assert_sundials_error(&err, "CVode", "CV_TOO_MUCH_WORK", "mxstep");
    assert!(t > 1.0 && t < 100.0, "time reached {t}");
    assert!(!err.to_string().contains("step too large"), "{err}");
    assert_eq!(live_objects(), before);
}

/// A system without states.
struct Empty;

impl OdeSystem for Empty {
    fn dim(&self) -> usize {
        0
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], _ydot: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
}

#[test]
fn empty_systems_and_unrepresentable_options_are_refused() {
    let before = live_objects();
    let options = SolverOptions::new(Method::Bdf, 1e-6, 1e-10);
    for method in [
        Method::Bdf,
        Method::Erk(ErkTable::DormandPrince),
        Method::Dirk(DirkTable::Trbdf2332),
    ] {
        let options = SolverOptions {
            method,
            ..options.clone()
        };
        let e = solve(&mut Empty, 0.0, &[], &[1.0], &options).unwrap_err();
        assert!(matches!(e, SolverError::Input(_)), "{e:?}");
        assert!(e.to_string().contains("0 states"), "{e}");
    }
    // u64::MAX does not fit CVODE's `long`; wrapped it would be −1, "no limit".
    let huge = SolverOptions {
        max_steps: u64::MAX,
        ..options.clone()
    };
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &huge).unwrap_err();
    assert!(matches!(e, SolverError::Input(_)), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains("max_steps") && text.contains(&u64::MAX.to_string()),
        "{text}"
    );
    assert!(
        text.contains(&i64::MAX.to_string()),
        "names the allowed range: {text}"
    );
    // The largest allowed value runs.
    let most = SolverOptions {
        max_steps: i64::MAX as u64,
        ..options.clone()
    };
    solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &most).expect("i64::MAX steps is fine");
    let zero = SolverOptions::new(Method::Bdf, 0.0, 0.0);
    let e = solve(&mut Robertson, 0.0, &[1.0, 0.0, 0.0], &[1.0], &zero).unwrap_err();
    assert!(e.to_string().contains("rtol and atol"), "{e}");
    assert_eq!(live_objects(), before);
}

/// y' = −λy with the model's own Newton solver (`OdeSystem::newton_solver`):
/// it solves, and its errors and panics come back as `Err`s naming the callback, with every
/// SUNDIALS object freed (CVODE BDF and an ARKStep DIRK table).
struct OwnNewton {
    lambda: f64,
    gamma: f64,
    setups: usize,
    fault: Option<bool>,
}

impl OdeSystem for OwnNewton {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        ydot[0] = -self.lambda * y[0];
        Ok(())
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }
    fn newton_solver(&mut self) -> Option<&mut dyn NewtonSolver> {
        Some(self)
    }
}

impl Jacobian for OwnNewton {
    fn jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        jac.set(0, 0, -self.lambda);
        Ok(())
    }
}

impl NewtonSolver for OwnNewton {
    fn newton_setup(&mut self, t: f64, _y: &[f64], gamma: f64) -> Result<(), ModelError> {
        self.gamma = gamma;
        self.setups += 1;
        match self.fault {
            Some(true) if t > 1.0 => panic!("Newton matrix bug"),
            Some(false) if t > 1.0 => Err(ModelError::fatal("the Newton matrix is singular")),
            _ => Ok(()),
        }
    }
    fn newton_solve(&mut self, b: &mut [f64]) -> Result<(), ModelError> {
        b[0] /= 1.0 + self.gamma * self.lambda;
        Ok(())
    }
}

#[test]
fn the_models_own_newton_solver_solves_and_its_failures_become_errors() {
    let before = live_objects();
    for method in [Method::Bdf, Method::Dirk(DirkTable::Esdirk436L2sa634)] {
        let options = SolverOptions::new(method, 1e-8, 1e-12);
        let mut m = OwnNewton {
            lambda: 50.0,
            gamma: 0.0,
            setups: 0,
            fault: None,
        };
        let sol = solve(&mut m, 0.0, &[1.0], &[1.0, 2.0], &options).unwrap();
        let exact = (-100.0f64).exp();
        assert!(
            (sol.y[1][0] - exact).abs() < 1e-10,
            "{method:?}: {}",
            sol.y[1][0]
        );
        assert!(m.setups > 0);
        assert_eq!(sol.stats.lin_setups as usize, m.setups, "{method:?}");
        assert_eq!(sol.stats.jac_evals, sol.stats.lin_setups);
        assert_eq!(sol.stats.rhs_evals_jacobian, 0);
        for panics in [false, true] {
            let mut m = OwnNewton {
                lambda: 50.0,
                gamma: 0.0,
                setups: 0,
                fault: Some(panics),
            };
            let err = solve(&mut m, 0.0, &[1.0], &[1.0, 2.0], &options).expect_err("fails");
            match &err {
                SolverError::Callback {
                    callback,
                    t,
                    cause,
                    panicked,
                    ..
                } => {
                    assert_eq!(*callback, "Newton solve", "{err}");
                    assert!(*t > 1.0 && *t < 2.0, "{err}");
                    assert_eq!(*panicked, panics, "{err}");
                    assert!(
                        cause.contains(if panics {
                            "Newton matrix bug"
                        } else {
                            "singular"
                        }),
                        "{err}"
                    );
                }
                other => panic!("expected a callback error, got {other:?}"),
            }
            assert_eq!(live_objects(), before);
        }
    }
}

/// A safe system whose root count reads 1 when an integration starts and 4,096 afterwards
/// (the size SUNDIALS's root buffer was made for is the first answer). Its root function
/// fills every slot it is given.
struct ShiftingRoots {
    counts: std::cell::Cell<usize>,
}

impl OdeSystem for ShiftingRoots {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        ydot[0] = -y[0];
        Ok(())
    }
    fn roots(&mut self) -> Option<&mut dyn Roots> {
        Some(self)
    }
}

impl Roots for ShiftingRoots {
    fn root_count(&self) -> usize {
        let calls = self.counts.get();
        self.counts.set(calls + 1);
        if calls == 0 {
            1
        } else {
            4096
        }
    }
    fn root_values(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        g.fill(y[0] - 0.5);
        Ok(())
    }
}

#[test]
fn a_root_count_that_changes_after_the_start_is_an_error_not_a_buffer_overrun() {
    let before = live_objects();
    for method in [
        Method::Bdf,
        Method::Erk(ErkTable::DormandPrince),
        Method::Dirk(DirkTable::Sdirk212),
    ] {
        let mut system = ShiftingRoots {
            counts: std::cell::Cell::new(0),
        };
        let options = SolverOptions::new(method, 1e-6, 1e-10);
        let e = solve(&mut system, 0.0, &[1.0], &[1.0, 2.0], &options).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("root functions"), "{method:?}: {text}");
        assert!(
            text.contains("4096") && text.contains("was 1 when the integration started"),
            "{method:?}: {text}"
        );
        assert_eq!(live_objects(), before, "{method:?}");
    }
}
