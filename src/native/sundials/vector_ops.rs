//! Compiled replacements for the hot operations of SUNDIALS's serial `N_Vector`.
//!
//! Debian's `libsundials-dev` 6.4.1 ships its libraries built without optimisation: the
//! serial vector's kernels keep every loop variable on the stack (`objdump -d
//! libsundials_nvecserial.so` shows `-O0` code), and on the finite-element ribbon they were
//! 30 % of a run (perf: `N_VWSqrSumLocal_Serial` alone 15 %). SUNDIALS's vectors are an open
//! interface: each vector carries its own table of operations, and every vector an integrator
//! makes is an `N_VClone` of the state vector, which copies that table. [`install`] replaces
//! the entries of the plain operations in a new serial vector's table with the functions
//! below, which do exactly the same floating-point operations in the same order as
//! SUNDIALS's `nvector_serial.c` (including `N_VLinearSum`'s special cases for ±1 and a = ±b,
//! whose rounding differs from `a x + b y`), so results are bit for bit those of Debian's
//! library (tests in `super::tests` compare every operation and special case with
//! Debian's). The vector itself (content, clone, destroy, fused and array operations,
//! which stay disabled as in SUNDIALS's default) remains SUNDIALS's.

use std::ffi::c_int;
use sundials_sys as sys;

/// Replaces the plain operations of the live serial vector `v` (made by `N_VNew_Serial`).
///
/// # Safety
/// `v` must be a live serial `N_Vector` whose ops table nobody else is reading or writing.
pub(super) unsafe fn install(v: sys::N_Vector) {
    // SAFETY: caller: `v` and its ops table are live and ours.
    unsafe {
        let ops = (*v).ops;
        (*ops).nvlinearsum = Some(linear_sum);
        (*ops).nvconst = Some(constant);
        (*ops).nvprod = Some(prod);
        (*ops).nvdiv = Some(div);
        (*ops).nvscale = Some(scale);
        (*ops).nvabs = Some(abs);
        (*ops).nvinv = Some(inv);
        (*ops).nvaddconst = Some(add_const);
        (*ops).nvdotprod = Some(dot_prod);
        (*ops).nvmaxnorm = Some(max_norm);
        (*ops).nvwrmsnorm = Some(wrms_norm);
        (*ops).nvwrmsnormmask = Some(wrms_norm_mask);
        (*ops).nvmin = Some(min);
        (*ops).nvcompare = Some(compare);
        (*ops).nvinvtest = Some(inv_test);
    }
}

/// Data pointer and length of a serial vector.
///
/// # Safety
/// `v` must be a live serial `N_Vector` (SUNDIALS passes only those to these operations).
#[inline]
unsafe fn raw(v: sys::N_Vector) -> (*mut f64, usize) {
    // SAFETY: caller.
    unsafe {
        (
            sys::N_VGetArrayPointer_Serial(v),
            usize::try_from(sys::N_VGetLength_Serial(v)).unwrap_or(0),
        )
    }
}

// Every operation below: SUNDIALS passes live serial vectors of one length, possibly the
// same vector more than once (z = x, …). The loops go through raw pointers, reading an
// element before writing it, so aliasing is as in the C originals.

/// z = a x + b y, with `nvector_serial.c`'s cases.
unsafe extern "C" fn linear_sum(
    a: f64,
    x: sys::N_Vector,
    b: f64,
    y: sys::N_Vector,
    z: sys::N_Vector,
) {
    // SAFETY: see above.
    unsafe {
        let n = raw(x).1;
        if b == 1.0 && z == y {
            axpy(a, raw(x).0, raw(y).0, n);
        } else if a == 1.0 && z == x {
            axpy(b, raw(y).0, raw(x).0, n);
        } else if a == 1.0 && b == 1.0 {
            binary(x, y, z, |x, y| x + y);
        } else if a == 1.0 && b == -1.0 {
            binary(x, y, z, |x, y| x - y);
        } else if a == -1.0 && b == 1.0 {
            binary(x, y, z, |x, y| y - x);
        } else if a == 1.0 {
            binary(x, y, z, |x, y| (b * y) + x);
        } else if b == 1.0 {
            binary(x, y, z, |x, y| (a * x) + y);
        } else if a == -1.0 {
            binary(x, y, z, |x, y| (b * y) - x);
        } else if b == -1.0 {
            binary(x, y, z, |x, y| (a * x) - y);
        } else if a == b {
            binary(x, y, z, |x, y| a * (x + y));
        } else if a == -b {
            binary(x, y, z, |x, y| a * (x - y));
        } else {
            binary(x, y, z, |x, y| (a * x) + (b * y));
        }
    }
}

/// y += a x (`Vaxpy_Serial`).
///
/// # Safety
/// `x` and `y` point to `n` elements (possibly the same).
#[inline]
unsafe fn axpy(a: f64, x: *const f64, y: *mut f64, n: usize) {
    // SAFETY: caller.
    unsafe {
        if a == 1.0 {
            for i in 0..n {
                *y.add(i) += *x.add(i);
            }
        } else if a == -1.0 {
            for i in 0..n {
                *y.add(i) -= *x.add(i);
            }
        } else {
            for i in 0..n {
                *y.add(i) += a * *x.add(i);
            }
        }
    }
}

unsafe extern "C" fn constant(c: f64, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe {
        let (zd, n) = raw(z);
        for i in 0..n {
            *zd.add(i) = c;
        }
    }
}

