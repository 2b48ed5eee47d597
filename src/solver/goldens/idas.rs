//! IDAS's forward sensitivity example `idasRoberts_FSA_dns` (the Robertson DAE, the
//! sensitivities to its three rate constants, full error control): the consistent initial
//! conditions `IDACalcIC` finds for the state and the sensitivities, then 12 output blocks
//! and the final statistics, as printed in `idas/serial/idasRoberts_FSA_dns_-sensi_stg_t.out`
//! (staggered), and the simultaneous corrector against the C example built on this library
//! (no `.out` for it).
//!
//! Not reproduced: the example's quadrature `G = ∫ y3 dt` and its sensitivities (the
//! "Quadrature" block and the `Quad*`/`QuadSens*` counters; this crate does not integrate
//! quadratures), and the counters of iterative linear solvers (`Prec *`, `LS iters`, `LS
//! fails`, `Jac-times *`, all 0 with the dense direct solver). The quadratures take no part
//! in the error test (`IDASetQuadErrCon` is not called), so the rest does not depend on
//! them: the C example built without them prints every other number the same.
//!
//! The C example built on this library (Debian's 6.4.1) prints `..._stg_t.out` character for
//! character, so every staggered value here is the `.out`'s; the simultaneous ones are that
//! C build's.

use super::cvodes::{fsa_mismatches, FsaGolden, FsaRow};
use super::ida_roberts_times;
use crate::solver::problems::IdaRobertsonParams;
use crate::solver::*;

/// The "Consistent IC" block: y, y', then s_i and s_i' of each sensitivity (`%12.4e`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FsaInitial {
    pub y: [f64; 3],
    pub yp: [f64; 3],
    pub s: [[f64; 3]; 3],
    pub sp: [[f64; 3]; 3],
}

/// `idasRoberts_FSA_dns_-sensi_stg_t.out`'s consistent initial conditions.
pub const IDAS_FSA_STG_IC: FsaInitial = FsaInitial {
    y: [1.0000e+00, 0.0000e+00, -5.3101e-16],
    yp: [-4.0000e-02, 4.0000e-02, 0.0000e+00],
    s: [
        [0.0000e+00, 0.0000e+00, -5.1214e-14],
        [0.0000e+00, 0.0000e+00, 0.0000e+00],
        [0.0000e+00, 0.0000e+00, 0.0000e+00],
    ],
    sp: [
        [-1.0000e+00, 1.0000e+00, 0.0000e+00],
        [0.0000e+00, 0.0000e+00, 0.0000e+00],
        [0.0000e+00, 0.0000e+00, 0.0000e+00],
    ],
};

