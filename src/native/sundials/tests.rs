//! Unit tests of the FFI layer's own error paths: constructors that SUNDIALS rejects part-way
//! (everything freed, in order) and trampolines given objects they cannot use (an error with
//! a cause, never a panic across C or an abort).

use super::arkstep::{dirk_id, imex_ids, ArkSession};
use super::cvode::CvodeSession;
use super::erkstep::ErkSession;
use super::kinsol::KinsolSession;
use super::live_objects;
use super::owners::{Context, Matrix, UserData, Vector};
use super::raw;
use super::trampolines::{self, CallbackData};
use crate::solver::goldens::KinLaplace;
use crate::solver::problems::Robertson;
use crate::solver::{DirkTable, ErkTable, ImexTable, JacobianStructure, Method, SolverError};
use crate::solver::{NonlinearOptions, SolverOptions, Tolerance};
use std::ffi::{c_int, c_void};
use std::ptr;
use sundials_sys as sys;

const Y0: [f64; 3] = [1.0, 0.0, 0.0];

/// Robertson (Jacobian, two roots) with per-component tolerances, so that every owner exists.
fn options(method: Method) -> SolverOptions {
    SolverOptions {
        atol: Tolerance::PerComponent(vec![1e-8, 1e-14, 1e-6]),
        ..SolverOptions::new(method, 1e-4, 0.0)
    }
}

fn assert_rejected(err: SolverError, function: &str, flag_name: &str) {
    match &err {
        SolverError::Sundials {
            function: f,
            flag_name: n,
            message,
            ..
        } => {
            assert_eq!((*f, n.as_str()), (function, flag_name), "{err}");
            assert!(message.is_some(), "SUNDIALS's message is kept: {err}");
        }
        other => panic!("expected {function} to be rejected, got {other:?}"),
    }
}

#[test]
fn constructors_rejected_part_way_free_everything() {
    let before = live_objects();
    // Options that SolverOptions::validate would refuse, passed straight to the sessions so
    // that SUNDIALS rejects them: after the linear solver is attached (max order, stability
    // limit detection with Adams) and before (a negative tolerance).
    let cases = [
        (
            SolverOptions {
                max_order: Some(9),
                ..options(Method::Bdf)
            },
            "CVodeSetMaxOrd",
        ),
        (
            SolverOptions {
                stability_limit_detection: true,
                ..options(Method::Adams)
            },
            "CVodeSetStabLimDet",
        ),
        (
            SolverOptions {
                atol: Tolerance::PerComponent(vec![1e-8, -1.0, 1e-6]),
                ..options(Method::Bdf)
            },
            "CVodeSVtolerances",
        ),
    ];
    for (opts, function) in cases {
        let err = CvodeSession::new(&mut Robertson, shape(), 0.0, &Y0, &opts).unwrap_err();
        assert_rejected(err, function, "CV_ILL_INPUT");
        assert_eq!(live_objects(), before, "after {function}");
    }
    let opts = SolverOptions {
        atol: Tolerance::PerComponent(vec![1e-8, -1.0, 1e-6]),
        ..options(Method::Erk(ErkTable::DormandPrince))
    };
    let err = ErkSession::new(
        &mut Robertson,
        shape(),
        0.0,
        &Y0,
        &opts,
        ErkTable::DormandPrince,
    )
    .unwrap_err();
    assert_rejected(err, "ERKStepSVtolerances", "ARK_ILL_INPUT");
    assert_eq!(live_objects(), before);
    let dirk = Method::Dirk(DirkTable::Kvaerno745);
    let opts = SolverOptions {
        atol: Tolerance::PerComponent(vec![1e-8, -1.0, 1e-6]),
        ..options(dirk)
    };
    let err = ArkSession::new(&mut Robertson, shape(), 0.0, &Y0, &opts).unwrap_err();
    assert_rejected(err, "ARKStepSVtolerances", "ARK_ILL_INPUT");
    assert_eq!(live_objects(), before);
    // And the sessions that succeed free as much.
    drop(CvodeSession::new(&mut Robertson, shape(), 0.0, &Y0, &options(Method::Bdf)).unwrap());
    drop(ArkSession::new(&mut Robertson, shape(), 0.0, &Y0, &options(dirk)).unwrap());
    assert_eq!(live_objects(), before);
}

