//! CVODES's forward sensitivity example `cvsRoberts_FSA_dns` (Robertson's kinetics, the
//! sensitivities to its three rate constants, full error control), simultaneous and
//! staggered-1, as printed in `cvodes/serial/cvsRoberts_FSA_dns_-sensi_{sim,stg1}_t.out`.

use crate::solver::problems::RobertsonParams;
use crate::solver::*;

/// One output block of the example: `T Q H NST`, then the solution and the three
/// sensitivities, each printed with 5 significant digits (`%12.4e`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FsaRow {
    pub t: f64,
    pub order: i32,
    pub step: f64,
    pub steps: u64,
    pub y: [f64; 3],
    pub s: [[f64; 3]; 3],
}

/// `cvodes/serial/cvsRoberts_FSA_dns_-sensi_sim_t.out`: t, order, step, steps, y, s_1..s_3 (5 digits each).
pub const ROBERTS_FSA_SIM: [FsaRow; 12] = [
    FsaRow {
        t: 4.000e-01,
        order: 3,
        step: 4.881e-02,
        steps: 115,
        y: [9.8517e-01, 3.3864e-05, 1.4794e-02],
        s: [
            [-3.5595e-01, 3.9025e-04, 3.5556e-01],
            [9.5431e-08, -2.1309e-10, -9.5218e-08],
            [-1.5833e-11, -5.2900e-13, 1.6362e-11],
        ],
    },
    FsaRow {
        t: 4.000e+00,
        order: 5,
        step: 2.363e-01,
        steps: 138,
        y: [9.0552e-01, 2.2405e-05, 9.4459e-02],
        s: [
            [-1.8761e+00, 1.7922e-04, 1.8759e+00],
            [2.9614e-06, -5.8305e-10, -2.9608e-06],
            [-4.9334e-10, -2.7626e-13, 4.9362e-10],
        ],
    },
    FsaRow {
        t: 4.000e+01,
        order: 3,
        step: 1.485e+00,
        steps: 219,
        y: [7.1583e-01, 9.1856e-06, 2.8416e-01],
        s: [
            [-4.2475e+00, 4.5913e-05, 4.2475e+00],
            [1.3731e-05, -2.3573e-10, -1.3730e-05],
            [-2.2883e-09, -1.1380e-13, 2.2884e-09],
        ],
    },
    FsaRow {
        t: 4.000e+02,
        order: 3,
        step: 8.882e+00,
        steps: 331,
        y: [4.5052e-01, 3.2229e-06, 5.4947e-01],
        s: [
            [-5.9584e+00, 3.5431e-06, 5.9584e+00],
            [2.2738e-05, -2.2605e-11, -2.2738e-05],
            [-3.7896e-09, -4.9948e-14, 3.7897e-09],
        ],
    },
    FsaRow {
        t: 4.000e+03,
        order: 2,
        step: 1.349e+02,
        steps: 457,
        y: [1.8320e-01, 8.9423e-07, 8.1680e-01],
        s: [
            [-4.7501e+00, -5.9938e-06, 4.7501e+00],
            [1.8809e-05, 2.3126e-11, -1.8809e-05],
            [-3.1348e-09, -1.8758e-14, 3.1348e-09],
        ],
    },
    FsaRow {
        t: 4.000e+04,
        order: 3,
        step: 1.928e+03,
        steps: 545,
        y: [3.8977e-02, 1.6215e-07, 9.6102e-01],
        s: [
            [-1.5748e+00, -2.7619e-06, 1.5748e+00],
            [6.2870e-06, 1.1002e-11, -6.2870e-06],
            [-1.0478e-09, -4.5362e-15, 1.0478e-09],
        ],
    },
    FsaRow {
        t: 4.000e+05,
        order: 3,
        step: 1.751e+04,
        steps: 603,
        y: [4.9394e-03, 1.9854e-08, 9.9506e-01],
        s: [
            [-2.3640e-01, -4.5856e-07, 2.3640e-01],
            [9.4530e-07, 1.8331e-12, -9.4530e-07],
            [-1.5753e-10, -6.3637e-16, 1.5753e-10],
        ],
    },
    FsaRow {
        t: 4.000e+06,
        order: 4,
        step: 1.831e+05,
        steps: 655,
        y: [5.1681e-04, 2.0683e-09, 9.9948e-01],
        s: [
            [-2.5663e-02, -5.1050e-08, 2.5663e-02],
            [1.0265e-07, 2.0418e-13, -1.0265e-07],
            [-1.7110e-11, -6.8509e-17, 1.7110e-11],
        ],
    },
    FsaRow {
        t: 4.000e+07,
        order: 4,
        step: 2.417e+06,
        steps: 711,
        y: [5.2039e-05, 2.0817e-10, 9.9995e-01],
        s: [
            [-2.5997e-03, -5.1956e-09, 2.5997e-03],
            [1.0399e-08, 2.0782e-14, -1.0399e-08],
            [-1.7330e-12, -6.9328e-18, 1.7330e-12],
        ],
    },
    FsaRow {
        t: 4.000e+08,
        order: 3,
        step: 2.636e+07,
        steps: 755,
        y: [5.2092e-06, 2.0837e-11, 9.9999e-01],
        s: [
            [-2.6049e-04, -5.2122e-10, 2.6049e-04],
            [1.0419e-09, 2.0849e-15, -1.0419e-09],
            [-1.7362e-13, -6.9448e-19, 1.7362e-13],
        ],
    },
    FsaRow {
        t: 4.000e+09,
        order: 2,
        step: 3.136e+08,
        steps: 794,
        y: [5.1691e-07, 2.0676e-12, 1.0000e+00],
        s: [
            [-2.5902e-05, -5.1894e-11, 2.5902e-05],
            [1.0361e-10, 2.0757e-16, -1.0361e-10],
            [-1.7230e-14, -6.8920e-20, 1.7230e-14],
        ],
    },
    FsaRow {
        t: 4.000e+10,
        order: 3,
        step: 7.184e+09,
        steps: 818,
        y: [5.5845e-08, 2.2338e-13, 1.0000e+00],
        s: [
            [-2.6510e-06, -4.9641e-12, 2.6510e-06],
            [1.0604e-11, 1.9856e-17, -1.0604e-11],
            [-1.8615e-15, -7.4460e-21, 1.8615e-15],
        ],
    },
];
/// `cvodes/serial/cvsRoberts_FSA_dns_-sensi_stg1_t.out`: t, order, step, steps, y, s_1..s_3 (5 digits each).
pub const ROBERTS_FSA_STG1: [FsaRow; 12] = [
    FsaRow {
        t: 4.000e-01,
        order: 3,
        step: 5.346e-02,
        steps: 105,
        y: [9.8517e-01, 3.3864e-05, 1.4794e-02],
        s: [
            [-3.5595e-01, 3.9025e-04, 3.5556e-01],
            [9.5428e-08, -2.1310e-10, -9.5215e-08],
            [-1.5833e-11, -5.2901e-13, 1.6362e-11],
        ],
    },
    FsaRow {
        t: 4.000e+00,
        order: 4,
        step: 2.676e-01,
        steps: 140,
        y: [9.0552e-01, 2.2405e-05, 9.4457e-02],
        s: [
            [-1.8760e+00, 1.7923e-04, 1.8758e+00],
            [2.9615e-06, -5.8302e-10, -2.9610e-06],
            [-4.9337e-10, -2.7627e-13, 4.9364e-10],
        ],
    },
    FsaRow {
        t: 4.000e+01,
        order: 2,
        step: 1.483e+00,
        steps: 256,
        y: [7.1582e-01, 9.1851e-06, 2.8417e-01],
        s: [
            [-4.2477e+00, 4.5907e-05, 4.2476e+00],
            [1.3732e-05, -2.3569e-10, -1.3731e-05],
            [-2.2885e-09, -1.1380e-13, 2.2886e-09],
        ],
    },
    FsaRow {
        t: 4.000e+02,
        order: 2,
        step: 8.856e+00,
        steps: 386,
        y: [4.5047e-01, 3.2223e-06, 5.4953e-01],
        s: [
            [-5.9588e+00, 3.5358e-06, 5.9588e+00],
            [2.2740e-05, -2.2567e-11, -2.2740e-05],
            [-3.7900e-09, -4.9944e-14, 3.7901e-09],
        ],
    },
    FsaRow {
        t: 4.000e+03,
        order: 3,
        step: 1.673e+02,
        steps: 533,
        y: [1.8317e-01, 8.9408e-07, 8.1683e-01],
        s: [
            [-4.7500e+00, -5.9955e-06, 4.7500e+00],
            [1.8809e-05, 2.3132e-11, -1.8809e-05],
            [-3.1348e-09, -1.8757e-14, 3.1348e-09],
        ],
    },
    FsaRow {
        t: 4.000e+04,
        order: 3,
        step: 1.994e+03,
        steps: 629,
        y: [3.8992e-02, 1.6221e-07, 9.6101e-01],
        s: [
            [-1.5752e+00, -2.7620e-06, 1.5752e+00],
            [6.2882e-06, 1.1002e-11, -6.2882e-06],
            [-1.0480e-09, -4.5372e-15, 1.0480e-09],
        ],
    },
    FsaRow {
        t: 4.000e+05,
        order: 4,
        step: 1.219e+04,
        steps: 678,
        y: [4.9392e-03, 1.9853e-08, 9.9506e-01],
        s: [
            [-2.3634e-01, -4.5834e-07, 2.3634e-01],
            [9.4507e-07, 1.8324e-12, -9.4507e-07],
            [-1.5753e-10, -6.3636e-16, 1.5753e-10],
        ],
    },
    FsaRow {
        t: 4.000e+06,
        order: 5,
        step: 9.487e+04,
        steps: 735,
        y: [5.1683e-04, 2.0684e-09, 9.9948e-01],
        s: [
            [-2.5661e-02, -5.1039e-08, 2.5661e-02],
            [1.0262e-07, 2.0408e-13, -1.0262e-07],
            [-1.7111e-11, -6.8512e-17, 1.7111e-11],
        ],
    },
    FsaRow {
        t: 4.000e+07,
        order: 4,
        step: 1.995e+06,
        steps: 788,
        y: [5.2060e-05, 2.0825e-10, 9.9995e-01],
        s: [
            [-2.5995e-03, -5.1927e-09, 2.5995e-03],
            [1.0395e-08, 2.0760e-14, -1.0395e-08],
            [-1.7340e-12, -6.9367e-18, 1.7340e-12],
        ],
    },
    FsaRow {
        t: 4.000e+08,
        order: 5,
        step: 2.372e+07,
        steps: 835,
        y: [5.2135e-06, 2.0854e-11, 9.9999e-01],
        s: [
            [-2.6031e-04, -5.1992e-10, 2.6031e-04],
            [1.0412e-09, 2.0793e-15, -1.0412e-09],
            [-1.7376e-13, -6.9506e-19, 1.7376e-13],
        ],
    },
    FsaRow {
        t: 4.000e+09,
        order: 3,
        step: 4.792e+08,
        steps: 895,
        y: [5.1887e-07, 2.0755e-12, 1.0000e+00],
        s: [
            [-2.6036e-05, -5.2257e-11, 2.6036e-05],
            [1.0415e-10, 2.0906e-16, -1.0415e-10],
            [-1.7316e-14, -6.9265e-20, 1.7316e-14],
        ],
    },
    FsaRow {
        t: 4.000e+10,
        order: 3,
        step: 1.237e+09,
        steps: 930,
        y: [5.1573e-08, 2.0629e-13, 1.0000e+00],
        s: [
            [-2.6618e-06, -5.4901e-12, 2.6619e-06],
            [1.0763e-11, 2.2422e-17, -1.0763e-11],
            [-1.7339e-15, -6.9355e-21, 1.7339e-15],
        ],
    },
];

