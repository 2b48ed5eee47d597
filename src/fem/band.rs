//! A small general band matrix with LU factorisation without pivoting, for the static
//! equilibrium (Newton) and the inverse iterations of the finite-element ribbon, whose
//! stiffness matrices are diagonally dominant enough in practice; a zero or non-finite pivot
//! is reported, not divided by.

/// An `n × n` matrix with `k` sub- and super-diagonals, stored by rows: row `i` holds columns
/// `i − k ..= i + k` at `data[i * (2k + 1) + (j + k − i)]`.
#[derive(Debug, Clone)]
pub struct Band {
    pub n: usize,
    pub k: usize,
    data: Vec<f64>,
}

impl Band {
    pub fn zeros(n: usize, k: usize) -> Self {
        Self {
            n,
            k,
            data: vec![0.0; n * (2 * k + 1)],
        }
    }

    pub fn fill_zero(&mut self) {
        self.data.fill(0.0);
    }

    fn at(&self, i: usize, j: usize) -> usize {
        debug_assert!(
            i + self.k >= j && j + self.k >= i,
            "({i}, {j}) outside the band"
        );
        i * (2 * self.k + 1) + (j + self.k - i)
    }

    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && i + self.k >= j && j + self.k >= i
    }

    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[self.at(i, j)]
    }

    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let a = self.at(i, j);
        self.data[a] += v;
    }

    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        let a = self.at(i, j);
        self.data[a] = v;
    }

    /// y = A x.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.n) {
            let lo = i.saturating_sub(self.k);
            let hi = (i + self.k).min(self.n - 1);
            *yi = (lo..=hi).map(|j| self.get(i, j) * x[j]).sum();
        }
    }

    /// In-place LU (Doolittle, no pivoting): L (unit) below, U on and above the diagonal.
    pub fn factor(&mut self) -> Result<(), String> {
        let (n, k) = (self.n, self.k);
        for p in 0..n {
            let piv = self.get(p, p);
            if !(piv.is_finite() && piv != 0.0) {
                return Err(format!("zero or non-finite pivot {piv} at row {p} of {n}"));
            }
            let hi = (p + k).min(n - 1);
            for i in p + 1..=hi {
                let l = self.get(i, p) / piv;
                self.set(i, p, l);
                if l != 0.0 {
                    for j in p + 1..=hi {
                        let v = self.get(p, j);
                        self.add(i, j, -l * v);
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves A x = b in place with the factors of [`factor`](Self::factor).
    pub fn solve(&self, b: &mut [f64]) {
        let (n, k) = (self.n, self.k);
        for i in 0..n {
            let lo = i.saturating_sub(k);
            let s: f64 = (lo..i).map(|j| self.get(i, j) * b[j]).sum();
            b[i] -= s;
        }
        for i in (0..n).rev() {
            let hi = (i + k).min(n - 1);
            let s: f64 = (i + 1..=hi).map(|j| self.get(i, j) * b[j]).sum();
            b[i] = (b[i] - s) / self.get(i, i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_lu_solves_a_tridiagonal_system() {
        let n = 50;
        let mut a = Band::zeros(n, 2);
        for i in 0..n {
            a.set(i, i, 4.0);
            if i + 1 < n {
                a.set(i, i + 1, -1.0);
                a.set(i + 1, i, -1.5);
            }
            if i + 2 < n {
                a.set(i, i + 2, 0.3);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        a.mul(&x, &mut b);
        a.factor().unwrap();
        a.solve(&mut b);
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-13);
        }
    }
}
