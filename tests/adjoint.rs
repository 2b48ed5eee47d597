//! CVODES's adjoint sensitivities through the solver layer: the gradient of Robertson's
//! integral `G = ∫ y3 dt` against forward sensitivities of the integral carried as a fourth
//! state, bad inputs refused with the reason, and failures and panics in every adjoint
//! callback reported by name with every SUNDIALS object freed.

use space_elevator::solver::problems::{Robertson, RobertsonParams};
use space_elevator::solver::{
    solve_adjoint, solve_sensitivities, AdjointJacobian, AdjointOptions, AdjointQuadrature,
    AdjointSystem, BackwardOptions, BackwardRun, Jacobian, JacobianMatrix, JacobianMode, Method,
    ModelError, OdeSystem, Parameters, Quadrature, QuadratureTolerances, SensitivityOptions,
    SensitivityRhs, SensitivityTolerances, SolverError, SolverOptions, Tolerance,
};
use space_elevator::sundials::live_objects;

const Y0: [f64; 3] = [1.0, 0.0, 0.0];
const T_END: f64 = 50.0;

fn forward_options(rtol: f64) -> SolverOptions {
    SolverOptions {
        atol: Tolerance::PerComponent(vec![1e-4 * rtol, 1e-10 * rtol, 1e-2 * rtol]),
        max_steps: 100_000,
        jacobian: JacobianMode::Analytic,
        ..SolverOptions::new(Method::Bdf, rtol, 0.0)
    }
}

fn adjoint_options(rtol: f64) -> AdjointOptions {
    AdjointOptions {
        checkpoint_steps: 50,
        quadrature: Some(QuadratureTolerances { rtol, atol: 1e-14 }),
        backward: BackwardOptions {
            rtol,
            atol: Tolerance::Scalar(1e-12),
            max_steps: 100_000,
            quadrature: Some(QuadratureTolerances { rtol, atol: 1e-20 }),
            ..BackwardOptions::default()
        },
        ..AdjointOptions::default()
    }
}

fn run_from(t_start: f64) -> BackwardRun {
    BackwardRun {
        t_start,
        lambda: vec![0.0; 3],
        mu: None,
        output_times: vec![0.0],
    }
}

/// Robertson with `y4' = y3`, so that `y4(T) = G`, and its exact sensitivity right-hand
/// side: `dG/dp = s_4(T)` by forward sensitivities.
struct WithIntegral(RobertsonParams);

impl OdeSystem for WithIntegral {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.0.rhs(t, &y[..3], &mut ydot[..3])?;
        ydot[3] = y[2];
        Ok(())
    }
    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        Some(self)
    }
}

impl Parameters for WithIntegral {
    fn param_count(&self) -> usize {
        3
    }
    fn param_values(&self, p: &mut [f64]) {
        self.0.param_values(p)
    }
    fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError> {
        self.0.set_param_values(p)
    }
    fn exact_rhs(&mut self) -> Option<&mut dyn SensitivityRhs> {
        Some(self)
    }
}

impl SensitivityRhs for WithIntegral {
    fn sensitivity_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        i: usize,
        s: &[f64],
        sdot: &mut [f64],
    ) -> Result<(), ModelError> {
        let (y3, f3, s3) = (&y[..3], &fy[..3], &s[..3]);
        self.0.sensitivity_rhs(t, y3, f3, i, s3, &mut sdot[..3])?;
        sdot[3] = s[2];
        Ok(())
    }
}

