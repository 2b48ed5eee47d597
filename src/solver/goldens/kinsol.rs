//! KINSOL's examples `kinLaplace_bnd` (band Newton) and `kinFerTron_dns` (constraints).

use crate::solver::*;

/// `kinsol/serial/kinLaplace_bnd.out`: the solution at every third grid point,
/// `[row j][column i]` for `i, j = 1, 4, …, 31`, printed `%8.5f`.
#[rustfmt::skip]
pub const KIN_LAPLACE_OUTPUT: [[f64; 11]; 11] = [
    [0.00405, 0.01165, 0.01617, 0.01896, 0.02051, 0.02100, 0.02051, 0.01896, 0.01617, 0.01165, 0.00405],
    [0.01165, 0.03772, 0.05461, 0.06530, 0.07126, 0.07318, 0.07126, 0.06530, 0.05461, 0.03772, 0.01165],
    [0.01617, 0.05461, 0.08098, 0.09813, 0.10780, 0.11093, 0.10780, 0.09813, 0.08098, 0.05461, 0.01617],
    [0.01896, 0.06530, 0.09813, 0.11989, 0.13229, 0.13631, 0.13229, 0.11989, 0.09813, 0.06530, 0.01896],
    [0.02051, 0.07126, 0.10780, 0.13229, 0.14632, 0.15089, 0.14632, 0.13229, 0.10780, 0.07126, 0.02051],
    [0.02100, 0.07318, 0.11093, 0.13631, 0.15089, 0.15564, 0.15089, 0.13631, 0.11093, 0.07318, 0.02100],
    [0.02051, 0.07126, 0.10780, 0.13229, 0.14632, 0.15089, 0.14632, 0.13229, 0.10780, 0.07126, 0.02051],
    [0.01896, 0.06530, 0.09813, 0.11989, 0.13229, 0.13631, 0.13229, 0.11989, 0.09813, 0.06530, 0.01896],
    [0.01617, 0.05461, 0.08098, 0.09813, 0.10780, 0.11093, 0.10780, 0.09813, 0.08098, 0.05461, 0.01617],
    [0.01165, 0.03772, 0.05461, 0.06530, 0.07126, 0.07318, 0.07126, 0.06530, 0.05461, 0.03772, 0.01165],
    [0.00405, 0.01165, 0.01617, 0.01896, 0.02051, 0.02100, 0.02051, 0.01896, 0.01617, 0.01165, 0.00405],
];

/// `kinLaplace_bnd.out`: `||F||` printed `%g` (5 significant digits).
pub const KIN_LAPLACE_FNORM: f64 = 1.3498e-12;

/// `kinLaplace_bnd.out`'s final statistics.
pub const KIN_LAPLACE_COUNTS: [(&str, u64); 10] = [
    ("nni", 7),
    ("nfe", 8),
    ("nbcfails", 0),
    ("nbacktr", 0),
    ("nje", 1),
    ("nfeB", 63),
    ("lenrw", 4822),
    ("leniw", 27),
    ("lenrwB", 962),
    ("leniwB", 985),
];