/// The final statistics both runs print, by the names `CVodePrintAllStats` gives them.
pub const ROBERTS_FSA_SIM_COUNTS: [(&str, u64); 15] = [
    ("Steps", 818),
    ("Error test fails", 28),
    ("NLS step fails", 2),
    ("Last method order", 3),
    ("RHS fn evals", 1160),
    ("NLS iters", 1157),
    ("NLS fails", 6),
    ("LS setups", 136),
    ("Jac fn evals", 20),
    ("LS RHS fn evals", 0),
    ("Stab. lim. order reductions", 0),
    ("Sens fn evals", 3480),
    ("Sens RHS fn evals", 0),
    ("Sens error test fails", 0),
    ("Sens LS setups", 0),
];
/// `..._sim_t.out`: current time, initial and last step size (printed `%.16g`).
pub const ROBERTS_FSA_SIM_TIMES: [(&str, f64); 3] = [
    ("Current time", 43900737657.75381),
    ("Initial step size", 8.236259832589498e-14),
    ("Last step size", 7184288709.869884),
];
/// `..._stg1_t.out`'s final statistics, the staggered correctors' ones among them.
pub const ROBERTS_FSA_STG1_COUNTS: [(&str, u64); 27] = [
    ("Steps", 930),
    ("Error test fails", 0),
    ("NLS step fails", 0),
    ("Last method order", 3),
    ("RHS fn evals", 2104),
    ("NLS iters", 1105),
    ("NLS fails", 0),
    ("LS setups", 182),
    ("Jac fn evals", 17),
    ("LS RHS fn evals", 0),
    ("Stab. lim. order reductions", 0),
    ("Sens fn evals", 3564),
    ("Sens RHS fn evals", 0),
    ("Sens error test fails", 66),
    ("Sens LS setups", 0),
    ("Sens NLS iters", 3555),
    ("Sens NLS fails", 0),
    ("Sens NLS step fails", 0),
    ("Sens stgr1 NLS iters 1", 1251),
    ("Sens stgr1 NLS iters 2", 1199),
    ("Sens stgr1 NLS iters 3", 1105),
    ("Sens stgr1 NLS fails 1", 0),
    ("Sens stgr1 NLS fails 2", 0),
    ("Sens stgr1 NLS fails 3", 0),
    ("Sens stgr1 NLS step fails 1", 0),
    ("Sens stgr1 NLS step fails 2", 0),
    ("Sens stgr1 NLS step fails 3", 0),
];
/// `..._stg1_t.out`: current time, initial and last step size.
pub const ROBERTS_FSA_STG1_TIMES: [(&str, f64); 3] = [
    ("Current time", 41016848848.50709),
    ("Initial step size", 8.236259832589498e-14),
    ("Last step size", 1236650880.556721),
];

