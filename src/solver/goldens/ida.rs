//! IDA's example `idaRoberts_dns` (the Robertson DAE, two roots).

use crate::solver::problems::*;
use crate::solver::*;

/// `ida/serial/idaRoberts_dns.out`: at each output time t, (y1, y2, y3) printed `%12.4e`
/// and the steps, order and step size `nst k h` printed after it.
pub const IDA_ROBERTS_OUTPUT: [(f64, [f64; 3], u64, i32, f64); 12] = [
    (
        4.0000e-01,
        [9.8517e-01, 3.3864e-05, 1.4794e-02],
        29,
        3,
        8.8024e-02,
    ),
    (
        4.0000e+00,
        [9.0553e-01, 2.2406e-05, 9.4452e-02],
        43,
        4,
        6.3377e-01,
    ),
    (
        4.0000e+01,
        [7.1579e-01, 9.1838e-06, 2.8420e-01],
        68,
        4,
        3.1932e+00,
    ),
    (
        4.0000e+02,
        [4.5044e-01, 3.2218e-06, 5.4956e-01],
        95,
        4,
        3.3201e+01,
    ),
    (
        4.0000e+03,
        [1.8320e-01, 8.9444e-07, 8.1680e-01],
        126,
        3,
        3.1458e+02,
    ),
    (
        4.0000e+04,
        [3.8992e-02, 1.6221e-07, 9.6101e-01],
        161,
        5,
        2.5058e+03,
    ),
    (
        4.0000e+05,
        [4.9369e-03, 1.9842e-08, 9.9506e-01],
        202,
        3,
        2.6371e+04,
    ),
    (
        4.0000e+06,
        [5.1674e-04, 2.0684e-09, 9.9948e-01],
        250,
        3,
        1.7187e+05,
    ),
    (
        4.0000e+07,
        [5.2009e-05, 2.0805e-10, 9.9995e-01],
        293,
        4,
        2.3655e+06,
    ),
    (
        4.0000e+08,
        [5.2012e-06, 2.0805e-11, 9.9999e-01],
        325,
        4,
        2.6808e+07,
    ),
    (
        4.0000e+09,
        [5.1850e-07, 2.0740e-12, 1.0000e+00],
        348,
        3,
        7.4305e+08,
    ),
    (
        4.0000e+10,
        [4.8641e-08, 1.9456e-13, 1.0000e+00],
        362,
        2,
        7.5480e+09,
    ),
];
/// `idaRoberts_dns.out` roots: (t printed `%10.4e`, y, rootsfound).
pub const IDA_ROBERTS_ROOTS: [(f64, [f64; 3], [i32; 2]); 2] = [
    (2.6402e-01, [9.8997e-01, 3.4706e-05, 1.0000e-02], [0, 1]),
    (2.0788e+07, [1.0000e-04, 4.0004e-10, 9.9990e-01], [-1, 0]),
];
/// `idaRoberts_dns.out` final statistics by the names it prints.
pub const IDA_ROBERTS_COUNTS: [(&str, u64); 10] = [
    ("Steps", 362),
    ("Error test fails", 15),
    ("NLS step fails", 0),
    ("Residual fn evals", 537),
    ("NLS iters", 537),
    ("NLS fails", 5),
    ("LS setups", 60),
    ("Jac fn evals", 60),
    ("LS residual fn evals", 0),
    ("Root fn evals", 404),
];
/// `idaRoberts_dns.out`: current time, initial and last step size (`%.16g`), last order.
pub const IDA_ROBERTS_TIMES: [(&str, f64); 3] = [
    ("Current time", 41226212070.53522),
    ("Initial step size", 2.164955286048077e-05),
    ("Last step size", 7548045540.281308),
];

/// The statistics of a run by the names `idaRoberts_dns.out` prints.
pub fn ida_roberts_counts(s: &SolverStats) -> [(&'static str, u64); 10] {
    [
        ("Steps", s.steps),
        ("Error test fails", s.err_test_fails),
        ("NLS step fails", s.nonlin_step_fails),
        ("Residual fn evals", s.rhs_evals),
        ("NLS iters", s.nonlin_iters),
        ("NLS fails", s.nonlin_conv_fails),
        ("LS setups", s.lin_setups),
        ("Jac fn evals", s.jac_evals),
        ("LS residual fn evals", s.rhs_evals_jacobian),
        ("Root fn evals", s.root_evals),
    ]
}

/// The output times of `idaRoberts_dns.c` (0.4, then times 10 each, as the C loop computes
/// them), the first `count` of them.
pub fn ida_roberts_times(count: usize) -> Vec<f64> {
    std::iter::successors(Some(0.4f64), |t| Some(t * 10.0))
        .take(count)
        .collect()
}

/// `idaRoberts_dns` up to its `count`-th output time: IDA, dense Newton with the user
/// Jacobian, rtol 1e-4, atol (1e-8, 1e-6, 1e-6), two roots, IDA's default 500 steps.
pub fn run_ida_roberts(count: usize) -> Result<Solution, SolverError> {
    let options = DaeOptions {
        rtol: 1.0e-4,
        atol: Tolerance::PerComponent(vec![1.0e-8, 1.0e-6, 1.0e-6]),
        max_steps: 500,
        ..DaeOptions::default()
    };
    solve_dae(
        &mut RobertsonDae,
        0.0,
        &[1.0, 0.0, 0.0],
        &[-0.04, 0.04, 0.0],
        &ida_roberts_times(count),
        &options,
    )
}