/// z_i = f(x_i, y_i).
///
/// # Safety
/// Live serial vectors of one length.
#[inline]
unsafe fn binary(
    x: sys::N_Vector,
    y: sys::N_Vector,
    z: sys::N_Vector,
    f: impl Fn(f64, f64) -> f64,
) {
    // SAFETY: caller.
    unsafe {
        let (xd, n) = raw(x);
        let (yd, zd) = (raw(y).0, raw(z).0);
        for i in 0..n {
            *zd.add(i) = f(*xd.add(i), *yd.add(i));
        }
    }
}

/// z_i = f(x_i).
///
/// # Safety
/// Live serial vectors of one length.
#[inline]
unsafe fn unary(x: sys::N_Vector, z: sys::N_Vector, f: impl Fn(f64) -> f64) {
    // SAFETY: caller.
    unsafe {
        let (xd, n) = raw(x);
        let zd = raw(z).0;
        for i in 0..n {
            *zd.add(i) = f(*xd.add(i));
        }
    }
}

unsafe extern "C" fn prod(x: sys::N_Vector, y: sys::N_Vector, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe { binary(x, y, z, |x, y| x * y) }
}

unsafe extern "C" fn div(x: sys::N_Vector, y: sys::N_Vector, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe { binary(x, y, z, |x, y| x / y) }
}

/// z = c x (`N_VScale_Serial`: in place, copy, negation or product).
unsafe extern "C" fn scale(c: f64, x: sys::N_Vector, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe {
        if z == x {
            unary(x, x, |v| v * c);
        } else if c == 1.0 {
            unary(x, z, |v| v);
        } else if c == -1.0 {
            unary(x, z, |v| -v);
        } else {
            unary(x, z, |v| c * v);
        }
    }
}

unsafe extern "C" fn abs(x: sys::N_Vector, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe { unary(x, z, f64::abs) }
}

unsafe extern "C" fn inv(x: sys::N_Vector, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe { unary(x, z, |v| 1.0 / v) }
}

unsafe extern "C" fn add_const(x: sys::N_Vector, b: f64, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe { unary(x, z, |v| v + b) }
}

unsafe extern "C" fn dot_prod(x: sys::N_Vector, y: sys::N_Vector) -> f64 {
    // SAFETY: see above.
    unsafe {
        let (xd, n) = raw(x);
        let yd = raw(y).0;
        let mut sum = 0.0;
        for i in 0..n {
            sum += *xd.add(i) * *yd.add(i);
        }
        sum
    }
}

unsafe extern "C" fn max_norm(x: sys::N_Vector) -> f64 {
    // SAFETY: see above.
    unsafe {
        let (xd, n) = raw(x);
        let mut max = 0.0;
        for i in 0..n {
            let v = (*xd.add(i)).abs();
            if v > max {
                max = v;
            }
        }
        max
    }
}

/// √(Σ (x_i w_i)² / n), summed in order; with a mask, over `id_i > 0` only.
///
/// # Safety
/// Live serial vectors of one length.
#[inline]
unsafe fn wrms(x: sys::N_Vector, w: sys::N_Vector, id: Option<sys::N_Vector>) -> f64 {
    // SAFETY: caller.
    unsafe {
        let (xd, n) = raw(x);
        let wd = raw(w).0;
        let mut sum = 0.0;
        match id {
            None => {
                for i in 0..n {
                    let p = *xd.add(i) * *wd.add(i);
                    sum += p * p;
                }
            }
            Some(id) => {
                let idd = raw(id).0;
                for i in 0..n {
                    if *idd.add(i) > 0.0 {
                        let p = *xd.add(i) * *wd.add(i);
                        sum += p * p;
                    }
                }
            }
        }
        (sum / n as f64).sqrt()
    }
}

unsafe extern "C" fn wrms_norm(x: sys::N_Vector, w: sys::N_Vector) -> f64 {
    // SAFETY: see above.
    unsafe { wrms(x, w, None) }
}

unsafe extern "C" fn wrms_norm_mask(x: sys::N_Vector, w: sys::N_Vector, id: sys::N_Vector) -> f64 {
    // SAFETY: see above.
    unsafe { wrms(x, w, Some(id)) }
}

/// The smallest component; `f64::MAX` (SUNDIALS's `BIG_REAL`, as its parallel vector's
/// local minimum) for a vector of no components, whose data pointer may be NULL.
unsafe extern "C" fn min(x: sys::N_Vector) -> f64 {
    // SAFETY: see above; element 0 is read only when there is one.
    unsafe {
        let (xd, n) = raw(x);
        if n == 0 || xd.is_null() {
            return f64::MAX;
        }
        let mut m = *xd;
        for i in 1..n {
            let v = *xd.add(i);
            if v < m {
                m = v;
            }
        }
        m
    }
}

unsafe extern "C" fn compare(c: f64, x: sys::N_Vector, z: sys::N_Vector) {
    // SAFETY: see above.
    unsafe { unary(x, z, |v| if v.abs() >= c { 1.0 } else { 0.0 }) }
}

unsafe extern "C" fn inv_test(x: sys::N_Vector, z: sys::N_Vector) -> c_int {
    // SAFETY: see above.
    unsafe {
        let (xd, n) = raw(x);
        let zd = raw(z).0;
        let mut no_zero = 1;
        for i in 0..n {
            let v = *xd.add(i);
            if v == 0.0 {
                no_zero = 0;
            } else {
                *zd.add(i) = 1.0 / v;
            }
        }
        no_zero
    }
}
