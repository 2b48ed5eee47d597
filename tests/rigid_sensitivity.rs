//! The rigid model's parameters (base mass, anchor stiffness and damping, torsional
//! stiffness, climber masses): its exact sensitivity right-hand side against central
//! differences of its right-hand side, and CVODES's forward sensitivities of the Fig. 4.2
//! climb (with an anchor, so that every parameter acts) against central differences of
//! independent integrations at rtol 1e-10.

use space_elevator::rigid::RigidModel;
use space_elevator::scenario::{Override, Scenario};
use space_elevator::solver::{
    solve, solve_sensitivities, Jacobian, JacobianMatrix, Method, OdeSystem, Parameters,
    SensitivityOptions, SensitivityRhs, SensitivityRhsMode, SolverOptions, Tolerance,
};

fn anchored(fixed: bool) -> RigidModel {
    let mut o = vec![
        "base.anchor_stiffness_n_m=10.0",
        "base.anchor_damping_n_s_m=1000.0",
        "base.torsional_stiffness_n_m_rad=1e14",
    ];
    if fixed {
        o.push("base.fixed=true");
    }
    let o: Vec<Override> = o.iter().map(|s| Override::parse(s).unwrap()).collect();
    let s = Scenario::load(std::path::Path::new("scenarios/thesis-fig4-2.toml"), &o).unwrap();
    RigidModel::from_scenario(&s).unwrap()
}

fn values(m: &RigidModel) -> Vec<f64> {
    let mut p = vec![0.0; m.param_count()];
    m.param_values(&mut p);
    p
}

#[test]
fn the_sensitivity_rhs_is_the_jacobian_product_plus_central_differences_in_each_parameter() {
    for fixed in [false, true] {
        let mut m = anchored(fixed);
        let n = m.dim();
        assert_eq!(m.parameter_keys().len(), m.param_count());
        assert_eq!(
            m.parameter_keys()[4..],
            [
                "climbers[0].mass_kg",
                "climbers[0].speed_km_h",
                "climbers[0].time_ratio",
                "climbers[0].start_s",
                "climbers[0].from_fraction",
                "climbers[0].to_fraction"
            ]
        );
        let p0 = values(&m);
        // Mid-climb (τ = 2 days), a tilted, displaced, moving state.
        let tau = 2.0 * 2.0 * std::f64::consts::PI;
        let y = [2e-4, -3e-4, 0.4, -0.7];
        let s = [0.3, -0.2, 1.5, 0.8];
        let (y, s) = (&y[..n], &s[..n]);
        let mut fy = vec![0.0; n];
        m.rhs(tau, y, &mut fy).unwrap();
        let mut jd = vec![0.0; n * n];
        m.jacobian(tau, y, &fy, &mut JacobianMatrix::dense(&mut jd, n))
            .unwrap();
        let js: Vec<f64> = (0..n)
            .map(|r| (0..n).map(|c| jd[c * n + r] * s[c]).sum())
            .collect();
        for i in 0..p0.len() {
            let mut sdot = vec![0.0; n];
            m.sensitivity_rhs(tau, y, &fy, i, s, &mut sdot).unwrap();
            let h = 1e-5 * p0[i].abs().max(1.0);
            let mut f_at = |d: f64| {
                let mut p = p0.clone();
                p[i] += d;
                m.set_param_values(&p).unwrap();
                let mut f = vec![0.0; n];
                m.rhs(tau, y, &mut f).unwrap();
                f
            };
            let (fp, fm) = (f_at(h), f_at(-h));
            m.set_param_values(&p0).unwrap();
            for r in 0..n {
                let want = js[r] + (fp[r] - fm[r]) / (2.0 * h);
                let scale = want.abs().max(js[r].abs()).max(1e-12);
                assert!(
                    (sdot[r] - want).abs() <= 1e-6 * scale,
                    "fixed {fixed}, {}: row {r} {} vs {want}",
                    m.parameter_keys()[i],
                    sdot[r]
                );
            }
        }
        // Setting the values back restores the model bit for bit.
        let mut again = vec![0.0; n];
        m.rhs(tau, y, &mut again).unwrap();
        assert_eq!(again, fy);
    }
}

fn options(rtol: f64) -> SolverOptions {
    SolverOptions {
        atol: Tolerance::PerComponent(vec![1e-9 * rtol, 1e-9 * rtol, 1e-6 * rtol, 1e-6 * rtol]),
        max_steps: 1_000_000,
        ..SolverOptions::new(Method::Bdf, rtol, 0.0)
    }
}

