//! Linearised modes of banded systems: the band LU, the undamped problem (a fixed–free chain
//! of springs and masses, analytic ω_k), the gyroscopic problem (a string under tension
//! spinning about its axis, seen in the rotating frame: ω_k ± Ω), dense against shift-invert
//! paths, residuals, and errors for bad input.

use nalgebra::DVector;
use space_elevator::linear_modes::*;
use std::f64::consts::PI;

/// Fixed–free chain: `n` masses `mass`, springs `k` (the first to the wall).
fn chain(n: usize, mass: f64, k: f64) -> (BandMatrix, BandMatrix) {
    let m = BandMatrix::diagonal(&vec![mass; n]);
    let mut kk = BandMatrix::zeros(n, 1, 1);
    for i in 0..n {
        kk.set(i, i, if i + 1 == n { k } else { 2.0 * k });
        if i + 1 < n {
            kk.set(i, i + 1, -k);
            kk.set(i + 1, i, -k);
        }
    }
    (m, kk)
}

fn chain_omega(n: usize, mass: f64, k: f64, j: usize) -> f64 {
    2.0 * (k / mass).sqrt() * ((2 * j - 1) as f64 * PI / (2.0 * (2 * n + 1) as f64)).sin()
}

fn opts(nev: usize, method: EigenMethod) -> ModesOptions {
    ModesOptions {
        nev,
        method,
        ..ModesOptions::default()
    }
}

#[test]
fn band_lu_solves_like_dense_and_allocates_nothing() {
    let (n, kl, ku) = (60, 3, 2);
    let mut a = BandMatrix::zeros(n, kl, ku);
    for j in 0..n {
        for i in j.saturating_sub(ku)..=(j + kl).min(n - 1) {
            // Small diagonal: partial pivoting must swap rows.
            let v = if i == j {
                1e-3
            } else {
                ((i * 7 + j * 3) % 11) as f64 - 5.0
            };
            a.set(i, j, v);
        }
    }
    let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let lu = a.lu().unwrap();
    let mut x = b.clone();
    let count = allocation_counter::measure(|| lu.solve_in_place(&mut x));
    assert_eq!(count.count_total, 0, "band LU solves allocate nothing");
    let dense = a
        .to_dense()
        .lu()
        .solve(&DVector::from_vec(b.clone()))
        .unwrap();
    for i in 0..n {
        assert!((x[i] - dense[i]).abs() <= 1e-10 * dense.amax(), "x[{i}]");
    }
    // And A x = b.
    let mut ax = vec![0.0; n];
    a.mul_vec(&x, &mut ax);
    for i in 0..n {
        assert!((ax[i] - b[i]).abs() < 1e-9);
    }
}

#[test]
fn fixed_free_chain_matches_the_analytic_frequencies() {
    let (mass, k) = (2.0, 3.0);
    for (n, method) in [
        (100, EigenMethod::Dense),
        (100, EigenMethod::ShiftInvert),
        (3000, EigenMethod::Auto),
    ] {
        let (m, kk) = chain(n, mass, k);
        let modes = undamped_modes(&m, &kk, &opts(5, method)).unwrap();
        if n == 3000 {
            assert_eq!(modes.method, "shift-invert Lanczos");
            assert!(modes.krylov_dim < n / 10, "{}", modes.krylov_dim);
        }
        for (j, mode) in modes.modes.iter().enumerate() {
            let exact = chain_omega(n, mass, k, j + 1);
            assert!(
                (mode.omega - exact).abs() <= 1e-10 * exact,
                "n = {n}, {method:?}, mode {}: {} vs {exact}",
                j + 1,
                mode.omega
            );
            assert!(
                mode.residual <= 1e-9 * 4.0 * k,
                "residual {}",
                mode.residual
            );
            // M-orthonormal shape, the analytic sine.
            let norm: f64 = mode.shape.iter().map(|v| mass * v * v).sum();
            assert!((norm - 1.0).abs() < 1e-10);
        }
    }
}

/// A chain with varying masses and springs and a consistent (tridiagonal) mass matrix.
fn irregular(n: usize) -> (BandMatrix, BandMatrix) {
    let mut m = BandMatrix::zeros(n, 1, 1);
    let mut k = BandMatrix::zeros(n, 1, 1);
    for e in 0..=n {
        // Element e joins node e − 1 and node e (node −1 is the wall, node n is free).
        let (me, ke) = (
            1.0 + 0.5 * (e as f64 * 0.37).sin(),
            2.0 + (e as f64 * 0.11).cos(),
        );
        let nodes = [e.checked_sub(1), (e < n).then_some(e)];
        for (a, na) in nodes.iter().enumerate() {
            for (b, nb) in nodes.iter().enumerate() {
                if let (Some(i), Some(j)) = (na, nb) {
                    let same = a == b;
                    m.add(*i, *j, me * if same { 2.0 / 6.0 } else { 1.0 / 6.0 });
                    k.add(*i, *j, if same { ke } else { -ke });
                }
            }
        }
    }
    (m, k)
}