#[test]
fn kinsol_sessions_rejected_part_way_free_everything() {
    let before = live_objects();
    let u0 = vec![0.0; 31 * 31];
    // Options that NonlinearOptions::validate would refuse, passed straight to the session so
    // that KINSOL rejects them: before the linear solver is attached (a negative tolerance)
    // and after (a negative largest step), with user scales and constraints so that every
    // owner exists.
    let scaled = NonlinearOptions {
        u_scale: Some(vec![1.0; u0.len()]),
        f_scale: Some(vec![2.0; u0.len()]),
        constraints: Some(vec![0.0; u0.len()]),
        ..NonlinearOptions::default()
    };
    let cases = [
        (
            NonlinearOptions {
                ftol: -1.0,
                ..scaled.clone()
            },
            "KINSetFuncNormTol",
        ),
        (
            NonlinearOptions {
                max_newton_step: Some(-1.0),
                ..scaled.clone()
            },
            "KINSetMaxNewtonStep",
        ),
    ];
    // KINSOL's setters report through KINProcessError(NULL, …), which prints to stderr and
    // skips the registered handler: there is no message to keep (validate() refuses these).
    for (opts, function) in cases {
        let err = KinsolSession::new(&mut KinLaplace, &u0, &opts).unwrap_err();
        assert!(
            matches!(&err, SolverError::Sundials { function: f, flag_name, .. }
                if *f == function && flag_name == "KIN_ILL_INPUT"),
            "expected {function} to be rejected, got {err:?}"
        );
        assert_eq!(live_objects(), before, "after {function}");
    }
    // A session that solves frees as much, and so does one dropped before solving.
    let mut model = KinLaplace;
    let mut s = KinsolSession::new(&mut model, &u0, &scaled).unwrap();
    assert!(s.solve(crate::solver::Globalization::LineSearch).is_ok());
    assert!(s.stats().unwrap().iterations > 0);
    drop(s);
    drop(KinsolSession::new(&mut KinLaplace, &u0, &scaled).unwrap());
    assert_eq!(live_objects(), before);
}

/// Stages, embedding order and order of ARKODE's built-in table `id` (DIRK or ERK).
fn loaded_table(id: c_int, dirk: bool) -> (c_int, c_int, c_int) {
    // SAFETY: the loaders return a new copy of a built-in table (or NULL), which we read and
    // free exactly once with the table's own destructor.
    unsafe {
        let b = if dirk {
            raw::ARKodeButcherTable_LoadDIRK(id)
        } else {
            raw::ARKodeButcherTable_LoadERK(id)
        };
        assert!(!b.is_null(), "table {id}");
        let shape = ((*b).stages, (*b).p, (*b).q);
        raw::ARKodeButcherTable_Free(b);
        shape
    }
}

#[test]
fn dirk_tables_are_numbered_as_arkode_numbers_them() {
    for &table in DirkTable::ALL {
        let (s, p, q) = table.stages_and_orders();
        let expected = (s as c_int, p as c_int, q as c_int);
        let id = dirk_id(table).unwrap();
        assert_eq!(loaded_table(id, true), expected, "{}", table.name());
        assert_eq!(DirkTable::from_name(table.name()), Some(table));
    }
    let last = DirkTable::ALL[DirkTable::ALL.len() - 1];
    assert_eq!(dirk_id(last).unwrap(), raw::ARKODE_MAX_DIRK_NUM);
    assert_eq!(DirkTable::from_name("ARKODE_NO_SUCH_TABLE"), None);
    for &pair in ImexTable::ALL {
        let shape = pair.implicit().stages_and_orders();
        let (dirk, erk) = imex_ids(pair).unwrap();
        assert_eq!(dirk, dirk_id(pair.implicit()).unwrap());
        let (s, p, q) = shape;
        assert_eq!(
            loaded_table(erk, false),
            (s as c_int, p as c_int, q as c_int)
        );
    }
}

