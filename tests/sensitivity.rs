//! CVODES's forward sensitivities through the solver layer: difference quotients against
//! the exact sensitivity right-hand side, sensitivities against central differences of
//! plain runs, the parameters restored, bad options refused, and failures and panics in the
//! sensitivity callback reported by name with every SUNDIALS object freed.

use space_elevator::solver::problems::RobertsonParams;
use space_elevator::solver::{
    solve, solve_sensitivities, Method, ModelError, OdeSystem, Parameters, SensitivityMethod,
    SensitivityOptions, SensitivityRhs, SensitivityRhsMode, SolverError, SolverOptions, Tolerance,
};
use space_elevator::sundials::live_objects;

fn options(rtol: f64) -> SolverOptions {
    SolverOptions {
        atol: Tolerance::PerComponent(vec![
            1e-8 * rtol / 1e-4,
            1e-14 * rtol / 1e-4,
            1e-6 * rtol / 1e-4,
        ]),
        max_steps: 100_000,
        ..SolverOptions::new(Method::Bdf, rtol, 0.0)
    }
}

const Y0: [f64; 3] = [1.0, 0.0, 0.0];
const TIMES: [f64; 3] = [0.4, 40.0, 4.0e4];

fn run(method: SensitivityMethod, rhs: SensitivityRhsMode, rtol: f64) -> Vec<Vec<Vec<f64>>> {
    let sens = SensitivityOptions {
        method,
        error_control: true,
        rhs,
        ..SensitivityOptions::default()
    };
    let mut p = RobertsonParams::default();
    let sol = solve_sensitivities(&mut p, 0.0, &Y0, &TIMES, &options(rtol), &sens).unwrap();
    assert_eq!(p.p, RobertsonParams::default().p, "parameters restored");
    sol.sensitivities.unwrap().at_outputs
}

