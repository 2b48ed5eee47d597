//! Linearised modes of large banded systems `M q̈ + G q̇ + K q = 0` about an equilibrium:
//! `M` symmetric positive definite (lumped: diagonal, or consistent: banded), `K` symmetric
//! banded, `G` skew-symmetric banded (Coriolis, `2 M Ω×`). Everything is in the caller's
//! (non-dimensional) units: frequencies come out in the inverse of the time unit of `M`, `K`.
//!
//! # API
//!
//! ```text
//! pub struct BandMatrix                     // n × n, `lower` / `upper` bandwidths
//!   BandMatrix::zeros(n, lower, upper) -> BandMatrix
//!   BandMatrix::diagonal(d: &[f64]) -> BandMatrix
//!   .dim() .lower() .upper() .get(i, j) .set(i, j, v) .add(i, j, v)   // set/add panic outside
//!   .mul_vec(&x, &mut y)   .to_dense() -> DMatrix<f64>   .lu() -> Result<BandLu, ModesError>
//! pub struct BandLu                          // partial pivoting, O(n·b²); solves allocate nothing
//!   .dim()   .solve_in_place(&mut b)
//! pub enum EigenMethod { Auto, Dense, ShiftInvert }
//! pub struct ModesOptions { pub nev: usize, pub method: EigenMethod, pub shift: f64,
//!     pub tol: f64, pub max_krylov: Option<usize> }                    // Default: 6 modes
//! pub const DENSE_LIMIT_UNDAMPED: usize = 800;   // Auto: dense up to this many DOF
//! pub const DENSE_LIMIT_GYROSCOPIC: usize = 300;
//! pub struct Mode { pub eigenvalue: f64, pub omega: f64, pub shape: Vec<f64>, pub residual: f64 }
//! pub struct Modes { pub modes: Vec<Mode>, pub method: &'static str, pub krylov_dim: usize }
//! pub struct GyroscopicMode { pub lambda: Complex<f64>, pub omega: f64,
//!     pub shape: Vec<Complex<f64>>, pub residual: f64 }
//! pub struct GyroscopicModes { pub modes: Vec<GyroscopicMode>, pub method: &'static str,
//!     pub krylov_dim: usize }
//! pub fn undamped_modes(m: &BandMatrix, k: &BandMatrix, opts: &ModesOptions)
//!     -> Result<Modes, ModesError>;
//! pub fn gyroscopic_modes(m: &BandMatrix, g: &BandMatrix, k: &BandMatrix, opts: &ModesOptions)
//!     -> Result<GyroscopicModes, ModesError>;
//! pub enum ModesError { Input(String), Singular { what: &'static str, column: usize },
//!     NotPositiveDefinite(&'static str), NotConverged { converged, wanted, krylov_dim } }
//! ```
//!
//! * Undamped (`K φ = ω² M φ`): dense path, `SymmetricEigen` of `L⁻¹ K L⁻ᵀ` (`M = L Lᵀ`),
//!   up to [`DENSE_LIMIT_UNDAMPED`] DOF; beyond, shift-invert Lanczos on the band LU of
//!   `K − σ M` in the `M` inner product, with full reorthogonalisation, the Krylov dimension
//!   growing until the wanted Ritz pairs converge. Modes are `M`-orthonormal (`φᵀ M φ = 1`).
//!   `omega = √λ`, or `−√(−λ)` for an unstable mode (`λ < 0`).
//! * Gyroscopic: the first-order pencil `A x = λ B x` of `x = (q, q̇)`, interleaved DOF by DOF
//!   (`x = (q₀, v₀, q₁, v₁, …)`) so that it stays banded. Dense path: the complex eigenvalues
//!   (real Schur form) of `B⁻¹A` up to [`DENSE_LIMIT_GYROSCOPIC`] DOF, each shape the null
//!   vector of `λ²M + λG + K` by inverse iteration; beyond, shift-invert Arnoldi on
//!   `(A − σB)⁻¹ B` (real shift σ, full reorthogonalisation, growing Krylov dimension). Of each
//!   conjugate pair the eigenvalue with `Im λ ≥ 0` is kept; `omega = Im λ`; shapes are scaled
//!   so that their largest component is 1.
//! * Both return the `nev` eigenvalues nearest the shift σ (the lowest frequencies for
//!   σ = 0, the default, or any σ at or below the lowest eigenvalue; a real σ orders ±iω by ω
//!   too), sorted by frequency, each with its residual `‖(λ²M + λG + K) φ‖ / ‖φ‖` (G = 0 for
//!   the undamped problem). σ = 0 needs a nonsingular `K` (rigid-body modes: give σ < 0).