/// `idasRoberts_FSA_dns_-sensi_stg_t.out`: t, order, step, steps, y, s_1..s_3 (5 digits each).
pub const IDAS_FSA_STG: [FsaRow; 12] = [
    FsaRow {
        t: 4.000e-01,
        order: 5,
        step: 4.754e-02,
        steps: 222,
        y: [9.8517e-01, 3.3864e-05, 1.4794e-02],
        s: [
            [-3.5595e-01, 3.9025e-04, 3.5556e-01],
            [9.5424e-08, -2.1310e-10, -9.5211e-08],
            [-1.5832e-11, -5.2900e-13, 1.6361e-11],
        ],
    },
    FsaRow {
        t: 4.000e+00,
        order: 5,
        step: 1.902e-01,
        steps: 258,
        y: [9.0552e-01, 2.2405e-05, 9.4459e-02],
        s: [
            [-1.8761e+00, 1.7922e-04, 1.8759e+00],
            [2.9614e-06, -5.8305e-10, -2.9608e-06],
            [-4.9334e-10, -2.7626e-13, 4.9362e-10],
        ],
    },
    FsaRow {
        t: 4.000e+01,
        order: 5,
        step: 7.147e-01,
        steps: 378,
        y: [7.1583e-01, 9.1855e-06, 2.8416e-01],
        s: [
            [-4.2476e+00, 4.5912e-05, 4.2475e+00],
            [1.3731e-05, -2.3572e-10, -1.3731e-05],
            [-2.2884e-09, -1.1381e-13, 2.2885e-09],
        ],
    },
    FsaRow {
        t: 4.000e+02,
        order: 4,
        step: 6.129e+00,
        steps: 551,
        y: [4.5052e-01, 3.2229e-06, 5.4948e-01],
        s: [
            [-5.9584e+00, 3.5427e-06, 5.9584e+00],
            [2.2738e-05, -2.2601e-11, -2.2738e-05],
            [-3.7897e-09, -4.9948e-14, 3.7897e-09],
        ],
    },
    FsaRow {
        t: 4.000e+03,
        order: 4,
        step: 7.430e+01,
        steps: 709,
        y: [1.8320e-01, 8.9424e-07, 8.1680e-01],
        s: [
            [-4.7501e+00, -5.9937e-06, 4.7501e+00],
            [1.8809e-05, 2.3127e-11, -1.8809e-05],
            [-3.1348e-09, -1.8758e-14, 3.1348e-09],
        ],
    },
    FsaRow {
        t: 4.000e+04,
        order: 5,
        step: 8.471e+02,
        steps: 815,
        y: [3.8983e-02, 1.6218e-07, 9.6102e-01],
        s: [
            [-1.5750e+00, -2.7620e-06, 1.5750e+00],
            [6.2875e-06, 1.1002e-11, -6.2875e-06],
            [-1.0479e-09, -4.5367e-15, 1.0479e-09],
        ],
    },
    FsaRow {
        t: 4.000e+05,
        order: 5,
        step: 1.357e+04,
        steps: 1006,
        y: [4.9383e-03, 1.9850e-08, 9.9506e-01],
        s: [
            [-2.3633e-01, -4.5841e-07, 2.3633e-01],
            [9.4503e-07, 1.8325e-12, -9.4503e-07],
            [-1.5750e-10, -6.3625e-16, 1.5751e-10],
        ],
    },
    FsaRow {
        t: 4.000e+06,
        order: 5,
        step: 1.533e+05,
        steps: 1083,
        y: [5.1681e-04, 2.0683e-09, 9.9948e-01],
        s: [
            [-2.5666e-02, -5.1061e-08, 2.5666e-02],
            [1.0266e-07, 2.0423e-13, -1.0266e-07],
            [-1.7110e-11, -6.8510e-17, 1.7110e-11],
        ],
    },
    FsaRow {
        t: 4.000e+07,
        order: 5,
        step: 2.208e+06,
        steps: 1139,
        y: [5.2034e-05, 2.0815e-10, 9.9995e-01],
        s: [
            [-2.5993e-03, -5.1946e-09, 2.5993e-03],
            [1.0397e-08, 2.0778e-14, -1.0397e-08],
            [-1.7329e-12, -6.9321e-18, 1.7329e-12],
        ],
    },
    FsaRow {
        t: 4.000e+08,
        order: 5,
        step: 3.180e+07,
        steps: 1185,
        y: [5.2080e-06, 2.0832e-11, 9.9999e-01],
        s: [
            [-2.6037e-04, -5.2068e-10, 2.6037e-04],
            [1.0415e-09, 2.0827e-15, -1.0415e-09],
            [-1.7358e-13, -6.9432e-19, 1.7358e-13],
        ],
    },
    FsaRow {
        t: 4.000e+09,
        order: 3,
        step: 3.946e+08,
        steps: 1214,
        y: [5.2246e-07, 2.0898e-12, 1.0000e+00],
        s: [
            [-2.6119e-05, -5.2232e-11, 2.6119e-05],
            [1.0448e-10, 2.0893e-16, -1.0448e-10],
            [-1.7415e-14, -6.9660e-20, 1.7415e-14],
        ],
    },
    FsaRow {
        t: 4.000e+10,
        order: 3,
        step: 6.314e+09,
        steps: 1235,
        y: [5.2586e-08, 2.1035e-13, 1.0000e+00],
        s: [
            [-2.6329e-06, -5.2729e-12, 2.6329e-06],
            [1.0532e-11, 2.1092e-17, -1.0532e-11],
            [-1.7530e-15, -7.0120e-21, 1.7530e-15],
        ],
    },
];