#[test]
fn the_adjoint_gradient_agrees_with_forward_sensitivities() {
    let rtol = 1e-10;
    let mut problem = RobertsonParams::default();
    let sol = solve_adjoint(
        &mut problem,
        0.0,
        &Y0,
        &[T_END],
        &forward_options(rtol),
        &adjoint_options(rtol),
        &[run_from(T_END)],
    )
    .unwrap();
    let mu = &sol.backward[0].mu[0];
    let adjoint: Vec<f64> = mu.iter().map(|m| -m).collect();

    let mut options = forward_options(rtol);
    if let Tolerance::PerComponent(a) = &mut options.atol {
        a.push(1e-2 * rtol);
    }
    let p = RobertsonParams::default().p;
    let sens = SensitivityOptions {
        error_control: true,
        tolerances: SensitivityTolerances::Scalar {
            rtol,
            atol: p.iter().map(|pi| 1e-2 * rtol / pi).collect(),
        },
        ..SensitivityOptions::default()
    };
    let mut augmented = WithIntegral(RobertsonParams::default());
    let y0 = [1.0, 0.0, 0.0, 0.0];
    let fwd = solve_sensitivities(&mut augmented, 0.0, &y0, &[T_END], &options, &sens).unwrap();
    let s = &fwd.sensitivities.unwrap().at_outputs[0];
    // G itself: the forward quadrature against the fourth state.
    let g = sol.quadrature[0];
    assert!(
        (g - fwd.y[0][3]).abs() <= 1e-8 * g.abs(),
        "G {g} vs {}",
        fwd.y[0][3]
    );
    for i in 0..3 {
        let forward = s[i][3];
        let rel = (adjoint[i] - forward).abs() / forward.abs();
        assert!(
            rel <= 1e-6,
            "dG/dp{}: adjoint {} vs forward {forward} (relative {rel:e})",
            i + 1,
            adjoint[i]
        );
    }
    // λ(t0) = dG/dy0: the integrand's weight of a unit of each species at the start.
    assert!(sol.backward[0].lambda[0].iter().all(|l| *l > 0.0));
}

#[test]
fn bad_adjoint_inputs_are_refused_with_the_reason() {
    let before = live_objects();
    let (f, a) = (forward_options(1e-6), adjoint_options(1e-6));
    let mut p = RobertsonParams::default();
    let solve = |system: &mut dyn OdeSystem, times: &[f64], a: &AdjointOptions, runs: &[_]| {
        match solve_adjoint(system, 0.0, &Y0, times, &f, a, runs) {
            Err(SolverError::Input(m)) => m,
            other => panic!("expected an input error, got {other:?}"),
        }
    };
    let m = solve(&mut Robertson, &[T_END], &a, &[]);
    assert!(m.contains("root functions"), "{m}");
    let m = solve(&mut p, &[0.0], &a, &[]);
    assert!(m.contains("output time after t0"), "{m}");
    let m = solve(&mut p, &[T_END], &a, &[run_from(2.0 * T_END)]);
    assert!(m.contains("backward run 0") && m.contains("t_start"), "{m}");
    let mut run = run_from(T_END);
    run.lambda = vec![0.0; 2];
    let m = solve(&mut p, &[T_END], &a, &[run]);
    assert!(m.contains("lambda must have 3"), "{m}");
    let mut run = run_from(T_END);
    run.output_times = vec![10.0, 20.0];
    let m = solve(&mut p, &[T_END], &a, &[run]);
    assert!(m.contains("decreasing"), "{m}");
    let mut run = run_from(T_END);
    run.mu = Some(vec![0.0]);
    let m = solve(&mut p, &[T_END], &a, &[run]);
    assert!(m.contains("mu must have 3"), "{m}");
    let mut bad = a.clone();
    bad.checkpoint_steps = 0;
    let m = solve(&mut p, &[T_END], &bad, &[]);
    assert!(m.contains("checkpoint_steps"), "{m}");
    let mut bad = a.clone();
    bad.backward.rtol = -1.0;
    let m = solve(&mut p, &[T_END], &bad, &[]);
    assert!(m.contains("backward options: rtol"), "{m}");
    let mut plain = FaultyAdjoint::new(None, false);
    plain.no_adjoint = true;
    let m = solve(&mut plain, &[T_END], &a, &[run_from(T_END)]);
    assert!(m.contains("OdeSystem::adjoint"), "{m}");
    assert_eq!(live_objects(), before, "every SUNDIALS object freed");
}

/// Robertson's adjoint whose callback `fails` fails or panics.
struct FaultyAdjoint {
    inner: RobertsonParams,
    fails: Option<&'static str>,
    panic: bool,
    no_adjoint: bool,
}

