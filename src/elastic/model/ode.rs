//! The first-order system: the elastic model as an `OdeSystem` (y = [q, q']), its
//! accelerations −M⁻¹ R and the Jacobian, structured or by dual numbers, and the linearised
//! stiffness and gyroscopic matrices.

use super::{structured, Dual8, DualResidual, ElasticModel, Part, CHUNK};
use crate::solver::{ImplicitJacobian, Jacobian, JacobianMatrix, ModelError, OdeSystem, SplitRhs};
use nalgebra::DMatrix;

impl ElasticModel {
    /// ∂R/∂y (y = [q, q']) at fixed q'' by forward-mode AD in chunks of 8 directions.
    #[cfg(test)]
    fn residual_jacobian(&mut self, q: &[f64], qp: &[f64], qpp: &[f64], out: &mut DMatrix<f64>) {
        self.dual_jacobian(Self::residual::<Dual8>, q, qp, qpp, out);
    }

    /// ∂F/∂y of the residual-like `f` (y = [q, q']) at fixed q'' by forward-mode AD.
    fn dual_jacobian(
        &mut self,
        f: DualResidual,
        q: &[f64],
        qp: &[f64],
        qpp: &[f64],
        out: &mut DMatrix<f64>,
    ) {
        let n = self.n;
        let mut dq = std::mem::take(&mut self.work.dq);
        let mut dres = std::mem::take(&mut self.work.dres);
        for start in (0..2 * n).step_by(CHUNK) {
            for i in 0..2 * n {
                let v = if i < n { q[i] } else { qp[i - n] };
                dq[i] = Dual8::from(v);
                if i >= start && i < start + CHUNK {
                    dq[i] = dq[i].derivative(i - start);
                }
            }
            let (dqa, dqb) = dq.split_at(n);
            f(self, dqa, dqb, qpp, &mut dres);
            for r in 0..n {
                let eps = dres[r]
                    .eps
                    .unwrap_generic(nalgebra::Const::<CHUNK>, nalgebra::U1);
                for c in start..(start + CHUNK).min(2 * n) {
                    out[(r, c)] = eps[c - start];
                }
            }
        }
        self.work.dq = dq;
        self.work.dres = dres;
    }

    /// K = ∂R/∂q at (q, q' = 0, q'' = 0): the stiffness about a static state (with q at
    /// equilibrium, the linearised model's stiffness; the gyroscopic part is ∂R/∂q'), from the
    /// structured Jacobian (a dual-number pass over every node in 2n/8 chunks costs ~20 ms at
    /// N = 5, M = 50: most of a short run's fixed cost).
    pub fn stiffness_and_gyroscopic(
        &mut self,
        tau: f64,
        q: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        self.set_time(tau);
        let n = self.n;
        let mut d = DMatrix::zeros(n, 2 * n);
        let zeros = vec![0.0; n];
        self.structured_residual_jacobian(q, &zeros, &zeros, Part::All, &mut d);
        (d.columns(0, n).into_owned(), d.columns(n, n).into_owned())
    }

    /// [`ElasticModel::stiffness_and_gyroscopic`] by dual numbers: the independent route the
    /// structured one is tested against.
    #[cfg(test)]
    fn stiffness_and_gyroscopic_dual(&mut self, tau: f64, q: &[f64]) -> DMatrix<f64> {
        self.set_time(tau);
        let n = self.n;
        let mut d = DMatrix::zeros(n, 2 * n);
        let zeros = vec![0.0; n];
        self.residual_jacobian(q, &zeros, &zeros, &mut d);
        d
    }
}

impl OdeSystem for ElasticModel {
    fn dim(&self) -> usize {
        2 * self.n
    }

    fn rhs(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        let n = self.n;
        ydot[..n].copy_from_slice(&y[n..]);
        self.part_accelerations(tau, y, Part::All, &mut ydot[n..])?;
        if ydot[..n].iter().any(|v| !v.is_finite()) {
            return Err(ModelError::recoverable(format!(
                "non-finite velocity at τ = {}",
                crate::check::show(tau)
            )));
        }
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }

    fn split(&mut self) -> Option<&mut dyn SplitRhs> {
        Some(self)
    }
}

impl Jacobian for ElasticModel {
    fn jacobian(
        &mut self,
        tau: f64,
        y: &[f64],
        fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.first_order_jacobian(tau, y, &fy[self.n..], Part::All, jac)
    }
}

impl SplitRhs for ElasticModel {
    fn rhs_explicit(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        let n = self.n;
        ydot[..n].copy_from_slice(&y[n..]);
        self.part_accelerations(tau, y, Part::Explicit, &mut ydot[n..])
    }

    fn rhs_implicit(&mut self, tau: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        let n = self.n;
        ydot[..n].fill(0.0);
        self.part_accelerations(tau, y, Part::Stiff, &mut ydot[n..])
    }

