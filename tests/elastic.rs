//! Invariants of the elastic assumed-modes model (thesis Ch. 5).
use space_elevator::climber::{Climber, Leg};
use space_elevator::design::{Ribbon, RibbonParams};
use space_elevator::earth::{Earth, SOLAR_DAY_RATE_RAD_S};
use space_elevator::elastic::basis::LongitudinalBasis;
use space_elevator::elastic::{ElasticModel, ModeSet};
use space_elevator::solver::{
    solve, ImplicitJacobian, Jacobian, JacobianMatrix, Method, OdeSystem,
};
use space_elevator::solver::{SolverOptions, SplitRhs, Tolerance};

fn earth() -> Earth {
    Earth {
        rotation_rate_rad_s: SOLAR_DAY_RATE_RAD_S,
        ..Earth::default()
    }
}

fn model(
    na: usize,
    nb: usize,
    aero: bool,
    basis: LongitudinalBasis,
    climbers: Vec<Climber>,
    eta: f64,
) -> ElasticModel {
    let ribbon = Ribbon::new(earth(), RibbonParams::default()).unwrap();
    let modes = ModeSet {
        longitudinal: na,
        lateral: nb,
        aerodynamic: aero,
        basis,
    };
    ElasticModel::new(ribbon, modes, climbers, None, 0.0, eta, 7074.0)
}

fn parked(mass: f64, at: f64) -> Climber {
    Climber {
        mass_kg: mass,
        legs: vec![Leg {
            start: -1000.0,
            from: 0.0,
            to: at,
            cruise_speed: 0.01,
            time_ratio: 0.1,
        }],
    }
}

fn moving(mass: f64) -> Climber {
    Climber {
        mass_kg: mass,
        legs: vec![Leg {
            start: 0.0,
            from: 0.0,
            to: 1.0,
            cruise_speed: 0.0107,
            time_ratio: 0.1,
        }],
    }
}

