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

use nalgebra::{Complex, DMatrix, DVector, SymmetricEigen};
use thiserror::Error;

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

/// An `n × n` band matrix: entries `(i, j)` with `j − upper ≤ i ≤ j + lower`, stored by
/// columns (`lower + upper + 1` per column).
#[derive(Debug, Clone, PartialEq)]
pub struct BandMatrix {
    n: usize,
    lower: usize,
    upper: usize,
    data: Vec<f64>,
}

impl BandMatrix {
    /// The zero matrix (bandwidths clipped to `n − 1`).
    pub fn zeros(n: usize, lower: usize, upper: usize) -> Self {
        let (lower, upper) = (
            lower.min(n.saturating_sub(1)),
            upper.min(n.saturating_sub(1)),
        );
        Self {
            n,
            lower,
            upper,
            data: vec![0.0; n * (lower + upper + 1)],
        }
    }

    /// The diagonal matrix `diag(d)`.
    pub fn diagonal(d: &[f64]) -> Self {
        Self {
            n: d.len(),
            lower: 0,
            upper: 0,
            data: d.to_vec(),
        }
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    pub fn lower(&self) -> usize {
        self.lower
    }

    pub fn upper(&self) -> usize {
        self.upper
    }

    /// Whether `(i, j)` is stored.
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && i + self.upper >= j && i <= j + self.lower
    }

    fn index(&self, i: usize, j: usize) -> usize {
        assert!(
            self.in_band(i, j),
            "band matrix entry ({i}, {j}) lies outside n = {}, lower {}, upper {}",
            self.n,
            self.lower,
            self.upper
        );
        j * (self.lower + self.upper + 1) + (i + self.upper - j)
    }

    /// Overwrites the matrix with `Σ s_k A_k` of matrices of its own size and bandwidths
    /// (entry by entry over the stored band; allocates nothing).
    pub fn set_combination(&mut self, terms: &[(f64, &BandMatrix)]) {
        for (_, a) in terms {
            assert!(
                a.n == self.n && a.lower == self.lower && a.upper == self.upper,
                "band combination of matrices of another shape"
            );
        }
        for (k, out) in self.data.iter_mut().enumerate() {
            *out = terms.iter().map(|(s, a)| s * a.data[k]).sum();
        }
    }

    /// Replaces row and column `i` by those of the identity.
    pub fn set_identity_row_col(&mut self, i: usize) {
        let lo = i.saturating_sub(self.lower.max(self.upper));
        let hi = (i + self.lower.max(self.upper)).min(self.n - 1);
        for j in lo..=hi {
            if self.in_band(i, j) {
                self.set(i, j, 0.0);
            }
            if self.in_band(j, i) {
                self.set(j, i, 0.0);
            }
        }
        self.set(i, i, 1.0);
    }

    /// Sets every entry to zero (the matrix is refilled in place).
    pub fn fill_zero(&mut self) {
        self.data.fill(0.0);
    }