/// Where the C example built against this library (Debian's 6.4.1, `gcc
/// cvsRoberts_FSA_dns.c -lsundials_cvodes -lsundials_nvecserial -lm`) prints otherwise than
/// the `.out` files, which another build made: the final times in their 6th digit and, for
/// staggered-1, three sensitivities of the last output in their 5th. Our runs print what
/// that C build prints, digit for digit; these entries replace the `.out`'s values, by the
/// names [`roberts_fsa_mismatches`] uses.
pub const ROBERTS_FSA_SIM_C_BUILD: [(&str, f64); 2] = [
    ("Current time", 43900558490.17576),
    ("Last step size", 7184239983.513188),
];
/// As [`ROBERTS_FSA_SIM_C_BUILD`], for staggered-1.
pub const ROBERTS_FSA_STG1_C_BUILD: [(&str, f64); 5] = [
    ("sensitivity 1 of y2 at output 12", -5.4900e-12),
    ("sensitivity 2 of y2 at output 12", 2.2421e-17),
    ("sensitivity 1 of y3 at output 12", 2.6618e-06),
    ("Current time", 41016872194.61566),
    ("Last step size", 1236651497.958958),
];

/// The two runs of the example with their golden tables: corrector, output rows, final
/// counters, final times and the C build's values ([`ROBERTS_FSA_SIM_C_BUILD`]).
pub type FsaCase = (
    SensitivityMethod,
    &'static [FsaRow],
    &'static [(&'static str, u64)],
    &'static [(&'static str, f64)],
    &'static [(&'static str, f64)],
);

