//! Reference problems with known answers, used by the golden tests and the benchmarks.
//! Each is written from its mathematical definition (the SUNDIALS example it mirrors is
//! named so that its `.out` file can serve as a golden).

use super::{AdjointJacobian, AdjointQuadrature, AdjointSystem, Quadrature};
use super::{DaeJacobian, DaeRoots, DaeSystem, ImplicitJacobian, Jacobian, JacobianMatrix};
use super::{DaeSensitivityResidual, Parameters, SensitivityRhs};
use super::{JacobianStructure, ModelError, OdeSystem, Roots, SplitRhs};

/// Robertson's three-species kinetics (SUNDIALS `cvRoberts_dns.c`):
/// y1' = −0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 − 1e4 y2 y3 − 3e7 y2², y3' = 3e7 y2²,
/// with roots g1 = y1 − 1e-4 and g2 = y3 − 0.01.
#[derive(Debug, Default, Clone)]
pub struct Robertson;

impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }

    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        RobertsonParams::default().rhs(t, y, ydot)
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }

    fn roots(&mut self) -> Option<&mut dyn Roots> {
        Some(self)
    }
}

impl Jacobian for Robertson {
    fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        RobertsonParams::default().jacobian(t, y, fy, j)
    }
}

impl Roots for Robertson {
    fn root_count(&self) -> usize {
        2
    }

    fn root_values(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        g[0] = y[0] - 1.0e-4;
        g[1] = y[2] - 0.01;
        Ok(())
    }
}

/// Robertson's kinetics with its three rate constants as parameters p = (0.04, 1e4, 3e7)
/// and no roots (SUNDIALS `cvsRoberts_FSA_dns.c`): y1' = −p1 y1 + p2 y2 y3,
/// y3' = p3 y2², y2' = −y1' − y3'; the exact sensitivity right-hand side as in the example.
#[derive(Debug, Clone)]
pub struct RobertsonParams {
    pub p: [f64; 3],
}

impl Default for RobertsonParams {
    fn default() -> Self {
        Self {
            p: [0.04, 1.0e4, 3.0e7],
        }
    }
}

impl OdeSystem for RobertsonParams {
    fn dim(&self) -> usize {
        3
    }

    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        let yd1 = -p1 * y[0] + p2 * y[1] * y[2];
        let yd3 = p3 * y[1] * y[1];
        ydot[0] = yd1;
        ydot[1] = -yd1 - yd3;
        ydot[2] = yd3;
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }

    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        Some(self)
    }

    fn quadrature(&mut self) -> Option<&mut dyn Quadrature> {
        Some(self)
    }

    fn adjoint(&mut self) -> Option<&mut dyn AdjointSystem> {
        Some(self)
    }
}

impl Jacobian for RobertsonParams {
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        j.set(0, 0, -p1);
        j.set(0, 1, p2 * y[2]);
        j.set(0, 2, p2 * y[1]);
        j.set(1, 0, p1);
        j.set(1, 1, -p2 * y[2] - 2.0 * p3 * y[1]);
        j.set(1, 2, -p2 * y[1]);
        j.set(2, 1, 2.0 * p3 * y[1]);
        Ok(())
    }
}

/// `impl Parameters for T { … }` for a problem whose parameters are its field `p: [f64; 3]`,
/// with the further items given.
macro_rules! parameters_in_p {
    ($t:ty { $($extra:tt)* }) => {
        impl Parameters for $t {
            fn param_count(&self) -> usize {
                3
            }

            fn param_values(&self, p: &mut [f64]) {
                p.copy_from_slice(&self.p);
            }

            fn set_param_values(&mut self, p: &[f64]) -> Result<(), ModelError> {
                self.p.copy_from_slice(p);
                Ok(())
            }

            $($extra)*
        }
    };
}

parameters_in_p!(RobertsonParams {
    fn exact_rhs(&mut self) -> Option<&mut dyn SensitivityRhs> {
        Some(self)
    }
});