/// Robertson's shape, as `solve` reads it.
fn shape() -> crate::solver::Shape {
    crate::solver::Shape::of(&mut Robertson)
}

/// A trampoline call given the user-data pointer.
type Trampoline<'a> = dyn Fn(*mut c_void) -> c_int + 'a;

/// Calls a trampoline on Robertson's callback data and returns its code and recorded cause.
fn call_with_data(call: impl FnOnce(*mut c_void) -> c_int) -> (c_int, Option<String>) {
    let mut model = Robertson;
    let mut data = UserData::new(CallbackData::new(&mut model));
    let code = call(data.as_ptr());
    let cause = data.get().failure.take().map(|f| f.cause);
    (code, cause)
}

#[test]
fn trampolines_refuse_objects_they_cannot_use_with_a_cause() {
    let before = live_objects();
    let ctx = Context::new().unwrap();
    let y = Vector::from_slice(&ctx, &Y0).unwrap();
    let short = Vector::from_slice(&ctx, &[1.0, 2.0]).unwrap();
    let small = Matrix::new(&ctx, 2, JacobianStructure::Dense).unwrap();
    let (yp, sp, mp) = (y.as_ptr(), short.as_ptr(), small.as_ptr());
    let null = ptr::null_mut();
    // SAFETY (all calls below): the vectors and matrices are live owners above, the user
    // data is the live CallbackData of `call_with_data`, and nothing else uses them.
    let jac = |m: sys::SUNMatrix, ud| unsafe {
        trampolines::jacobian(0.0, yp, yp, m, ud, null, null, null)
    };
    let cases: [(&str, Box<Trampoline>); 5] = [
        ("2 × 2 dense", Box::new(|ud| jac(mp, ud))),
        (
            "no Jacobian matrix",
            Box::new(|ud| jac(ptr::null_mut(), ud)),
        ),
        (
            "neither dense nor band",
            Box::new(|ud| with_custom_matrix(&ctx, |m| jac(m, ud))),
        ),
        (
            "of length 2",
            Box::new(|ud| unsafe { trampolines::rhs(0.0, sp, yp, ud) }),
        ),
        (
            "no array",
            Box::new(|ud| unsafe { trampolines::roots(0.0, yp, ptr::null_mut(), ud) }),
        ),
    ];
    for (expected, call) in cases {
        let (code, cause) = call_with_data(call);
        assert_eq!(code, -1, "{expected}");
        let cause = cause.unwrap_or_else(|| panic!("no cause recorded for {expected}"));
        assert!(cause.contains(expected), "{expected}: {cause}");
    }
    // SAFETY: a NULL user_data reaches no data at all.
    assert_eq!(
        unsafe { trampolines::rhs(0.0, yp, yp, ptr::null_mut()) },
        -1
    );
    drop((y, short, small, ctx));
    assert_eq!(live_objects(), before);
}