/// Simultaneous and staggered-1, as [`FsaCase`]s.
pub fn roberts_fsa_cases() -> [FsaCase; 2] {
    [
        (
            SensitivityMethod::Simultaneous,
            &ROBERTS_FSA_SIM,
            &ROBERTS_FSA_SIM_COUNTS,
            &ROBERTS_FSA_SIM_TIMES,
            &ROBERTS_FSA_SIM_C_BUILD,
        ),
        (
            SensitivityMethod::Staggered1,
            &ROBERTS_FSA_STG1,
            &ROBERTS_FSA_STG1_COUNTS,
            &ROBERTS_FSA_STG1_TIMES,
            &ROBERTS_FSA_STG1_C_BUILD,
        ),
    ]
}

/// The settings of `cvsRoberts_FSA_dns.c`: BDF, rtol 1e-4 with the example's absolute
/// tolerances (its `ewt` function computes SUNDIALS's own weights 1/(rtol|y| + atol_i)),
/// dense Newton with the user Jacobian; sensitivities by the user's `fS`, tolerances
/// estimated from the state's, p̄ = p, full error control.
pub fn roberts_fsa_options(method: SensitivityMethod) -> (SolverOptions, SensitivityOptions) {
    let solver = SolverOptions {
        max_steps: 500,
        ..super::roberts_options()
    };
    let sens = SensitivityOptions {
        method,
        error_control: true,
        scales: Some(RobertsonParams::default().p.to_vec()),
        ..SensitivityOptions::default()
    };
    (solver, sens)
}

