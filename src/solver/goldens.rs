//! Reference outputs of SUNDIALS's own examples, as printed in Debian libsundials-dev 6.4.1's
//! `/usr/share/doc/libsundials-dev/examples/**.out` files, and the runs that reproduce them
//! through this crate's solver layer. One copy serves the tests and `space-elevator selftest`.

use super::problems::RobertsonNoRoots;
use super::problems::{AdvectionDiffusion, AnalyticNonlinear, Robertson, RobertsonDae};
use super::{
    solve, solve_dae, DaeOptions, DirkTable, ErkTable, ImplicitOptions, JacobianMode, Method,
    Solution, SolverError, SolverOptions, SolverStats, Tolerance,
};
use super::{
    solve_nonlinear, Globalization, JacobianStructure, ModelError, NonlinearOptions,
    NonlinearStats, NonlinearSystem,
};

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

/// `arkode/C_serial/ark_analytic_nonlin.out`: (t, u) printed with `%10.6f`.
pub const ANALYTIC_NONLIN_OUTPUT: [(f64, f64); 10] = [
    (1.0, 0.916291),
    (2.0, 1.609437),
    (3.0, 2.140066),
    (4.0, 2.564949),
    (5.0, 2.917770),
    (6.0, 3.218876),
    (7.0, 3.481240),
    (8.0, 3.713572),
    (9.0, 3.921973),
    (10.0, 4.110874),
];
/// `ark_analytic_nonlin.out`: steps, step attempts, RHS evaluations, error-test failures.
pub const ANALYTIC_NONLIN_COUNTS: (u64, u64, u64, u64) = (82, 83, 417, 1);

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

