//! KINSOL through the solver layer: dense and band Newton, analytic and difference-quotient
//! Jacobians, the options, and every failure path (an error naming its cause, never a panic,
//! every SUNDIALS object freed).

use space_elevator::solver::{
    solve_nonlinear, Globalization, JacobianMatrix, JacobianMode, JacobianStructure, ModelError,
    NonlinearJacobian, NonlinearOptions, NonlinearSystem, SolverError,
};
use space_elevator::sundials::live_objects;

/// `x² + y² = 4`, `x y = 1`: root near (1.9319, 0.5176) from (2, 0.5).
#[derive(Default)]
struct Circle {
    fault: Option<Fault>,
    residual_calls: u64,
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Fault {
    NanAtGuess,
    PanicInResidual,
    ErrorInResidual,
    PanicInJacobian,
    ErrorInJacobian,
}

const ROOT: [f64; 2] = [1.9318516525781366, 0.5176380902050415];

impl NonlinearSystem for Circle {
    fn dim(&self) -> usize {
        2
    }
    fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError> {
        self.residual_calls += 1;
        match self.fault {
            Some(Fault::NanAtGuess) => {
                f[0] = f64::NAN;
                f[1] = 0.0;
                return Ok(());
            }
            Some(Fault::PanicInResidual) if self.residual_calls > 1 => panic!("residual boom"),
            Some(Fault::ErrorInResidual) if self.residual_calls > 1 => {
                return Err(ModelError::fatal("residual refused"))
            }
            _ => {}
        }
        f[0] = u[0] * u[0] + u[1] * u[1] - 4.0;
        f[1] = u[0] * u[1] - 1.0;
        Ok(())
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn NonlinearJacobian> {
        Some(self)
    }
}

impl NonlinearJacobian for Circle {
    fn jacobian(
        &mut self,
        u: &[f64],
        _f: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        match self.fault {
            Some(Fault::PanicInJacobian) => panic!("jacobian boom"),
            Some(Fault::ErrorInJacobian) => return Err(ModelError::fatal("jacobian refused")),
            _ => {}
        }
        jac.set(0, 0, 2.0 * u[0]);
        jac.set(0, 1, 2.0 * u[1]);
        jac.set(1, 0, u[1]);
        jac.set(1, 1, u[0]);
        Ok(())
    }
}

/// Bratu's problem `u'' + λ eᵘ = 0` on (0, 1), `u(0) = u(1) = 0`, central differences on `n`
/// interior points: tridiagonal, so band widths 1.
struct Bratu {
    n: usize,
    lambda: f64,
    analytic: bool,
}

impl NonlinearSystem for Bratu {
    fn dim(&self) -> usize {
        self.n
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Band { upper: 1, lower: 1 }
    }
    fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError> {
        let h2 = (1.0 / (self.n as f64 + 1.0)).powi(2);
        for i in 0..self.n {
            let left = if i == 0 { 0.0 } else { u[i - 1] };
            let right = if i + 1 == self.n { 0.0 } else { u[i + 1] };
            f[i] = (left - 2.0 * u[i] + right) / h2 + self.lambda * u[i].exp();
        }
        Ok(())
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn NonlinearJacobian> {
        if self.analytic {
            Some(self)
        } else {
            None
        }
    }
}

impl NonlinearJacobian for Bratu {
    fn jacobian(
        &mut self,
        u: &[f64],
        _f: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        let h2 = (1.0 / (self.n as f64 + 1.0)).powi(2);
        for i in 0..self.n {
            jac.set(i, i, -2.0 / h2 + self.lambda * u[i].exp());
            if i > 0 {
                jac.set(i, i - 1, 1.0 / h2);
            }
            if i + 1 < self.n {
                jac.set(i, i + 1, 1.0 / h2);
            }
        }
        Ok(())
    }
}

fn circle(fault: Option<Fault>) -> Circle {
    Circle {
        fault,
        residual_calls: 0,
    }
}

#[test]
fn dense_newton_with_the_analytic_jacobian_finds_the_root() {
    let before = live_objects();
    let mut u = [2.0, 0.5];
    let opts = NonlinearOptions {
        ftol: 1e-13,
        ..NonlinearOptions::default()
    };
    let s = solve_nonlinear(&mut circle(None), &mut u, &opts).unwrap();
    assert!(
        (u[0] - ROOT[0]).abs() < 1e-12 && (u[1] - ROOT[1]).abs() < 1e-12,
        "{u:?}"
    );
    assert!(s.final_fnorm <= 1e-13);
    assert!(s.iterations >= 2 && s.jacobian_evals >= 1);
    assert_eq!(s.residual_evals_jacobian, 0, "no difference quotients");
    assert_eq!(s.linear_solver, "dense");
    assert_eq!(live_objects(), before);
}

#[test]
fn difference_quotients_and_exact_newton_without_line_search_agree() {
    let opts = NonlinearOptions {
        ftol: 1e-13,
        jacobian: JacobianMode::DifferenceQuotient,
        globalization: Globalization::None,
        msbset: Some(1),
        ..NonlinearOptions::default()
    };
    let mut u = [2.0, 0.5];
    let s = solve_nonlinear(&mut circle(None), &mut u, &opts).unwrap();
    assert!((u[0] - ROOT[0]).abs() < 1e-10 && (u[1] - ROOT[1]).abs() < 1e-10);
    // Exact Newton: one Jacobian per iteration, 2 residuals per dense DQ Jacobian.
    assert_eq!(s.jacobian_evals, s.iterations);
    assert_eq!(s.residual_evals_jacobian, 2 * s.jacobian_evals);
    assert_eq!(s.backtracks, 0);
}

#[test]
fn band_newton_analytic_and_difference_quotients_agree_with_scaling() {
    let n = 200;
    let mut results = Vec::new();
    for analytic in [true, false] {
        let mut sys = Bratu {
            n,
            lambda: 1.0,
            analytic,
        };
        let mut u = vec![0.0; n];
        let opts = NonlinearOptions {
            ftol: 1e-10,
            u_scale: Some(vec![10.0; n]),
            f_scale: Some(vec![1e-3; n]),
            // KINSOL's default largest step is 1000 ‖D_u u0‖₂ but at least 1: from u0 = 0
            // with D_u = 10 it would cap every step at 1 (and stop after five).
            max_newton_step: Some(1e3),
            ..NonlinearOptions::default()
        };
        let s = solve_nonlinear(&mut sys, &mut u, &opts).unwrap();
        assert_eq!(s.linear_solver, "band");
        if analytic {
            assert_eq!(s.residual_evals_jacobian, 0);
        } else {
            // Band DQ: upper + lower + 1 = 3 residuals per Jacobian.
            assert_eq!(s.residual_evals_jacobian, 3 * s.jacobian_evals);
        }
        let mut f = vec![0.0; n];
        sys.residual(&u, &mut f).unwrap();
        let scaled = f.iter().fold(0.0f64, |m, v| m.max(v.abs() * 1e-3));
        assert!(scaled <= 1e-10, "scaled residual {scaled:e}");
        assert!(f.iter().any(|v| v.abs() > 1e-10), "the f scale was applied");
        results.push(u);
    }
    // The lower branch of Bratu at λ = 1 peaks at u(1/2) ≈ 0.1405.
    assert!(
        (results[0][n / 2] - 0.1405).abs() < 1e-3,
        "{}",
        results[0][n / 2]
    );
    for (a, b) in results[0].iter().zip(&results[1]) {
        assert!((a - b).abs() < 1e-9);
    }
}

fn expect_input_error(err: SolverError, needle: &str) {
    match &err {
        SolverError::Input(m) => assert!(m.contains(needle), "{needle}: {m}"),
        other => panic!("expected an input error about {needle}, got {other:?}"),
    }
}

struct Empty;
impl NonlinearSystem for Empty {
    fn dim(&self) -> usize {
        0
    }
    fn residual(&mut self, _u: &[f64], _f: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
}

#[test]
fn bad_input_is_refused_before_kinsol_runs() {
    let before = live_objects();
    let opts = NonlinearOptions::default();
    let err = solve_nonlinear(&mut Empty, &mut [], &opts).unwrap_err();
    expect_input_error(err, "0 unknowns");
    let err = solve_nonlinear(&mut circle(None), &mut [1.0], &opts).unwrap_err();
    expect_input_error(err, "initial guess has 1 components");
    let err = solve_nonlinear(&mut circle(None), &mut [1.0, f64::NAN], &opts).unwrap_err();
    expect_input_error(err, "component 1 is NaN");
    let mut wide = Bratu {
        n: 3,
        lambda: 1.0,
        analytic: true,
    };
    // Band widths must be below the dimension.
    struct Wide<'a>(&'a mut Bratu);
    impl NonlinearSystem for Wide<'_> {
        fn dim(&self) -> usize {
            self.0.dim()
        }
        fn jacobian_structure(&self) -> JacobianStructure {
            JacobianStructure::Band { upper: 3, lower: 1 }
        }
        fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError> {
            self.0.residual(u, f)
        }
    }
    let err = solve_nonlinear(&mut Wide(&mut wide), &mut [0.0; 3], &opts).unwrap_err();
    expect_input_error(err, "band widths");
    let cases: [(NonlinearOptions, &str); 10] = [
        (
            NonlinearOptions {
                ftol: -1.0,
                ..opts.clone()
            },
            "ftol = -1",
        ),
        (
            NonlinearOptions {
                steptol: f64::NAN,
                ..opts.clone()
            },
            "steptol = NaN",
        ),
        (
            NonlinearOptions {
                max_iters: 0,
                ..opts.clone()
            },
            "max_iters = 0",
        ),
        (
            NonlinearOptions {
                u_scale: Some(vec![1.0]),
                ..opts.clone()
            },
            "u_scale has 1",
        ),
        (
            NonlinearOptions {
                f_scale: Some(vec![1.0, 0.0]),
                ..opts.clone()
            },
            "f_scale[1] = 0",
        ),
        (
            NonlinearOptions {
                max_newton_step: Some(-2.0),
                ..opts.clone()
            },
            "max_newton_step = -2",
        ),
        (
            NonlinearOptions {
                msbset: Some(0),
                ..opts.clone()
            },
            "msbset = 0",
        ),
        (
            NonlinearOptions {
                constraints: Some(vec![1.0]),
                ..opts.clone()
            },
            "constraints has 1",
        ),
        (
            NonlinearOptions {
                constraints: Some(vec![0.0, 3.0]),
                ..opts.clone()
            },
            "constraints[1] = 3",
        ),
        (
            NonlinearOptions {
                constraints: Some(vec![0.0, -1.0]),
                ..opts.clone()
            },
            "violates constraints[1]",
        ),
    ];
    for (o, needle) in cases {
        let err = solve_nonlinear(&mut circle(None), &mut [2.0, 0.5], &o).unwrap_err();
        expect_input_error(err, needle);
    }
    assert_eq!(live_objects(), before);
}

#[test]
fn callback_failures_are_errors_naming_their_cause_and_leave_u_alone() {
    let before = live_objects();
    let cases = [
        (
            Fault::NanAtGuess,
            "residual",
            "not finite: component 0 is NaN",
            false,
        ),
        (Fault::PanicInResidual, "residual", "residual boom", true),
        (
            Fault::ErrorInResidual,
            "residual",
            "residual refused",
            false,
        ),
        (Fault::PanicInJacobian, "Jacobian", "jacobian boom", true),
        (
            Fault::ErrorInJacobian,
            "Jacobian",
            "jacobian refused",
            false,
        ),
    ];
    for (fault, which, needle, panics) in cases {
        let mut u = [2.0, 0.5];
        let err = solve_nonlinear(
            &mut circle(Some(fault)),
            &mut u,
            &NonlinearOptions::default(),
        )
        .unwrap_err();
        match &err {
            SolverError::Callback {
                callback,
                function,
                cause,
                panicked,
                ..
            } => {
                assert_eq!(
                    (*callback, *function),
                    (which, "KINSol"),
                    "{fault:?}: {err}"
                );
                assert!(cause.contains(needle), "{fault:?}: {cause}");
                assert_eq!(*panicked, panics, "{fault:?}");
            }
            other => panic!("{fault:?}: expected a callback error, got {other:?}"),
        }
        let text = err.to_string();
        assert!(!text.contains("t = NaN"), "KINSOL has no time: {text}");
        assert_eq!(u, [2.0, 0.5], "{fault:?}: the guess is left as it was");
        assert_eq!(live_objects(), before, "{fault:?}: objects leaked");
    }
}

/// The flag name of a failure of `KINSol` itself (not of a callback).
fn kinsol_flag(err: &SolverError) -> Option<&str> {
    match err {
        SolverError::Sundials {
            function: "KINSol",
            flag_name,
            ..
        } => Some(flag_name),
        _ => None,
    }
}

/// `x² + 1 = 0` has no real root.
struct NoRoot;
impl NonlinearSystem for NoRoot {
    fn dim(&self) -> usize {
        1
    }
    fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError> {
        f[0] = u[0] * u[0] + 1.0;
        Ok(())
    }
}

#[test]
fn kinsol_failures_carry_the_function_and_flag() {
    let before = live_objects();
    // Too few iterations for the band problem.
    let mut sys = Bratu {
        n: 50,
        lambda: 3.0,
        analytic: true,
    };
    let opts = NonlinearOptions {
        ftol: 1e-12,
        max_iters: 1,
        ..NonlinearOptions::default()
    };
    let err = solve_nonlinear(&mut sys, &mut vec![0.0; 50], &opts).unwrap_err();
    assert_eq!(kinsol_flag(&err), Some("KIN_MAXITER_REACHED"), "{err:?}");
    assert!(
        matches!(&err, SolverError::Sundials { message: Some(m), .. } if m.contains("KINSol")),
        "KINSOL's own message is kept: {err}"
    );
    // No root at all: KINSOL stalls or its line search fails; either way an error.
    for globalization in [Globalization::LineSearch, Globalization::None] {
        let opts = NonlinearOptions {
            globalization,
            ..NonlinearOptions::default()
        };
        let mut u = [0.5];
        let err = solve_nonlinear(&mut NoRoot, &mut u, &opts).unwrap_err();
        assert!(
            matches!(
                err,
                SolverError::Sundials {
                    function: "KINSol",
                    ..
                }
            ),
            "{globalization:?}: {err:?}"
        );
        assert_eq!(u, [0.5]);
    }
    assert_eq!(live_objects(), before);
}
