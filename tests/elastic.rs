//! Invariants of the elastic assumed-modes model (thesis Ch. 5).
use space_elevator::climber::{Climber, Leg};
use space_elevator::design::{Ribbon, RibbonParams};
use space_elevator::earth::{Earth, SOLAR_DAY_RATE_RAD_S};
use space_elevator::elastic::basis::LongitudinalBasis;
use space_elevator::elastic::{ElasticModel, ModeSet};
use space_elevator::solver::{solve, JacobianMatrix, Method, OdeSystem, SolverOptions, Tolerance};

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