impl SensitivityRhs for RobertsonParams {
    fn sensitivity_rhs(
        &mut self,
        _t: f64,
        y: &[f64],
        _fy: &[f64],
        i: usize,
        s: &[f64],
        sdot: &mut [f64],
    ) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        let mut sd1 = -p1 * s[0] + p2 * y[2] * s[1] + p2 * y[1] * s[2];
        let mut sd3 = 2.0 * p3 * y[1] * s[1];
        let mut sd2 = -sd1 - sd3;
        match i {
            0 => {
                sd1 += -y[0];
                sd2 += y[0];
            }
            1 => {
                sd1 += y[1] * y[2];
                sd2 += -y[1] * y[2];
            }
            _ => {
                sd2 += -y[1] * y[1];
                sd3 += y[1] * y[1];
            }
        }
        sdot.copy_from_slice(&[sd1, sd2, sd3]);
        Ok(())
    }
}

/// `cvsRoberts_ASAi_dns.c`'s functional `G = ∫ g dt` with `g(t, y) = y3`.
impl Quadrature for RobertsonParams {
    fn quadrature_count(&self) -> usize {
        1
    }

    fn quadrature_rhs(&mut self, _t: f64, y: &[f64], qdot: &mut [f64]) -> Result<(), ModelError> {
        qdot[0] = y[2];
        Ok(())
    }
}

/// The adjoint of `G = ∫ y3 dt` as `cvsRoberts_ASAi_dns.c` writes it (its `fB`, `JacB` and
/// `fQB`, the same arithmetic): `λ' = −(∂f/∂y)ᵀ λ − (∂g/∂y)ᵀ`, `μ' = (∂f/∂p)ᵀ λ`, so that
/// `dG/dp = −μ(t0)` from `λ = μ = 0` at the end.
impl AdjointSystem for RobertsonParams {
    fn adjoint_rhs(
        &mut self,
        _t: f64,
        y: &[f64],
        l: &[f64],
        ldot: &mut [f64],
    ) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        let (l21, l32) = (l[1] - l[0], l[2] - l[1]);
        ldot[0] = -p1 * l21;
        ldot[1] = p2 * y[2] * l21 - 2.0 * p3 * y[1] * l32;
        ldot[2] = p2 * y[1] * l21 - 1.0;
        Ok(())
    }

    fn adjoint_jacobian(&mut self) -> Option<&mut dyn AdjointJacobian> {
        Some(self)
    }

    fn adjoint_quadrature(&mut self) -> Option<&mut dyn AdjointQuadrature> {
        Some(self)
    }
}

impl AdjointJacobian for RobertsonParams {
    fn jacobian_adjoint(
        &mut self,
        _t: f64,
        y: &[f64],
        _l: &[f64],
        _ldot: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        j.set(0, 0, p1);
        j.set(0, 1, -p1);
        j.set(1, 0, -p2 * y[2]);
        j.set(1, 1, p2 * y[2] + 2.0 * p3 * y[1]);
        j.set(1, 2, -2.0 * p3 * y[1]);
        j.set(2, 0, -p2 * y[1]);
        j.set(2, 1, p2 * y[1]);
        Ok(())
    }
}

impl AdjointQuadrature for RobertsonParams {
    fn adjoint_quadrature_count(&self) -> usize {
        3
    }

    fn adjoint_quadrature_rhs(
        &mut self,
        _t: f64,
        y: &[f64],
        l: &[f64],
        mudot: &mut [f64],
    ) -> Result<(), ModelError> {
        let (l21, l32) = (l[1] - l[0], l[2] - l[1]);
        mudot[0] = y[0] * l21;
        mudot[1] = -(y[1] * y[2]) * l21;
        mudot[2] = y[1] * y[1] * l32;
        Ok(())
    }
}

/// [`Robertson`] without its root functions (SUNDIALS `ark_robertson.c`).
#[derive(Debug, Default, Clone)]
pub struct RobertsonNoRoots;

impl OdeSystem for RobertsonNoRoots {
    fn dim(&self) -> usize {
        3
    }

    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        Robertson.rhs(t, y, ydot)
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }
}

impl Jacobian for RobertsonNoRoots {
    fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        Robertson.jacobian(t, y, fy, j)
    }
}

/// Robertson's kinetics as the DAE of SUNDIALS `idaRoberts_dns.c` (the conservation law
/// y1 + y2 + y3 = 1 replaces y3's equation; y3 is algebraic), with its two roots
/// g1 = y1 − 1e-4 and g2 = y3 − 0.01. Written in the C file's order of operations.
#[derive(Debug, Default, Clone)]
pub struct RobertsonDae;