/// `arkode/C_serial/ark_robertson.out`: (t, u, v, w) at t = 1e9, 2e9, …, 1e11 (printed
/// `%12.5e`: 6 significant digits). Upstream's output, from another build than Debian's
/// library: reproduced within the run's tolerances, not digit for digit (see
/// [`ARK_ROBERTSON_C_BUILD_OUTPUT`]).
pub const ARK_ROBERTSON_OUTPUT: [(f64, [f64; 3]); 100] = [
    (1.000e+09, [2.08324e-06, 8.34276e-12, 9.99998e-01]),
    (2.000e+09, [1.04164e-06, 4.17283e-12, 9.99999e-01]),
    (3.000e+09, [6.94437e-07, 2.78375e-12, 9.99999e-01]),
    (4.000e+09, [5.20830e-07, 2.05394e-12, 9.99999e-01]),
    (5.000e+09, [4.16667e-07, 1.66756e-12, 1.00000e+00]),
    (6.000e+09, [3.47220e-07, 1.38545e-12, 1.00000e+00]),
    (7.000e+09, [2.97617e-07, 1.17655e-12, 1.00000e+00]),
    (8.000e+09, [2.60409e-07, 1.02537e-12, 1.00000e+00]),
    (9.000e+09, [2.31480e-07, 9.41190e-13, 1.00000e+00]),
    (1.000e+10, [2.08335e-07, 8.36764e-13, 1.00000e+00]),
    (1.100e+10, [1.89395e-07, 7.64332e-13, 1.00000e+00]),
    (1.200e+10, [1.73606e-07, 6.70149e-13, 1.00000e+00]),
    (1.300e+10, [1.60258e-07, 6.41057e-13, 1.00000e+00]),
    (1.400e+10, [1.48808e-07, 6.17193e-13, 1.00000e+00]),
    (1.500e+10, [1.38890e-07, 5.48220e-13, 1.00000e+00]),
    (1.600e+10, [1.30203e-07, 4.86507e-13, 1.00000e+00]),
    (1.700e+10, [1.22547e-07, 4.67931e-13, 1.00000e+00]),
    (1.800e+10, [1.15742e-07, 4.70245e-13, 1.00000e+00]),
    (1.900e+10, [1.09647e-07, 4.55585e-13, 1.00000e+00]),
    (2.000e+10, [1.04167e-07, 4.24475e-13, 1.00000e+00]),
    (2.100e+10, [9.92072e-08, 3.90746e-13, 1.00000e+00]),
    (2.200e+10, [9.46966e-08, 3.68978e-13, 1.00000e+00]),
    (2.300e+10, [9.05806e-08, 3.58503e-13, 1.00000e+00]),
    (2.400e+10, [8.68057e-08, 3.53926e-13, 1.00000e+00]),
    (2.500e+10, [8.33309e-08, 3.44650e-13, 1.00000e+00]),
    (2.600e+10, [8.01259e-08, 3.30901e-13, 1.00000e+00]),
    (2.700e+10, [7.71607e-08, 3.13931e-13, 1.00000e+00]),
    (2.800e+10, [7.44057e-08, 2.95253e-13, 1.00000e+00]),
    (2.900e+10, [7.18388e-08, 2.78961e-13, 1.00000e+00]),
    (3.000e+10, [6.94438e-08, 2.67061e-13, 1.00000e+00]),
    (3.100e+10, [6.72046e-08, 2.60762e-13, 1.00000e+00]),
    (3.200e+10, [6.51052e-08, 2.61201e-13, 1.00000e+00]),
    (3.300e+10, [6.31308e-08, 2.61658e-13, 1.00000e+00]),
    (3.400e+10, [6.12720e-08, 2.57843e-13, 1.00000e+00]),
    (3.500e+10, [5.95204e-08, 2.50778e-13, 1.00000e+00]),
    (3.600e+10, [5.78677e-08, 2.41487e-13, 1.00000e+00]),
    (3.700e+10, [5.63054e-08, 2.30992e-13, 1.00000e+00]),
    (3.800e+10, [5.48254e-08, 2.20317e-13, 1.00000e+00]),
    (3.900e+10, [5.34196e-08, 2.10724e-13, 1.00000e+00]),
    (4.000e+10, [5.20833e-08, 2.03599e-13, 1.00000e+00]),
    (4.100e+10, [5.08123e-08, 1.98476e-13, 1.00000e+00]),
    (4.200e+10, [4.96023e-08, 1.94720e-13, 1.00000e+00]),
    (4.300e+10, [4.84493e-08, 1.91698e-13, 1.00000e+00]),
    (4.400e+10, [4.73490e-08, 1.88774e-13, 1.00000e+00]),
    (4.500e+10, [4.62972e-08, 1.85299e-13, 1.00000e+00]),
    (4.600e+10, [4.52907e-08, 1.78904e-13, 1.00000e+00]),
    (4.700e+10, [4.43271e-08, 1.74761e-13, 1.00000e+00]),
    (4.800e+10, [4.34036e-08, 1.75489e-13, 1.00000e+00]),
    (4.900e+10, [4.25178e-08, 1.67760e-13, 1.00000e+00]),
    (5.000e+10, [4.16674e-08, 1.68504e-13, 1.00000e+00]),
    (5.100e+10, [4.08503e-08, 1.72673e-13, 1.00000e+00]),
    (5.200e+10, [4.00645e-08, 1.71906e-13, 1.00000e+00]),
    (5.300e+10, [3.93085e-08, 1.67608e-13, 1.00000e+00]),
    (5.400e+10, [3.85807e-08, 1.61181e-13, 1.00000e+00]),
    (5.500e+10, [3.78794e-08, 1.54027e-13, 1.00000e+00]),
    (5.600e+10, [3.72030e-08, 1.47521e-13, 1.00000e+00]),
    (5.700e+10, [3.65500e-08, 1.42263e-13, 1.00000e+00]),
    (5.800e+10, [3.59194e-08, 1.38124e-13, 1.00000e+00]),
    (5.900e+10, [3.53102e-08, 1.34960e-13, 1.00000e+00]),
    (6.000e+10, [3.47215e-08, 1.32628e-13, 1.00000e+00]),
    (6.100e+10, [3.41523e-08, 1.30983e-13, 1.00000e+00]),
    (6.200e+10, [3.36017e-08, 1.29882e-13, 1.00000e+00]),
    (6.300e+10, [3.30688e-08, 1.29180e-13, 1.00000e+00]),
    (6.400e+10, [3.25525e-08, 1.28734e-13, 1.00000e+00]),
    (6.500e+10, [3.20519e-08, 1.28399e-13, 1.00000e+00]),
    (6.600e+10, [3.15661e-08, 1.28511e-13, 1.00000e+00]),
    (6.700e+10, [3.10945e-08, 1.29667e-13, 1.00000e+00]),
    (6.800e+10, [3.06366e-08, 1.31575e-13, 1.00000e+00]),
    (6.900e+10, [3.01919e-08, 1.33923e-13, 1.00000e+00]),
    (7.000e+10, [2.97600e-08, 1.36404e-13, 1.00000e+00]),
    (7.100e+10, [2.93405e-08, 1.38706e-13, 1.00000e+00]),
    (7.200e+10, [2.89328e-08, 1.40520e-13, 1.00000e+00]),
    (7.300e+10, [2.85365e-08, 1.41536e-13, 1.00000e+00]),
    (7.400e+10, [2.81511e-08, 1.41445e-13, 1.00000e+00]),
    (7.500e+10, [2.77762e-08, 1.39937e-13, 1.00000e+00]),
    (7.600e+10, [2.74113e-08, 1.36702e-13, 1.00000e+00]),
    (7.700e+10, [2.70559e-08, 1.31431e-13, 1.00000e+00]),
    (7.800e+10, [2.67096e-08, 1.23813e-13, 1.00000e+00]),
    (7.900e+10, [2.63719e-08, 1.13538e-13, 1.00000e+00]),
    (8.000e+10, [2.60423e-08, 1.00933e-13, 1.00000e+00]),
    (8.100e+10, [2.57208e-08, 9.31863e-14, 1.00000e+00]),
    (8.200e+10, [2.54071e-08, 9.21249e-14, 1.00000e+00]),
    (8.300e+10, [2.51010e-08, 9.73996e-14, 1.00000e+00]),
    (8.400e+10, [2.48022e-08, 1.03740e-13, 1.00000e+00]),
    (8.500e+10, [2.45104e-08, 1.01400e-13, 1.00000e+00]),
    (8.600e+10, [2.42254e-08, 9.65651e-14, 1.00000e+00]),
    (8.700e+10, [2.39469e-08, 9.61320e-14, 1.00000e+00]),
    (8.800e+10, [2.36747e-08, 9.68559e-14, 1.00000e+00]),
    (8.900e+10, [2.34087e-08, 9.44562e-14, 1.00000e+00]),
    (9.000e+10, [2.31485e-08, 9.00151e-14, 1.00000e+00]),
    (9.100e+10, [2.28941e-08, 8.46151e-14, 1.00000e+00]),
    (9.200e+10, [2.26453e-08, 7.93387e-14, 1.00000e+00]),
    (9.300e+10, [2.24018e-08, 7.52684e-14, 1.00000e+00]),
    (9.400e+10, [2.21635e-08, 7.34866e-14, 1.00000e+00]),
    (9.500e+10, [2.19303e-08, 7.50757e-14, 1.00000e+00]),
    (9.600e+10, [2.17019e-08, 8.11182e-14, 1.00000e+00]),
    (9.700e+10, [2.14781e-08, 9.01508e-14, 1.00000e+00]),
    (9.800e+10, [2.12589e-08, 9.22475e-14, 1.00000e+00]),
    (9.900e+10, [2.10442e-08, 8.92813e-14, 1.00000e+00]),
    (1.000e+11, [2.08338e-08, 8.47365e-14, 1.00000e+00]),
];
/// The same table as printed by `ark_robertson.c` compiled here (gcc, no flags beyond
/// `-O2`) and linked with Debian's `libsundials_arkode.so.5`: Debian's `.out` is upstream's,
/// from another build, and this problem (v ≈ 1e-12, below atol = 1e-11) is sensitive enough
/// to roundoff that the C example itself does not reproduce it here (see
/// [`ARK_ROBERTSON_OUTPUT`]). Regenerate with
/// `gcc -O2 ark_robertson.c -lsundials_arkode -lsundials_nvecserial -lsundials_sunmatrixdense
/// -lsundials_sunlinsoldense -lm && ./a.out`.
pub const ARK_ROBERTSON_C_BUILD_OUTPUT: [(f64, [f64; 3]); 100] = [
    (1.000e+09, [2.08322e-06, 8.35461e-12, 9.99998e-01]),
    (2.000e+09, [1.04163e-06, 4.15843e-12, 9.99999e-01]),
    (3.000e+09, [6.94419e-07, 2.79367e-12, 9.99999e-01]),
    (4.000e+09, [5.20829e-07, 2.09127e-12, 9.99999e-01]),
    (5.000e+09, [4.16657e-07, 1.68292e-12, 1.00000e+00]),
    (6.000e+09, [3.47222e-07, 1.39522e-12, 1.00000e+00]),
    (7.000e+09, [2.97621e-07, 1.19135e-12, 1.00000e+00]),
    (8.000e+09, [2.60418e-07, 1.04160e-12, 1.00000e+00]),
    (9.000e+09, [2.31482e-07, 9.19586e-13, 1.00000e+00]),
    (1.000e+10, [2.08334e-07, 8.31408e-13, 1.00000e+00]),
    (1.100e+10, [1.89389e-07, 7.54261e-13, 1.00000e+00]),
    (1.200e+10, [1.73612e-07, 7.00191e-13, 1.00000e+00]),
    (1.300e+10, [1.60256e-07, 6.37271e-13, 1.00000e+00]),
    (1.400e+10, [1.48811e-07, 5.99552e-13, 1.00000e+00]),
    (1.500e+10, [1.38890e-07, 5.63863e-13, 1.00000e+00]),
    (1.600e+10, [1.30209e-07, 5.19676e-13, 1.00000e+00]),
    (1.700e+10, [1.22548e-07, 4.97996e-13, 1.00000e+00]),
    (1.800e+10, [1.15740e-07, 4.65845e-13, 1.00000e+00]),
    (1.900e+10, [1.09650e-07, 4.39477e-13, 1.00000e+00]),
    (2.000e+10, [1.04166e-07, 4.26591e-13, 1.00000e+00]),
    (2.100e+10, [9.92073e-08, 3.97764e-13, 1.00000e+00]),
    (2.200e+10, [9.46978e-08, 3.79695e-13, 1.00000e+00]),
    (2.300e+10, [9.05805e-08, 3.62708e-13, 1.00000e+00]),
    (2.400e+10, [8.68057e-08, 3.38077e-13, 1.00000e+00]),
    (2.500e+10, [8.33337e-08, 3.25666e-13, 1.00000e+00]),
    (2.600e+10, [8.01288e-08, 3.25392e-13, 1.00000e+00]),
    (2.700e+10, [7.71607e-08, 3.16443e-13, 1.00000e+00]),
    (2.800e+10, [7.44054e-08, 2.99457e-13, 1.00000e+00]),
    (2.900e+10, [7.18388e-08, 2.82051e-13, 1.00000e+00]),
    (3.000e+10, [6.94419e-08, 2.67337e-13, 1.00000e+00]),
    (3.100e+10, [6.72009e-08, 2.55924e-13, 1.00000e+00]),
    (3.200e+10, [6.51019e-08, 2.48393e-13, 1.00000e+00]),
    (3.300e+10, [6.31313e-08, 2.45326e-13, 1.00000e+00]),
    (3.400e+10, [6.12752e-08, 2.46751e-13, 1.00000e+00]),
    (3.500e+10, [5.95236e-08, 2.43315e-13, 1.00000e+00]),
    (3.600e+10, [5.78694e-08, 2.34367e-13, 1.00000e+00]),
    (3.700e+10, [5.63054e-08, 2.23727e-13, 1.00000e+00]),
    (3.800e+10, [5.48245e-08, 2.15213e-13, 1.00000e+00]),
    (3.900e+10, [5.34195e-08, 2.12644e-13, 1.00000e+00]),
    (4.000e+10, [5.20840e-08, 2.09189e-13, 1.00000e+00]),
    (4.100e+10, [5.08137e-08, 2.00372e-13, 1.00000e+00]),
    (4.200e+10, [4.96038e-08, 2.04317e-13, 1.00000e+00]),
    (4.300e+10, [4.84502e-08, 1.99080e-13, 1.00000e+00]),
    (4.400e+10, [4.73490e-08, 1.84766e-13, 1.00000e+00]),
    (4.500e+10, [4.62965e-08, 1.78453e-13, 1.00000e+00]),
    (4.600e+10, [4.52898e-08, 1.79063e-13, 1.00000e+00]),
    (4.700e+10, [4.43262e-08, 1.81623e-13, 1.00000e+00]),
    (4.800e+10, [4.34030e-08, 1.81162e-13, 1.00000e+00]),
    (4.900e+10, [4.25175e-08, 1.72710e-13, 1.00000e+00]),
    (5.000e+10, [4.16671e-08, 1.60256e-13, 1.00000e+00]),
    (5.100e+10, [4.08499e-08, 1.57772e-13, 1.00000e+00]),
    (5.200e+10, [4.00642e-08, 1.60658e-13, 1.00000e+00]),
    (5.300e+10, [3.93084e-08, 1.63691e-13, 1.00000e+00]),
    (5.400e+10, [3.85806e-08, 1.61642e-13, 1.00000e+00]),
    (5.500e+10, [3.78792e-08, 1.49534e-13, 1.00000e+00]),
    (5.600e+10, [3.72028e-08, 1.41581e-13, 1.00000e+00]),
    (5.700e+10, [3.65501e-08, 1.42504e-13, 1.00000e+00]),
    (5.800e+10, [3.59200e-08, 1.43913e-13, 1.00000e+00]),
    (5.900e+10, [3.53111e-08, 1.41984e-13, 1.00000e+00]),
    (6.000e+10, [3.47226e-08, 1.38828e-13, 1.00000e+00]),
    (6.100e+10, [3.41534e-08, 1.36461e-13, 1.00000e+00]),
    (6.200e+10, [3.36024e-08, 1.34547e-13, 1.00000e+00]),
    (6.300e+10, [3.30688e-08, 1.32412e-13, 1.00000e+00]),
    (6.400e+10, [3.25520e-08, 1.30162e-13, 1.00000e+00]),
    (6.500e+10, [3.20512e-08, 1.27901e-13, 1.00000e+00]),
    (6.600e+10, [3.15656e-08, 1.25733e-13, 1.00000e+00]),
    (6.700e+10, [3.10947e-08, 1.23762e-13, 1.00000e+00]),
    (6.800e+10, [3.06375e-08, 1.22094e-13, 1.00000e+00]),
    (6.900e+10, [3.01936e-08, 1.20726e-13, 1.00000e+00]),
    (7.000e+10, [2.97621e-08, 1.17461e-13, 1.00000e+00]),
    (7.100e+10, [2.93426e-08, 1.11980e-13, 1.00000e+00]),
    (7.200e+10, [2.89348e-08, 1.05062e-13, 1.00000e+00]),
    (7.300e+10, [2.85381e-08, 9.74845e-14, 1.00000e+00]),
    (7.400e+10, [2.81523e-08, 9.00271e-14, 1.00000e+00]),
    (7.500e+10, [2.77770e-08, 8.34683e-14, 1.00000e+00]),
    (7.600e+10, [2.74116e-08, 7.85868e-14, 1.00000e+00]),
    (7.700e+10, [2.70558e-08, 7.61614e-14, 1.00000e+00]),
    (7.800e+10, [2.67092e-08, 7.69708e-14, 1.00000e+00]),
    (7.900e+10, [2.63714e-08, 8.17936e-14, 1.00000e+00]),
    (8.000e+10, [2.60420e-08, 9.14087e-14, 1.00000e+00]),
    (8.100e+10, [2.57205e-08, 1.06179e-13, 1.00000e+00]),
    (8.200e+10, [2.54068e-08, 1.14173e-13, 1.00000e+00]),
    (8.300e+10, [2.51007e-08, 1.12827e-13, 1.00000e+00]),
    (8.400e+10, [2.48019e-08, 1.06526e-13, 1.00000e+00]),
    (8.500e+10, [2.45101e-08, 9.96500e-14, 1.00000e+00]),
    (8.600e+10, [2.42251e-08, 9.59761e-14, 1.00000e+00]),
    (8.700e+10, [2.39467e-08, 9.32727e-14, 1.00000e+00]),
    (8.800e+10, [2.36745e-08, 9.11342e-14, 1.00000e+00]),
    (8.900e+10, [2.34085e-08, 9.02024e-14, 1.00000e+00]),
    (9.000e+10, [2.31484e-08, 9.11190e-14, 1.00000e+00]),
    (9.100e+10, [2.28940e-08, 9.23413e-14, 1.00000e+00]),
    (9.200e+10, [2.26452e-08, 8.91720e-14, 1.00000e+00]),
    (9.300e+10, [2.24017e-08, 8.83546e-14, 1.00000e+00]),
    (9.400e+10, [2.21634e-08, 9.22125e-14, 1.00000e+00]),
    (9.500e+10, [2.19301e-08, 9.17864e-14, 1.00000e+00]),
    (9.600e+10, [2.17016e-08, 8.75596e-14, 1.00000e+00]),
    (9.700e+10, [2.14779e-08, 8.24134e-14, 1.00000e+00]),
    (9.800e+10, [2.12587e-08, 7.93821e-14, 1.00000e+00]),
    (9.900e+10, [2.10439e-08, 7.80465e-14, 1.00000e+00]),
    (1.000e+11, [2.08335e-08, 7.79516e-14, 1.00000e+00]),
];
/// The final statistics of the C example built here (see [`ARK_ROBERTSON_C_BUILD_OUTPUT`]).
pub const ARK_ROBERTSON_C_BUILD_COUNTS: [(&str, u64); 11] = [
    ("Steps", 979),
    ("Step attempts", 1171),
    ("Error test fails", 186),
    ("NLS step fails", 6),
    ("Explicit RHS fn evals", 0),
    ("Implicit RHS fn evals", 33021),
    ("NLS iters", 27187),
    ("NLS fails", 51),
    ("LS setups", 528),
    ("Jac fn evals", 61),
    ("LS RHS fn evals", 0),
];
/// The C example built here: current time, initial and last step size.
pub const ARK_ROBERTSON_C_BUILD_TIMES: [(&str, f64); 3] = [
    ("Current time", 105539160516.6834),
    ("Initial step size", 1e-08),
    ("Last step size", 9422110325.490158),
];
/// `ark_robertson.out` final statistics, by the names it prints them under.
pub const ARK_ROBERTSON_COUNTS: [(&str, u64); 11] = [
    ("Steps", 990),
    ("Step attempts", 1170),
    ("Error test fails", 177),
    ("NLS step fails", 3),
    ("Explicit RHS fn evals", 0),
    ("Implicit RHS fn evals", 33161),
    ("NLS iters", 27313),
    ("NLS fails", 46),
    ("LS setups", 517),
    ("Jac fn evals", 56),
    ("LS RHS fn evals", 0),
];
/// `ark_robertson.out`: current time, initial and last step size (printed `%.16g`).
pub const ARK_ROBERTSON_TIMES: [(&str, f64); 3] = [
    ("Current time", 100509725868.0247),
    ("Initial step size", 1e-08),
    ("Last step size", 4072648616.470474),
];