/// `cvsRoberts_FSA_dns -sensi {sim|stg1} t` through its first `outputs` output times
/// (CVODE's steps do not depend on later output times, so the statistics at the end of
/// such a run are the ones the example prints after its `outputs`-th output).
pub fn run_roberts_fsa(method: SensitivityMethod, outputs: usize) -> Result<Solution, SolverError> {
    let times: Vec<f64> = ROBERTS_FSA_SIM.iter().take(outputs).map(|r| r.t).collect();
    let (solver, sens) = roberts_fsa_options(method);
    let mut problem = RobertsonParams::default();
    solve_sensitivities(&mut problem, 0.0, &[1.0, 0.0, 0.0], &times, &solver, &sens)
}

/// The statistics of a run by the names [`ROBERTS_FSA_SIM_COUNTS`] and
/// [`ROBERTS_FSA_STG1_COUNTS`] give them (the first 15, or all for staggered-1).
pub fn roberts_fsa_counts(sol: &Solution) -> Vec<(&'static str, u64)> {
    let mut v = cvode_counts(&sol.stats);
    let Some(sens) = &sol.sensitivities else {
        return v;
    };
    let z = &sens.stats;
    v.extend([
        ("Sens fn evals", z.sens_rhs_evals),
        ("Sens RHS fn evals", z.rhs_evals_for_sens),
        ("Sens error test fails", z.err_test_fails),
        ("Sens LS setups", z.lin_setups),
    ]);
    if z.staggered1_nonlin_iters.is_empty() {
        return v;
    }
    v.extend([
        ("Sens NLS iters", z.nonlin_iters),
        ("Sens NLS fails", z.nonlin_conv_fails),
        ("Sens NLS step fails", z.nonlin_step_fails),
    ]);
    const NAMES: [[&str; 3]; 3] = [
        [
            "Sens stgr1 NLS iters 1",
            "Sens stgr1 NLS iters 2",
            "Sens stgr1 NLS iters 3",
        ],
        [
            "Sens stgr1 NLS fails 1",
            "Sens stgr1 NLS fails 2",
            "Sens stgr1 NLS fails 3",
        ],
        [
            "Sens stgr1 NLS step fails 1",
            "Sens stgr1 NLS step fails 2",
            "Sens stgr1 NLS step fails 3",
        ],
    ];
    let per = [
        &z.staggered1_nonlin_iters,
        &z.staggered1_nonlin_conv_fails,
        &z.staggered1_nonlin_step_fails,
    ];
    for (names, values) in NAMES.iter().zip(per) {
        v.extend(names.iter().copied().zip(values.iter().copied()));
    }
    v
}

/// The counters `CVodePrintAllStats` prints of a CVODE run without sensitivities, by its
/// names (the direct solvers' only: no preconditioner or Krylov counters).
pub fn cvode_counts(s: &SolverStats) -> Vec<(&'static str, u64)> {
    vec![
        ("Steps", s.steps),
        ("Error test fails", s.err_test_fails),
        ("NLS step fails", s.nonlin_step_fails),
        (
            "Last method order",
            u64::try_from(s.last_order).unwrap_or(0),
        ),
        ("RHS fn evals", s.rhs_evals),
        ("NLS iters", s.nonlin_iters),
        ("NLS fails", s.nonlin_conv_fails),
        ("LS setups", s.lin_setups),
        ("Jac fn evals", s.jac_evals),
        ("LS RHS fn evals", s.rhs_evals_jacobian),
        ("Stab. lim. order reductions", s.stab_lim_order_reductions),
    ]
}