impl DaeSystem for RobertsonDae {
    fn dim(&self) -> usize {
        3
    }

    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ModelError> {
        r[0] = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
        r[1] = -r[0] - 3.0e7 * y[1] * y[1] - yp[1];
        r[0] -= yp[0];
        r[2] = y[0] + y[1] + y[2] - 1.0;
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn DaeJacobian> {
        Some(self)
    }

    fn roots(&mut self) -> Option<&mut dyn DaeRoots> {
        Some(self)
    }

    fn differential_components(&self) -> Option<Vec<bool>> {
        Some(vec![true, true, false])
    }
}

impl DaeJacobian for RobertsonDae {
    fn iteration_matrix(
        &mut self,
        _t: f64,
        cj: f64,
        y: &[f64],
        _yp: &[f64],
        _r: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        j.set(0, 0, -0.04 - cj);
        j.set(1, 0, 0.04);
        j.set(2, 0, 1.0);
        j.set(0, 1, 1.0e4 * y[2]);
        j.set(1, 1, -1.0e4 * y[2] - 6.0e7 * y[1] - cj);
        j.set(2, 1, 1.0);
        j.set(0, 2, 1.0e4 * y[1]);
        j.set(1, 2, -1.0e4 * y[1]);
        j.set(2, 2, 1.0);
        Ok(())
    }
}

impl DaeRoots for RobertsonDae {
    fn dae_root_count(&self) -> usize {
        2
    }

    fn dae_root_values(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ModelError> {
        g[0] = y[0] - 0.0001;
        g[1] = y[2] - 0.01;
        Ok(())
    }
}

/// The Robertson DAE of SUNDIALS `idasRoberts_FSA_dns.c`, its three rate constants as
/// parameters p = (0.04, 1e4, 3e7): F = (y1' + p1 y1 − p2 y2 y3, y2' − p1 y1 + p2 y2 y3 +
/// p3 y2², y1 + y2 + y3 − 1), no roots, no analytic Jacobian (the example's IDA uses
/// difference quotients); the exact sensitivity residual as the example's `resS`.
#[derive(Debug, Clone)]
pub struct IdaRobertsonParams {
    pub p: [f64; 3],
}

impl Default for IdaRobertsonParams {
    fn default() -> Self {
        Self {
            p: RobertsonParams::default().p,
        }
    }
}

impl DaeSystem for IdaRobertsonParams {
    fn dim(&self) -> usize {
        3
    }

    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        r[0] = yp[0] + p1 * y[0] - p2 * y[1] * y[2];
        r[1] = yp[1] - p1 * y[0] + p2 * y[1] * y[2] + p3 * y[1] * y[1];
        r[2] = y[0] + y[1] + y[2] - 1.0;
        Ok(())
    }

    fn differential_components(&self) -> Option<Vec<bool>> {
        Some(vec![true, true, false])
    }

    fn parameters(&mut self) -> Option<&mut dyn Parameters> {
        Some(self)
    }

    fn exact_sensitivity_residual(&mut self) -> Option<&mut dyn DaeSensitivityResidual> {
        Some(self)
    }
}

parameters_in_p!(IdaRobertsonParams {});

impl DaeSensitivityResidual for IdaRobertsonParams {
    fn sensitivity_residual(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        _r: &[f64],
        i: usize,
        s: &[f64],
        sp: &[f64],
        rs: &mut [f64],
    ) -> Result<(), ModelError> {
        let [p1, p2, p3] = self.p;
        let mut rs1 = sp[0] + p1 * s[0] - p2 * y[2] * s[1] - p2 * y[1] * s[2];
        let mut rs2 =
            sp[1] - p1 * s[0] + p2 * y[2] * s[1] + p2 * y[1] * s[2] + 2.0 * p3 * y[1] * s[1];
        let rs3 = s[0] + s[1] + s[2];
        match i {
            0 => {
                rs1 += y[0];
                rs2 -= y[0];
            }
            1 => {
                rs1 -= y[1] * y[2];
                rs2 += y[1] * y[2];
            }
            _ => rs2 += y[1] * y[1],
        }
        rs.copy_from_slice(&[rs1, rs2, rs3]);
        Ok(())
    }
}

/// The scalar nonlinear problem of SUNDIALS `ark_analytic_nonlin.c`:
/// y' = (t + 1) e^(−y), y(0) = 0, with solution y = ln(t²/2 + t + 1).
#[derive(Debug, Default, Clone)]
pub struct AnalyticNonlinear;

impl AnalyticNonlinear {
    pub fn exact(t: f64) -> f64 {
        (0.5 * t * t + t + 1.0).ln()
    }
}

impl OdeSystem for AnalyticNonlinear {
    fn dim(&self) -> usize {
        1
    }

    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        ydot[0] = (t + 1.0) * (-y[0]).exp();
        Ok(())
    }
}