impl FaultyAdjoint {
    fn new(fails: Option<&'static str>, panic: bool) -> Self {
        Self {
            inner: RobertsonParams::default(),
            fails,
            panic,
            no_adjoint: false,
        }
    }

    fn maybe_fail(&self, callback: &str) -> Result<(), ModelError> {
        if self.fails != Some(callback) {
            return Ok(());
        }
        if self.panic {
            panic!("{callback} bug");
        }
        Err(ModelError::fatal(format!("{callback} went NaN")))
    }
}

impl OdeSystem for FaultyAdjoint {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.inner.rhs(t, y, ydot)
    }
    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        self.inner.analytic_jacobian()
    }
    fn quadrature(&mut self) -> Option<&mut dyn Quadrature> {
        Some(self)
    }
    fn adjoint(&mut self) -> Option<&mut dyn AdjointSystem> {
        if self.no_adjoint {
            return None;
        }
        Some(self)
    }
}

impl Quadrature for FaultyAdjoint {
    fn quadrature_count(&self) -> usize {
        1
    }
    fn quadrature_rhs(&mut self, t: f64, y: &[f64], q: &mut [f64]) -> Result<(), ModelError> {
        self.maybe_fail("quadrature right-hand side")?;
        self.inner.quadrature_rhs(t, y, q)
    }
}

impl AdjointSystem for FaultyAdjoint {
    fn adjoint_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        l: &[f64],
        ld: &mut [f64],
    ) -> Result<(), ModelError> {
        self.maybe_fail("backward right-hand side")?;
        self.inner.adjoint_rhs(t, y, l, ld)
    }
    fn adjoint_jacobian(&mut self) -> Option<&mut dyn AdjointJacobian> {
        Some(self)
    }
    fn adjoint_quadrature(&mut self) -> Option<&mut dyn AdjointQuadrature> {
        Some(self)
    }
}

impl AdjointJacobian for FaultyAdjoint {
    fn jacobian_adjoint(
        &mut self,
        t: f64,
        y: &[f64],
        l: &[f64],
        ld: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.maybe_fail("backward Jacobian")?;
        self.inner.jacobian_adjoint(t, y, l, ld, j)
    }
}

impl AdjointQuadrature for FaultyAdjoint {
    fn adjoint_quadrature_count(&self) -> usize {
        3
    }
    fn adjoint_quadrature_rhs(
        &mut self,
        t: f64,
        y: &[f64],
        l: &[f64],
        md: &mut [f64],
    ) -> Result<(), ModelError> {
        self.maybe_fail("backward quadrature right-hand side")?;
        self.inner.adjoint_quadrature_rhs(t, y, l, md)
    }
}

#[test]
fn a_failing_or_panicking_adjoint_callback_is_an_error_naming_it() {
    let before = live_objects();
    let cases = [
        ("quadrature right-hand side", "CVodeF"),
        ("backward right-hand side", "CVodeB"),
        ("backward Jacobian", "CVodeB"),
        ("backward quadrature right-hand side", "CVodeB"),
    ];
    for (callback, function) in cases {
        for panic in [false, true] {
            let mut model = FaultyAdjoint::new(Some(callback), panic);
            let err = solve_adjoint(
                &mut model,
                0.0,
                &Y0,
                &[T_END],
                &forward_options(1e-6),
                &adjoint_options(1e-6),
                &[run_from(T_END)],
            )
            .unwrap_err();
            let text = err.to_string();
            assert!(
                matches!(&err, SolverError::Callback { callback: c, .. } if *c == callback),
                "{callback}: {text}"
            );
            assert!(
                text.contains(if panic { "panicked" } else { "failed" }),
                "{text}"
            );
            let cause = if panic { "bug" } else { "went NaN" };
            assert!(text.contains(cause), "{text}");
            assert!(text.contains(function), "{text}");
            assert_eq!(live_objects(), before, "every SUNDIALS object freed");
        }
    }
}