/// The times of a run as [`ROBERTS_FSA_SIM_TIMES`] names them.
pub fn roberts_fsa_times(s: &SolverStats) -> [(&'static str, f64); 3] {
    [
        ("Current time", s.current_time),
        ("Initial step size", s.initial_step),
        ("Last step size", s.last_step),
    ]
}

/// Whether every printed number of the example's output blocks and final statistics is
/// what the run prints: the rows at 5 digits (`%.4e`), T and H at 4 (`%10.3e`), Q and NST
/// exactly; the counters exactly; the times at 16 digits (`%.16g`). `runs[k]` is the run
/// through output k + 1 ([`run_roberts_fsa`]); the last one gives the final statistics.
/// `c_build` replaces golden values by name (see [`ROBERTS_FSA_SIM_C_BUILD`]).
pub fn roberts_fsa_mismatches(
    rows: &[FsaRow],
    counts: &[(&str, u64)],
    times: &[(&str, f64)],
    c_build: &[(&str, f64)],
    runs: &[Solution],
) -> Vec<String> {
    let last = runs
        .last()
        .map(|l| (roberts_fsa_counts(l), roberts_fsa_times(&l.stats).to_vec()));
    let golden = FsaGolden {
        rows,
        counts,
        times,
        c_build,
    };
    fsa_mismatches(&golden, runs, 0, last)
}

/// A forward-sensitivity example's golden tables: output rows, final counters and times by
/// name, and the C build's values that replace the `.out`'s by name.
#[derive(Debug, Clone, Copy)]
pub struct FsaGolden<'g> {
    pub rows: &'g [FsaRow],
    pub counts: &'g [(&'g str, u64)],
    pub times: &'g [(&'g str, f64)],
    pub c_build: &'g [(&'g str, f64)],
}

impl FsaGolden<'_> {
    /// The golden value of `name`: the C build's where it has one, else the `.out`'s.
    pub fn value(&self, name: &str, out: f64) -> f64 {
        self.c_build
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(out, |(_, v)| *v)
    }
}

/// The mismatches of [`roberts_fsa_mismatches`] for any forward-sensitivity example: row k
/// is output `first + k` of `runs[k]`, and `last` holds the final counters and times of the
/// last run by name.
#[allow(clippy::type_complexity)]
pub fn fsa_mismatches(
    golden: &FsaGolden<'_>,
    runs: &[Solution],
    first: usize,
    last: Option<(Vec<(&str, u64)>, Vec<(&str, f64)>)>,
) -> Vec<String> {
    use super::prints_as;
    let mut bad = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            bad.push(what);
        }
    };
    let rows = golden.rows;
    check(
        runs.len() == rows.len(),
        format!("{} runs for {} rows", runs.len(), rows.len()),
    );
    for (k, (row, sol)) in rows.iter().zip(runs).enumerate() {
        let (Some(y), Some(sens)) = (sol.y.get(first + k), sol.sensitivities.as_ref()) else {
            check(false, format!("output {} missing", k + 1));
            continue;
        };
        let s = &sol.stats;
        check(
            prints_as(sol.t[first + k], row.t, 4),
            format!("T at output {}", k + 1),
        );
        check(
            s.last_order == row.order,
            format!("Q {} vs {} at t = {}", s.last_order, row.order, row.t),
        );
        check(
            prints_as(s.last_step, row.step, 4),
            format!("H {} vs {} at t = {}", s.last_step, row.step, row.t),
        );
        check(
            s.steps == row.steps,
            format!("NST {} vs {} at t = {}", s.steps, row.steps, row.t),
        );
        for c in 0..3 {
            check(
                prints_as(y[c], row.y[c], 5),
                format!("y{} {} vs {} at t = {}", c + 1, y[c], row.y[c], row.t),
            );
            for i in 0..3 {
                let v = sens.at_outputs.get(first + k).map_or(f64::NAN, |s| s[i][c]);
                let name = format!("sensitivity {} of y{} at output {}", i + 1, c + 1, k + 1);
                let g = golden.value(&name, row.s[i][c]);
                check(prints_as(v, g, 5), format!("{name}: {v} vs {g}"));
            }
        }
    }
    if let Some((ours, our_times)) = last {
        for (name, g) in golden.counts {
            let v = ours.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
            check(v == Some(*g), format!("{name}: {v:?} vs {g}"));
        }
        for (name, out) in golden.times {
            let v = our_times.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
            let g = golden.value(name, *out);
            let ok = v.is_some_and(|v| prints_as(v, g, 16));
            check(ok, format!("{name}: {v:?} vs {g}"));
        }
    }
    bad
}