#[test]
fn kinsol_trampolines_refuse_what_they_cannot_use_with_a_cause() {
    let before = live_objects();
    let ctx = Context::new().unwrap();
    let u = Vector::from_slice(&ctx, &vec![0.0; 31 * 31]).unwrap();
    let short = Vector::from_slice(&ctx, &[1.0, 2.0]).unwrap();
    let three = Vector::from_slice(&ctx, &Y0).unwrap();
    let (up, sp, tp) = (u.as_ptr(), short.as_ptr(), three.as_ptr());
    let null = ptr::null_mut();
    let mut model = KinLaplace;
    let mut data = UserData::new(CallbackData::new_nonlinear(&mut model));
    let ud = data.as_ptr();
    let mut check = |code: c_int, expected: &str| {
        assert_eq!(code, -1, "{expected}");
        let cause = data.get().failure.take().map(|f| f.cause);
        let cause = cause.unwrap_or_else(|| panic!("no cause recorded for {expected}"));
        assert!(cause.contains(expected), "{expected}: {cause}");
    };
    // SAFETY (the three calls below): the vectors are live owners above, the user data is
    // live callback data (of a nonlinear system, or of an ODE system in `call_with_data`),
    // and nothing else uses them.
    check(
        unsafe { trampolines::nonlinear_residual(sp, up, ud) },
        "of length 2",
    );
    check(
        unsafe { trampolines::nonlinear_jacobian(up, up, ptr::null_mut(), ud, null, null) },
        "no Jacobian matrix",
    );
    let (code, cause) = call_with_data(|ud| unsafe { trampolines::nonlinear_residual(tp, tp, ud) });
    assert_eq!(code, -1);
    assert!(cause.is_some_and(|c| c.contains("another kind of system")));
    drop(data);
    drop((u, short, three, ctx));
    assert_eq!(live_objects(), before);
}

/// Runs `f` on an empty matrix of a custom type (neither dense nor band).
fn with_custom_matrix(ctx: &Context, f: impl FnOnce(sys::SUNMatrix) -> i32) -> i32 {
    unsafe extern "C" fn custom_id(_: sys::SUNMatrix) -> sys::SUNMatrix_ID {
        sys::SUNMatrix_ID_SUNMATRIX_CUSTOM
    }
    // SAFETY: SUNMatNewEmpty returns a matrix with a zeroed operations table (or NULL); we
    // set only `getid`, the one operation the trampoline calls, and free it with
    // SUNMatFreeEmpty, its own destructor.
    unsafe {
        let m = sys::SUNMatNewEmpty(ctx.as_ptr());
        assert!(!m.is_null());
        (*(*m).ops).getid = Some(custom_id);
        let code = f(m);
        sys::SUNMatFreeEmpty(m);
        code
    }
}

