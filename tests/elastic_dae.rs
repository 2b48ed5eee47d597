//! IDA on the elastic model's residual form (issue 10, item 2): the residual vanishes on the
//! ODE form, its iteration matrix ∂F/∂y + c_j ∂F/∂y' matches finite differences, a run with
//! `run.method = "ida"` agrees with CVODE's BDF (libration, modal coordinates, tip), conserves
//! the Jacobi integral like BDF, releases a payload into the same orbit, and counts its work;
//! on models without a residual form (rigid, finite-element) `ida` is refused with exit 2.
mod common;
use common::bin;
use predicates::prelude::*;
use space_elevator::climber::{Climber, Leg};
use space_elevator::design::{Ribbon, RibbonParams};
use space_elevator::earth::{Earth, SOLAR_DAY_RATE_RAD_S};
use space_elevator::elastic::basis::LongitudinalBasis;
use space_elevator::elastic::{ElasticModel, ModeSet};
use space_elevator::run::{run_scenario, RunResult};
use space_elevator::scenario::{Override, Scenario};
use space_elevator::solver::{
    solve, solve_dae, DaeOptions, DaeSystem, JacobianMatrix, Method, OdeSystem, SolverOptions,
};
use std::path::Path;

fn model(na: usize, nb: usize, aero: bool, climbers: Vec<Climber>, eta: f64) -> ElasticModel {
    let earth = Earth {
        rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
        ..Earth::default()
    };
    let ribbon = Ribbon::new(earth, RibbonParams::default()).unwrap();
    let modes = ModeSet {
        longitudinal: na,
        lateral: nb,
        aerodynamic: aero,
        basis: LongitudinalBasis::Legendre,
    };
    ElasticModel::new(ribbon, modes, climbers, None, 0.0, eta, 7074.0)
}

fn climber(mass: f64, start: f64, to: f64) -> Climber {
    Climber {
        mass_kg: mass,
        legs: vec![Leg {
            start,
            from: 0.0,
            to,
            cruise_speed: 0.0107,
            time_ratio: 0.1,
        }],
    }
}