use nalgebra::Complex;
use thiserror::Error;

mod band;
mod gyroscopic;
mod undamped;

pub use band::{BandLu, BandMatrix};
pub use gyroscopic::gyroscopic_modes;
pub use undamped::undamped_modes;

/// Every way a modal analysis can fail.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModesError {
    #[error("invalid modal-analysis input: {0}")]
    Input(String),
    #[error(
        "{what} is singular to working precision (zero pivot in column {column}); \
         for rigid-body modes give a negative shift"
    )]
    Singular { what: &'static str, column: usize },
    #[error("{0} is not positive definite")]
    NotPositiveDefinite(&'static str),
    #[error(
        "the eigensolver did not converge: {converged} of {wanted} modes at Krylov \
         dimension {krylov_dim} (raise max_krylov or relax tol)"
    )]
    NotConverged {
        converged: usize,
        wanted: usize,
        krylov_dim: usize,
    },
}

/// Which eigensolver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EigenMethod {
    /// Dense up to [`DENSE_LIMIT_UNDAMPED`] / [`DENSE_LIMIT_GYROSCOPIC`] DOF, shift-invert
    /// beyond.
    #[default]
    Auto,
    Dense,
    ShiftInvert,
}

/// `EigenMethod::Auto` solves undamped problems of up to this many DOF densely.
pub const DENSE_LIMIT_UNDAMPED: usize = 800;
/// `EigenMethod::Auto` solves gyroscopic problems of up to this many DOF densely.
pub const DENSE_LIMIT_GYROSCOPIC: usize = 300;

/// Settings of a modal analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesOptions {
    /// How many modes (lowest frequencies), at least 1 and at most the DOF count.
    pub nev: usize,
    pub method: EigenMethod,
    /// Real shift σ of shift-invert (0: the lowest modes of a nonsingular K).
    pub shift: f64,
    /// Relative convergence tolerance of the Ritz pairs (shift-invert).
    pub tol: f64,
    /// Largest Krylov dimension (default: the problem's size).
    pub max_krylov: Option<usize>,
}

impl Default for ModesOptions {
    fn default() -> Self {
        Self {
            nev: 6,
            method: EigenMethod::Auto,
            shift: 0.0,
            tol: 1e-12,
            max_krylov: None,
        }
    }
}

/// One mode of `K φ = ω² M φ`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// `λ = ω²`.
    pub eigenvalue: f64,
    /// `√λ` (or `−√(−λ)` when `λ < 0`, an unstable mode).
    pub omega: f64,
    /// `M`-orthonormal shape (`φᵀ M φ = 1`), its largest component positive.
    pub shape: Vec<f64>,
    /// `‖K φ − λ M φ‖ / ‖φ‖`.
    pub residual: f64,
}

/// The lowest modes of an undamped problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    pub modes: Vec<Mode>,
    /// `"dense"` or `"shift-invert Lanczos"`.
    pub method: &'static str,
    /// Krylov dimension used (0 for dense).
    pub krylov_dim: usize,
}

/// One mode of `M q̈ + G q̇ + K q = 0`: `q = Re(φ e^{λt})`.
#[derive(Debug, Clone, PartialEq)]
pub struct GyroscopicMode {
    pub lambda: Complex<f64>,
    /// `Im λ`.
    pub omega: f64,
    /// Complex shape, scaled so that its largest component is 1.
    pub shape: Vec<Complex<f64>>,
    /// `‖(λ²M + λG + K) φ‖ / ‖φ‖`.
    pub residual: f64,
}