/// Every replaced vector operation against Debian's serial one, bit for bit: all of
/// `N_VLinearSum`'s special cases (±1, a = ±b, in place), with aliasing, signed zeros, NaN
/// and infinities in the data.
#[test]
fn compiled_vector_operations_equal_debians_bit_for_bit() {
    let ctx = Context::new().unwrap();
    let n = 37;
    let data = |seed: f64| -> Vec<f64> {
        (0..n)
            .map(|i| match i {
                3 => 0.0,
                4 => -0.0,
                5 => 1e-310,
                6 => -7.5e300,
                _ => ((i as f64 + seed) * 0.737).sin() * 10f64.powi(i % 7 - 3),
            })
            .collect()
    };
    // Ours (installed by Vector::from_slice) and Debian's (a plain N_VNew_Serial), same data.
    let ours = |v: &[f64]| Vector::from_slice(&ctx, v).unwrap();
    let plain = |v: &[f64]| {
        let o = Vector::from_slice(&ctx, v).unwrap();
        // SAFETY: a live serial vector; restoring Debian's operations in its own table.
        unsafe {
            let ops = (*o.as_ptr()).ops;
            (*ops).nvlinearsum = Some(sys::N_VLinearSum_Serial);
            (*ops).nvconst = Some(sys::N_VConst_Serial);
            (*ops).nvprod = Some(sys::N_VProd_Serial);
            (*ops).nvdiv = Some(sys::N_VDiv_Serial);
            (*ops).nvscale = Some(sys::N_VScale_Serial);
            (*ops).nvabs = Some(sys::N_VAbs_Serial);
            (*ops).nvinv = Some(sys::N_VInv_Serial);
            (*ops).nvaddconst = Some(sys::N_VAddConst_Serial);
            (*ops).nvdotprod = Some(sys::N_VDotProd_Serial);
            (*ops).nvmaxnorm = Some(sys::N_VMaxNorm_Serial);
            (*ops).nvwrmsnorm = Some(sys::N_VWrmsNorm_Serial);
            (*ops).nvwrmsnormmask = Some(sys::N_VWrmsNormMask_Serial);
            (*ops).nvmin = Some(sys::N_VMin_Serial);
            (*ops).nvcompare = Some(sys::N_VCompare_Serial);
            (*ops).nvinvtest = Some(sys::N_VInvTest_Serial);
        }
        o
    };
    let bits = |v: &Vector| v.as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (x0, y0, w0) = (data(0.0), data(1.3), data(2.9));
    let coefficients = [1.0, -1.0, 0.0, 2.5, -2.5, 0.3, 1e-300];
    for &a in &coefficients {
        for &b in &coefficients {
            // z distinct, z = y, z = x, and x = y = z.
            for alias in 0..4 {
                let run = |make: &dyn Fn(&[f64]) -> Vector| {
                    let (x, y, z) = (make(&x0), make(&y0), make(&w0));
                    let (px, py, pz) = match alias {
                        0 => (x.as_ptr(), y.as_ptr(), z.as_ptr()),
                        1 => (x.as_ptr(), y.as_ptr(), y.as_ptr()),
                        2 => (x.as_ptr(), y.as_ptr(), x.as_ptr()),
                        _ => (x.as_ptr(), x.as_ptr(), x.as_ptr()),
                    };
                    // SAFETY: live serial vectors of one length (aliasing allowed by SUNDIALS).
                    unsafe { sys::N_VLinearSum(a, px, b, py, pz) };
                    [bits(&x), bits(&y), bits(&z)]
                };
                assert_eq!(
                    run(&ours),
                    run(&plain),
                    "N_VLinearSum a {a} b {b} alias {alias}"
                );
            }
        }
        for alias in [false, true] {
            let run = |make: &dyn Fn(&[f64]) -> Vector| {
                let (x, z) = (make(&x0), make(&w0));
                let pz = if alias { x.as_ptr() } else { z.as_ptr() };
                // SAFETY: as above.
                unsafe {
                    sys::N_VScale(a, x.as_ptr(), pz);
                    sys::N_VAddConst(x.as_ptr(), a, z.as_ptr());
                }
                [bits(&x), bits(&z)]
            };
            assert_eq!(
                run(&ours),
                run(&plain),
                "N_VScale/N_VAddConst c {a} alias {alias}"
            );
        }
    }
    // The others, each on fresh vectors.
    let run = |make: &dyn Fn(&[f64]) -> Vector| {
        let (x, y, w, z) = (make(&x0), make(&y0), make(&w0), make(&w0));
        let mask: Vec<f64> = (0..n).map(|i| if i % 3 == 0 { 0.0 } else { 1.0 }).collect();
        let id = make(&mask);
        let mut out = Vec::new();
        // SAFETY: live serial vectors of one length.
        unsafe {
            let (px, py, pw, pz) = (x.as_ptr(), y.as_ptr(), w.as_ptr(), z.as_ptr());
            let scalars = [
                sys::N_VDotProd(px, py),
                sys::N_VMaxNorm(px),
                sys::N_VWrmsNorm(px, pw),
                sys::N_VWrmsNormMask(px, pw, id.as_ptr()),
                sys::N_VMin(px),
                f64::from(sys::N_VInvTest(px, pz)),
            ];
            out.extend(scalars.iter().map(|s| vec![s.to_bits()]));
            out.push(bits(&z));
            sys::N_VProd(px, py, pz);
            out.push(bits(&z));
            sys::N_VDiv(px, py, pz);
            out.push(bits(&z));
            sys::N_VAbs(px, pz);
            out.push(bits(&z));
            sys::N_VInv(px, pz);
            out.push(bits(&z));
            sys::N_VCompare(0.01, px, pz);
            out.push(bits(&z));
            sys::N_VConst(-3.25, pz);
            out.push(bits(&z));
        }
        out
    };
    assert_eq!(run(&ours), run(&plain));
}

