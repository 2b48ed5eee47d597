/// Storage of a system's Jacobian, which also picks CVODE's direct linear solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianStructure {
    Dense,
    /// Nonzeros only for `j − upper ≤ i ≤ j + lower` (row `i`, column `j`).
    Band {
        upper: usize,
        lower: usize,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layout {
    /// Column-major `n × n`.
    Dense,
    /// SUNDIALS band storage: column `j` holds rows `j − smu ..= j + lower` with leading
    /// dimension `ldim = smu + lower + 1`; `smu = upper + lower` leaves room for LU fill-in.
    Band {
        upper: usize,
        lower: usize,
        smu: usize,
        ldim: usize,
    },
}

/// A Jacobian being filled in by a model: a safe view of SUNDIALS's dense or band matrix.
#[derive(Debug)]
pub struct JacobianMatrix<'a> {
    data: &'a mut [f64],
    n: usize,
    layout: Layout,
}

impl<'a> JacobianMatrix<'a> {
    /// A dense column-major `n × n` view.
    pub fn dense(data: &'a mut [f64], n: usize) -> Self {
        assert_eq!(data.len(), n * n, "dense Jacobian storage");
        Self {
            data,
            n,
            layout: Layout::Dense,
        }
    }

    /// A view of SUNDIALS band storage (`smu` stored upper bandwidth, `ldim` column stride).
    pub fn band(
        data: &'a mut [f64],
        n: usize,
        upper: usize,
        lower: usize,
        smu: usize,
        ldim: usize,
    ) -> Self {
        assert_eq!(data.len(), n * ldim, "band Jacobian storage");
        assert!(smu >= upper && ldim == smu + lower + 1, "band layout");
        Self {
            data,
            n,
            layout: Layout::Band {
                upper,
                lower,
                smu,
                ldim,
            },
        }
    }

    /// Dimension of the (square) matrix.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The structure this matrix stores.
    pub fn structure(&self) -> JacobianStructure {
        match self.layout {
            Layout::Dense => JacobianStructure::Dense,
            Layout::Band { upper, lower, .. } => JacobianStructure::Band { upper, lower },
        }
    }

    /// Whether entry `(i, j)` is stored.
    pub fn in_structure(&self, i: usize, j: usize) -> bool {
        i < self.n
            && j < self.n
            && match self.layout {
                Layout::Dense => true,
                Layout::Band { upper, lower, .. } => i + upper >= j && i <= j + lower,
            }
    }

    fn index(&self, i: usize, j: usize) -> usize {
        assert!(
            self.in_structure(i, j),
            "Jacobian entry ({i}, {j}) lies outside the declared {:?}",
            self.structure()
        );
        match self.layout {
            Layout::Dense => j * self.n + i,
            Layout::Band { smu, ldim, .. } => j * ldim + (i + smu - j),
        }
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[self.index(i, j)]
    }

    /// Sets entry `(i, j)`; it must lie inside the declared structure.
    pub fn set(&mut self, i: usize, j: usize, value: f64) {
        let k = self.index(i, j);
        self.data[k] = value;
    }

    /// Adds to entry `(i, j)`.
    pub fn add(&mut self, i: usize, j: usize, value: f64) {
        let k = self.index(i, j);
        self.data[k] += value;
    }

    /// Sets every stored entry to zero.
    pub fn fill_zero(&mut self) {
        self.data.fill(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_indexing_matches_sundials_layout() {
        // n = 4, upper 1, lower 1, smu 2, ldim 4.
        let mut data = vec![0.0; 16];
        let mut m = JacobianMatrix::band(&mut data, 4, 1, 1, 2, 4);
        m.set(0, 0, 1.0);
        m.set(1, 0, 2.0);
        m.set(0, 1, 3.0);
        assert!(!m.in_structure(2, 0));
        assert!(!m.in_structure(0, 2));
        assert_eq!(m.get(1, 0), 2.0);
        // SUNDIALS: column j, row i at data[j*ldim + i - j + smu].
        assert_eq!(data[2], 1.0);
        assert_eq!(data[3], 2.0);
        assert_eq!(data[4 + 1], 3.0);
    }

    #[test]
    #[should_panic(expected = "outside the declared")]
    fn band_rejects_entries_outside_the_band() {
        let mut data = vec![0.0; 16];
        let mut m = JacobianMatrix::band(&mut data, 4, 1, 1, 2, 4);
        m.set(3, 0, 1.0);
    }
}