/// (y, y') with y off equilibrium in every coordinate and rate and y' = f(τ, y), at the τ
/// where the moving climber is at mid-ribbon.
fn state(m: &mut ElasticModel) -> (f64, Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (0.0, 400.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if m.climber_kinematics(0, mid)[0] < 0.5 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let n = m.n;
    let mut y = m.equilibrium();
    y.extend(vec![0.0; n]);
    for (k, v) in y.iter_mut().enumerate() {
        let scale = if k < n { 3e-4 } else { 1e-3 };
        *v += scale * ((k as f64) * 1.3 + 0.2).sin() / (1.0 + (k % n) as f64).sqrt();
    }
    let mut yp = vec![0.0; 2 * n];
    m.rhs(lo, &y, &mut yp).unwrap();
    (lo, y, yp)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// Asserts F = 0 at (τ, y, y') with y' from the ODE form: F = [q' − v; M(q) q'' + R(q, v, 0)]
/// vanishes to roundoff of the terms M q'' (|M| ≤ 1, so their scale is that of q'').
fn assert_consistent(m: &mut ElasticModel, tau: f64, y: &[f64], yp: &[f64]) {
    let dim = y.len();
    let mut r = vec![0.0; dim];
    m.residual(tau, y, yp, &mut r).unwrap();
    let scale = max_abs(&yp[dim / 2..]);
    assert!(max_abs(&r) <= 1e-11 * scale, "|F| = {:e}", max_abs(&r));
}

/// The iteration matrix ∂F/∂y + c_j ∂F/∂y' at (τ, y, y') against 4th-order central
/// differences of F in y and in y': the largest difference relative to the matrix's largest
/// entry.
fn iteration_matrix_error(m: &mut ElasticModel, tau: f64, y: &[f64], yp: &[f64]) -> f64 {
    let dim = y.len();
    let mut r = vec![0.0; dim];
    m.residual(tau, y, yp, &mut r).unwrap();
    let cj = 3.7;
    let mut data = vec![0.0; dim * dim];
    let mut jac = JacobianMatrix::dense(&mut data, dim);
    space_elevator::solver::DaeJacobian::iteration_matrix(m, tau, cj, y, yp, &r, &mut jac).unwrap();
    let norm = (0..dim)
        .flat_map(|r| (0..dim).map(move |c| (r, c)))
        .fold(0.0f64, |a, (r, c)| a.max(jac.get(r, c).abs()));
    let eval = |m: &mut ElasticModel, c: usize, d: f64, in_yp: bool| {
        let (mut yy, mut pp) = (y.to_vec(), yp.to_vec());
        if in_yp {
            pp[c] += d;
        } else {
            yy[c] += d;
        }
        let mut f = vec![0.0; dim];
        m.residual(tau, &yy, &pp, &mut f).unwrap();
        f
    };
    let fd = |m: &mut ElasticModel, c: usize, in_yp: bool| {
        let base = if in_yp { yp[c] } else { y[c] };
        let h = 1e-4 * base.abs().max(1e-3);
        let (f1, f_1) = (eval(m, c, h, in_yp), eval(m, c, -h, in_yp));
        let (f2, f_2) = (eval(m, c, 2.0 * h, in_yp), eval(m, c, -2.0 * h, in_yp));
        (0..dim)
            .map(|r| (8.0 * (f1[r] - f_1[r]) - (f2[r] - f_2[r])) / (12.0 * h))
            .collect::<Vec<f64>>()
    };
    let mut worst: f64 = 0.0;
    for c in 0..dim {
        let (dy, dyp) = (fd(m, c, false), fd(m, c, true));
        for r in 0..dim {
            let combined = dy[r] + cj * dyp[r];
            worst = worst.max((combined - jac.get(r, c)).abs() / norm);
        }
    }
    worst
}

#[test]
fn residual_vanishes_on_the_ode_form_and_its_iteration_matrix_matches_finite_differences() {
    // N = 5, M = 50 (+ the aerodynamic mode's coordinate), a climber mid-ribbon, a parked
    // one, Kelvin–Voigt damping: every term of R and of its derivative is exercised.
    let mut m = model(
        5,
        50,
        true,
        vec![climber(800.0, 0.0, 1.0), climber(300.0, -1000.0, 0.6)],
        0.02,
    );
    let (tau, y, yp) = state(&mut m);
    assert!((m.climber_kinematics(0, tau)[0] - 0.5).abs() < 1e-9);
    assert_consistent(&mut m, tau, &y, &yp);
    let worst = iteration_matrix_error(&mut m, tau, &y, &yp);
    eprintln!("DAE iteration matrix, N = 5, M = 50: worst |FD − exact| / max|J| = {worst:e}");
    assert!(worst < 1e-6, "{worst:e}");
    // Away from the ODE form (Newton's iterates are): accelerations 1000× larger, so that
    // the mass matrix's derivative ∂(M(q) v')/∂q weighs in the matrix.
    let n = y.len() / 2;
    let big: Vec<f64> = (0..2 * n)
        .map(|k| if k < n { yp[k] } else { 1e3 * yp[k] })
        .collect();
    let worst = iteration_matrix_error(&mut m, tau, &y, &big);
    eprintln!("DAE iteration matrix, large v': worst |FD − exact| / max|J| = {worst:e}");
    assert!(worst < 1e-6, "{worst:e}");
    // With wind on the aerodynamic nodes (their loads keep a dual-number derivative).
    let s = Scenario::from_toml(
        "model = \"elastic\"\n[elastic]\nlongitudinal_modes = 2\nlateral_modes = 3\n\
         aerodynamic_mode = true\ndamping_ratio = 0.05\n[aerodynamics]\n\
         effective_width_m = 0.05\nwind_eastward_m_s = -30.0\n\
         [[climbers]]\nmass_kg = 500.0\nto_fraction = 1.0\nspeed_km_h = 200.0\ntime_ratio = 0.1\n\
         [run]\nduration_s = 1.0e5\n",
        "windy",
        &[],
    )
    .unwrap();
    let mut m = ElasticModel::from_scenario(&s).unwrap();
    let (tau, y, yp) = state(&mut m);
    assert_consistent(&mut m, tau, &y, &yp);
    let worst = iteration_matrix_error(&mut m, tau, &y, &yp);
    eprintln!("DAE iteration matrix with wind: worst |FD − exact| / max|J| = {worst:e}");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn ida_conserves_the_jacobi_integral_to_the_order_bdf_does() {
    // Undamped, a parked climber, no wind: the Jacobi integral is conserved; 5 days. The
    // drift is measured against the perturbation's share of it, H(y0) − H(equilibrium).
    let mut m = model(3, 3, false, vec![climber(800.0, -1000.0, 0.5)], 0.0);
    let n = m.n;
    let mut y = m.equilibrium();
    y.extend(vec![0.0; n]);
    let h_eq = m.jacobi_integral(0.0, &y);
    y[0] = 1e-3;
    y[m.ia()] += 1e-5;
    y[m.ib()] = 1e-6;
    let h0 = m.jacobi_integral(0.0, &y);
    let tau_end = 5.0 * 2.0 * std::f64::consts::PI;
    let times: Vec<f64> = (1..=20).map(|k| tau_end * k as f64 / 20.0).collect();
    let ode = SolverOptions {
        max_steps: 1_000_000,
        ..SolverOptions::new(Method::Bdf, 1e-8, 1e-12)
    };
    let bdf = solve(&mut m, 0.0, &y, &times, &ode).unwrap();
    let mut yp = vec![0.0; 2 * n];
    m.rhs(0.0, &y, &mut yp).unwrap();
    let ida = solve_dae(&mut m, 0.0, &y, &yp, &times, &DaeOptions::from_ode(&ode)).unwrap();
    let drift = |m: &mut ElasticModel, t: &[f64], ys: &[Vec<f64>]| {
        t.iter()
            .zip(ys)
            .map(|(t, y)| (m.jacobi_integral(*t, y) - h0).abs())
            .fold(0.0, f64::max)
            / (h0 - h_eq).abs()
    };
    let (db, di) = (drift(&mut m, &bdf.t, &bdf.y), drift(&mut m, &ida.t, &ida.y));
    eprintln!(
        "Jacobi drift over 5 days / perturbation energy: BDF {db:e} ({} steps), IDA {di:e} \
         ({} steps)",
        bdf.stats.steps, ida.stats.steps
    );
    assert!(di <= 1e-4, "IDA drift {di:e}");
    assert!(di <= 10.0 * db, "IDA {di:e} vs BDF {db:e}");
    // IDA returned y' with y: the ODE form's at the same state, to the tolerance.
    let last = ida.y.last().unwrap();
    let mut f = vec![0.0; 2 * n];
    m.rhs(tau_end, last, &mut f).unwrap();
    let d = f
        .iter()
        .zip(ida.yp.last().unwrap())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        d <= 1e-4 * max_abs(&f),
        "|y' − f(y)| = {d:e} of {:e}",
        max_abs(&f)
    );
}

fn scenario(path: &str, sets: &[&str]) -> Scenario {
    let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    Scenario::load(Path::new(path), &o).unwrap()
}

fn with_method(s: &Scenario, method: &str) -> RunResult {
    let mut s = s.clone();
    s.run.method = method.parse().unwrap();
    run_scenario(&s, &mut |_| {}).unwrap()
}

/// max |a − b| over the rows, and max |b|, of column `c`.
fn column_gap(a: &RunResult, b: &RunResult, c: &str) -> (f64, f64) {
    let (x, y) = (a.table.column(c).unwrap(), b.table.column(c).unwrap());
    assert_eq!(x.len(), y.len(), "{c}");
    let gap = x
        .iter()
        .zip(&y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    (gap, max_abs(&y))
}

#[test]
fn an_elastic_run_with_ida_agrees_with_bdf_and_counts_its_work() {
    // The Fig. 5.5 transit's first 4.6 days (ramp and cruise), N = M = 3, at rtol 1e-10.
    let s = scenario(
        "scenarios/thesis-fig5-5.toml",
        &[
            "run.duration_s=4.0e5",
            "run.rtol=1e-10",
            "run.atol_modal=1e-12",
        ],
    );
    let (ida, bdf) = (with_method(&s, "ida"), with_method(&s, "bdf"));
    assert_eq!(
        (ida.summary.method.as_str(), bdf.summary.method.as_str()),
        ("IDA", "CVODE BDF")
    );
    assert_eq!(ida.table.columns, bdf.table.columns);
    assert_eq!(ida.table.rows.len(), bdf.table.rows.len());
    let modal: Vec<&String> = ida
        .table
        .columns
        .iter()
        .filter(|c| (c.starts_with('A') && !c.ends_with("_bar")) || c.starts_with('B'))
        .collect();
    assert_eq!(modal.len(), 6);
    let (ga, sa) = column_gap(&ida, &bdf, "alpha_rad");
    eprintln!("alpha: |IDA − BDF| = {ga:e} of {sa:e}");
    assert!(ga <= 1e-7 * sa, "alpha {ga:e} of {sa:e}");
    // Modal coordinates: the largest (A1 ≈ ε0) sets the scale of the error control.
    let scale = modal
        .iter()
        .map(|c| column_gap(&ida, &bdf, c).1)
        .fold(0.0, f64::max);
    for c in &modal {
        let (g, _) = column_gap(&ida, &bdf, c);
        eprintln!("{c}: |IDA − BDF| = {g:e} (scale {scale:e})");
        assert!(g <= 1e-7 * scale, "{c}: {g:e} of {scale:e}");
    }
    let (gt, st) = column_gap(&ida, &bdf, "tip_extension_m");
    assert!(gt <= 1e-6 * st, "tip {gt:e} m of {st:e} m");
    // Counts: IDA's own, with the model's iteration matrix (no difference quotients).
    let c = &ida.summary.solver;
    eprintln!("IDA: {c:?}");
    assert!(c.steps > 100 && c.jac_evals > 0 && c.nonlin_iters >= c.steps);
    assert!(c.rhs_evals >= c.nonlin_iters && c.lin_setups >= c.jac_evals);
    assert_eq!(c.rhs_evals_jacobian, 0);
    assert!((1..=5).contains(&c.last_order));
    // run.max_order reaches IDASetMaxOrd; difference quotients are IDA's own.
    let mut s2 = s.clone();
    s2.run.max_order = Some(2);
    s2.run.rtol = 1e-6;
    s2.run.jacobian = space_elevator::solver::JacobianMode::DifferenceQuotient;
    let r2 = with_method(&s2, "ida");
    let c2 = &r2.summary.solver;
    assert!(c2.last_order <= 2 && c2.jac_evals > 0, "{c2:?}");
    assert_eq!(
        c2.rhs_evals_jacobian,
        c2.jac_evals * 14,
        "one residual per state"
    );
}

#[test]
fn a_release_from_the_elastic_ribbon_via_ida_gives_the_same_orbit() {
    // The GEO release (root on α after the arrival) and a time-triggered release on the way
    // up (a scheduled restart), N = M = 3.
    let base = std::fs::read_to_string("scenarios/release-at-geo.toml").unwrap();
    let text = base.replace("model = \"rigid\"", "model = \"elastic\"")
        + "\n[elastic]\nlongitudinal_modes = 3\nlateral_modes = 3\n\
           \n[[releases]]\nclimber = 0\ntrigger = \"time\"\ntime_s = 3.0e5\n";
    let mut s = Scenario::from_toml(&text, "release-at-geo (elastic)", &[]).unwrap();
    s.run.rtol = 1e-9;
    let (ida, bdf) = (with_method(&s, "ida"), with_method(&s, "bdf"));
    assert_eq!(ida.summary.releases.len(), 2);
    assert_eq!(bdf.summary.releases.len(), 2);
    for (a, b) in ida.summary.releases.iter().zip(&bdf.summary.releases) {
        eprintln!(
            "release {}: t {} / {} s, a {} / {} m, e {:e} / {:e}",
            a.release,
            a.t_s,
            b.t_s,
            a.orbit.semi_major_axis_m,
            b.orbit.semi_major_axis_m,
            a.orbit.eccentricity,
            b.orbit.eccentricity
        );
        assert_eq!((a.release, a.trigger), (b.release, b.trigger));
        assert!((a.t_s - b.t_s).abs() <= 1e-3, "{} vs {} s", a.t_s, b.t_s);
        let (oa, ob) = (&a.orbit, &b.orbit);
        assert!(
            (oa.semi_major_axis_m - ob.semi_major_axis_m).abs() <= 1e-6 * ob.semi_major_axis_m,
            "a {} vs {} m",
            oa.semi_major_axis_m,
            ob.semi_major_axis_m
        );
        assert!((oa.eccentricity - ob.eccentricity).abs() <= 1e-6);
        assert!((a.alpha_rad - b.alpha_rad).abs() <= 1e-9);
    }
    // The GEO release happened while vertical.
    let geo = ida
        .summary
        .releases
        .iter()
        .find(|r| r.release == 0)
        .unwrap();
    assert!(geo.alpha_rad.abs() < 1e-9, "{}", geo.alpha_rad);
}

#[test]
fn ida_is_refused_with_exit_2_on_models_without_a_residual_form() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |args: &[&str]| {
        bin()
            .args(args)
            .arg("--out")
            .arg(dir.path().join("o"))
            .assert()
            .code(2)
            .stderr(
                predicate::str::contains("run.method = \"ida\"")
                    .and(predicate::str::contains("residual form"))
                    .and(predicate::str::contains(
                        "Methods that fit: auto, bdf, adams, erk-dp",
                    )),
            );
    };
    refused(&["run", "scenarios/thesis-fig4-2.toml", "--method", "ida"]);
    refused(&["run", "scenarios/fem-fig4-2.toml", "--method", "ida"]);
    refused(&[
        "run",
        "scenarios/thesis-fig4-2.toml",
        "--set",
        "run.method=\"ida\"",
    ]);
    assert!(
        !dir.path().join("o/timeseries.csv").exists(),
        "nothing written"
    );
    bin()
        .args([
            "bench",
            "scenarios/bench/rigid-fig4-2.toml",
            "--methods",
            "ida2",
        ])
        .arg("--out")
        .arg(dir.path().join("b"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("--methods: ida2")
                .and(predicate::str::contains("residual form")),
        );
    // On the elastic model `ida` runs from the command line, and its summary says so.
    let a = bin()
        .args([
            "run",
            "scenarios/thesis-fig5-5.toml",
            "--method",
            "ida",
            "--set",
            "run.duration_s=1.0e5",
            "--json",
            "--out",
        ])
        .arg(dir.path().join("e"))
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert_eq!(v["method"], "IDA");
    assert_eq!(v["run_method"], "ida");
    assert!(v["solver"]["steps"].as_u64().unwrap() > 0);
}

#[test]
fn ida_failures_report_the_function_flag_time_and_sundials_message() {
    // IDA's own failure through the run path (the model alone, no companion): the function,
    // the flag's name, the time reached and SUNDIALS's message, as for CVODE.
    let mut s = scenario("scenarios/thesis-fig5-5.toml", &["run.max_steps=5"]);
    s.run.method = "ida".parse().unwrap();
    let mut model = space_elevator::model::build(&s).unwrap();
    let err =
        space_elevator::run::run(model.as_mut(), &s.run, &[], false, &mut |_| {}).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("integration failed at t = "), "{text}");
    assert!(!err.refused && err.t_s > 0.0, "{text}");
    match &err.source {
        space_elevator::solver::SolverError::Sundials {
            function,
            flag_name,
            t,
            message,
            ..
        } => {
            assert_eq!(
                (*function, flag_name.as_str()),
                ("IDASolve", "IDA_TOO_MUCH_WORK")
            );
            assert!(
                message.as_deref().unwrap_or("").contains("mxstep"),
                "{text}"
            );
            assert!(
                (t / model.omega() - err.t_s).abs() <= 1e-9 * err.t_s,
                "{text}"
            );
        }
        other => panic!("expected IDA's own failure, got {other:?}"),
    }
}