#[test]
fn dense_and_band_paths_agree() {
    let (m, k) = irregular(200);
    let dense = undamped_modes(&m, &k, &opts(8, EigenMethod::Dense)).unwrap();
    let band = undamped_modes(&m, &k, &opts(8, EigenMethod::ShiftInvert)).unwrap();
    assert_eq!(
        (dense.method, band.method),
        ("dense", "shift-invert Lanczos")
    );
    for (d, b) in dense.modes.iter().zip(&band.modes) {
        assert!(
            (d.omega - b.omega).abs() <= 1e-9 * d.omega,
            "{} {}",
            d.omega,
            b.omega
        );
        for (x, y) in d.shape.iter().zip(&b.shape) {
            assert!((x - y).abs() <= 1e-9, "shape {x} vs {y}");
        }
        assert!(d.residual < 1e-10 && b.residual < 1e-10);
    }
}

/// A string of `nodes` interior nodes (spacing h, node mass `mu h`, tension `t`) spinning at
/// `omega` about its own axis, in the rotating frame; DOF interleaved (x_i, y_i).
fn spinning_string(nodes: usize, t: f64, mu: f64, omega: f64) -> [BandMatrix; 3] {
    let h = 1.0 / (nodes + 1) as f64;
    let mass = mu * h;
    let n = 2 * nodes;
    let m = BandMatrix::diagonal(&vec![mass; n]);
    let mut g = BandMatrix::zeros(n, 1, 1);
    let mut k = BandMatrix::zeros(n, 2, 2);
    for i in 0..nodes {
        let (x, y) = (2 * i, 2 * i + 1);
        g.set(x, y, -2.0 * mass * omega);
        g.set(y, x, 2.0 * mass * omega);
        for d in [x, y] {
            k.set(d, d, 2.0 * t / h - mass * omega * omega);
            if i + 1 < nodes {
                k.set(d, d + 2, -t / h);
                k.set(d + 2, d, -t / h);
            }
        }
    }
    [m, g, k]
}

fn string_omega(nodes: usize, t: f64, mu: f64, k: usize) -> f64 {
    let h = 1.0 / (nodes + 1) as f64;
    2.0 * (t / (mu * h * h)).sqrt() * (k as f64 * PI / (2.0 * (nodes + 1) as f64)).sin()
}

#[test]
fn spinning_string_with_coriolis_splits_each_frequency_by_the_spin() {
    let (t, mu) = (4.0, 1.5);
    for (nodes, method) in [
        (60, EigenMethod::Dense),
        (60, EigenMethod::ShiftInvert),
        (1500, EigenMethod::Auto),
    ] {
        let spin = 0.3 * string_omega(nodes, t, mu, 1);
        let [m, g, k] = spinning_string(nodes, t, mu, spin);
        let nev = 6;
        let modes = gyroscopic_modes(&m, &g, &k, &opts(nev, method)).unwrap();
        if nodes == 1500 {
            assert_eq!(modes.method, "shift-invert Arnoldi");
        }
        let mut exact: Vec<f64> = (1..=4)
            .flat_map(|j| {
                let w = string_omega(nodes, t, mu, j);
                [w - spin, w + spin]
            })
            .collect();
        exact.sort_by(f64::total_cmp);
        assert_eq!(modes.modes.len(), nev);
        for (mode, w) in modes.modes.iter().zip(&exact) {
            assert!(
                (mode.omega - w).abs() <= 1e-9 * w,
                "{nodes} nodes, {method:?}: {} vs {w}",
                mode.omega
            );
            assert!(
                mode.lambda.re.abs() <= 1e-9 * w,
                "undamped: Re λ = {}",
                mode.lambda.re
            );
            let scale = 4.0 * t * (nodes + 1) as f64;
            assert!(mode.residual <= 1e-8 * scale, "residual {}", mode.residual);
        }
    }
}

