//! CVODE's examples: `cvRoberts_dns` (BDF, dense, two roots) and `cvAdvDiff_bnd` (band).

use crate::solver::problems::*;
use crate::solver::*;

/// `cvode/serial/cvRoberts_dns.out`: (t, y1, y2, y3) at the output times.
pub const ROBERTS_OUTPUT: [(f64, [f64; 3]); 12] = [
    (4.0e-1, [9.851641e-01, 3.386242e-05, 1.480205e-02]),
    (4.0e+0, [9.055097e-01, 2.240338e-05, 9.446793e-02]),
    (4.0e+1, [7.158017e-01, 9.185037e-06, 2.841892e-01]),
    (4.0e+2, [4.505360e-01, 3.223271e-06, 5.494608e-01]),
    (4.0e+3, [1.832299e-01, 8.944378e-07, 8.167692e-01]),
    (4.0e+4, [3.898902e-02, 1.622006e-07, 9.610108e-01]),
    (4.0e+5, [4.936383e-03, 1.984224e-08, 9.950636e-01]),
    (4.0e+6, [5.168093e-04, 2.068293e-09, 9.994832e-01]),
    (4.0e+7, [5.202440e-05, 2.081083e-10, 9.999480e-01]),
    (4.0e+8, [5.201061e-06, 2.080435e-11, 9.999948e-01]),
    (4.0e+9, [5.258603e-07, 2.103442e-12, 9.999995e-01]),
    (4.0e+10, [6.934511e-08, 2.773804e-13, 9.999999e-01]),
];
/// `cvRoberts_dns.out` roots: (t printed to 5 digits, y, rootsfound).
pub const ROBERTS_ROOTS: [(f64, [f64; 3], [i32; 2]); 2] = [
    (
        2.6391e-01,
        [9.899653e-01, 3.470564e-05, 1.000000e-02],
        [0, 1],
    ),
    (
        2.0790e+07,
        [1.000000e-04, 4.000397e-10, 9.999000e-01],
        [-1, 0],
    ),
];
/// `cvRoberts_dns.out` final statistics: steps, RHS evaluations, Jacobian evaluations.
pub const ROBERTS_COUNTS: (u64, u64, u64) = (542, 754, 11);

/// `cvode/serial/cvAdvDiff_bnd.out`: max norm of u and cumulative steps at t = 0.1, …, 1.0.
pub const ADV_DIFF_OUTPUT: [(f64, u64); 10] = [
    (4.132889e+00, 85),
    (1.039294e+00, 103),
    (2.979829e-01, 113),
    (8.765774e-02, 120),
    (2.625637e-02, 126),
    (7.830425e-03, 130),
    (2.329387e-03, 134),
    (6.953434e-04, 137),
    (2.115983e-04, 140),
    (6.556853e-05, 142),
];
/// `cvAdvDiff_bnd.out`: max norm of u at t = 0.
pub const ADV_DIFF_INITIAL_MAX: f64 = 8.954716e+01;

/// The settings of `cvRoberts_dns.c`.
pub fn roberts_options() -> SolverOptions {
    SolverOptions {
        method: Method::Bdf,
        rtol: 1.0e-4,
        atol: Tolerance::PerComponent(vec![1.0e-8, 1.0e-14, 1.0e-6]),
        // cvRoberts_dns.c keeps CVODE's default of 500 steps per output interval.
        max_steps: 500,
        jacobian: JacobianMode::Analytic,
        ..SolverOptions::default()
    }
}

/// `cvRoberts_dns`: CVODE BDF, dense Newton with the user Jacobian, two roots.
pub fn run_roberts() -> Result<Solution, SolverError> {
    let times: Vec<f64> = ROBERTS_OUTPUT.iter().map(|g| g.0).collect();
    solve(
        &mut Robertson,
        0.0,
        &[1.0, 0.0, 0.0],
        &times,
        &roberts_options(),
    )
}

/// `cvAdvDiff_bnd`: CVODE BDF with the band solver and user Jacobian, rtol 0, atol 1e-5.
pub fn run_adv_diff() -> Result<(Vec<f64>, Solution), SolverError> {
    let mut problem = AdvectionDiffusion::new(10, 5);
    let u0 = problem.initial_state();
    let options = SolverOptions {
        max_steps: 500,
        ..SolverOptions::new(Method::Bdf, 0.0, 1.0e-5)
    };
    let times: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
    let sol = solve(&mut problem, 0.0, &u0, &times, &options)?;
    Ok((u0, sol))
}