#[test]
fn forward_sensitivities_of_the_climb_match_central_differences_of_independent_runs() {
    let mut m = anchored(false);
    let p0 = values(&m);
    let y0 = space_elevator::model::Model::initial_state(&m).to_vec();
    // 3 days: the climber's ramp-up, cruise; outputs every half day.
    let day = 2.0 * std::f64::consts::PI;
    let times: Vec<f64> = (1..=6).map(|k| 0.5 * day * k as f64).collect();
    let mut resolved = 0;
    let mut exact: Vec<Vec<Vec<f64>>> = Vec::new();
    for rhs in [
        SensitivityRhsMode::Exact,
        SensitivityRhsMode::DifferenceQuotient {
            centered: true,
            rho_max: 0.0,
        },
    ] {
        let sens = SensitivityOptions {
            error_control: true,
            rhs,
            ..Default::default()
        };
        let rtol = if rhs == SensitivityRhsMode::Exact {
            1e-10
        } else {
            1e-6
        };
        let sol = solve_sensitivities(&mut m, 0.0, &y0, &times, &options(rtol), &sens).unwrap();
        assert_eq!(values(&m), p0, "parameters restored");
        let s = sol.sensitivities.unwrap().at_outputs;
        if rhs != SensitivityRhsMode::Exact {
            // CVODES's quotients at rtol 1e-6 against the exact sensitivities, to 1 % of each
            // one's size or 100 times its absolute tolerance (atol / |p|).
            let atol = [1e-15, 1e-15, 1e-12, 1e-12];
            for i in 0..p0.len() {
                for c in 0..4 {
                    let scale = (0..times.len())
                        .map(|j| exact[j][i][c])
                        .fold(0.0, |m: f64, v: f64| m.max(v.abs()));
                    for k in 0..times.len() {
                        let e: f64 = exact[k][i][c];
                        let floor = 100.0 * atol[c] / p0[i].abs();
                        assert!(
                            (s[k][i][c] - e).abs() <= 1e-2 * scale + floor,
                            "{i} {c} {k}: {} vs {e}",
                            s[k][i][c]
                        );
                    }
                }
            }
            continue;
        }
        exact = s.clone();
        for i in 0..p0.len() {
            // The motion's parameters by less (the base's fast mode, ω ≈ 17 per τ, answers a
            // moved ramp with a phase: 1e-3 of the speed shifts it by 0.14 rad, and the
            // quotient's truncation error with it): the departure (0 s here) by 60 s, a
            // fraction at 0 by 1e-4.
            let key = m.parameter_keys()[i].clone();
            let motion = i > 4;
            let h = match (key.ends_with("start_s"), p0[i] == 0.0) {
                (true, _) => 60.0,
                (false, true) => 1e-4,
                (false, false) => (if motion { 1e-4 } else { 1e-3 }) * p0[i].abs(),
            };
            let run = |d: f64| {
                let mut q = anchored(false);
                let mut p = p0.clone();
                p[i] += d;
                q.set_param_values(&p).unwrap();
                solve(&mut q, 0.0, &y0, &times, &options(1e-10)).unwrap().y
            };
            let (plus, minus) = (run(h), run(-h));
            for c in 0..4 {
                // The quotient resolves what moves the state by more than the runs' own
                // error (rtol 1e-10 of the state's size, ten times over): below that a
                // sensitivity is checked to that floor only.
                let size = plus.iter().map(|y| y[c].abs()).fold(0.0, f64::max);
                let floor = 10.0 * 1e-10 * size / h;
                let scale = (0..times.len())
                    .map(|j| s[j][i][c].abs())
                    .fold(0.0, f64::max);
                let tol = if rhs == SensitivityRhsMode::Exact {
                    1e-3
                } else {
                    1e-2
                };
                for k in 0..times.len() {
                    let fd = (plus[k][c] - minus[k][c]) / (2.0 * h);
                    assert!(
                        (s[k][i][c] - fd).abs() <= tol * scale + floor,
                        "{rhs:?} {}: state {c} at output {k}: {} vs {fd} (floor {floor:e})",
                        m.parameter_keys()[i],
                        s[k][i][c]
                    );
                    resolved += usize::from(scale > 100.0 * floor);
                }
            }
        }
    }
    // Most (parameter, state) pairs are resolved well above the floor.
    assert!(resolved >= 6 * 4 * 8, "{resolved}");
}
