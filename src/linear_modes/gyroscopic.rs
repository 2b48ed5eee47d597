//! Gyroscopic modes of `M q̈ + G q̇ + K q = 0`: dense, or shift-invert Arnoldi on the band.

use super::{
    dot, krylov_sizes, norm, start_vector, validate, BandMatrix, ComplexPairs, EigenMethod,
    GyroscopicMode, GyroscopicModes, ModesError, ModesOptions, DENSE_LIMIT_GYROSCOPIC,
};
use nalgebra::{Complex, DMatrix, DVector};

/// `(λ²M + λG + K) φ` for a complex λ and shape.
fn quadratic_apply(
    m: &BandMatrix,
    g: &BandMatrix,
    k: &BandMatrix,
    lambda: Complex<f64>,
    phi: &[Complex<f64>],
) -> Vec<Complex<f64>> {
    let n = phi.len();
    let (re, im): (Vec<f64>, Vec<f64>) = phi.iter().map(|c| (c.re, c.im)).unzip();
    let mut out = vec![Complex::new(0.0, 0.0); n];
    let mut tmp = vec![0.0; n];
    let l2 = lambda * lambda;
    for (a, coef) in [(m, l2), (g, lambda), (k, Complex::new(1.0, 0.0))] {
        a.mul_vec(&re, &mut tmp);
        out.iter_mut().zip(&tmp).for_each(|(o, t)| *o += coef * *t);
        a.mul_vec(&im, &mut tmp);
        out.iter_mut()
            .zip(&tmp)
            .for_each(|(o, t)| *o += coef * Complex::new(0.0, *t));
    }
    out
}

fn cnorm(v: &[Complex<f64>]) -> f64 {
    v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt()
}

/// Scales a complex shape so that its largest component is 1.
fn normalise_max(phi: &mut [Complex<f64>]) {
    let big = phi.iter().copied().fold(Complex::new(0.0, 0.0), |b, v| {
        if v.norm() > b.norm() {
            v
        } else {
            b
        }
    });
    if big.norm() > 0.0 {
        phi.iter_mut().for_each(|v| *v /= big);
    }
}

/// The null vector of the complex square matrix `a` (nearly singular) by two steps of
/// inverse iteration.
fn null_vector(a: DMatrix<Complex<f64>>) -> Vec<Complex<f64>> {
    let n = a.nrows();
    let scale = a
        .iter()
        .fold(0.0f64, |m, v| m.max(v.norm()))
        .max(f64::MIN_POSITIVE);
    let mut a = a;
    // A hair off the eigenvalue keeps the factorisation nonsingular.
    for i in 0..n {
        a[(i, i)] += Complex::new(scale * 1e-14, scale * 1e-14);
    }
    let lu = a.lu();
    let start = start_vector(n, 7);
    let mut x = DVector::from_iterator(n, start.iter().map(|&v| Complex::new(v, 0.0)));
    for _ in 0..3 {
        match lu.solve(&x) {
            Some(y) => {
                let nrm = y.norm();
                if nrm.is_finite() && nrm > 0.0 {
                    x = y / Complex::new(nrm, 0.0);
                }
            }
            None => break,
        }
    }
    x.as_slice().to_vec()
}

/// The lowest `opts.nev` modes of `M q̈ + G q̇ + K q = 0` (see the module doc).
pub fn gyroscopic_modes(
    m: &BandMatrix,
    g: &BandMatrix,
    k: &BandMatrix,
    opts: &ModesOptions,
) -> Result<GyroscopicModes, ModesError> {
    let n = validate(m, k, Some(g), opts)?;
    let dense = match opts.method {
        EigenMethod::Dense => true,
        EigenMethod::ShiftInvert => false,
        EigenMethod::Auto => n <= DENSE_LIMIT_GYROSCOPIC,
    };
    let (pairs, method, krylov_dim) = if dense {
        (gyroscopic_dense(m, g, k, opts)?, "dense", 0)
    } else {
        let (p, dim) = gyroscopic_arnoldi(m, g, k, opts)?;
        (p, "shift-invert Arnoldi", dim)
    };
    let modes = pairs
        .into_iter()
        .map(|(lambda, mut phi)| {
            normalise_max(&mut phi);
            let r = quadratic_apply(m, g, k, lambda, &phi);
            GyroscopicMode {
                lambda,
                omega: lambda.im,
                residual: cnorm(&r) / cnorm(&phi),
                shape: phi,
            }
        })
        .collect();
    Ok(GyroscopicModes {
        modes,
        method,
        krylov_dim,
    })
}

