//! Undamped modes `K φ = ω² M φ`: dense, or shift-invert Lanczos on the band.

use super::{
    combine, dot, krylov_sizes, norm, start_vector, validate, BandMatrix, EigenMethod, Mode, Modes,
    ModesError, ModesOptions, RealPairs, DENSE_LIMIT_UNDAMPED,
};
use nalgebra::{DMatrix, SymmetricEigen};

/// `‖K φ − λ M φ‖ / ‖φ‖`.
fn undamped_residual(m: &BandMatrix, k: &BandMatrix, lambda: f64, phi: &[f64]) -> f64 {
    let n = phi.len();
    let (mut kp, mut mp) = (vec![0.0; n], vec![0.0; n]);
    k.mul_vec(phi, &mut kp);
    m.mul_vec(phi, &mut mp);
    let r: Vec<f64> = kp.iter().zip(&mp).map(|(a, b)| a - lambda * b).collect();
    norm(&r) / norm(phi)
}

fn signed_sqrt(l: f64) -> f64 {
    if l >= 0.0 {
        l.sqrt()
    } else {
        -(-l).sqrt()
    }
}

/// `M`-normalises `phi` and makes its largest component positive.
fn normalise_m(m: &BandMatrix, phi: &mut [f64]) {
    let mut mp = vec![0.0; phi.len()];
    m.mul_vec(phi, &mut mp);
    let s = dot(phi, &mp).sqrt();
    let big = phi
        .iter()
        .fold(0.0f64, |b, v| if v.abs() > b.abs() { *v } else { b });
    let s = if big < 0.0 { -s } else { s };
    phi.iter_mut().for_each(|v| *v /= s);
}

/// The lowest `opts.nev` modes of `K φ = ω² M φ` (see the module doc).
pub fn undamped_modes(
    m: &BandMatrix,
    k: &BandMatrix,
    opts: &ModesOptions,
) -> Result<Modes, ModesError> {
    let n = validate(m, k, None, opts)?;
    let dense = match opts.method {
        EigenMethod::Dense => true,
        EigenMethod::ShiftInvert => false,
        EigenMethod::Auto => n <= DENSE_LIMIT_UNDAMPED,
    };
    let (pairs, method, krylov_dim) = if dense {
        (undamped_dense(m, k, opts)?, "dense", 0)
    } else {
        let (p, dim) = undamped_lanczos(m, k, opts)?;
        (p, "shift-invert Lanczos", dim)
    };
    let modes = pairs
        .into_iter()
        .map(|(lambda, mut phi)| {
            normalise_m(m, &mut phi);
            Mode {
                eigenvalue: lambda,
                omega: signed_sqrt(lambda),
                residual: undamped_residual(m, k, lambda, &phi),
                shape: phi,
            }
        })
        .collect();
    Ok(Modes {
        modes,
        method,
        krylov_dim,
    })
}

/// Keeps the `nev` eigenvalues nearest σ, sorted by value.
fn nearest_sorted<T>(mut pairs: Vec<(f64, T)>, sigma: f64, nev: usize) -> Vec<(f64, T)> {
    pairs.sort_by(|a, b| (a.0 - sigma).abs().total_cmp(&(b.0 - sigma).abs()));
    pairs.truncate(nev);
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs
}

fn undamped_dense(
    m: &BandMatrix,
    k: &BandMatrix,
    opts: &ModesOptions,
) -> Result<RealPairs, ModesError> {
    let chol = nalgebra::Cholesky::new(m.to_dense()).ok_or(ModesError::NotPositiveDefinite("M"))?;
    let l = chol.l();
    // C = L⁻¹ K L⁻ᵀ.
    let linv_k = l
        .solve_lower_triangular(&k.to_dense())
        .ok_or(ModesError::NotPositiveDefinite("M"))?;
    let c = l
        .solve_lower_triangular(&linv_k.transpose())
        .ok_or(ModesError::NotPositiveDefinite("M"))?;
    let c = (&c + c.transpose()) * 0.5;
    let eig = SymmetricEigen::new(c);
    let lt = l.transpose();
    let pairs: Vec<(f64, usize)> = eig.eigenvalues.iter().copied().zip(0..).collect();
    nearest_sorted(pairs, opts.shift, opts.nev)
        .into_iter()
        .map(|(lambda, col)| {
            let y = eig.eigenvectors.column(col).into_owned();
            let phi = lt
                .solve_upper_triangular(&y)
                .ok_or(ModesError::NotPositiveDefinite("M"))?;
            Ok((lambda, phi.as_slice().to_vec()))
        })
        .collect()
}