/// `..._stg_t.out`'s final counters by the names `IDAPrintAllStats` gives them. (Its "Quad
/// error test fails = 20" are the staggered sensitivities' error-test failures: IDAS 6.4.1
/// counts them there, not in "Sens error test fails".)
pub const IDAS_FSA_STG_COUNTS: [(&str, u64); 20] = [
    ("Steps", 1235),
    ("Error test fails", 5),
    ("NLS step fails", 0),
    ("Last method order", 3),
    ("Current method order", 3),
    ("Residual fn evals", 1515),
    ("IC linesearch backtrack ops", 0),
    ("NLS iters", 1512),
    ("NLS fails", 1),
    ("LS setups", 101),
    ("Jac fn evals", 102),
    ("LS residual fn evals", 306),
    ("Root fn evals", 0),
    ("Sens fn evals", 1661),
    ("Sens residual fn evals", 0),
    ("Sens error test fails", 0),
    ("Sens NLS iters", 1659),
    ("Sens NLS fails", 1),
    ("Sens NLS step fails", 0),
    ("Sens LS setups", 1),
];

/// `..._stg_t.out`: the times and ratios it prints with `%.16g`.
pub const IDAS_FSA_STG_TIMES: [(&str, f64); 6] = [
    ("Current time", 40566745825.88869),
    ("Initial step size", 2.165063509460281e-13),
    ("Last step size", 6313652610.623295),
    ("Current step size", 6313652610.623295),
    ("NLS iters per step", 1.226720647773279),
    ("Jac evals per NLS iter", 0.06746031746031746),
];

/// The C example built on this library (Debian's 6.4.1, `gcc idasRoberts_FSA_dns.c
/// -lsundials_idas -lsundials_nvecserial -lm`), run as `-sensi sim t` (no `.out` ships for
/// it): its consistent initial conditions (s_1's y3 component differs from staggered's).
pub const IDAS_FSA_SIM_IC: FsaInitial = FsaInitial {
    s: [
        [0.0000e+00, 0.0000e+00, -1.6997e-14],
        [0.0000e+00, 0.0000e+00, 0.0000e+00],
        [0.0000e+00, 0.0000e+00, 0.0000e+00],
    ],
    ..IDAS_FSA_STG_IC
};