    fn implicit_jacobian(&mut self) -> Option<&mut dyn ImplicitJacobian> {
        Some(self)
    }
}

impl ImplicitJacobian for ElasticModel {
    fn jacobian_implicit(
        &mut self,
        tau: f64,
        y: &[f64],
        fy: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.first_order_jacobian(tau, y, &fy[self.n..], Part::Stiff, jac)
    }
}

impl ElasticModel {
    /// −M⁻¹ R_part(q, q', 0) at (τ, y): the accelerations of one part of the split.
    fn part_accelerations(
        &mut self,
        tau: f64,
        y: &[f64],
        part: Part,
        qpp: &mut [f64],
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let n = self.n;
        let (q, qp) = y.split_at(n);
        let mut res = std::mem::take(&mut self.work.res);
        self.residual_structured(q, qp, part, &mut res);
        for i in 0..n {
            self.work.rhs[i] = -res[i];
        }
        self.work.res = res;
        let mut rhs = std::mem::replace(&mut self.work.rhs, nalgebra::DVector::zeros(0));
        let solved = self.solve_mass(q, rhs.as_mut_slice());
        self.work.rhs = rhs;
        solved?;
        qpp.copy_from_slice(self.work.rhs.as_slice());
        if qpp.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::recoverable(format!(
                "non-finite acceleration at τ = {}",
                crate::check::show(tau)
            )));
        }
        Ok(())
    }

    /// ∂R/∂(q, q') of `part` at fixed q'' = `qpp`, structured (see [`structured`]).
    pub(super) fn structured_residual_jacobian(
        &mut self,
        q: &[f64],
        qp: &[f64],
        qpp: &[f64],
        part: Part,
        out: &mut DMatrix<f64>,
    ) {
        out.fill(0.0);
        let mut w = std::mem::take(&mut self.modal_work);
        self.add_ribbon_jacobian(&mut w, q, qp, part, out);
        self.add_mass_derivative(&mut w, q, qpp, out);
        if part == Part::All {
            self.add_climber_jacobian(&mut w, q, qp, out);
        }
        self.modal_work = w;
        if part == Part::All && self.aero.is_some() {
            let mut aero = std::mem::replace(&mut self.work.aero_cols, DMatrix::zeros(0, 0));
            self.dual_jacobian(Self::aero_residual::<Dual8>, q, qp, qpp, &mut aero);
            *out += &aero;
            self.work.aero_cols = aero;
        }
    }

    /// The first-order system's Jacobian [[0, I], −M⁻¹ ∂R/∂(q, q')] of `part` (for
    /// `Part::Stiff` the upper right block is zero: q' = v is explicit), with q'' = `qpp`.
    fn first_order_jacobian(
        &mut self,
        tau: f64,
        y: &[f64],
        qpp: &[f64],
        part: Part,
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        self.set_time(tau);
        let n = self.n;
        let (q, qp) = y.split_at(n);
        let mut cols = std::mem::replace(&mut self.work.cols, DMatrix::zeros(0, 0));
        self.structured_residual_jacobian(q, qp, qpp, part, &mut cols);
        // ∂q''/∂y = −M⁻¹ ∂R/∂y (implicit function theorem on R(y, q''(y)) = 0).
        let chol = match self.factor_mass(q) {
            Ok(c) => c,
            Err(e) => {
                self.work.cols = cols;
                return Err(e);
            }
        };
        structured::cholesky_solve_columns(chol.l_dirty(), &mut self.work.chol_t, &mut cols);
        self.work.mass = Some(chol.unpack());
        if part != Part::Stiff {
            for i in 0..n {
                jac.set(i, n + i, 1.0);
            }
        }
        for r in 0..n {
            for c in 0..2 * n {
                jac.set(n + r, c, -cols[(r, c)]);
            }
        }
        self.work.cols = cols;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn structured_stiffness_and_gyroscopic_match_dual_numbers() {
        // The linearisation a run's summary uses (structured) against dual numbers over
        // every node: a climber mid-ribbon, Kelvin–Voigt damping, the aerodynamic mode with
        // wind, at a state off equilibrium.
        let mut m = super::super::windy_test_model(4, 9, false);
        let tau = 0.3 * m.climbers[0].final_arrival();
        let mut q = m.equilibrium();
        for (k, v) in q.iter_mut().enumerate() {
            *v += 2e-4 * ((k as f64) * 1.7 + 0.4).sin();
        }
        let n = m.n;
        let (k, g) = m.stiffness_and_gyroscopic(tau, &q);
        let d = m.stiffness_and_gyroscopic_dual(tau, &q);
        let scale = d.amax();
        let ek = (&k - d.columns(0, n)).amax() / scale;
        let eg = (&g - d.columns(n, n)).amax() / scale;
        assert!(
            ek < 1e-12 && eg < 1e-12,
            "stiffness {ek:e}, gyroscopic {eg:e}"
        );
        assert!(g.amax() > 0.0 && k.amax() > 0.0);
    }
}
