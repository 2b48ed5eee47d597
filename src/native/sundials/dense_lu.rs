//! Compiled replacements for the setup (LU factorisation) and solve of SUNDIALS's dense
//! direct linear solver (`SUNLinSol_Dense`).
//!
//! Like its vectors ([`super::vector_ops`]), Debian's SUNDIALS 6.4.1 builds its dense LU
//! (`SUNDlsMat_denseGETRF`/`GETRS`) without optimisation; on the elastic ribbon (N = 5,
//! M = 50, 112 states) it was 38 % of the Fig. 5.5 transit (perf). [`install`] replaces the
//! `setup` and `solve` entries of a `SUNLinSol_Dense` object's ops table with functions that
//! do exactly what `sunlinsol_dense.c` does — the same column-oriented partial-pivoting LU
//! (the first largest |pivot|, rows swapped across all columns, multipliers scaled by the
//! pivot's reciprocal, columns updated only where a(k, j) ≠ 0) and the same substitutions,
//! in the same order — on the solver's own content (its pivot array and last flag), so the
//! results are bit for bit SUNDIALS's (tests compare them with Debian's on random and
//! singular matrices; the goldens reproduce SUNDIALS's example outputs). The object, its
//! memory and every other operation stay SUNDIALS's.

use std::ffi::c_int;
use sundials_sys as sys;

/// Replaces `setup` and `solve` of the live `SUNLinSol_Dense` object `ls`.
///
/// # Safety
/// `ls` must be a live solver made by `SUNLinSol_Dense` whose ops table nobody else touches.
pub(super) unsafe fn install(ls: sys::SUNLinearSolver) {
    // SAFETY: caller.
    unsafe {
        let ops = (*ls).ops;
        (*ops).setup = Some(setup);
        (*ops).solve = Some(solve);
    }
}

/// The dense solver's content (`SUNLinearSolverContent_Dense`).
///
/// # Safety
/// `ls` must be a live `SUNLinSol_Dense` object.
unsafe fn content(ls: sys::SUNLinearSolver) -> *mut sys::_SUNLinearSolverContent_Dense {
    // SAFETY: caller: a dense solver's content is this struct.
    unsafe { (*ls).content.cast() }
}

/// The column-major data of the square dense matrix `a` and its order.
///
/// # Safety
/// `a` must be a live `SUNDenseMatrix`.
unsafe fn matrix(a: sys::SUNMatrix) -> (*mut f64, usize, usize) {
    // SAFETY: caller.
    unsafe {
        let m = usize::try_from(sys::SUNDenseMatrix_Rows(a)).unwrap_or(0);
        let n = usize::try_from(sys::SUNDenseMatrix_Columns(a)).unwrap_or(0);
        (sys::SUNDenseMatrix_Data(a), m, n)
    }
}

/// LU factorisation of the m × n column-major `a` in place, pivots into `p`: 0, or the
/// 1-based column of a zero pivot (`SUNDlsMat_denseGETRF`).
///
/// # Safety
/// `a` holds m × n values, `p` n.
pub(super) unsafe fn getrf(a: *mut f64, m: usize, n: usize, p: *mut sys::sunindextype) -> usize {
    // SAFETY: caller; every index below is < m or < n.
    unsafe {
        let at = |i: usize, j: usize| a.add(j * m + i);
        for k in 0..n {
            let mut l = k;
            for i in k + 1..m {
                if (*at(i, k)).abs() > (*at(l, k)).abs() {
                    l = i;
                }
            }
            *p.add(k) = l as sys::sunindextype;
            if *at(l, k) == 0.0 {
                return k + 1;
            }
            if l != k {
                for j in 0..n {
                    std::ptr::swap(at(l, j), at(k, j));
                }
            }
            let mult = 1.0 / *at(k, k);
            for i in k + 1..m {
                *at(i, k) *= mult;
            }
            for j in k + 1..n {
                let akj = *at(k, j);
                if akj != 0.0 {
                    for i in k + 1..m {
                        *at(i, j) -= akj * *at(i, k);
                    }
                }
            }
        }
        0
    }
}