fn undamped_lanczos(
    m: &BandMatrix,
    k: &BandMatrix,
    opts: &ModesOptions,
) -> Result<(RealPairs, usize), ModesError> {
    let n = k.dim();
    let sigma = opts.shift;
    let lu = combine(k, m, -sigma).lu_named("K − σM")?;
    let max = opts.max_krylov.unwrap_or(n).min(n);
    // Basis q_j (M-orthonormal) and M q_j; T's diagonal α and off-diagonal β.
    let (mut q, mut mq): (Vec<Vec<f64>>, Vec<Vec<f64>>) = (Vec::new(), Vec::new());
    let (mut alpha, mut beta): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let (mut w, mut mw) = (vec![0.0; n], vec![0.0; n]);
    // Next basis vector: M-orthogonalised against the basis (twice) and M-normalised, or
    // None when it lies in the basis's span.
    let orthonormalise =
        |v: &mut Vec<f64>, q: &[Vec<f64>], mq: &[Vec<f64>], mv: &mut Vec<f64>| -> Option<f64> {
            let before = {
                m.mul_vec(v, mv);
                dot(v, mv).max(0.0).sqrt()
            };
            for _ in 0..2 {
                for (qi, mqi) in q.iter().zip(mq) {
                    let c = dot(mqi, v);
                    v.iter_mut().zip(qi).for_each(|(a, b)| *a -= c * b);
                }
            }
            m.mul_vec(v, mv);
            let b = dot(v, mv).max(0.0).sqrt();
            (b > 1e-10 * before && b > 0.0).then_some(b)
        };
    let mut seed = 1u64;
    for target in krylov_sizes(opts.nev, max) {
        while alpha.len() < target {
            if q.len() == alpha.len() {
                // Start, or restart after an invariant subspace: a new random direction.
                let mut v = start_vector(n, seed);
                seed += 1;
                let Some(b) = orthonormalise(&mut v, &q, &mq, &mut mw) else {
                    break;
                };
                v.iter_mut().for_each(|x| *x /= b);
                mw.iter_mut().for_each(|x| *x /= b);
                if !alpha.is_empty() {
                    beta.push(0.0);
                }
                q.push(v);
                mq.push(mw.clone());
            }
            let j = alpha.len();
            // w = (K − σM)⁻¹ M q_j.
            w.copy_from_slice(&mq[j]);
            lu.solve_in_place(&mut w);
            alpha.push(dot(&w, &mq[j]));
            if let Some(b) = orthonormalise(&mut w, &q, &mq, &mut mw) {
                q.push(w.iter().map(|x| x / b).collect());
                mq.push(mw.iter().map(|x| x / b).collect());
                beta.push(b);
            }
        }
        // Ritz pairs of T (alpha.len() × alpha.len()).
        let dim = alpha.len();
        let t = DMatrix::from_fn(dim, dim, |i, j| {
            if i == j {
                alpha[i]
            } else if i + 1 == j || j + 1 == i {
                beta[i.min(j)]
            } else {
                0.0
            }
        });
        let eig = SymmetricEigen::new(t);
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&a, &b| {
            eig.eigenvalues[b]
                .abs()
                .total_cmp(&eig.eigenvalues[a].abs())
        });
        let wanted = &order[..opts.nev.min(dim)];
        // ‖residual‖ of a Ritz pair: β_m |s_m| when the recurrence goes on.
        let tail = if q.len() > dim { beta[dim - 1] } else { 0.0 };
        let converged = wanted
            .iter()
            .filter(|&&i| {
                let theta = eig.eigenvalues[i];
                (tail * eig.eigenvectors[(dim - 1, i)]).abs() <= opts.tol * theta.abs()
            })
            .count();
        if converged == opts.nev || dim >= max {
            if converged < opts.nev {
                return Err(ModesError::NotConverged {
                    converged,
                    wanted: opts.nev,
                    krylov_dim: dim,
                });
            }
            let pairs = wanted
                .iter()
                .map(|&i| {
                    let theta = eig.eigenvalues[i];
                    let mut phi = vec![0.0; n];
                    for (c, qc) in q.iter().take(dim).enumerate() {
                        let s = eig.eigenvectors[(c, i)];
                        phi.iter_mut().zip(qc).for_each(|(p, x)| *p += s * x);
                    }
                    (sigma + 1.0 / theta, phi)
                })
                .collect();
            return Ok((nearest_sorted(pairs, sigma, opts.nev), dim));
        }
    }
    unreachable!("krylov_sizes ends at max, where the loop returns")
}