#[test]
fn equilibrium_of_eq_5_36_has_zero_residual() {
    for basis in [LongitudinalBasis::Monomial, LongitudinalBasis::Legendre] {
        for aero in [false, true] {
            let mut m = model(5, 10, aero, basis, vec![], 0.0);
            let n = m.n;
            let mut y = m.equilibrium();
            y.extend(vec![0.0; n]);
            let mut ydot = vec![1.0; 2 * n];
            m.rhs(0.0, &y, &mut ydot).unwrap();
            let worst = ydot.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            // Against the size of the separate gravity, centrifugal and elastic terms (O(1)).
            assert!(worst < 1e-9, "{basis:?} aero {aero}: max |y'| = {worst:e}");
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut m = model(
        5,
        8,
        true,
        LongitudinalBasis::Legendre,
        vec![moving(800.0)],
        0.0,
    );
    let mut q = m.equilibrium();
    for (k, v) in q.iter_mut().enumerate() {
        *v += 1e-4 * ((k as f64) * 0.7).sin();
    }
    let mm = m.mass_matrix(20.0, &q);
    let asym = (&mm - mm.transpose()).amax();
    assert!(asym <= 1e-15 * mm.amax(), "asymmetry {asym:e}");
    let eig = nalgebra::SymmetricEigen::new(mm.clone());
    assert!(
        eig.eigenvalues.iter().all(|&l| l > 0.0),
        "{:?}",
        eig.eigenvalues
    );
}

#[test]
fn jacobian_matches_finite_differences() {
    let mut m = model(
        3,
        4,
        true,
        LongitudinalBasis::Legendre,
        vec![moving(800.0), parked(300.0, 0.6)],
        0.01,
    );
    let n = m.n;
    let mut y = m.equilibrium();
    y.extend(vec![0.0; n]);
    for (k, v) in y.iter_mut().enumerate() {
        *v += 3e-4 * ((k as f64) * 1.3 + 0.2).sin();
    }
    let tau = 5.0;
    let mut f0 = vec![0.0; 2 * n];
    m.rhs(tau, &y, &mut f0).unwrap();
    let mut data = vec![0.0; 4 * n * n];
    let mut jac = JacobianMatrix::dense(&mut data, 2 * n);
    m.jacobian(tau, &y, &f0, &mut jac).unwrap();
    let mut worst: f64 = 0.0;
    // Fourth-order central differences (truncation O(h⁴)) with a step above round-off.
    let h = 1e-6;
    let eval = |m: &mut ElasticModel, c: usize, d: f64| {
        let mut yy = y.clone();
        yy[c] += d;
        let mut f = vec![0.0; 2 * n];
        m.rhs(tau, &yy, &mut f).unwrap();
        f
    };
    for c in 0..2 * n {
        let (f1, f_1) = (eval(&mut m, c, h), eval(&mut m, c, -h));
        let (f2, f_2) = (eval(&mut m, c, 2.0 * h), eval(&mut m, c, -2.0 * h));
        for r in 0..2 * n {
            let fd = (8.0 * (f1[r] - f_1[r]) - (f2[r] - f_2[r])) / (12.0 * h);
            let ex = jac.get(r, c);
            let scale = ex.abs().max(1e-3 * data_scale(&f1));
            let rel = ((fd - ex) / scale).abs();
            if rel > 1e-6 {
                eprintln!("J[{r}][{c}] exact {ex:e} fd {fd:e}");
            }
            worst = worst.max(rel);
        }
    }
    assert!(worst < 1e-6, "worst relative difference {worst:e}");
}

/// Fourth-order central differences of `f` (a first-order right-hand side) at (τ, y), column
/// by column, against `jac`: the largest difference relative to the matrix's largest entry.
fn fd_error_vs_norm(
    m: &mut ElasticModel,
    f: fn(&mut ElasticModel, f64, &[f64], &mut [f64]),
    tau: f64,
    y: &[f64],
    jac: &JacobianMatrix<'_>,
) -> f64 {
    let dim = y.len();
    let norm = (0..dim)
        .flat_map(|r| (0..dim).map(move |c| (r, c)))
        .fold(0.0f64, |a, (r, c)| a.max(jac.get(r, c).abs()));
    let mut worst: f64 = 0.0;
    for c in 0..dim {
        let h = 1e-4 * y[c].abs().max(1e-3);
        let eval = |m: &mut ElasticModel, d: f64| {
            let mut yy = y.to_vec();
            yy[c] += d;
            let mut out = vec![0.0; dim];
            f(m, tau, &yy, &mut out);
            out
        };
        let (f1, f_1) = (eval(m, h), eval(m, -h));
        let (f2, f_2) = (eval(m, 2.0 * h), eval(m, -2.0 * h));
        for r in 0..dim {
            let fd = (8.0 * (f1[r] - f_1[r]) - (f2[r] - f_2[r])) / (12.0 * h);
            worst = worst.max((fd - jac.get(r, c)).abs() / norm);
        }
    }
    worst
}

/// The N = 5, M = 50 model with ζ-like damping, a climber at mid-ribbon (τ found by
/// bisection) and a state off equilibrium in every coordinate and rate.
fn stiff_case() -> (ElasticModel, f64, Vec<f64>) {
    let m = model(
        5,
        50,
        false,
        LongitudinalBasis::Legendre,
        vec![moving(800.0)],
        0.02,
    );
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
    (m, lo, y)
}

#[test]
fn structured_jacobian_matches_finite_differences_at_n5_m50() {
    // Issue 10 item 3: the structured exact Jacobian (GEMM over nodes, trigonometric sums for
    // the lateral blocks, rank-1 climber terms) against 4th-order central differences, with a
    // climber mid-ribbon and Kelvin–Voigt damping on.
    let (mut m, tau, y) = stiff_case();
    let dim = y.len();
    assert!((m.climber_kinematics(0, tau)[0] - 0.5).abs() < 1e-9);
    let mut f0 = vec![0.0; dim];
    m.rhs(tau, &y, &mut f0).unwrap();
    let mut data = vec![0.0; dim * dim];
    let mut jac = JacobianMatrix::dense(&mut data, dim);
    m.jacobian(tau, &y, &f0, &mut jac).unwrap();
    let full = |m: &mut ElasticModel, t: f64, y: &[f64], out: &mut [f64]| m.rhs(t, y, out).unwrap();
    let worst = fd_error_vs_norm(&mut m, full, tau, &y, &jac);
    eprintln!("full Jacobian: worst |FD − exact| / max|J| = {worst:e}");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn elastic_split_sums_to_the_rhs_and_its_jacobian_is_exact() {
    // Issue 10 item 3: f = f_E + f_I with f_I the stiff elastic terms; ∂f_I/∂y exact.
    let (mut m, tau, y) = stiff_case();
    let dim = y.len();
    assert!(m.split().is_some_and(|s| s.implicit_jacobian().is_some()));
    let (mut f, mut fe, mut fi) = (vec![0.0; dim], vec![0.0; dim], vec![0.0; dim]);
    m.rhs(tau, &y, &mut f).unwrap();
    m.rhs_explicit(tau, &y, &mut fe).unwrap();
    m.rhs_implicit(tau, &y, &mut fi).unwrap();
    let scale = data_scale(&f);
    for k in 0..dim {
        assert!(
            (fe[k] + fi[k] - f[k]).abs() <= 1e-12 * scale,
            "component {k}: {} + {} vs {}",
            fe[k],
            fi[k],
            f[k]
        );
    }
    let mut data = vec![0.0; dim * dim];
    let mut jac = JacobianMatrix::dense(&mut data, dim);
    m.jacobian_implicit(tau, &y, &fi, &mut jac).unwrap();
    let implicit = |m: &mut ElasticModel, t: f64, y: &[f64], out: &mut [f64]| {
        m.rhs_implicit(t, y, out).unwrap()
    };
    let worst = fd_error_vs_norm(&mut m, implicit, tau, &y, &jac);
    eprintln!("implicit Jacobian: worst |FD − exact| / max|J| = {worst:e}");
    assert!(worst < 1e-6, "{worst:e}");
}

fn data_scale(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-12)
}

#[test]
fn jacobi_integral_is_conserved_over_30_days() {
    let mut m = model(
        3,
        3,
        false,
        LongitudinalBasis::Legendre,
        vec![parked(800.0, 0.5)],
        0.0,
    );
    let n = m.n;
    let mut y = m.equilibrium();
    y.extend(vec![0.0; n]);
    y[0] = 1e-3;
    y[m.ia()] += 1e-5;
    y[m.ib()] = 1e-6;
    let h0 = m.jacobi_integral(0.0, &y);
    let tau_end = 30.0 * 2.0 * std::f64::consts::PI;
    let times: Vec<f64> = (1..=120).map(|k| tau_end * k as f64 / 120.0).collect();
    let opts = SolverOptions {
        atol: Tolerance::Scalar(1e-14),
        max_steps: 1_000_000,
        ..SolverOptions::new(Method::Bdf, 1e-11, 1e-14)
    };
    let sol = solve(&mut m, 0.0, &y, &times, &opts).unwrap();
    let worst = sol
        .t
        .iter()
        .zip(&sol.y)
        .map(|(t, y)| (m.jacobi_integral(*t, y) - h0).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-7 * h0.abs(), "drift {worst:e} of {h0:e}");
    eprintln!(
        "Jacobi drift {:e} relative, steps {}",
        worst / h0.abs(),
        sol.stats.steps
    );
}

mod modal {
    use super::*;
    use space_elevator::elastic::modes::{generalized_eigen, TensionFactor};

    fn thesis_model(na: usize, nb: usize, basis: LongitudinalBasis) -> ElasticModel {
        model(na, nb, false, basis, vec![], 0.0)
    }

    fn longitudinal(na: usize, basis: LongitudinalBasis) -> Vec<f64> {
        let m = thesis_model(na, 2, basis);
        let (mm, kk) = m.longitudinal_matrices();
        generalized_eigen(&mm, &kk)
            .expect("positive definite")
            .frequencies
    }

    #[test]
    fn table_5_2_with_the_thesis_monomials() {
        // Thesis Table 5.2 (Ω = 2π/86400 s). N = 3 reproduces to its printed digits; for
        // N = 4, 5 the higher modes differ where the thesis's matrices lost accuracy.
        let f = longitudinal(3, LongitudinalBasis::Monomial);
        for (got, want) in f.iter().zip([4.52, 12.85, 24.76]) {
            assert!((got - want).abs() < 0.006, "{got} vs {want}");
        }
        let f5 = longitudinal(5, LongitudinalBasis::Monomial);
        for (got, want) in f5.iter().zip([4.41, 12.73, 24.36]) {
            assert!((got - want).abs() < 0.006, "{got} vs {want}");
        }
        // Same space, same answer: monomials and integrated Legendre agree for N = 5.
        let l5 = longitudinal(5, LongitudinalBasis::Legendre);
        for (a, b) in f5.iter().zip(&l5) {
            assert!(((a - b) / b).abs() < 1e-9);
        }
    }

    #[test]
    fn longitudinal_and_lateral_frequencies_converge() {
        let (a20, a40) = (
            longitudinal(20, LongitudinalBasis::Legendre),
            longitudinal(40, LongitudinalBasis::Legendre),
        );
        for k in 0..5 {
            assert!(
                ((a20[k] - a40[k]) / a40[k]).abs() < 1e-3,
                "mode {k}: {} vs {}",
                a20[k],
                a40[k]
            );
            assert!(a20[k] > 0.0);
        }
        let lat = |nb: usize| {
            let m = thesis_model(2, nb, LongitudinalBasis::Legendre);
            let (mm, kk) = m.lateral_matrices(TensionFactor::Exact);
            generalized_eigen(&mm, &kk).unwrap().frequencies
        };
        let (b20, b40, b80) = (lat(20), lat(40), lat(80));
        // Sinusoidal modes 1–5: < 0.1 % from M = 20 to 40.
        for k in 1..=5 {
            assert!(
                ((b20[k] - b40[k]) / b40[k]).abs() < 1e-3,
                "lateral {k}: {} vs {}",
                b20[k],
                b40[k]
            );
        }
        // The pendulum (zeroth) mode converges more slowly, about as 1/M² (its shape bends
        // where the transverse gravity gradient is strong, near the base): 0.85 % from 20 to 40,
        // 0.25 % from 40 to 80. Thesis: 0.16, against the rigid ribbon's 0.183.
        assert!(
            ((b40[0] - b80[0]) / b80[0]).abs() < 3e-3,
            "{} vs {}",
            b40[0],
            b80[0]
        );
        assert!(((b20[0] - b40[0]) / b40[0]).abs() > ((b40[0] - b80[0]) / b80[0]).abs() * 2.0);
        assert!((b80[0] - 0.159).abs() < 0.001, "zeroth mode {}", b80[0]);
    }

    #[test]
    fn modal_problems_equal_the_linearised_time_domain_model() {
        let mut m = thesis_model(4, 6, LongitudinalBasis::Legendre);
        let (ma, ka) = m.longitudinal_matrices();
        let (mb, kb) = m.lateral_matrices(TensionFactor::Exact);
        let mut modal: Vec<f64> = generalized_eigen(&ma, &ka)
            .unwrap()
            .frequencies
            .into_iter()
            .chain(generalized_eigen(&mb, &kb).unwrap().frequencies)
            .collect();
        modal.sort_by(|a, b| a.total_cmp(b));
        let jac = m.linearised_frequencies(false);
        assert_eq!(modal.len(), jac.len());
        for (a, b) in modal.iter().zip(&jac) {
            assert!(((a - b) / b).abs() < 1e-8, "{a} vs {b}");
        }
        // The gyroscopic coupling moves the pendulum mode down by several percent.
        let gyro = m.linearised_frequencies(true);
        assert!(gyro[0] < 0.95 * jac[0], "{} vs {}", gyro[0], jac[0]);
        // The thesis's tension ε0 − ε0² differs from the exact ε0/(1+ε0) at O(ε0³).
        let (mt, kt) = m.lateral_matrices(TensionFactor::Thesis);
        let thesis = generalized_eigen(&mt, &kt).unwrap().frequencies;
        let exact = generalized_eigen(&mb, &kb).unwrap().frequencies;
        for (a, b) in thesis.iter().zip(&exact).skip(1) {
            assert!(((a - b) / b).abs() < 1e-3, "{a} vs {b}");
        }
    }
}

mod runs {
    use space_elevator::run::run_scenario;
    use space_elevator::scenario::{Override, Scenario};

    fn fig55(extra: &[&str]) -> Scenario {
        let o: Vec<Override> = extra.iter().map(|s| Override::parse(s).unwrap()).collect();
        Scenario::load(std::path::Path::new("scenarios/thesis-fig5-5.toml"), &o).unwrap()
    }

    #[test]
    fn maxima_come_from_the_solution_not_the_output_rows() {
        let run = |extra: &[&str]| run_scenario(&fig55(extra), &mut |_| {}).unwrap().summary;
        let (fine, coarse) = (run(&[]), run(&["run.output_interval_s=432000"]));
        let pairs = [
            (fine.max_abs_libration_rad, coarse.max_abs_libration_rad),
            (
                fine.post_arrival_max_abs_libration_rad.unwrap(),
                coarse.post_arrival_max_abs_libration_rad.unwrap(),
            ),
            (
                fine.max_abs_libration_in_transit_rad,
                coarse.max_abs_libration_in_transit_rad,
            ),
        ];
        for (a, b) in pairs {
            assert!((a - b).abs() < 1e-4 * b.abs(), "{a} vs {b}");
        }
        // The tip extension and the base tension's extremes too (the tension's least value
        // moved by 0.42 % with the rows alone).
        for key in [
            "max_abs_tip_extension_m",
            "max_tension_base_n",
            "min_tension_base_n",
        ] {
            let (a, b) = (
                fine.detail_f64(key).unwrap(),
                coarse.detail_f64(key).unwrap(),
            );
            assert!((a - b).abs() < 1e-4 * b.abs(), "{key}: {a} vs {b}");
        }
        let short = run(&["run.duration_s=86400"]);
        assert_eq!(short.last_arrival_days, None);
        assert_eq!(short.post_arrival_max_abs_libration_rad, None);
        assert_eq!(short.residual_libration_rad, None);
    }

    fn libration_gap(s: &Scenario) -> (f64, f64, f64) {
        let r = run_scenario(s, &mut |_| {}).unwrap();
        let rigid = r.table.column("alpha_rigid_rad").unwrap();
        let elastic = r.table.column("alpha_rad").unwrap();
        let peak = rigid.iter().map(|a| a.abs()).fold(0.0, f64::max);
        let gap = elastic
            .iter()
            .zip(&rigid)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (
            gap / peak,
            r.summary.detail_f64("pendulum_frequency").unwrap(),
            r.summary.detail_f64("rigid_libration_frequency").unwrap(),
        )
    }

    #[test]
    fn rigid_limit_e_times_1000_without_lateral_modes() {
        let base = [
            "ribbon.modulus_pa=1.0e15",
            "elastic.basis=\"legendre\"",
            "run.duration_s=1.6e6",
        ];
        let mut no_lateral = base.to_vec();
        no_lateral.push("elastic.lateral_modes=0");
        let (gap, _, _) = libration_gap(&fig55(&no_lateral));
        assert!(
            gap < 0.01,
            "elastic (E×1000, M = 0) departs from the rigid model by {:.3} %",
            gap * 100.0
        );
        // With lateral modes the pendulum mode stays softer whatever E: lateral stiffness
        // comes from tension, not from E.
        let (gap3, pend, w) = libration_gap(&fig55(&base));
        eprintln!(
            "E×1000: M = 0 gap {:.3} %, M = 3 gap {:.1} %, pendulum {pend:.4} vs rigid W {w:.4}",
            gap * 100.0,
            gap3 * 100.0
        );
        assert!(pend < 0.97 * w);
        assert!(gap3 > 5.0 * gap);
    }

    #[test]
    fn fig_5_5_elastic_libration_is_like_the_rigid_one_with_a_longer_period() {
        let s = fig55(&[]);
        let r = run_scenario(&s, &mut |_| {}).unwrap();
        let summary = &r.summary;
        let f = |k: &str| summary.detail_f64(k).unwrap();
        // Longer period than the rigid ribbon's (thesis: 0.16 against 0.183).
        assert!(f("pendulum_frequency") < f("rigid_libration_frequency"));
        assert!(summary.libration_frequency < f("rigid_libration_frequency"));
        // All Ā_k ≪ ε0 ≈ 0.035.
        for a in summary.details["max_abs_a_bar"].as_array().unwrap() {
            let a = a.as_f64().unwrap();
            assert!(a < 0.03 * f("nominal_strain"), "Ā = {a:e}");
        }
        // Residual of the same order as the rigid one (thesis: somewhat less here).
        let (e, rr) = (
            summary.residual_libration_rad.unwrap(),
            f("rigid_residual_libration_rad"),
        );
        assert!(
            e > 0.5 * rr && e < 1.2 * rr,
            "elastic {e:e} vs rigid {rr:e}"
        );
        // Base tension: σ0 A0 at equilibrium, plus the climber's load.
        let t0 = r.table.column("tension_base_n").unwrap()[0];
        let ribbon = space_elevator::design::Ribbon::new(s.earth, s.ribbon).unwrap();
        let nominal = s.ribbon.stress_pa * ribbon.base_area_m2();
        assert!(((t0 - nominal) / nominal).abs() < 1e-9, "{t0} vs {nominal}");
        assert!(f("max_tension_base_n") > nominal);
    }
}

mod bubble {
    use space_elevator::elastic::ElasticModel;
    use space_elevator::run::run_scenario;
    use space_elevator::scenario::{Override, Scenario};

    const BUBBLE: &str = "model = \"elastic\"\n[earth]\nrotation_rate_rad_s = 7.27220521664304e-5\n[base]\ntorsional_stiffness_n_m_rad = 1.0e15\n[elastic]\nlongitudinal_modes = 1\nlateral_modes = 0\naerodynamic_mode = true\ndamping_ratio = 0.05\n[aerodynamics]\neffective_width_m = 0.05\nwind_eastward_m_s = -30.0\nforce_model = \"drag-only\"\n[run]\nduration_s = 1.0e5\noutput_interval_s = 600.0\nrtol = 1e-8\n";

    fn settle(wind: f64) -> (f64, f64, f64) {
        let o = [Override::parse(&format!("aerodynamics.wind_eastward_m_s={wind}")).unwrap()];
        let s = Scenario::from_toml(BUBBLE, "bubble", &o).unwrap();
        let steady = ElasticModel::from_scenario(&s)
            .unwrap()
            .steady_bubble(wind)
            .unwrap();
        let at = Override::parse(&format!(
            "elastic.output_altitudes_m=[{:e}]",
            steady.bubble_position_m
        ))
        .unwrap();
        let s = Scenario::from_toml(BUBBLE, "bubble", &[o[0].clone(), at]).unwrap();
        let t = run_scenario(&s, &mut |_| {}).unwrap().table;
        let last = |name: &str| *t.column(name).unwrap().last().unwrap();
        let lateral = t
            .columns
            .iter()
            .find(|c| c.starts_with("lateral_displacement_at_"))
            .unwrap()
            .clone();
        (last("C"), steady.c_ss, last(&lateral))
    }

    #[test]
    fn damped_time_domain_run_reaches_the_steady_bubble_in_the_linear_regime() {
        // 2 m/s: the base departure angle C V_a'(0) is about 0.01 rad, so the linearised
        // strain of Eq. (5.48) holds and the exact-strain time-domain model must agree.
        let (c, steady, d) = settle(-2.0);
        assert!(
            ((c - steady) / steady).abs() < 0.02,
            "time domain {c:e} vs steady {steady:e}"
        );
        assert!(d < 0.0, "the bubble goes westward: {d} m");
        // 30 m/s: tilts of tens of degrees near the base stretch the ribbon in the exact
        // strain, which one polynomial longitudinal mode cannot relieve locally; Eq. (5.52),
        // first-order in the strain, does not see it and gives a larger bubble.
        let (c30, steady30, d30) = settle(-30.0);
        eprintln!("30 m/s: time domain C = {c30:e}, Eq. (5.52) {steady30:e} (ratio {:.2}), bubble {:.1} km", steady30 / c30, d30 / 1e3);
        assert!(c30 < steady30 && c30 > 0.1 * steady30);
        assert!(d30 < -1000.0, "kilometres of lateral displacement: {d30} m");
    }

    #[test]
    fn bubble_is_quadratic_at_low_wind_and_quasi_linear_at_high() {
        let s = Scenario::from_toml(
            BUBBLE,
            "bubble",
            &[Override::parse("run.duration_s=1.0").unwrap()],
        )
        .unwrap();
        let mut model = ElasticModel::from_scenario(&s).unwrap();
        let mut c = |v: f64| model.steady_bubble(v).unwrap().c_ss.abs();
        let (c1, c2) = (c(-1.0), c(-2.0));
        assert!((c2 / c1 - 4.0).abs() < 0.05, "low wind ratio {}", c2 / c1);
        let (c40, c80) = (c(-40.0), c(-80.0));
        assert!(c80 / c40 < 3.0, "high wind ratio {}", c80 / c40);
    }
}