/// The statistics of a KINSOL solve by the names `kinLaplace_bnd.out` prints.
pub fn kin_laplace_counts(s: &NonlinearStats) -> [(&'static str, u64); 10] {
    [
        ("nni", s.iterations),
        ("nfe", s.residual_evals),
        ("nbcfails", s.beta_condition_fails),
        ("nbacktr", s.backtracks),
        ("nje", s.jacobian_evals),
        ("nfeB", s.residual_evals_jacobian),
        ("lenrw", s.real_workspace),
        ("leniw", s.int_workspace),
        ("lenrwB", s.linear_real_workspace),
        ("leniwB", s.linear_int_workspace),
    ]
}

/// Grid points per direction of `kinLaplace_bnd.c`.
pub const KIN_LAPLACE_N: usize = 31;

/// `kinLaplace_bnd.c`'s problem: `Δu = u³ − u + 2` on the unit square, homogeneous Dirichlet
/// conditions, 5-point differences on a 31 × 31 interior grid, `u(i, j)` at `(j−1) + (i−1)·31`
/// (the C's `IJth`); band widths 31.
#[derive(Debug, Clone, Copy, Default)]
pub struct KinLaplace;

impl NonlinearSystem for KinLaplace {
    fn dim(&self) -> usize {
        KIN_LAPLACE_N * KIN_LAPLACE_N
    }

    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Band {
            upper: KIN_LAPLACE_N,
            lower: KIN_LAPLACE_N,
        }
    }

    fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError> {
        // The C's arithmetic, operation by operation (the counters depend on the last bits).
        let n = KIN_LAPLACE_N;
        let dx = 1.0 / (n as f64 + 1.0);
        let dy = 1.0 / (n as f64 + 1.0);
        let (hdc, vdc) = (1.0 / (dx * dx), 1.0 / (dy * dy));
        let at = |i: usize, j: usize| (j - 1) + (i - 1) * n;
        for j in 1..=n {
            for i in 1..=n {
                let uij = u[at(i, j)];
                let udn = if j == 1 { 0.0 } else { u[at(i, j - 1)] };
                let uup = if j == n { 0.0 } else { u[at(i, j + 1)] };
                let ult = if i == 1 { 0.0 } else { u[at(i - 1, j)] };
                let urt = if i == n { 0.0 } else { u[at(i + 1, j)] };
                let hdiff = hdc * (ult - 2.0 * uij + urt);
                let vdiff = vdc * (uup - 2.0 * uij + udn);
                f[at(i, j)] = hdiff + vdiff + uij - uij * uij * uij + 2.0;
            }
        }
        Ok(())
    }
}

/// The printed points of a `kinLaplace_bnd` solution, as [`KIN_LAPLACE_OUTPUT`] holds them.
pub fn kin_laplace_printed(u: &[f64]) -> [[f64; 11]; 11] {
    let mut out = [[0.0; 11]; 11];
    for (r, j) in (1..=KIN_LAPLACE_N).step_by(3).enumerate() {
        for (c, i) in (1..=KIN_LAPLACE_N).step_by(3).enumerate() {
            out[r][c] = u[(j - 1) + (i - 1) * KIN_LAPLACE_N];
        }
    }
    out
}

/// The options of `kinLaplace_bnd.c`: ftol 1e-12, line search, modified Newton (a Jacobian
/// at most every 100 iterations, the residual monitored every iteration), band difference
/// quotients, no scaling.
pub fn kin_laplace_options() -> NonlinearOptions {
    NonlinearOptions {
        ftol: 1.0e-12,
        globalization: Globalization::LineSearch,
        msbset: Some(100),
        msbset_sub: Some(1),
        jacobian: JacobianMode::DifferenceQuotient,
        ..NonlinearOptions::default()
    }
}

/// `kinLaplace_bnd`: KINSOL from u = 0; the solution and the statistics.
pub fn run_kin_laplace() -> Result<(Vec<f64>, NonlinearStats), SolverError> {
    let mut u = vec![0.0; KinLaplace.dim()];
    let stats = solve_nonlinear(&mut KinLaplace, &mut u, &kin_laplace_options())?;
    Ok((u, stats))
}

/// One solve of `kinFerTron_dns`: initial guess (1 or 2), exact Newton or not, the global
/// strategy, the printed solution and `(nni, nfe, nje, nfeD)`.
pub type FerTronCase = (usize, bool, Globalization, [f64; 2], [u64; 4]);

/// `kinsol/serial/kinFerTron_dns.out`: per solve (guess 1 on the lower bounds, guess 2 in
/// the middle of the feasible region; exact Newton or modified; line search or not) the
/// solution `[x1, x2]` printed `%8.6g` and `(nni, nfe, nje, nfeD)`.
#[allow(clippy::approx_constant)] // the printed digits, not π
#[rustfmt::skip]
pub const KIN_FERTRON_OUTPUT: [FerTronCase; 8] = [
    (1, true, Globalization::None, [0.299449, 2.83693], [3, 4, 3, 18]),
    (1, true, Globalization::LineSearch, [0.299449, 2.83693], [3, 4, 3, 18]),
    (1, false, Globalization::None, [0.299449, 2.83693], [11, 12, 2, 12]),
    (1, false, Globalization::LineSearch, [0.299449, 2.83693], [11, 12, 2, 12]),
    (2, true, Globalization::None, [0.5, 3.14159], [5, 6, 5, 30]),
    (2, true, Globalization::LineSearch, [0.5, 3.14159], [5, 6, 5, 30]),
    (2, false, Globalization::None, [0.500003, 3.1416], [12, 13, 2, 12]),
    (2, false, Globalization::LineSearch, [0.500003, 3.1416], [12, 13, 2, 12]),
];