/// That C build's `-sensi sim t` output blocks.
pub const IDAS_FSA_SIM: [FsaRow; 12] = [
    FsaRow {
        t: 4.000e-01,
        order: 3,
        step: 5.448e-02,
        steps: 405,
        y: [9.8517e-01, 3.3864e-05, 1.4792e-02],
        s: [
            [-3.5590e-01, 3.9026e-04, 3.5551e-01],
            [9.5519e-08, -2.1305e-10, -9.5306e-08],
            [-1.5848e-11, -5.2902e-13, 1.6377e-11],
        ],
    },
    FsaRow {
        t: 4.000e+00,
        order: 4,
        step: 1.610e-01,
        steps: 447,
        y: [9.0552e-01, 2.2405e-05, 9.4458e-02],
        s: [
            [-1.8761e+00, 1.7922e-04, 1.8759e+00],
            [2.9614e-06, -5.8304e-10, -2.9608e-06],
            [-4.9335e-10, -2.7627e-13, 4.9362e-10],
        ],
    },
    FsaRow {
        t: 4.000e+01,
        order: 4,
        step: 1.510e+00,
        steps: 510,
        y: [7.1583e-01, 9.1855e-06, 2.8416e-01],
        s: [
            [-4.2476e+00, 4.5912e-05, 4.2475e+00],
            [1.3731e-05, -2.3572e-10, -1.3731e-05],
            [-2.2884e-09, -1.1381e-13, 2.2885e-09],
        ],
    },
    FsaRow {
        t: 4.000e+02,
        order: 4,
        step: 1.196e+01,
        steps: 585,
        y: [4.5052e-01, 3.2229e-06, 5.4948e-01],
        s: [
            [-5.9584e+00, 3.5426e-06, 5.9584e+00],
            [2.2738e-05, -2.2601e-11, -2.2738e-05],
            [-3.7897e-09, -4.9948e-14, 3.7897e-09],
        ],
    },
    FsaRow {
        t: 4.000e+03,
        order: 4,
        step: 1.095e+02,
        steps: 698,
        y: [1.8320e-01, 8.9424e-07, 8.1680e-01],
        s: [
            [-4.7501e+00, -5.9937e-06, 4.7501e+00],
            [1.8809e-05, 2.3127e-11, -1.8809e-05],
            [-3.1348e-09, -1.8758e-14, 3.1348e-09],
        ],
    },
    FsaRow {
        t: 4.000e+04,
        order: 5,
        step: 1.141e+03,
        steps: 781,
        y: [3.8983e-02, 1.6218e-07, 9.6102e-01],
        s: [
            [-1.5750e+00, -2.7620e-06, 1.5750e+00],
            [6.2875e-06, 1.1002e-11, -6.2875e-06],
            [-1.0479e-09, -4.5367e-15, 1.0479e-09],
        ],
    },
    FsaRow {
        t: 4.000e+05,
        order: 5,
        step: 1.091e+04,
        steps: 859,
        y: [4.9383e-03, 1.9850e-08, 9.9506e-01],
        s: [
            [-2.3633e-01, -4.5841e-07, 2.3633e-01],
            [9.4503e-07, 1.8325e-12, -9.4503e-07],
            [-1.5751e-10, -6.3625e-16, 1.5751e-10],
        ],
    },
    FsaRow {
        t: 4.000e+06,
        order: 5,
        step: 5.207e+04,
        steps: 934,
        y: [5.1681e-04, 2.0683e-09, 9.9948e-01],
        s: [
            [-2.5666e-02, -5.1061e-08, 2.5666e-02],
            [1.0266e-07, 2.0422e-13, -1.0266e-07],
            [-1.7110e-11, -6.8510e-17, 1.7110e-11],
        ],
    },
    FsaRow {
        t: 4.000e+07,
        order: 5,
        step: 2.809e+06,
        steps: 992,
        y: [5.2033e-05, 2.0814e-10, 9.9995e-01],
        s: [
            [-2.5993e-03, -5.1945e-09, 2.5993e-03],
            [1.0397e-08, 2.0778e-14, -1.0397e-08],
            [-1.7328e-12, -6.9320e-18, 1.7328e-12],
        ],
    },
    FsaRow {
        t: 4.000e+08,
        order: 5,
        step: 3.588e+07,
        steps: 1030,
        y: [5.2110e-06, 2.0844e-11, 9.9999e-01],
        s: [
            [-2.6024e-04, -5.1980e-10, 2.6024e-04],
            [1.0409e-09, 2.0792e-15, -1.0409e-09],
            [-1.7368e-13, -6.9472e-19, 1.7368e-13],
        ],
    },
    FsaRow {
        t: 4.000e+09,
        order: 3,
        step: 4.651e+08,
        steps: 1063,
        y: [5.2193e-07, 2.0877e-12, 1.0000e+00],
        s: [
            [-2.6105e-05, -5.2246e-11, 2.6105e-05],
            [1.0442e-10, 2.0898e-16, -1.0442e-10],
            [-1.7398e-14, -6.9590e-20, 1.7398e-14],
        ],
    },
    FsaRow {
        t: 4.000e+10,
        order: 2,
        step: 5.002e+09,
        steps: 1087,
        y: [5.1252e-08, 2.0501e-13, 1.0000e+00],
        s: [
            [-2.5626e-06, -5.0902e-12, 2.5626e-06],
            [1.0251e-11, 2.0361e-17, -1.0251e-11],
            [-1.7084e-15, -6.8336e-21, 1.7084e-15],
        ],
    },
];

/// That C build's `-sensi sim t` final counters (the staggered corrector's own not printed).
pub const IDAS_FSA_SIM_COUNTS: [(&str, u64); 17] = [
    ("Steps", 1087),
    ("Error test fails", 21),
    ("NLS step fails", 22),
    ("Last method order", 2),
    ("Current method order", 2),
    ("Residual fn evals", 1820),
    ("IC linesearch backtrack ops", 0),
    ("NLS iters", 1818),
    ("NLS fails", 33),
    ("LS setups", 164),
    ("Jac fn evals", 164),
    ("LS residual fn evals", 492),
    ("Root fn evals", 0),
    ("Sens fn evals", 1820),
    ("Sens residual fn evals", 0),
    ("Sens error test fails", 0),
    ("Sens LS setups", 0),
];

