//! Four dot products at once with AVX where the processor has it, for the elastic model's
//! structured Jacobian (`elastic::model::structured`: its column products and the mass
//! matrix's multi-column Cholesky solve: three quarters of a Jacobian's instructions before),
//! and the right-hand side's column streams (`axpy`, `axpy2_to`, `dot_pair`: the fields over
//! the quadrature points and the loads' projections, issue 21).
//!
//! Same arithmetic on every machine: each of the four lanes of a product accumulates its own
//! elements (lane l the elements 4i + l) by a separate multiply and add in the same order as
//! the portable code (no fused multiply–add), so the lane sums are bit for bit those of
//! [`dots4_lanes_portable`] (a test compares them). The build targets plain x86-64 (SSE2),
//! so AVX is chosen at run time.

/// Lane sums s[k][l] = Σ_i a[4i + l] b_k[4i + l] over the whole chunks of four of `a`.
///
/// # Panics
/// If a `b_k` is shorter than `a`'s whole chunks.
pub(crate) fn dots4_lanes(a: &[f64], b: [&[f64]; 4]) -> [[f64; 4]; 4] {
    let n = a.len() - a.len() % 4;
    let (a, b) = (&a[..n], b.map(|y| &y[..n]));
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX (checked just now); `a` and every `b_k` have length
        // n, a multiple of four (sliced above).
        return unsafe { dots4_lanes_avx(a, b) };
    }
    dots4_lanes_portable(a, b)
}

/// [`dots4_lanes`] in plain arithmetic (two-lane pairs, which LLVM keeps in SSE2 registers).
pub(crate) fn dots4_lanes_portable(a: &[f64], b: [&[f64]; 4]) -> [[f64; 4]; 4] {
    let mut lo = [[0.0f64; 2]; 4];
    let mut hi = [[0.0f64; 2]; 4];
    for i in 0..a.len() / 4 {
        let x: &[f64; 4] = a[4 * i..4 * i + 4].try_into().expect("a chunk of four");
        for k in 0..4 {
            let y: &[f64; 4] = b[k][4 * i..4 * i + 4].try_into().expect("a chunk of four");
            lo[k][0] += x[0] * y[0];
            lo[k][1] += x[1] * y[1];
            hi[k][0] += x[2] * y[2];
            hi[k][1] += x[3] * y[3];
        }
    }
    std::array::from_fn(|k| [lo[k][0], lo[k][1], hi[k][0], hi[k][1]])
}

/// # Safety
/// The processor must have AVX; `a.len()` must be a multiple of four and every `b_k` at
/// least as long.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn dots4_lanes_avx(a: &[f64], b: [&[f64]; 4]) -> [[f64; 4]; 4] {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm256_storeu_pd,
    };
    let n = a.len();
    debug_assert!(n.is_multiple_of(4) && b.iter().all(|y| y.len() >= n));
    let mut acc = [_mm256_setzero_pd(); 4];
    let mut i = 0;
    while i < n {
        // SAFETY: i + 4 ≤ n ≤ the length of `a` and of every `b_k` (caller), and the loads
        // are unaligned ones.
        unsafe {
            let x = _mm256_loadu_pd(a.as_ptr().add(i));
            for (s, y) in acc.iter_mut().zip(b) {
                *s = _mm256_add_pd(*s, _mm256_mul_pd(x, _mm256_loadu_pd(y.as_ptr().add(i))));
            }
        }
        i += 4;
    }
    let mut out = [[0.0; 4]; 4];
    for (o, s) in out.iter_mut().zip(acc) {
        // SAFETY: `o` holds four f64, the store is an unaligned one.
        unsafe { _mm256_storeu_pd(o.as_mut_ptr(), s) };
    }
    out
}