/// `kinFerTron_dns.c`'s bounds `lb ≤ (x1, x2) ≤ ub` and its constants π, e as it writes them.
const FERTRON_LB: [f64; 2] = [0.25, 1.5];
#[allow(clippy::approx_constant)] // the C's constant, not π
const FERTRON_UB: [f64; 2] = [1.0, 2.0 * 3.1415926];
#[allow(clippy::approx_constant)]
const FERTRON_PI: f64 = 3.1415926;
#[allow(clippy::approx_constant)]
const FERTRON_E: f64 = 2.7182818;

/// Ferraris and Tronconi's problem as `kinFerTron_dns.c` poses it: two equations in
/// `(x1, x2)` and four slack unknowns `l1 = x1 − lb1 ≥ 0`, `L1 = x1 − ub1 ≤ 0`, `l2`, `L2`
/// (constrained in sign), dense difference quotients.
#[derive(Debug, Clone, Copy, Default)]
pub struct KinFerTron;

impl NonlinearSystem for KinFerTron {
    fn dim(&self) -> usize {
        6
    }

    fn residual(&mut self, u: &[f64], f: &mut [f64]) -> Result<(), ModelError> {
        let (lb, ub, pi, e) = (FERTRON_LB, FERTRON_UB, FERTRON_PI, FERTRON_E);
        let (x1, x2, l1, cap1, l2, cap2) = (u[0], u[1], u[2], u[3], u[4], u[5]);
        f[0] = 0.5 * (x1 * x2).sin() - 0.25 * x2 / pi - 0.5 * x1;
        f[1] = (1.0 - 0.25 / pi) * ((2.0 * x1).exp() - e) + e * x2 / pi - 2.0 * e * x1;
        f[2] = l1 - x1 + lb[0];
        f[3] = cap1 - x1 + ub[0];
        f[4] = l2 - x2 + lb[1];
        f[5] = cap2 - x2 + ub[1];
        Ok(())
    }
}

/// `kinFerTron_dns`'s initial guess 1 (on the lower bounds) or 2 (mid-way).
pub fn kin_fertron_guess(which: usize) -> Vec<f64> {
    let (lb, ub) = (FERTRON_LB, FERTRON_UB);
    let (x1, x2) = if which == 1 {
        (lb[0], lb[1])
    } else {
        (0.5 * (lb[0] + ub[0]), 0.5 * (lb[1] + ub[1]))
    };
    vec![x1, x2, x1 - lb[0], x1 - ub[0], x2 - lb[1], x2 - ub[1]]
}

/// One solve of `kinFerTron_dns`: ftol = steptol = 1e-5, no scaling, the sign constraints,
/// dense difference quotients, exact Newton (`msbset` 1) or modified (KINSOL's default 10).
pub fn run_kin_fertron(
    which: usize,
    exact: bool,
    globalization: Globalization,
) -> Result<(Vec<f64>, NonlinearStats), SolverError> {
    let mut u = kin_fertron_guess(which);
    let options = NonlinearOptions {
        ftol: 1.0e-5,
        steptol: 1.0e-5,
        globalization,
        msbset: exact.then_some(1),
        jacobian: JacobianMode::DifferenceQuotient,
        constraints: Some(vec![0.0, 0.0, 1.0, -1.0, 1.0, -1.0]),
        ..NonlinearOptions::default()
    };
    let stats = solve_nonlinear(&mut KinFerTron, &mut u, &options)?;
    Ok((u, stats))
}