/// The Kværnø–Prothero–Robinson problem (stiff and oscillatory, with exact solution) in the
/// form SUNDIALS uses (`ark_kpr_mri.c`):
///
/// ```text
/// [u]' = [G  e] [(−1 + u² − r)/(2u)] + [r'(t)/(2u)             ]
/// [v]    [e −1] [(−2 + v² − s)/(2v)]   [s'(t)/(2 sqrt(2 + s))  ]
/// ```
/// with r = cos(t)/2, s = cos(ωt); exact u = sqrt(1 + r), v = sqrt(2 + s).
/// The Jacobian's eigenvalues are about G and −1, so G ≪ −1 makes it stiff.
#[derive(Debug, Clone)]
pub struct KvaernoProtheroRobinson {
    pub g: f64,
    pub e: f64,
    pub omega: f64,
}

impl Default for KvaernoProtheroRobinson {
    fn default() -> Self {
        Self {
            g: -1.0e4,
            e: 0.5,
            omega: 5.0,
        }
    }
}

impl KvaernoProtheroRobinson {
    fn r(&self, t: f64) -> f64 {
        0.5 * t.cos()
    }
    fn rdot(&self, t: f64) -> f64 {
        -0.5 * t.sin()
    }
    fn s(&self, t: f64) -> f64 {
        (self.omega * t).cos()
    }
    fn sdot(&self, t: f64) -> f64 {
        -self.omega * (self.omega * t).sin()
    }

    /// The exact solution (u, v).
    pub fn exact(&self, t: f64) -> [f64; 2] {
        [(1.0 + self.r(t)).sqrt(), (2.0 + self.s(t)).sqrt()]
    }

    /// The stiff term `G a` of `u'`, the implicit part of [`KprSplit`].
    fn stiff_part(&self, t: f64, u: f64) -> f64 {
        self.g * (-1.0 + u * u - self.r(t)) / (2.0 * u)
    }
}

impl OdeSystem for KvaernoProtheroRobinson {
    fn dim(&self) -> usize {
        2
    }

    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        let (u, v) = (y[0], y[1]);
        let a = (-1.0 + u * u - self.r(t)) / (2.0 * u);
        let b = (-2.0 + v * v - self.s(t)) / (2.0 * v);
        ydot[0] = self.g * a + self.e * b + self.rdot(t) / (2.0 * u);
        ydot[1] = self.e * a - b + self.sdot(t) / (2.0 * (2.0 + self.s(t)).sqrt());
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }
}

impl Jacobian for KvaernoProtheroRobinson {
    fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        _fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        let (u, v) = (y[0], y[1]);
        // d/du [(−1 + u² − r)/(2u)] = 1/2 + (1 + r)/(2u²), likewise for v.
        let da = 0.5 + (1.0 + self.r(t)) / (2.0 * u * u);
        let db = 0.5 + (2.0 + self.s(t)) / (2.0 * v * v);
        j.set(0, 0, self.g * da - self.rdot(t) / (2.0 * u * u));
        j.set(0, 1, self.e * db);
        j.set(1, 0, self.e * da);
        j.set(1, 1, -db);
        Ok(())
    }
}

/// [`KvaernoProtheroRobinson`] with an IMEX split: the stiff coupling `G a` of `u'` is
/// implicit (`f_I = (G a, 0)`), the rest explicit (the plain problem declares no split).
#[derive(Debug, Clone, Default)]
pub struct KprSplit(pub KvaernoProtheroRobinson);

impl OdeSystem for KprSplit {
    fn dim(&self) -> usize {
        2
    }

    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.0.rhs(t, y, ydot)
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(&mut self.0)
    }

    fn split(&mut self) -> Option<&mut dyn SplitRhs> {
        Some(self)
    }
}

impl SplitRhs for KprSplit {
    fn rhs_explicit(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        self.0.rhs(t, y, ydot)?;
        ydot[0] -= self.0.stiff_part(t, y[0]);
        Ok(())
    }