#[test]
fn dense_and_arnoldi_agree_on_a_gyroscopic_problem() {
    // Irregular chain (x and y per node) spinning: M banded, G = 2Ω M J, K from `irregular`.
    let nodes = 80;
    let (m1, k1) = irregular(nodes);
    let n = 2 * nodes;
    let spin = 0.05;
    let mut m = BandMatrix::zeros(n, 3, 3);
    let mut g = BandMatrix::zeros(n, 3, 3);
    let mut k = BandMatrix::zeros(n, 3, 3);
    for i in 0..nodes {
        for j in i.saturating_sub(1)..=(i + 1).min(nodes - 1) {
            let (mij, kij) = (m1.get(i, j), k1.get(i, j));
            for d in 0..2 {
                m.set(2 * i + d, 2 * j + d, mij);
                k.set(2 * i + d, 2 * j + d, kij - spin * spin * mij);
            }
            g.set(2 * i, 2 * j + 1, -2.0 * spin * mij);
            g.set(2 * i + 1, 2 * j, 2.0 * spin * mij);
        }
    }
    let dense = gyroscopic_modes(&m, &g, &k, &opts(6, EigenMethod::Dense)).unwrap();
    let band = gyroscopic_modes(&m, &g, &k, &opts(6, EigenMethod::ShiftInvert)).unwrap();
    for (d, b) in dense.modes.iter().zip(&band.modes) {
        assert!(
            (d.omega - b.omega).abs() <= 1e-9 * d.omega,
            "{} {}",
            d.omega,
            b.omega
        );
        assert!(
            d.residual < 1e-9 && b.residual < 1e-9,
            "{} {}",
            d.residual,
            b.residual
        );
    }
}

#[test]
fn bad_input_and_singular_stiffness_are_errors() {
    let (m, k) = chain(10, 1.0, 1.0);
    let empty = BandMatrix::zeros(0, 0, 0);
    let err = undamped_modes(&empty, &empty, &ModesOptions::default()).unwrap_err();
    assert!(
        matches!(&err, ModesError::Input(s) if s.contains("0 degrees")),
        "{err}"
    );
    let err = undamped_modes(&m, &k, &opts(11, EigenMethod::Auto)).unwrap_err();
    assert!(
        matches!(&err, ModesError::Input(s) if s.contains("nev = 11")),
        "{err}"
    );
    let (m5, _) = chain(5, 1.0, 1.0);
    let err = undamped_modes(&m5, &k, &opts(2, EigenMethod::Auto)).unwrap_err();
    assert!(
        matches!(&err, ModesError::Input(s) if s.contains("M is 5 × 5")),
        "{err}"
    );
    let mut asym = k.clone();
    asym.set(0, 1, -2.0);
    let err = undamped_modes(&m, &asym, &opts(2, EigenMethod::Auto)).unwrap_err();
    assert!(
        matches!(&err, ModesError::Input(s) if s.contains("K must be symmetric")),
        "{err}"
    );
    let neg = BandMatrix::diagonal(&[1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    let err = undamped_modes(&neg, &k, &opts(2, EigenMethod::Dense)).unwrap_err();
    assert_eq!(err, ModesError::NotPositiveDefinite("M"));
    // Free–free chain: K singular (a rigid-body mode).
    let mut free = k.clone();
    free.set(0, 0, 1.0);
    let err = undamped_modes(&m, &free, &opts(2, EigenMethod::ShiftInvert)).unwrap_err();
    assert!(matches!(err, ModesError::Singular { .. }), "{err}");
    assert!(err.to_string().contains("negative shift"));
    let g = BandMatrix::zeros(10, 0, 0);
    let err = gyroscopic_modes(&m, &g, &free, &opts(2, EigenMethod::ShiftInvert)).unwrap_err();
    assert!(matches!(err, ModesError::Singular { .. }), "{err}");
    let mut not_skew = BandMatrix::zeros(10, 1, 1);
    not_skew.set(0, 1, 1.0);
    not_skew.set(1, 0, 1.0);
    let err = gyroscopic_modes(&m, &not_skew, &k, &opts(2, EigenMethod::Auto)).unwrap_err();
    assert!(
        matches!(&err, ModesError::Input(s) if s.contains("skew")),
        "{err}"
    );
    // With a negative shift the rigid-body mode comes out at ω = 0.
    let shifted = ModesOptions {
        shift: -0.1,
        ..opts(2, EigenMethod::ShiftInvert)
    };
    let modes = undamped_modes(&m, &free, &shifted).unwrap();
    assert!(
        modes.modes[0].omega.abs() < 1e-6,
        "{}",
        modes.modes[0].omega
    );
    let dense = undamped_modes(&m, &free, &opts(2, EigenMethod::Dense)).unwrap();
    assert!((modes.modes[1].omega - dense.modes[1].omega).abs() < 1e-10);
}