/// The compiled dense LU and solve against Debian's `SUNDlsMat_denseGETRF`/`GETRS`, bit for
/// bit: random matrices of several orders (pivoting on every column), zeros that skip column
/// updates, and a singular matrix (the same 1-based failing column).
#[test]
fn compiled_dense_lu_equals_debians_bit_for_bit() {
    use super::dense_lu::{getrf, getrs};
    for n in [1usize, 2, 7, 31] {
        for singular in [false, true] {
            let mut a: Vec<f64> = (0..n * n)
                .map(|k| {
                    let v = ((k as f64) * 0.618 + 0.3).sin() * 3.0;
                    if k % 5 == 3 {
                        0.0
                    } else {
                        v
                    }
                })
                .collect();
            if singular && n > 1 {
                // Column 1 zero: a zero pivot at column 2 (1-based).
                for i in 0..n {
                    a[n + i] = 0.0;
                }
            }
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 1.7).cos()).collect();
            let (mut a1, mut a2) = (a.clone(), a.clone());
            let (mut p1, mut p2) = (vec![0; n], vec![0; n]);
            let (mut b1, mut b2) = (b.clone(), b.clone());
            let mut cols: Vec<*mut f64> = (0..n).map(|j| a2[j * n..].as_mut_ptr()).collect();
            // SAFETY: a1/a2 hold n × n values (column pointers into a2), p n pivots, b n values.
            let (f1, f2) = unsafe {
                let f1 = getrf(a1.as_mut_ptr(), n, n, p1.as_mut_ptr());
                let f2 = sys::SUNDlsMat_denseGETRF(
                    cols.as_mut_ptr(),
                    n as sys::sunindextype,
                    n as sys::sunindextype,
                    p2.as_mut_ptr(),
                );
                if f1 == 0 {
                    getrs(a1.as_ptr(), n, p1.as_ptr(), b1.as_mut_ptr());
                    sys::SUNDlsMat_denseGETRS(
                        cols.as_mut_ptr(),
                        n as sys::sunindextype,
                        p2.as_mut_ptr(),
                        b2.as_mut_ptr(),
                    );
                }
                (f1, f2)
            };
            assert_eq!(f1 as sys::sunindextype, f2, "n {n} singular {singular}");
            assert_eq!(if singular && n > 1 { 2 } else { 0 }, f1, "n {n}");
            assert_eq!(p1, p2, "n {n} pivots");
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a1), bits(&a2), "n {n} factors");
            assert_eq!(bits(&b1), bits(&b2), "n {n} solution");
        }
    }
}

#[test]
fn avx_dot_kernel_is_bit_for_bit_the_portable_one() {
    use crate::native::simd::{dots4_lanes, dots4_lanes_portable};
    #[cfg(target_arch = "x86_64")]
    if !std::arch::is_x86_feature_detected!("avx") {
        eprintln!("no AVX here: the fast kernel is the portable one, compared with itself");
    }
    // Values spread over many magnitudes, so any change of order or a fused multiply–add
    // would change some rounding.
    let v = |seed: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| (i as f64 * 0.618 + seed).sin() * 10f64.powi((i % 13) as i32 - 6))
            .collect()
    };
    for n in [0, 3, 4, 5, 8, 61, 900] {
        let a = v(0.1, n);
        let bs: Vec<Vec<f64>> = (0..4).map(|k| v(1.0 + k as f64, n + 2)).collect();
        let b = [&bs[0][..], &bs[1][..], &bs[2][..], &bs[3][..]];
        let whole = n - n % 4;
        let fast = dots4_lanes(&a, b);
        let plain = dots4_lanes_portable(&a[..whole], b.map(|y| &y[..whole]));
        for k in 0..4 {
            for l in 0..4 {
                assert_eq!(
                    fast[k][l].to_bits(),
                    plain[k][l].to_bits(),
                    "n {n}, {k}, {l}"
                );
            }
            let want: f64 = (0..whole).map(|i| a[i] * b[k][i]).sum();
            let got: f64 = fast[k].iter().sum();
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-300) + 1e-300,
                "n {n}"
            );
        }
    }
}