    fn rhs_implicit(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> Result<(), ModelError> {
        ydot[0] = self.0.stiff_part(t, y[0]);
        ydot[1] = 0.0;
        Ok(())
    }

    fn implicit_jacobian(&mut self) -> Option<&mut dyn ImplicitJacobian> {
        Some(self)
    }
}

impl ImplicitJacobian for KprSplit {
    fn jacobian_implicit(
        &mut self,
        t: f64,
        y: &[f64],
        _fy: &[f64],
        j: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        let u = y[0];
        let k = &self.0;
        j.set(0, 0, k.g * (0.5 + (1.0 + k.r(t)) / (2.0 * u * u)));
        Ok(())
    }
}

/// The 2-D advection–diffusion problem of SUNDIALS `cvAdvDiff_bnd.c`:
/// u_t = u_xx + 0.5 u_x + u_yy on [0, 2] × [0, 1], homogeneous Dirichlet boundaries,
/// u(x, y, 0) = x(2 − x) y(1 − y) e^(5xy), central differences on an `mx × my` interior grid.
/// Unknowns are ordered by y within x, so the Jacobian is banded with widths `my`.
#[derive(Debug, Clone)]
pub struct AdvectionDiffusion {
    pub mx: usize,
    pub my: usize,
    hdcoef: f64,
    hacoef: f64,
    vdcoef: f64,
}

impl AdvectionDiffusion {
    pub fn new(mx: usize, my: usize) -> Self {
        let dx = 2.0 / (mx as f64 + 1.0);
        let dy = 1.0 / (my as f64 + 1.0);
        Self {
            mx,
            my,
            hdcoef: 1.0 / (dx * dx),
            hacoef: 0.5 / (2.0 * dx),
            vdcoef: 1.0 / (dy * dy),
        }
    }

    /// The initial profile.
    pub fn initial_state(&self) -> Vec<f64> {
        let dx = 2.0 / (self.mx as f64 + 1.0);
        let dy = 1.0 / (self.my as f64 + 1.0);
        let mut u = vec![0.0; self.mx * self.my];
        for i in 0..self.mx {
            let x = (i + 1) as f64 * dx;
            for j in 0..self.my {
                let y = (j + 1) as f64 * dy;
                u[j + i * self.my] = x * (2.0 - x) * y * (1.0 - y) * (5.0 * x * y).exp();
            }
        }
        u
    }
}

impl OdeSystem for AdvectionDiffusion {
    fn dim(&self) -> usize {
        self.mx * self.my
    }

    fn rhs(&mut self, _t: f64, u: &[f64], udot: &mut [f64]) -> Result<(), ModelError> {
        let (mx, my) = (self.mx, self.my);
        for i in 0..mx {
            for j in 0..my {
                let k = j + i * my;
                let uij = u[k];
                let udn = if j == 0 { 0.0 } else { u[k - 1] };
                let uup = if j == my - 1 { 0.0 } else { u[k + 1] };
                let ult = if i == 0 { 0.0 } else { u[k - my] };
                let urt = if i == mx - 1 { 0.0 } else { u[k + my] };
                udot[k] = self.hdcoef * (ult - 2.0 * uij + urt)
                    + self.hacoef * (urt - ult)
                    + self.vdcoef * (uup - 2.0 * uij + udn);
            }
        }
        Ok(())
    }

    fn analytic_jacobian(&mut self) -> Option<&mut dyn Jacobian> {
        Some(self)
    }

    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Band {
            upper: self.my,
            lower: self.my,
        }
    }
}

impl Jacobian for AdvectionDiffusion {
    fn jacobian(
        &mut self,
        _t: f64,
        _u: &[f64],
        _fu: &[f64],
        jac: &mut JacobianMatrix<'_>,
    ) -> Result<(), ModelError> {
        let (mx, my) = (self.mx, self.my);
        for i in 0..mx {
            for j in 0..my {
                let k = j + i * my;
                jac.set(k, k, -2.0 * (self.vdcoef + self.hdcoef));
                if i != 0 {
                    jac.set(k - my, k, self.hdcoef + self.hacoef);
                }
                if i != mx - 1 {
                    jac.set(k + my, k, self.hdcoef - self.hacoef);
                }
                if j != 0 {
                    jac.set(k - 1, k, self.vdcoef);
                }
                if j != my - 1 {
                    jac.set(k + 1, k, self.vdcoef);
                }
            }
        }
        Ok(())
    }
}
