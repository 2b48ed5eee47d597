//! Band matrices and their LU factors (partial pivoting, LAPACK's band layout).

use super::ModesError;
use nalgebra::DMatrix;

/// An `n × n` band matrix: entries `(i, j)` with `j − upper ≤ i ≤ j + lower`, stored by
/// columns (`lower + upper + 1` per column).
#[derive(Debug, Clone, PartialEq)]
pub struct BandMatrix {
    n: usize,
    pub(super) lower: usize,
    pub(super) upper: usize,
    pub(super) data: Vec<f64>,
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
    pub(super) fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// `max |A − s Aᵀ|` over the band (s = 1: symmetry, s = −1: skew-symmetry defect).
    pub(super) fn symmetry_defect(&self, s: f64) -> f64 {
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
    pub(super) fn is_positive_definite(&self) -> bool {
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

    pub(super) fn lu_named(&self, what: &'static str) -> Result<BandLu, ModesError> {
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