/// Solves with the factors of [`getrf`] in place (`SUNDlsMat_denseGETRS`).
///
/// # Safety
/// `a` holds n × n values, `p` n pivots from `getrf`, `b` n values.
pub(super) unsafe fn getrs(a: *const f64, n: usize, p: *const sys::sunindextype, b: *mut f64) {
    // SAFETY: caller; every index below is < n.
    unsafe {
        let at = |i: usize, j: usize| *a.add(j * n + i);
        for k in 0..n {
            let pk = *p.add(k) as usize;
            if pk != k {
                std::ptr::swap(b.add(k), b.add(pk));
            }
        }
        for k in 0..n.saturating_sub(1) {
            let bk = *b.add(k);
            for i in k + 1..n {
                *b.add(i) -= at(i, k) * bk;
            }
        }
        for k in (1..n).rev() {
            *b.add(k) /= at(k, k);
            let bk = *b.add(k);
            for i in 0..k {
                *b.add(i) -= at(i, k) * bk;
            }
        }
        if n > 0 {
            *b /= at(0, 0);
        }
    }
}

/// `SUNLinSolSetup_Dense`: factors `a` in place.
unsafe extern "C" fn setup(ls: sys::SUNLinearSolver, a: sys::SUNMatrix) -> c_int {
    // SAFETY: SUNDIALS passes the dense solver this was installed on and its dense matrix.
    unsafe {
        if ls.is_null() || a.is_null() {
            return sys::SUNLS_MEM_NULL;
        }
        let c = content(ls);
        // sunlinsol_dense.c's check: only a dense matrix is factored (SUNDenseMatrix_Data
        // reads any other kind's content as a dense one's).
        if sys::SUNMatGetID(a) != sys::SUNMatrix_ID_SUNMATRIX_DENSE {
            (*c).last_flag = sys::SUNLS_ILL_INPUT as sys::sunindextype;
            return sys::SUNLS_ILL_INPUT;
        }
        let (data, m, n) = matrix(a);
        if data.is_null() || (*c).pivots.is_null() {
            (*c).last_flag = sys::SUNLS_MEM_FAIL as sys::sunindextype;
            return sys::SUNLS_MEM_FAIL;
        }
        let flag = getrf(data, m, n, (*c).pivots);
        (*c).last_flag = flag as sys::sunindextype;
        if flag > 0 {
            sys::SUNLS_LUFACT_FAIL as c_int
        } else {
            sys::SUNLS_SUCCESS as c_int
        }
    }
}

/// `SUNLinSolSolve_Dense`: x = A⁻¹ b with the factors in `a`.
unsafe extern "C" fn solve(
    ls: sys::SUNLinearSolver,
    a: sys::SUNMatrix,
    x: sys::N_Vector,
    b: sys::N_Vector,
    _tol: f64,
) -> c_int {
    // SAFETY: SUNDIALS passes the dense solver, its factored matrix and two serial vectors
    // of the matrix's order.
    unsafe {
        if ls.is_null() || a.is_null() || x.is_null() || b.is_null() {
            return sys::SUNLS_MEM_NULL;
        }
        let c = content(ls);
        // sunlinsol_dense.c solves with the matrix's row count.
        let (data, n, _) = matrix(a);
        sys::N_VScale(1.0, b, x);
        let xd = sys::N_VGetArrayPointer(x);
        if xd.is_null() || data.is_null() || (*c).pivots.is_null() {
            (*c).last_flag = sys::SUNLS_MEM_FAIL as sys::sunindextype;
            return sys::SUNLS_MEM_FAIL;
        }
        getrs(data, n, (*c).pivots, xd);
        (*c).last_flag = sys::SUNLS_SUCCESS as sys::sunindextype;
        sys::SUNLS_SUCCESS as c_int
    }
}