/// a += α x (elementwise multiply, then add: the same result with or without AVX).
pub(crate) fn axpy(a: &mut [f64], x: &[f64], alpha: f64) {
    let n = a.len().min(x.len());
    let (a, x) = (&mut a[..n], &x[..n]);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX (checked just now); `a` and `x` have length n.
        return unsafe { axpy_avx(a, x, alpha) };
    }
    for (a, x) in a.iter_mut().zip(x) {
        *a += alpha * x;
    }
}

/// a += α x and b += β x in one pass over x (multiply, then add, elementwise).
pub(crate) fn axpy2_to(a: &mut [f64], b: &mut [f64], x: &[f64], alpha: f64, beta: f64) {
    let n = a.len().min(b.len()).min(x.len());
    let (a, b, x) = (&mut a[..n], &mut b[..n], &x[..n]);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX (checked just now); `a`, `b` and `x` have length n.
        return unsafe { axpy2_to_avx(a, b, x, alpha, beta) };
    }
    for ((a, b), x) in a.iter_mut().zip(b.iter_mut()).zip(x) {
        *a += alpha * x;
        *b += beta * x;
    }
}

/// a·x + b·y: lane l of four accumulates the elements 4i + l (each element's two products
/// added, then accumulated), the lanes summed as (s₀ + s₂) + (s₁ + s₃), then the tail: the
/// same result with or without AVX.
pub(crate) fn dot_pair(a: &[f64], x: &[f64], b: &[f64], y: &[f64]) -> f64 {
    let n = a.len().min(x.len()).min(b.len()).min(y.len());
    let whole = n - n % 4;
    let s = dot_pair_lanes(&a[..whole], &x[..whole], &b[..whole], &y[..whole]);
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for i in whole..n {
        t += a[i] * x[i] + b[i] * y[i];
    }
    t
}

/// The four lane sums of [`dot_pair`] over slices of one length, a multiple of four.
fn dot_pair_lanes(a: &[f64], x: &[f64], b: &[f64], y: &[f64]) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX (checked just now); the four slices have one length,
        // a multiple of four (the caller slices them so).
        return unsafe { dot_pair_avx(a, x, b, y) };
    }
    let mut acc = [0.0; 4];
    for i in (0..a.len()).step_by(4) {
        for k in 0..4 {
            acc[k] += a[i + k] * x[i + k] + b[i + k] * y[i + k];
        }
    }
    acc
}

/// # Safety
/// The processor must have AVX; `x` at least as long as `a`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn axpy_avx(a: &mut [f64], x: &[f64], alpha: f64) {
    use std::arch::x86_64::_mm256_storeu_pd;
    use std::arch::x86_64::{_mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd};
    let n = a.len();
    let whole = n - n % 4;
    let al = _mm256_set1_pd(alpha);
    let mut i = 0;
    while i < whole {
        // SAFETY: i + 4 ≤ whole ≤ the lengths of `a` and `x` (caller); unaligned loads and
        // stores.
        unsafe {
            let v = _mm256_loadu_pd(a.as_ptr().add(i));
            let w = _mm256_mul_pd(al, _mm256_loadu_pd(x.as_ptr().add(i)));
            _mm256_storeu_pd(a.as_mut_ptr().add(i), _mm256_add_pd(v, w));
        }
        i += 4;
    }
    for i in whole..n {
        a[i] += alpha * x[i];
    }
}

/// # Safety
/// The processor must have AVX; `b` and `x` at least as long as `a`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn axpy2_to_avx(a: &mut [f64], b: &mut [f64], x: &[f64], alpha: f64, beta: f64) {
    use std::arch::x86_64::_mm256_storeu_pd;
    use std::arch::x86_64::{_mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd};
    let n = a.len();
    let whole = n - n % 4;
    let (al, be) = (_mm256_set1_pd(alpha), _mm256_set1_pd(beta));
    let mut i = 0;
    while i < whole {
        // SAFETY: i + 4 ≤ whole ≤ the lengths of `a`, `b` and `x` (caller); unaligned loads
        // and stores.
        unsafe {
            let xv = _mm256_loadu_pd(x.as_ptr().add(i));
            let va = _mm256_add_pd(_mm256_loadu_pd(a.as_ptr().add(i)), _mm256_mul_pd(al, xv));
            let vb = _mm256_add_pd(_mm256_loadu_pd(b.as_ptr().add(i)), _mm256_mul_pd(be, xv));
            _mm256_storeu_pd(a.as_mut_ptr().add(i), va);
            _mm256_storeu_pd(b.as_mut_ptr().add(i), vb);
        }
        i += 4;
    }
    for i in whole..n {
        a[i] += alpha * x[i];
        b[i] += beta * x[i];
    }
}