/// Of each conjugate pair the member with `Im λ ≥ 0` (real ones as they come), the `nev`
/// nearest σ, sorted by `Im λ` then `Re λ`.
fn select_upper<T>(
    pairs: Vec<(Complex<f64>, T)>,
    sigma: f64,
    nev: usize,
) -> Vec<(Complex<f64>, T)> {
    let scale = pairs.iter().fold(0.0f64, |m, p| m.max(p.0.norm()));
    let mut kept: Vec<(Complex<f64>, T)> = pairs
        .into_iter()
        .filter(|p| p.0.im >= -1e-12 * scale)
        .collect();
    let s = Complex::new(sigma, 0.0);
    kept.sort_by(|a, b| (a.0 - s).norm().total_cmp(&(b.0 - s).norm()));
    kept.truncate(nev);
    kept.sort_by(|a, b| a.0.im.total_cmp(&b.0.im).then(a.0.re.total_cmp(&b.0.re)));
    kept
}

fn gyroscopic_dense(
    m: &BandMatrix,
    g: &BandMatrix,
    k: &BandMatrix,
    opts: &ModesOptions,
) -> Result<ComplexPairs, ModesError> {
    let n = k.dim();
    let chol = nalgebra::Cholesky::new(m.to_dense()).ok_or(ModesError::NotPositiveDefinite("M"))?;
    let minv_k = chol.solve(&k.to_dense());
    let minv_g = chol.solve(&g.to_dense());
    // C = [[0, I], [−M⁻¹K, −M⁻¹G]].
    let mut c = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        c[(i, n + i)] = 1.0;
        for j in 0..n {
            c[(n + i, j)] = -minv_k[(i, j)];
            c[(n + i, n + j)] = -minv_g[(i, j)];
        }
    }
    let eigenvalues: Vec<(Complex<f64>, ())> =
        c.complex_eigenvalues().iter().map(|&l| (l, ())).collect();
    let (md, gd, kd) = (m.to_dense(), g.to_dense(), k.to_dense());
    let to_c = |a: &DMatrix<f64>| a.map(|v| Complex::new(v, 0.0));
    let (mc, gc, kc) = (to_c(&md), to_c(&gd), to_c(&kd));
    Ok(select_upper(eigenvalues, opts.shift, opts.nev)
        .into_iter()
        .map(|(lambda, ())| {
            let q = &mc * (lambda * lambda) + &gc * lambda + &kc;
            (lambda, null_vector(q))
        })
        .collect())
}

/// The first-order pencil of the interleaved state `x = (q₀, v₀, q₁, v₁, …)`: `A − σB` as a
/// band matrix, and `B x` as a closure's work.
fn first_order_shifted(m: &BandMatrix, g: &BandMatrix, k: &BandMatrix, sigma: f64) -> BandMatrix {
    let n = k.dim();
    let b = [m, g, k]
        .iter()
        .map(|a| a.lower.max(a.upper))
        .max()
        .unwrap_or(0);
    let mut a = BandMatrix::zeros(2 * n, 2 * b + 1, (2 * b).max(1));
    for i in 0..n {
        // q-row: v_i − σ q_i.
        a.set(2 * i, 2 * i + 1, 1.0);
        a.set(2 * i, 2 * i, -sigma);
        // v-row: −K q − G v − σ M v.
        for j in i.saturating_sub(b)..=(i + b).min(n - 1) {
            let (kij, gij, mij) = (k.get(i, j), g.get(i, j), m.get(i, j));
            if kij != 0.0 {
                a.add(2 * i + 1, 2 * j, -kij);
            }
            if gij != 0.0 || mij != 0.0 {
                a.add(2 * i + 1, 2 * j + 1, -gij - sigma * mij);
            }
        }
    }
    a
}

/// `y = B x` for the interleaved first-order pencil (`B = diag(I, M)` interleaved).
fn apply_b(m: &BandMatrix, x: &[f64], y: &mut [f64], vq: &mut [f64], mv: &mut [f64]) {
    let n = m.dim();
    for i in 0..n {
        vq[i] = x[2 * i + 1];
    }
    m.mul_vec(vq, mv);
    for i in 0..n {
        y[2 * i] = x[2 * i];
        y[2 * i + 1] = mv[i];
    }
}

/// Eigenvector of the small Hessenberg matrix `h` for its eigenvalue `mu`.
fn hessenberg_vector(h: &DMatrix<f64>, mu: Complex<f64>) -> Vec<Complex<f64>> {
    let n = h.nrows();
    let mut a = h.map(|v| Complex::new(v, 0.0));
    for i in 0..n {
        a[(i, i)] -= mu;
    }
    null_vector(a)
}