/// That C build's `-sensi sim t` times and ratios (`%.16g`).
pub const IDAS_FSA_SIM_TIMES: [(&str, f64); 6] = [
    ("Current time", 41484698915.27699),
    ("Initial step size", 2.165063509460281e-13),
    ("Last step size", 5002003930.279626),
    ("Current step size", 10004007860.55925),
    ("NLS iters per step", 1.674333026678933),
    ("Jac evals per NLS iter", 0.09020902090209021),
];

/// One run of the example with its golden tables: corrector, consistent initial conditions,
/// output rows, final counters and times.
pub type IdasFsaCase = (
    SensitivityMethod,
    &'static FsaInitial,
    &'static [FsaRow],
    &'static [(&'static str, u64)],
    &'static [(&'static str, f64)],
);

/// Staggered (the `.out`) and simultaneous (the C build), as [`IdasFsaCase`]s.
pub fn idas_fsa_cases() -> [IdasFsaCase; 2] {
    use SensitivityMethod::{Simultaneous, Staggered};
    [
        (
            Staggered,
            &IDAS_FSA_STG_IC,
            &IDAS_FSA_STG,
            &IDAS_FSA_STG_COUNTS,
            &IDAS_FSA_STG_TIMES,
        ),
        (
            Simultaneous,
            &IDAS_FSA_SIM_IC,
            &IDAS_FSA_SIM,
            &IDAS_FSA_SIM_COUNTS,
            &IDAS_FSA_SIM_TIMES,
        ),
    ]
}

/// The settings of `idasRoberts_FSA_dns.c`: rtol 1e-6, atol (1e-8, 1e-14, 1e-6), IDA's
/// default 500 steps, dense Newton with difference-quotient Jacobians, consistent initial
/// conditions (`IDA_YA_YDP_INIT` towards the first output); the sensitivities by the
/// example's `resS`, tolerances estimated from the state's, p̄ = p, full error control.
pub fn idas_fsa_options(method: SensitivityMethod) -> (DaeOptions, SensitivityOptions) {
    let dae = DaeOptions {
        rtol: 1.0e-6,
        atol: Tolerance::PerComponent(vec![1.0e-8, 1.0e-14, 1.0e-6]),
        max_steps: 500,
        jacobian: JacobianMode::DifferenceQuotient,
        consistent_initial_conditions: true,
        ..DaeOptions::default()
    };
    let sens = SensitivityOptions {
        method,
        error_control: true,
        scales: Some(IdaRobertsonParams::default().p.to_vec()),
        ..SensitivityOptions::default()
    };
    (dae, sens)
}

/// `idasRoberts_FSA_dns -sensi {sim|stg} t` through its first `outputs` output times, with
/// an output at t0 first (output 0: the consistent initial conditions). y'(0) = (0.1, 0, 0)
/// and s_i(0) = s_i'(0) = 0 as the example gives them, inconsistent: `IDACalcIC` corrects
/// them. IDA's steps do not depend on later output times, so the statistics at the end are
/// the ones the example prints after its `outputs`-th output.
pub fn run_idas_fsa(method: SensitivityMethod, outputs: usize) -> Result<Solution, SolverError> {
    let mut times = vec![0.0];
    times.extend(ida_roberts_times(outputs));
    let (dae, sens) = idas_fsa_options(method);
    let mut problem = IdaRobertsonParams::default();
    let (y0, yp0) = ([1.0, 0.0, 0.0], [0.1, 0.0, 0.0]);
    solve_dae_sensitivities(&mut problem, 0.0, &y0, &yp0, &times, &dae, &sens)
}