    /// Entry `(i, j)` (0 outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if self.in_band(i, j) {
            self.data[self.index(i, j)]
        } else {
            0.0
        }
    }

    /// Sets entry `(i, j)`, which must lie inside the band.
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        let k = self.index(i, j);
        self.data[k] = v;
    }

    /// Adds to entry `(i, j)`, which must lie inside the band.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.index(i, j);
        self.data[k] += v;
    }

    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        assert!(x.len() == self.n && y.len() == self.n, "band product sizes");
        y.fill(0.0);
        let ld = self.lower + self.upper + 1;
        for j in 0..self.n {
            let xj = x[j];
            let col = &self.data[j * ld..(j + 1) * ld];
            let (i0, i1) = (
                j.saturating_sub(self.upper),
                (j + self.lower).min(self.n - 1),
            );
            for i in i0..=i1 {
                y[i] += col[i + self.upper - j] * xj;
            }
        }
    }

    /// The matrix as a dense one.
    pub fn to_dense(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }

    /// Largest absolute entry.
    fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// `max |A − s Aᵀ|` over the band (s = 1: symmetry, s = −1: skew-symmetry defect).
    fn symmetry_defect(&self, s: f64) -> f64 {
        let mut d = 0.0f64;
        for j in 0..self.n {
            for i in j.saturating_sub(self.upper)..=(j + self.lower).min(self.n - 1) {
                d = d.max((self.get(i, j) - s * self.get(j, i)).abs());
            }
        }
        d
    }

    /// Whether the (symmetric) matrix is positive definite: a band Cholesky factorisation,
    /// `O(n · b²)`.
    fn is_positive_definite(&self) -> bool {
        let (n, b) = (self.n, self.lower.max(self.upper));
        // l[j][r]: L(j, j − b + r) for r in 0..=b (row j of L, the band's width).
        let mut l = vec![vec![0.0; b + 1]; n];
        for j in 0..n {
            for i in j.saturating_sub(b)..=j {
                let mut sum = self.get(j, i);
                for k in j.saturating_sub(b).max(i.saturating_sub(b))..i {
                    sum -= l[j][k + b - j] * l[i][k + b - i];
                }
                if i == j {
                    if sum.is_nan() || sum <= 0.0 {
                        return false;
                    }
                    l[j][b] = sum.sqrt();
                } else {
                    l[j][i + b - j] = sum / l[i][b];
                }
            }
        }
        true
    }

    /// LU factorisation with partial pivoting (LAPACK's `dgbtf2`): `O(n · lower · (lower +
    /// upper))`. A pivot below `n ε max|A|` is a [`ModesError::Singular`].
    pub fn lu(&self) -> Result<BandLu, ModesError> {
        self.lu_named("the matrix")
    }

    fn lu_named(&self, what: &'static str) -> Result<BandLu, ModesError> {
        let mut lu = self.lu_storage();
        self.factor_into(what, &mut lu)?;
        Ok(lu)
    }

    /// Storage for [`lu_into`](Self::lu_into) of this matrix's size and bandwidths.
    pub fn lu_storage(&self) -> BandLu {
        let (n, kl, ku) = (self.n, self.lower, self.upper);
        let kv = kl + ku;
        let ld = kl + kv + 1;
        BandLu {
            n,
            kl,
            kv,
            ld,
            ab: vec![0.0; n * ld],
            ipiv: vec![0; n],
        }
    }

    /// As [`lu`](Self::lu), into `lu` (from [`lu_storage`](Self::lu_storage) of a matrix of
    /// this shape): allocates nothing, for factorisations repeated at every step.
    pub fn lu_into(&self, lu: &mut BandLu) -> Result<(), ModesError> {
        self.factor_into("the matrix", lu)
    }

    fn factor_into(&self, what: &'static str, lu: &mut BandLu) -> Result<(), ModesError> {
        let (n, kl, ku) = (self.n, self.lower, self.upper);
        let kv = kl + ku;
        let ld = kl + kv + 1;
        assert!(
            lu.n == n && lu.kl == kl && lu.kv == kv,
            "band LU storage of another shape"
        );
        let ab = &mut lu.ab;
        let ipiv = &mut lu.ipiv;
        ab.fill(0.0);
        let lda = kl + ku + 1;
        for j in 0..n {
            for i in j.saturating_sub(ku)..=(j + kl).min(n.saturating_sub(1)) {
                ab[j * ld + kv + i - j] = self.data[j * lda + i + ku - j];
            }
        }
        let at = |i: usize, j: usize| j * ld + kv + i - j;
        let tiny = (n as f64) * f64::EPSILON * self.max_abs();
        let mut ju = 0usize;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let mut jp = 0;
            let mut best = ab[at(j, j)].abs();
            for r in 1..=km {
                let v = ab[at(j + r, j)].abs();
                if v > best {
                    best = v;
                    jp = r;
                }
            }
            ipiv[j] = j + jp;
            if best <= tiny || !best.is_finite() {
                return Err(ModesError::Singular { what, column: j });
            }
            ju = ju.max((j + ku + jp).min(n - 1));
            if jp != 0 {
                for c in j..=ju {
                    ab.swap(at(j, c), at(j + jp, c));
                }
            }
            let pivot = ab[at(j, j)];
            for r in 1..=km {
                ab[at(j + r, j)] /= pivot;
            }
            for c in j + 1..=ju {
                let u = ab[at(j, c)];
                if u != 0.0 {
                    for r in 1..=km {
                        ab[at(j + r, c)] -= ab[at(j + r, j)] * u;
                    }
                }
            }
        }
        Ok(())
    }
}

/// The LU factors of a [`BandMatrix`] (LAPACK band layout, `U` with `lower + upper` upper
/// diagonals for the fill-in).
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    kl: usize,
    kv: usize,
    ld: usize,
    ab: Vec<f64>,
    ipiv: Vec<usize>,
}

impl BandLu {
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Overwrites `b` with `A⁻¹ b`; allocates nothing.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        assert_eq!(b.len(), self.n, "band LU right-hand side length");
        let (n, kl, kv, ld) = (self.n, self.kl, self.kv, self.ld);
        let at = |i: usize, j: usize| j * ld + kv + i - j;
        for j in 0..n {
            let l = self.ipiv[j];
            if l != j {
                b.swap(l, j);
            }
            let bj = b[j];
            for r in 1..=kl.min(n - 1 - j) {
                b[j + r] -= self.ab[at(j + r, j)] * bj;
            }
        }
        for j in (0..n).rev() {
            b[j] /= self.ab[at(j, j)];
            let bj = b[j];
            for i in j.saturating_sub(kv)..j {
                b[i] -= self.ab[at(i, j)] * bj;
            }
        }
    }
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

/// The Krylov dimensions tried: from `2 nev + 20` (at least 40) up by half each time, to
/// `max`.
fn krylov_sizes(nev: usize, max: usize) -> impl Iterator<Item = usize> {
    let first = (2 * nev + 20).max(40).min(max);
    std::iter::successors(Some(first), move |&m| {
        (m < max).then(|| (m + m / 2).min(max))
    })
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
