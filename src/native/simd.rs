//! Four dot products at once with AVX where the processor has it, for the elastic model's
//! structured Jacobian (`elastic::model::structured`: its column products and the mass
//! matrix's multi-column Cholesky solve: three quarters of a Jacobian's instructions before).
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