/// The final counters of a run by the names [`IDAS_FSA_STG_COUNTS`] gives them.
pub fn idas_fsa_counts(sol: &Solution) -> Vec<(&'static str, u64)> {
    let s = &sol.stats;
    let order = |q: i32| u64::try_from(q).unwrap_or(0);
    let mut v = super::ida_roberts_counts(s).to_vec();
    v.extend([
        ("Last method order", order(s.last_order)),
        ("Current method order", order(s.current_order)),
        ("IC linesearch backtrack ops", s.ic_backtracks),
    ]);
    if let Some(z) = sol.sensitivities.as_ref().map(|s| &s.stats) {
        v.extend([
            ("Sens fn evals", z.sens_rhs_evals),
            ("Sens residual fn evals", z.rhs_evals_for_sens),
            ("Sens error test fails", z.err_test_fails),
            ("Sens NLS iters", z.nonlin_iters),
            ("Sens NLS fails", z.nonlin_conv_fails),
            ("Sens NLS step fails", z.nonlin_step_fails),
            ("Sens LS setups", z.lin_setups),
        ]);
    }
    v
}

/// The times and ratios of a run as [`IDAS_FSA_STG_TIMES`] names them (the ratios as
/// `IDAPrintAllStats` computes them: its "NLS iters per step" is `nre / nst`).
pub fn idas_fsa_times(s: &SolverStats) -> Vec<(&'static str, f64)> {
    vec![
        ("Current time", s.current_time),
        ("Initial step size", s.initial_step),
        ("Last step size", s.last_step),
        ("Current step size", s.current_step),
        // IDAPrintAllStats divides the residual evaluations, not the iterations, by the steps.
        ("NLS iters per step", s.rhs_evals as f64 / s.steps as f64),
        (
            "Jac evals per NLS iter",
            s.jac_evals as f64 / s.nonlin_iters as f64,
        ),
    ]
}

/// The printed numbers of the consistent-IC block that a run's output 0 does not print
/// alike (5 digits, `%12.4e`).
pub fn idas_fsa_ic_mismatches(golden: &FsaInitial, run: &Solution) -> Vec<String> {
    let mut bad = Vec::new();
    let mut check = |name: String, v: Option<f64>, g: f64| {
        if !v.is_some_and(|v| super::prints_as(v, g, 5)) {
            bad.push(format!("{name}: {v:?} vs {g}"));
        }
    };
    let sens = run.sensitivities.as_ref();
    for c in 0..3 {
        check(
            format!("IC y{}", c + 1),
            run.y.first().map(|y| y[c]),
            golden.y[c],
        );
        check(
            format!("IC y{}'", c + 1),
            run.yp.first().map(|y| y[c]),
            golden.yp[c],
        );
        for i in 0..3 {
            let s = sens.and_then(|s| s.at_outputs.first()).map(|s| s[i][c]);
            check(format!("IC s{} of y{}", i + 1, c + 1), s, golden.s[i][c]);
            let sp = sens.and_then(|s| s.derivatives_at_outputs.first());
            let name = format!("IC s{}' of y{}", i + 1, c + 1);
            check(name, sp.map(|s| s[i][c]), golden.sp[i][c]);
        }
    }
    bad
}

/// Every printed number of the example that this crate reproduces, against `rows` (the
/// output blocks; empty to check none), `counts` and `times`: the consistent initial
/// conditions of `runs[0]`, row k against `runs[k]` (through output k + 1, [`run_idas_fsa`]),
/// the final counters and times of the last run. The mismatches, by name.
pub fn idas_fsa_mismatches(
    ic: &FsaInitial,
    rows: &[FsaRow],
    counts: &[(&str, u64)],
    times: &[(&str, f64)],
    runs: &[Solution],
) -> Vec<String> {
    let mut bad = runs
        .first()
        .map_or_else(|| vec!["no run".into()], |r| idas_fsa_ic_mismatches(ic, r));
    let golden = FsaGolden {
        rows,
        counts,
        times,
        c_build: &[],
    };
    let last = runs
        .last()
        .map(|l| (idas_fsa_counts(l), idas_fsa_times(&l.stats)));
    let row_runs = if rows.is_empty() { &[] } else { runs };
    bad.extend(fsa_mismatches(&golden, row_runs, 1, None));
    let totals = FsaGolden {
        rows: &[],
        ..golden
    };
    bad.extend(fsa_mismatches(&totals, &[], 1, last));
    bad
}
