//! The elastic model's residual form for IDA (issue 10, item 2):
//!
//!   F(τ, y, y') = [q' − v; R(q, v, v')] = 0,   y = [q, v],
//!
//! with R the equations of motion's residual (module docs of [`super`]). R is affine in the
//! accelerations, R(q, v, v') = M(q) v' + R(q, v, 0), so the residual needs the mass matrix
//! but no factorisation of it, and the iteration matrix
//!
//!   ∂F/∂y + c_j ∂F/∂y' = [[c_j I, −I], [∂R(q, v, v')/∂q, ∂R/∂v] + [0, c_j M(q)]]
//!
//! is assembled from the structured ∂R(q, v, 0)/∂(q, v), the mass matrix's derivative
//! ∂(M(q) z)/∂q at z = v' ([`structured`](super::structured)) and c_j M(q): no M⁻¹ product.

use super::structured::Part;
use super::ElasticModel;
use crate::solver::{DaeJacobian, DaeSystem, JacobianMatrix, ModelError};
use nalgebra::DMatrix;

impl DaeSystem for ElasticModel {
    fn dim(&self) -> usize {
        2 * self.n
    }

    fn residual(
        &mut self,
        tau: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let n = self.n;
        let (q, v) = y.split_at(n);
        let (qp, vp) = yp.split_at(n);
        let (top, bottom) = r.split_at_mut(n);
        for i in 0..n {
            top[i] = qp[i] - v[i];
        }
        // R(q, v, 0), then + M(q) v'.
        self.residual_structured(q, v, Part::All, bottom);
        let m = self.assembled_mass(q);
        for c in 0..n {
            let z = vp[c];
            if z != 0.0 {
                for (rr, mm) in bottom.iter_mut().zip(m.column(c).iter()) {
                    *rr += mm * z;
                }
            }
        }
        self.work.mass = Some(m);
        if r.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::recoverable(format!(
                "non-finite residual at τ = {}",
                crate::check::show(tau)
            )));
        }
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn DaeJacobian> {
        Some(self)
    }

    fn differential_components(&self) -> Option<Vec<bool>> {
        // Every component is differential: the mass matrix is positive definite.
        Some(vec![true; 2 * self.n])
    }
}

impl DaeJacobian for ElasticModel {
    fn iteration_matrix(
        &mut self,
        tau: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        _r: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let n = self.n;
        let (q, v) = y.split_at(n);
        let vp = &yp[n..];
        let mut cols = std::mem::replace(&mut self.work.cols, DMatrix::zeros(0, 0));
        // ∂R(q, v, v')/∂(q, v) at fixed v' (the mass derivative taken at z = v').
        self.structured_residual_jacobian(q, v, vp, Part::All, &mut cols);
        let m = self.assembled_mass(q);
        for i in 0..n {
            jac.set(i, i, cj);
            jac.set(i, n + i, -1.0);
        }
        for c in 0..n {
            for r in 0..n {
                jac.set(n + r, c, cols[(r, c)]);
                jac.set(n + r, n + c, cols[(r, n + c)] + cj * m[(r, c)]);
            }
        }
        self.work.mass = Some(m);
        self.work.cols = cols;
        Ok(())
    }
}