/// The compiled dense setup makes sunlinsol_dense.c's check: a matrix that is not dense is
/// refused with `SUNLS_ILL_INPUT` (also its last flag), before anything reads its content;
/// a dense one is still factored.
#[test]
fn dense_setup_refuses_a_matrix_that_is_not_dense() {
    use super::owners::LinearSolver;
    let before = live_objects();
    let ctx = Context::new().unwrap();
    let y = Vector::from_slice(&ctx, &Y0).unwrap();
    let a = Matrix::new(&ctx, 3, JacobianStructure::Dense).unwrap();
    let ls = LinearSolver::new(&ctx, &y, &a, JacobianStructure::Dense).unwrap();
    // SAFETY: `ls` is a live dense solver with the compiled setup installed; the custom
    // matrix is live during the call.
    let code = with_custom_matrix(&ctx, |m| unsafe { sys::SUNLinSolSetup(ls.as_ptr(), m) });
    assert_eq!(code, sys::SUNLS_ILL_INPUT);
    // SAFETY: a live solver.
    let last = unsafe { sys::SUNLinSolLastFlag(ls.as_ptr()) };
    assert_eq!(last, sys::SUNLS_ILL_INPUT as sys::sunindextype);
    // SAFETY: `a` is the live 3 × 3 dense matrix the solver was made for; its data holds 9
    // values.
    let code = unsafe {
        let data = sys::SUNDenseMatrix_Data(a.as_ptr());
        for j in 0..3 {
            *data.add(4 * j) = 2.0;
        }
        sys::SUNLinSolSetup(ls.as_ptr(), a.as_ptr())
    };
    assert_eq!(code, sys::SUNLS_SUCCESS as c_int);
    drop((ls, a, y, ctx));
    assert_eq!(live_objects(), before);
}

/// The compiled `N_VMin` of a vector of no components reads nothing (its data pointer is
/// NULL) and returns `f64::MAX`, SUNDIALS's `BIG_REAL`; with components, their minimum.
#[test]
fn min_of_an_empty_vector_reads_nothing() {
    let ctx = Context::new().unwrap();
    // SAFETY: N_VNew_Serial makes a serial vector of length 0 (no data array) or NULL; the
    // compiled operations are installed on its own table, it is destroyed once.
    unsafe {
        let v = sys::N_VNew_Serial(0, ctx.as_ptr());
        assert!(!v.is_null());
        super::vector_ops::install(v);
        assert!(sys::N_VGetArrayPointer(v).is_null());
        assert_eq!(sys::N_VMin(v), f64::MAX);
        sys::N_VDestroy(v);
    }
    let v = Vector::from_slice(&ctx, &[3.0, -2.0, 5.0]).unwrap();
    // SAFETY: a live vector of 3 components.
    assert_eq!(unsafe { sys::N_VMin(v.as_ptr()) }, -2.0);
}

/// ARKStep's initialisation runs under the error handler: a message it reports (here no
/// right-hand side at all) is kept in the error, as for every later call.
#[test]
fn arkstep_initialisation_messages_are_kept() {
    let before = live_objects();
    let dirk = Method::Dirk(DirkTable::Kvaerno745);
    let mut model = Robertson;
    let mut session = ArkSession::new(&mut model, shape(), 0.0, &Y0, &options(dirk)).unwrap();
    let err = session
        .init_with_error_handler(None, None, 0.0)
        .unwrap_err();
    assert_rejected(err, "ARKStepReInit", "ARK_ILL_INPUT");
    drop(session);
    assert_eq!(live_objects(), before);
}