fn gyroscopic_arnoldi(
    m: &BandMatrix,
    g: &BandMatrix,
    k: &BandMatrix,
    opts: &ModesOptions,
) -> Result<(ComplexPairs, usize), ModesError> {
    let n = k.dim();
    let big_n = 2 * n;
    let sigma = opts.shift;
    let lu = first_order_shifted(m, g, k, sigma).lu_named("A − σB (K at σ = 0)")?;
    let max = opts.max_krylov.unwrap_or(big_n).min(big_n);
    // Each frequency is a conjugate pair: 2 nev Ritz values wanted.
    let want = (2 * opts.nev).min(big_n);
    let mut v: Vec<Vec<f64>> = Vec::new();
    let mut h_cols: Vec<Vec<f64>> = Vec::new(); // column j: h[0..=j+1, j]
    let (mut vq, mut mv) = (vec![0.0; n], vec![0.0; n]);
    let mut w = vec![0.0; big_n];
    let mut seed = 11u64;
    let orthogonalise = |w: &mut Vec<f64>, v: &[Vec<f64>], h: &mut Vec<f64>| -> f64 {
        let before = norm(w);
        h.clear();
        h.resize(v.len(), 0.0);
        for _ in 0..2 {
            for (i, vi) in v.iter().enumerate() {
                let c = dot(vi, w);
                h[i] += c;
                w.iter_mut().zip(vi).for_each(|(a, b)| *a -= c * b);
            }
        }
        let b = norm(w);
        if b > 1e-10 * before {
            b
        } else {
            0.0
        }
    };
    let mut hcol = Vec::new();
    let mut bx = vec![0.0; big_n];
    for target in krylov_sizes(want, max) {
        while h_cols.len() < target {
            if v.len() == h_cols.len() {
                // Start, or restart after an invariant subspace.
                let mut s = start_vector(big_n, seed);
                seed += 1;
                let b = orthogonalise(&mut s, &v, &mut hcol);
                if b == 0.0 {
                    break;
                }
                s.iter_mut().for_each(|x| *x /= b);
                v.push(s);
            }
            let j = h_cols.len();
            // w = (A − σB)⁻¹ B v_j.
            apply_b(m, &v[j], &mut bx, &mut vq, &mut mv);
            w.copy_from_slice(&bx);
            lu.solve_in_place(&mut w);
            let b = orthogonalise(&mut w, &v, &mut hcol);
            let mut col = hcol.clone();
            col.push(b);
            h_cols.push(col);
            if b > 0.0 {
                v.push(w.iter().map(|x| x / b).collect());
            }
        }
        let dim = h_cols.len();
        let h = DMatrix::from_fn(dim, dim, |i, j| h_cols[j].get(i).copied().unwrap_or(0.0));
        let ritz: Vec<Complex<f64>> = h.complex_eigenvalues().iter().copied().collect();
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&a, &b| ritz[b].norm().total_cmp(&ritz[a].norm()));
        // ‖residual‖ of a Ritz pair: h_{m+1,m} |s_m| when the recurrence goes on.
        let last_tail = if v.len() > dim {
            h_cols[dim - 1][dim]
        } else {
            0.0
        };
        // The `want` largest |ν| and two more, so that a conjugate pair split at the
        // boundary (by a real Ritz value) is whole among the candidates.
        let mut found = Vec::new();
        for &i in order.iter().take((want + 2).min(dim)) {
            let nu = ritz[i];
            let s = hessenberg_vector(&h, nu);
            let est = last_tail * s[dim - 1].norm() / cnorm(&s);
            found.push((nu, s, est <= opts.tol * nu.norm()));
        }
        let converged = found.iter().take(want).filter(|f| f.2).count();
        if (converged == want && found.len() >= want) || dim >= max {
            if converged < want {
                return Err(ModesError::NotConverged {
                    converged: converged / 2,
                    wanted: opts.nev,
                    krylov_dim: dim,
                });
            }
            let pairs: ComplexPairs = found
                .into_iter()
                .filter(|f| f.2)
                .map(|(nu, s, _)| {
                    let lambda = Complex::new(sigma, 0.0) + Complex::new(1.0, 0.0) / nu;
                    // q-part of the Ritz vector V s.
                    let mut phi = vec![Complex::new(0.0, 0.0); n];
                    for (c, vc) in v.iter().take(dim).enumerate() {
                        for i in 0..n {
                            phi[i] += s[c] * vc[2 * i];
                        }
                    }
                    (lambda, phi)
                })
                .collect();
            return Ok((select_upper(pairs, sigma, opts.nev), dim));
        }
    }
    unreachable!("krylov_sizes ends at max, where the loop returns")
}
