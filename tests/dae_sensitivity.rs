//! IDAS's forward sensitivities through the solver layer: the DAE Robertson's sensitivities
//! against CVODES's of the same kinetics as an ODE, difference quotients against the exact
//! sensitivity residual, the parameters restored, bad options refused, and failures and
//! panics in the sensitivity residual reported by name with every SUNDIALS object freed.

use space_elevator::solver::problems::{IdaRobertsonParams, RobertsonDae, RobertsonParams};
use space_elevator::solver::{
    solve_dae_sensitivities, solve_sensitivities, DaeOptions, DaeSensitivityResidual, DaeSystem,
    Method, ModelError, Parameters, SensitivityMethod, SensitivityOptions, SensitivityRhsMode,
    SolverError, SolverOptions, Tolerance,
};
use space_elevator::sundials::live_objects;

const Y0: [f64; 3] = [1.0, 0.0, 0.0];
/// Consistent y'(0) of the DAE, and s_1'(0) (∂F/∂p1 = (y1, −y1, 0) at y(0)).
const YP0: [f64; 3] = [-0.04, 0.04, 0.0];
const TIMES: [f64; 5] = [0.4, 4.0, 40.0, 400.0, 4.0e3];

/// Tolerances scaled from the examples' (rtol 1e-4 with atol 1e-8, 1e-14, 1e-6).
fn atol(rtol: f64) -> Tolerance {
    let k = rtol / 1e-4;
    Tolerance::PerComponent(vec![1e-8 * k, 1e-14 * k, 1e-6 * k])
}

fn dae_options(rtol: f64) -> DaeOptions {
    DaeOptions {
        rtol,
        atol: atol(rtol),
        max_steps: 100_000,
        ..DaeOptions::default()
    }
}

fn sens_options(method: SensitivityMethod, rhs: SensitivityRhsMode) -> SensitivityOptions {
    SensitivityOptions {
        method,
        error_control: true,
        rhs,
        initial_derivative: Some(vec![vec![-1.0, 1.0, 0.0], vec![0.0; 3], vec![0.0; 3]]),
        ..SensitivityOptions::default()
    }
}

fn run_dae(method: SensitivityMethod, rhs: SensitivityRhsMode, rtol: f64) -> Vec<Vec<Vec<f64>>> {
    let mut p = IdaRobertsonParams::default();
    let sens = sens_options(method, rhs);
    let sol =
        solve_dae_sensitivities(&mut p, 0.0, &Y0, &YP0, &TIMES, &dae_options(rtol), &sens).unwrap();
    assert_eq!(p.p, IdaRobertsonParams::default().p, "parameters restored");
    let s = sol.sensitivities.unwrap();
    assert_eq!(s.params, vec![0, 1, 2]);
    assert_eq!(s.at_outputs.len(), TIMES.len());
    assert_eq!(s.derivatives_at_outputs.len(), TIMES.len());
    s.at_outputs
}