/// The statistics of a run by the names `ark_robertson.out` prints (see
/// [`ARK_ROBERTSON_COUNTS`]).
pub fn ark_robertson_counts(s: &SolverStats) -> [(&'static str, u64); 11] {
    [
        ("Steps", s.steps),
        ("Step attempts", s.step_attempts),
        ("Error test fails", s.err_test_fails),
        ("NLS step fails", s.nonlin_step_fails),
        ("Explicit RHS fn evals", s.rhs_evals - s.rhs_evals_implicit),
        ("Implicit RHS fn evals", s.rhs_evals_implicit),
        ("NLS iters", s.nonlin_iters),
        ("NLS fails", s.nonlin_conv_fails),
        ("LS setups", s.lin_setups),
        ("Jac fn evals", s.jac_evals),
        ("LS RHS fn evals", s.rhs_evals_jacobian),
    ]
}

/// The times of a run as [`ARK_ROBERTSON_TIMES`] names them.
pub fn ark_robertson_times(s: &SolverStats) -> [(&'static str, f64); 3] {
    [
        ("Current time", s.current_time),
        ("Initial step size", s.initial_step),
        ("Last step size", s.last_step),
    ]
}

/// The settings of `ark_robertson.c`: ARKStep's default implicit table (SDIRK 5(3)4 for
/// order 4), rtol 1e-4, atol 1e-11, h0 = 1e-8, up to 20 error-test failures and 8 Newton
/// iterations per stage, Newton coefficient 1e-7, the maximum-order predictor, 100,000 steps.
pub fn ark_robertson_options() -> SolverOptions {
    SolverOptions {
        initial_step: Some(1.0e-4 * 1.0e-4),
        max_steps: 100_000,
        implicit: ImplicitOptions {
            max_err_test_fails: Some(20),
            max_nonlin_iters: Some(8),
            nonlin_conv_coef: Some(1.0e-7),
            predictor: Some(1),
            ..ImplicitOptions::default()
        },
        ..SolverOptions::new(Method::Dirk(DirkTable::Sdirk534), 1.0e-4, 1.0e-11)
    }
}

/// `ark_robertson`: ARKStep DIRK, dense Newton with the user Jacobian, no roots.
pub fn run_ark_robertson() -> Result<Solution, SolverError> {
    let times: Vec<f64> = ARK_ROBERTSON_OUTPUT.iter().map(|g| g.0).collect();
    solve(
        &mut RobertsonNoRoots,
        0.0,
        &[1.0, 0.0, 0.0],
        &times,
        &ark_robertson_options(),
    )
}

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

/// `ark_analytic_nonlin`: ERKStep with ARKODE's default table, rtol 1e-6, atol 1e-10.
pub fn run_analytic_nonlin() -> Result<Solution, SolverError> {
    let times: Vec<f64> = ANALYTIC_NONLIN_OUTPUT.iter().map(|g| g.0).collect();
    let options = SolverOptions {
        max_steps: 500,
        ..SolverOptions::new(Method::Erk(ErkTable::ArkodeDefault), 1.0e-6, 1.0e-10)
    };
    solve(&mut AnalyticNonlinear, 0.0, &[0.0], &times, &options)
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

/// Whether `value` prints as `printed` with C's `%.{decimals}f` (fixed decimals).
pub fn prints_fixed(value: f64, printed: f64, decimals: usize) -> bool {
    format!("{value:.decimals$}") == format!("{printed:.decimals$}")
}

/// Whether `value` rounds to `printed` at `digits` significant digits (half a unit of the
/// last printed digit, with a hair of slack for the decimal conversion).
pub fn agrees_to_printed_digits(value: f64, printed: f64, digits: i32) -> bool {
    let scale = if printed == 0.0 { 1.0 } else { printed.abs() };
    let unit = 10f64.powi((scale.log10().floor() as i32) - (digits - 1));
    (value - printed).abs() <= 0.5 * unit * 1.000_001
}

/// Whether `value` prints as `printed` does with `digits` significant digits (C's `%.{digits}g`
/// rounding of the exact binary value), for numbers printed to the last bits of a double,
/// where [`agrees_to_printed_digits`]'s half unit is finer than the spacing of doubles.
pub fn prints_as(value: f64, printed: f64, digits: usize) -> bool {
    let p = digits.saturating_sub(1);
    format!("{value:.p$e}") == format!("{printed:.p$e}")
}

/// Max norm of a vector.
pub fn max_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}