/// |a − b| ≤ tol · (|b| + floor) componentwise, floor per state as the tolerances scale.
fn close(a: &[Vec<Vec<f64>>], b: &[Vec<Vec<f64>>], tol: f64) -> Result<(), String> {
    for (k, (ak, bk)) in a.iter().zip(b).enumerate() {
        for (i, (ai, bi)) in ak.iter().zip(bk).enumerate() {
            let scale = bi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (c, (x, y)) in ai.iter().zip(bi).enumerate() {
                if (x - y).abs() > tol * scale {
                    return Err(format!("output {k}, parameter {i}, y{}: {x} vs {y}", c + 1));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn difference_quotients_agree_with_the_exact_sensitivity_rhs_in_every_corrector() {
    for method in [
        SensitivityMethod::Simultaneous,
        SensitivityMethod::Staggered,
        SensitivityMethod::Staggered1,
    ] {
        // CVODES's increment is sqrt(rtol) relative: the quotients are first-order (forward)
        // or second-order (centred) in it.
        let exact = run(method, SensitivityRhsMode::Exact, 1e-6);
        for (centered, tol) in [(true, 1e-4), (false, 1e-2)] {
            let dq = SensitivityRhsMode::DifferenceQuotient {
                centered,
                rho_max: 0.0,
            };
            let quotients = run(method, dq, 1e-6);
            close(&quotients, &exact, tol).unwrap_or_else(|e| panic!("{method:?} {centered}: {e}"));
        }
    }
}

#[test]
fn sensitivities_agree_with_central_differences_of_plain_runs() {
    let exact = run(
        SensitivityMethod::Simultaneous,
        SensitivityRhsMode::Exact,
        1e-10,
    );
    for i in 0..3 {
        let h = 1e-4 * RobertsonParams::default().p[i];
        let at = |d: f64| {
            let mut p = RobertsonParams::default();
            p.p[i] += d;
            solve(&mut p, 0.0, &Y0, &TIMES, &options(1e-12)).unwrap().y
        };
        let (plus, minus) = (at(h), at(-h));
        for k in 0..TIMES.len() {
            for c in 0..3 {
                let fd = (plus[k][c] - minus[k][c]) / (2.0 * h);
                let s = exact[k][i][c];
                let scale = exact[k][i].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(
                    (fd - s).abs() <= 1e-5 * scale,
                    "p{i} y{c} t{k}: {fd} vs {s}"
                );
            }
        }
    }
}

#[test]
fn bad_sensitivity_options_are_refused_with_the_reason() {
    let mut p = RobertsonParams::default();
    let o = options(1e-6);
    let refuse = |p: &mut RobertsonParams, s: SensitivityOptions, o: &SolverOptions| {
        match solve_sensitivities(p, 0.0, &Y0, &TIMES, o, &s) {
            Err(SolverError::Input(m)) => m,
            other => panic!("{other:?}"),
        }
    };
    let m = refuse(
        &mut p,
        SensitivityOptions {
            params: vec![3],
            ..Default::default()
        },
        &o,
    );
    assert!(
        m.contains("parameter index 3") && m.contains("3 parameters"),
        "{m}"
    );
    let m = refuse(
        &mut p,
        SensitivityOptions {
            scales: Some(vec![1.0, 0.0, 1.0]),
            ..Default::default()
        },
        &o,
    );
    assert!(m.contains("nonzero"), "{m}");
    let m = refuse(
        &mut p,
        SensitivityOptions {
            initial: Some(vec![vec![0.0; 2]; 3]),
            ..Default::default()
        },
        &o,
    );
    assert!(m.contains("3 vectors of 3 components"), "{m}");
    let erk = SolverOptions::new(
        Method::Erk(space_elevator::solver::ErkTable::DormandPrince),
        1e-6,
        1e-8,
    );
    let m = refuse(&mut p, SensitivityOptions::default(), &erk);
    assert!(m.contains("BDF or Adams"), "{m}");
    // A system without parameters.
    let mut plain = space_elevator::solver::problems::Robertson;
    match solve_sensitivities(
        &mut plain,
        0.0,
        &Y0,
        &TIMES,
        &o,
        &SensitivityOptions::default(),
    ) {
        Err(SolverError::Input(m)) => assert!(m.contains("declares no parameters"), "{m}"),
        other => panic!("{other:?}"),
    }
}

/// Robertson whose sensitivity right-hand side fails or panics after t = 1.
struct FaultySensitivity {
    inner: RobertsonParams,
    panic: bool,
}

impl OdeSystem for FaultySensitivity {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.inner.rhs(t, y, ydot)
    }
    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        Some(self)
    }
}

impl Parameters for FaultySensitivity {
    fn param_count(&self) -> usize {
        3
    }
    fn param_values(&self, p: &mut [f64]) {
        self.inner.param_values(p)
    }
    fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError> {
        self.inner.set_param_values(p)
    }
    fn exact_rhs(&mut self) -> Option<&mut dyn SensitivityRhs> {
        Some(self)
    }
}

impl SensitivityRhs for FaultySensitivity {
    fn sensitivity_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        i: usize,
        s: &[f64],
        sdot: &mut [f64],
    ) -> Result<(), ModelError> {
        if t > 1.0 {
            if self.panic {
                panic!("sensitivity bug");
            }
            return Err(ModelError::fatal("sensitivity went NaN"));
        }
        self.inner.sensitivity_rhs(t, y, fy, i, s, sdot)
    }
}

#[test]
fn a_failing_or_panicking_sensitivity_rhs_is_an_error_naming_it() {
    let before = live_objects();
    for panic in [false, true] {
        let mut model = FaultySensitivity {
            inner: RobertsonParams::default(),
            panic,
        };
        let err = solve_sensitivities(
            &mut model,
            0.0,
            &Y0,
            &TIMES,
            &options(1e-6),
            &SensitivityOptions::default(),
        )
        .unwrap_err();
        let text = err.to_string();
        assert!(text.contains("sensitivity right-hand side"), "{text}");
        assert!(
            text.contains(if panic { "panicked" } else { "failed" }),
            "{text}"
        );
        assert!(
            text.contains(if panic { "sensitivity bug" } else { "went NaN" }),
            "{text}"
        );
        assert!(text.contains("CVode"), "{text}");
        assert_eq!(live_objects(), before, "every SUNDIALS object freed");
    }
}