/// Largest difference of `a` from `b`, relative to each sensitivity's largest component.
fn worst(a: &[Vec<Vec<f64>>], b: &[Vec<Vec<f64>>]) -> f64 {
    let mut worst = 0.0f64;
    for (ak, bk) in a.iter().zip(b) {
        for (ai, bi) in ak.iter().zip(bk) {
            let scale = bi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in ai.iter().zip(bi) {
                worst = worst.max((x - y).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn dae_sensitivities_equal_the_ode_sensitivities_of_the_same_kinetics() {
    let rtol = 1e-10;
    let ode_options = SolverOptions {
        atol: atol(rtol),
        max_steps: 100_000,
        ..SolverOptions::new(Method::Bdf, rtol, 0.0)
    };
    let sens = SensitivityOptions {
        error_control: true,
        ..SensitivityOptions::default()
    };
    let mut ode = RobertsonParams::default();
    let reference = solve_sensitivities(&mut ode, 0.0, &Y0, &TIMES, &ode_options, &sens)
        .unwrap()
        .sensitivities
        .unwrap()
        .at_outputs;
    for method in [
        SensitivityMethod::Simultaneous,
        SensitivityMethod::Staggered,
    ] {
        let dae = run_dae(method, SensitivityRhsMode::Exact, rtol);
        let w = worst(&dae, &reference);
        assert!(w < 1e-6, "{method:?}: relative difference {w:e}");
    }
}

#[test]
fn difference_quotients_agree_with_the_exact_sensitivity_residual() {
    for method in [
        SensitivityMethod::Simultaneous,
        SensitivityMethod::Staggered,
    ] {
        let exact = run_dae(method, SensitivityRhsMode::Exact, 1e-8);
        for centered in [true, false] {
            let dq = SensitivityRhsMode::DifferenceQuotient {
                centered,
                rho_max: 0.0,
            };
            let w = worst(&run_dae(method, dq, 1e-6), &exact);
            assert!(w < 1e-3, "{method:?} centered {centered}: {w:e}");
        }
    }
}

#[test]
fn consistent_initial_conditions_correct_the_sensitivities_too() {
    // s_1'(0) = 0, y'(0) = (0.1, 0, 0) given, inconsistent: IDACalcIC corrects both.
    let options = DaeOptions {
        consistent_initial_conditions: true,
        ..dae_options(1e-6)
    };
    let mut p = IdaRobertsonParams::default();
    let sens = SensitivityOptions::default();
    let times = [0.0, 0.4];
    let sol = solve_dae_sensitivities(&mut p, 0.0, &Y0, &[0.1, 0.0, 0.0], &times, &options, &sens)
        .unwrap();
    let s = sol.sensitivities.unwrap();
    for (c, want) in [-1.0, 1.0, 0.0].into_iter().enumerate() {
        assert!((s.derivatives_at_outputs[0][0][c] - want).abs() < 1e-12);
        assert!((sol.yp[0][c] - YP0[c]).abs() < 1e-12);
    }
}

#[test]
fn bad_options_are_refused() {
    let o = dae_options(1e-6);
    let refuse = |s: SensitivityOptions| {
        let mut p = IdaRobertsonParams::default();
        match solve_dae_sensitivities(&mut p, 0.0, &Y0, &YP0, &TIMES, &o, &s) {
            Err(SolverError::Input(m)) => m,
            other => panic!("{other:?}"),
        }
    };
    let m = refuse(SensitivityOptions {
        method: SensitivityMethod::Staggered1,
        ..Default::default()
    });
    assert!(m.contains("Staggered1") && m.contains("CVODES"), "{m}");
    let m = refuse(SensitivityOptions {
        params: vec![0, 5],
        ..Default::default()
    });
    assert!(m.contains("parameter index 5"), "{m}");
    let m = refuse(SensitivityOptions {
        initial_derivative: Some(vec![vec![0.0; 3]; 2]),
        ..Default::default()
    });
    assert!(
        m.contains("derivatives: need 3 vectors of 3 components"),
        "{m}"
    );
    let m = refuse(SensitivityOptions {
        initial: Some(vec![vec![0.0; 4]; 3]),
        ..Default::default()
    });
    assert!(m.contains("need 3 vectors of 3 components"), "{m}");
    let m = refuse(SensitivityOptions {
        scales: Some(vec![1.0; 2]),
        ..Default::default()
    });
    assert!(m.contains("2 parameter scales for 3 parameters"), "{m}");
    // No parameters; parameters without the exact residual.
    let s = SensitivityOptions::default();
    match solve_dae_sensitivities(&mut RobertsonDae, 0.0, &Y0, &YP0, &TIMES, &o, &s) {
        Err(SolverError::Input(m)) => assert!(m.contains("declares no parameters"), "{m}"),
        other => panic!("{other:?}"),
    }
    let mut quotients_only = Faulty {
        inner: IdaRobertsonParams::default(),
        fault: None,
    };
    match solve_dae_sensitivities(&mut quotients_only, 0.0, &Y0, &YP0, &TIMES, &o, &s) {
        Err(SolverError::Input(m)) => assert!(m.contains("sensitivity_residual"), "{m}"),
        other => panic!("{other:?}"),
    }
    // The derivatives' initial values are for DAEs.
    let ode = SolverOptions::new(Method::Bdf, 1e-6, 1e-10);
    let s = SensitivityOptions {
        initial_derivative: Some(vec![vec![0.0; 3]; 3]),
        ..Default::default()
    };
    let mut p = RobertsonParams::default();
    match solve_sensitivities(&mut p, 0.0, &Y0, &TIMES, &ode, &s) {
        Err(SolverError::Input(m)) => assert!(m.contains("for DAEs"), "{m}"),
        other => panic!("{other:?}"),
    }
}

/// The DAE Robertson whose sensitivity residual fails or panics after t = 1 (`fault`
/// Some(panic)), or that has none (`fault` None).
struct Faulty {
    inner: IdaRobertsonParams,
    fault: Option<bool>,
}

impl DaeSystem for Faulty {
    fn dim(&self) -> usize {
        3
    }
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), ModelError> {
        self.inner.residual(t, y, yp, r)
    }
    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        Some(&mut self.inner)
    }
    fn exact_sensitivity_residual(&mut self) -> Option<&mut dyn DaeSensitivityResidual> {
        self.fault.map(|_| self as &mut dyn DaeSensitivityResidual)
    }
}

impl DaeSensitivityResidual for Faulty {
    fn sensitivity_residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &[f64],
        i: usize,
        s: &[f64],
        sp: &[f64],
        rs: &mut [f64],
    ) -> Result<(), ModelError> {
        if t > 1.0 {
            if self.fault == Some(true) {
                panic!("residual bug");
            }
            return Err(ModelError::fatal("sensitivity residual went NaN"));
        }
        self.inner.sensitivity_residual(t, y, yp, r, i, s, sp, rs)
    }
}

#[test]
fn a_failing_or_panicking_sensitivity_residual_is_an_error_naming_it() {
    let before = live_objects();
    for method in [
        SensitivityMethod::Simultaneous,
        SensitivityMethod::Staggered,
    ] {
        for panic in [false, true] {
            let mut model = Faulty {
                inner: IdaRobertsonParams::default(),
                fault: Some(panic),
            };
            let sens = sens_options(method, SensitivityRhsMode::Exact);
            let err = solve_dae_sensitivities(
                &mut model,
                0.0,
                &Y0,
                &YP0,
                &TIMES,
                &dae_options(1e-6),
                &sens,
            )
            .unwrap_err();
            let text = err.to_string();
            assert!(text.contains("sensitivity residual"), "{text}");
            let how = if panic { "panicked" } else { "failed" };
            assert!(text.contains(how), "{text}");
            let cause = if panic { "residual bug" } else { "went NaN" };
            assert!(text.contains(cause), "{text}");
            assert!(text.contains("IDASolve"), "{text}");
            assert_eq!(live_objects(), before, "every SUNDIALS object freed");
        }
    }
}