/// The lowest modes of a gyroscopic problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GyroscopicModes {
    pub modes: Vec<GyroscopicMode>,
    /// `"dense"` or `"shift-invert Arnoldi"`.
    pub method: &'static str,
    pub krylov_dim: usize,
}

/// Eigenvalues with their (unnormalised) shapes.
type RealPairs = Vec<(f64, Vec<f64>)>;
type ComplexPairs = Vec<(Complex<f64>, Vec<Complex<f64>>)>;

fn input<T>(m: String) -> Result<T, ModesError> {
    Err(ModesError::Input(m))
}

/// The checks both problems make: sizes, `nev`, options, finite entries, symmetry of `M`
/// and `K` (to 1e-12 of their largest entry).
fn validate(
    m: &BandMatrix,
    k: &BandMatrix,
    g: Option<&BandMatrix>,
    opts: &ModesOptions,
) -> Result<usize, ModesError> {
    let n = k.dim();
    if n == 0 {
        return input("the system has 0 degrees of freedom; it needs at least 1".into());
    }
    let mut named = vec![("M", m), ("K", k)];
    if let Some(g) = g {
        named.push(("G", g));
    }
    for (name, a) in &named {
        if a.dim() != n {
            return input(format!("{name} is {0} × {0}, K is {n} × {n}", a.dim()));
        }
        if a.data.iter().any(|v| !v.is_finite()) {
            return input(format!("{name} has a non-finite entry"));
        }
    }
    for (name, a, s) in [("M", m, 1.0), ("K", k, 1.0)]
        .into_iter()
        .chain(g.map(|g| ("G", g, -1.0)))
    {
        let defect = a.symmetry_defect(s);
        if defect > 1e-12 * a.max_abs() {
            let kind = if s > 0.0 {
                "symmetric"
            } else {
                "skew-symmetric"
            };
            return input(format!(
                "{name} must be {kind}; its largest defect is {defect:e}"
            ));
        }
    }
    if !m.is_positive_definite() {
        return Err(ModesError::NotPositiveDefinite("M"));
    }
    if opts.nev == 0 || opts.nev > n {
        return input(format!(
            "nev = {}: the number of modes must be between 1 and the {n} degrees of freedom",
            opts.nev
        ));
    }
    if !opts.shift.is_finite() {
        return input(format!("shift = {}: must be finite", opts.shift));
    }
    if !(opts.tol.is_finite() && opts.tol > 0.0 && opts.tol < 1.0) {
        return input(format!("tol = {}: must lie in (0, 1)", opts.tol));
    }
    if opts.max_krylov.is_some_and(|m| m < opts.nev) {
        return input(format!(
            "max_krylov = {:?}: must be at least nev = {}",
            opts.max_krylov, opts.nev
        ));
    }
    Ok(n)
}

/// `A + s B` for two band matrices of the same size.
fn combine(a: &BandMatrix, b: &BandMatrix, s: f64) -> BandMatrix {
    let n = a.dim();
    let mut c = BandMatrix::zeros(n, a.lower.max(b.lower), a.upper.max(b.upper));
    for j in 0..n {
        for i in j.saturating_sub(c.upper)..=(j + c.lower).min(n - 1) {
            let v = a.get(i, j) + s * b.get(i, j);
            if v != 0.0 {
                c.set(i, j, v);
            }
        }
    }
    c
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// A deterministic start vector (SplitMix64 in [−1, 1)).
fn start_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

/// The Krylov dimensions tried: from `2 nev + 20` (at least 40) up by half each time, to
/// `max`.
fn krylov_sizes(nev: usize, max: usize) -> impl Iterator<Item = usize> {
    let first = (2 * nev + 20).max(40).min(max);
    std::iter::successors(Some(first), move |&m| {
        (m < max).then(|| (m + m / 2).min(max))
    })
}