/// # Safety
/// The processor must have AVX; the four slices of one length, a multiple of four.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn dot_pair_avx(a: &[f64], x: &[f64], b: &[f64], y: &[f64]) -> [f64; 4] {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm256_storeu_pd,
    };
    let n = a.len();
    debug_assert!(n.is_multiple_of(4) && x.len() >= n && b.len() >= n && y.len() >= n);
    let mut acc = _mm256_setzero_pd();
    let mut i = 0;
    while i < n {
        // SAFETY: i + 4 ≤ n ≤ every slice's length (caller); unaligned loads.
        unsafe {
            let p = _mm256_mul_pd(
                _mm256_loadu_pd(a.as_ptr().add(i)),
                _mm256_loadu_pd(x.as_ptr().add(i)),
            );
            let q = _mm256_mul_pd(
                _mm256_loadu_pd(b.as_ptr().add(i)),
                _mm256_loadu_pd(y.as_ptr().add(i)),
            );
            acc = _mm256_add_pd(acc, _mm256_add_pd(p, q));
        }
        i += 4;
    }
    let mut out = [0.0; 4];
    // SAFETY: `out` holds four f64, the store is an unaligned one.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), acc) };
    out
}

#[cfg(test)]
mod tests {
    /// Every length's remainder, values of mixed signs and magnitudes.
    fn data(n: usize, seed: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (i as f64 * 0.731 + seed).sin() * 10f64.powi((i % 7) as i32 - 3))
            .collect()
    }

    #[test]
    fn stream_kernels_give_the_portable_arithmetic_bit_for_bit() {
        for n in [0, 1, 3, 4, 5, 8, 13, 64, 897] {
            let (x, y, a0, b0) = (data(n, 0.1), data(n, 0.7), data(n, 1.3), data(n, 2.9));
            let (al, be) = (-0.37, 1.9e3);
            let mut a = a0.clone();
            super::axpy(&mut a, &x, al);
            let want: Vec<f64> = a0.iter().zip(&x).map(|(a, x)| a + al * x).collect();
            assert!(
                a.iter().zip(&want).all(|(u, v)| u.to_bits() == v.to_bits()),
                "axpy {n}"
            );
            let (mut a, mut b) = (a0.clone(), b0.clone());
            super::axpy2_to(&mut a, &mut b, &x, al, be);
            let wb: Vec<f64> = b0.iter().zip(&x).map(|(b, x)| b + be * x).collect();
            assert!(
                a.iter().zip(&want).all(|(u, v)| u.to_bits() == v.to_bits()),
                "axpy2 {n}"
            );
            assert!(
                b.iter().zip(&wb).all(|(u, v)| u.to_bits() == v.to_bits()),
                "axpy2 {n}"
            );
            // The documented order: lane l takes the elements 4i + l, (s0 + s2) + (s1 + s3),
            // then the tail.
            let whole = n - n % 4;
            let mut lanes = [0.0; 4];
            for i in 0..whole {
                lanes[i % 4] += a0[i] * x[i] + b0[i] * y[i];
            }
            let mut want = (lanes[0] + lanes[2]) + (lanes[1] + lanes[3]);
            for i in whole..n {
                want += a0[i] * x[i] + b0[i] * y[i];
            }
            let got = super::dot_pair(&a0, &x, &b0, &y);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "dot_pair {n}: {got:e} vs {want:e}"
            );
        }
    }
}
