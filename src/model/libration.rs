//! The lowest ("libration") mode of a model's linearisation about the state with its climbers
//! parked, and the projection of a state onto it: the residual libration of every model.
//!
//! About a parked equilibrium y_e the deviation z = y − y_e of a model obeys, to first order,
//! z' = A z with A = ∂f/∂y (τ-derivatives, the whole first-order state: Coriolis / gyroscopic
//! coupling and damping included). With the eigenpairs A v_k = λ_k v_k and the left
//! eigenvectors u_kᵀ A = λ_k u_kᵀ, biorthogonal (u_jᵀ v_k = 0 for λ_j ≠ λ_k), a free motion is
//! z(τ) = Σ_k c_k v_k e^{λ_k τ} with c_k = u_kᵀ z(0) / u_kᵀ v_k. The libration mode is the pair
//! λ, λ̄ = σ ± iω of lowest ω > 0; its share of α is
//!
//!   α(τ) = 2 Re(c v_α e^{λτ}) = A e^{στ} cos(ωτ − ψ),  A = 2 |c v_α|,  ψ = −arg(c v_α),
//!
//! v_α = ∂α/∂y · v the mode's α-component. [`LibrationMode`] keeps v scaled to v_α = 1 and u
//! to uᵀ v = 1, so that c = uᵀ z and the amplitude is 2|c| (in rad of α). The other modes do
//! not enter c (biorthogonality): a state's projection is what the libration mode alone will
//! carry on, whatever the faster modes hold.
//!
//! For the rigid ribbon of Ch. 4 (state α, α', A = [[0, 1], [−W², 0]], W of Eq. 4.16),
//! v = (1, iW), u = (1/2, −i/(2W)) and c = (α − iα'/W)/2: A = sqrt(α² + (α'/W)²) and
//! ψ = atan2(α', Wα), Eq. (4.23) exactly ([`LibrationMode::rigid`]).
use super::Model;
use nalgebra::{Complex, DMatrix, DVector};

pub type C64 = Complex<f64>;

/// Largest first-order state for which [`LibrationMode::from_linearisation`] forms A densely
/// (its eigenvalues by the real Schur form, O(n³)): about 2 s at this size.
pub const MAX_DENSE_DIM: usize = 1200;

/// The lowest mode of a model's linearisation about its parked equilibrium.
#[derive(Debug, Clone)]
pub struct LibrationMode {
    /// ω (per τ = Ωt): Im λ of the mode.
    pub frequency: f64,
    /// σ = Re λ (per τ): negative when damped.
    pub decay_rate: f64,
    /// How the mode was found (one sentence, for summaries and plans).
    pub source: String,
    /// The parked equilibrium y_e (model units): deviations are taken from it.
    pub equilibrium: Vec<f64>,
    /// Right eigenvector v, scaled so that its α-component is 1.
    pub right: Vec<C64>,
    /// Left eigenvector u, scaled so that uᵀ v = 1.
    pub left: Vec<C64>,
}

impl LibrationMode {
    /// The rigid ribbon's mode (Eq. 4.16's W on α, α'; other states, the mobile base's, do
    /// not enter): the projection is Eq. (4.23).
    pub fn rigid(w: f64, dim: usize, source: String) -> Self {
        let mut right = vec![C64::new(0.0, 0.0); dim];
        let mut left = right.clone();
        right[0] = C64::new(1.0, 0.0);
        right[1] = C64::new(0.0, w);
        left[0] = C64::new(0.5, 0.0);
        left[1] = C64::new(0.0, -0.5 / w);
        Self {
            frequency: w,
            decay_rate: 0.0,
            source,
            equilibrium: vec![0.0; dim],
            right,
            left,
        }
    }

    /// c = uᵀ (y − y_e): the mode's complex coordinate in state `y`.
    pub fn coordinate(&self, y: &[f64]) -> C64 {
        self.left
            .iter()
            .zip(y.iter().zip(&self.equilibrium))
            .map(|(u, (y, e))| u * (y - e))
            .sum()
    }

    /// uᵀ d: the change of the mode's coordinate for a change `d` of the state.
    pub fn coordinate_of_difference(&self, d: &[f64]) -> C64 {
        self.left.iter().zip(d).map(|(u, d)| u * d).sum()
    }

    /// Amplitude A (rad of α) and phase ψ (rad) of the libration mode in state `y`: the mode
    /// alone then gives α(τ) = A e^{σ(τ−τ_y)} cos(ω(τ − τ_y) − ψ).
    pub fn project(&self, y: &[f64]) -> (f64, f64) {
        let c = self.coordinate(y);
        (2.0 * c.norm(), -c.arg())
    }

    /// The mode of `model`'s linearisation at τ = `tau` (climbers parked), about the
    /// equilibrium found by Newton's method from `guess`: A by central differences of the
    /// right-hand side, its eigenvalues by the real Schur form, v and u by inverse iteration.
    /// None when the state is larger than [`MAX_DENSE_DIM`], no equilibrium is found, or A has
    /// no oscillating mode.
    pub fn from_linearisation(
        model: &mut dyn Model,
        tau: f64,
        guess: &[f64],
        source: String,
    ) -> Option<Self> {
        let n = model.dim();
        if n > MAX_DENSE_DIM || guess.len() != n {
            return None;
        }
        let eq = equilibrium(model, tau, guess)?;
        let a = jacobian(model, tau, &eq)?;
        let lambda = a
            .complex_eigenvalues()
            .iter()
            .filter(|z| z.im > 1e-4)
            .min_by(|x, y| x.im.total_cmp(&y.im))
            .copied()?;
        let mut right = inverse_iteration(&a, lambda)?;
        let mut left = inverse_iteration(&a.transpose(), lambda)?;
        // α-component of v: the gradient of the model's α at y_e.
        let va = alpha_component(model, &eq, right.as_slice());
        if !(va.norm().is_finite() && va.norm() != 0.0) {
            return None;
        }
        right.iter_mut().for_each(|v| *v /= va);
        let uv: C64 = left.iter().zip(right.iter()).map(|(u, v)| u * v).sum();
        if !(uv.norm().is_finite() && uv.norm() != 0.0) {
            return None;
        }
        left.iter_mut().for_each(|u| *u /= uv);
        Some(Self {
            frequency: lambda.im,
            decay_rate: lambda.re,
            source,
            equilibrium: eq,
            right: right.iter().copied().collect(),
            left: left.iter().copied().collect(),
        })
    }
}

/// τ after every climber's last arrival (1 past it): where a model's climbers are parked.
pub fn parked_tau(climbers: &[crate::climber::Climber]) -> f64 {
    climbers
        .iter()
        .map(|c| c.final_arrival())
        .fold(0.0, f64::max)
        + 1.0
}

/// Central-difference step of component j.
fn step(y: f64) -> f64 {
    1e-6 * y.abs().max(1e-2)
}

/// A = ∂f/∂y at (τ, y) by central differences.
fn jacobian(model: &mut dyn Model, tau: f64, y: &[f64]) -> Option<DMatrix<f64>> {
    let n = y.len();
    let mut a = DMatrix::zeros(n, n);
    let (mut yp, mut fp, mut fm) = (y.to_vec(), vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = step(y[j]);
        yp[j] = y[j] + h;
        model.rhs(tau, &yp, &mut fp).ok()?;
        yp[j] = y[j] - h;
        model.rhs(tau, &yp, &mut fm).ok()?;
        yp[j] = y[j];
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    Some(a)
}

/// The equilibrium f(τ, y) = 0 nearest `guess`, by the chord method (Newton's with the
/// Jacobian at the guess, factorised once by its singular value decomposition; f is close to
/// linear so near the equilibrium) with the pseudo-inverse (a free base's translation, fixed
/// coordinates and other neutral directions are left where the guess has them: they do not
/// enter a projection, u being orthogonal to them).
fn equilibrium(model: &mut dyn Model, tau: f64, guess: &[f64]) -> Option<Vec<f64>> {
    let n = guess.len();
    let mut y = guess.to_vec();
    let mut f = vec![0.0; n];
    let svd = jacobian(model, tau, &y)?.svd(true, true);
    let tol = 1e-10 * svd.singular_values.max();
    let mut converged = false;
    for _ in 0..30 {
        model.rhs(tau, &y, &mut f).ok()?;
        let dy = svd.solve(&DVector::from_column_slice(&f), tol).ok()?;
        let mut size = 0.0f64;
        for i in 0..n {
            y[i] -= dy[i];
            size = size.max(dy[i].abs() / y[i].abs().max(1e-2));
        }
        if size < 1e-11 {
            converged = true;
            break;
        }
    }
    model.rhs(tau, &y, &mut f).ok()?;
    (converged && f.iter().all(|v| v.is_finite())).then_some(y)
}

/// Two steps of inverse iteration for the eigenvector of `a` at λ (shifted off λ by a relative
/// 1e-9 so that the factorisation stays regular).
fn inverse_iteration(a: &DMatrix<f64>, lambda: C64) -> Option<DVector<C64>> {
    let n = a.nrows();
    let shift = lambda * (1.0 + 1e-9);
    let mut m: DMatrix<C64> = a.map(|x| C64::new(x, 0.0));
    for i in 0..n {
        m[(i, i)] -= shift;
    }
    let lu = m.lu();
    let mut x = DVector::from_fn(n, |i, _| C64::new(1.0, 0.37 * i as f64 / n as f64));
    for _ in 0..3 {
        x = lu.solve(&x)?;
        let norm = x.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        x /= C64::new(norm, 0.0);
    }
    Some(x)
}

/// The α-component ∂α/∂y · v of a (complex) state direction `v` at the state `y`.
pub fn alpha_component(model: &dyn Model, y: &[f64], v: &[C64]) -> C64 {
    alpha_gradient(model, y)
        .iter()
        .zip(v)
        .map(|(g, v)| v * *g)
        .sum()
}

/// ∂α/∂y at y by central differences of the model's libration.
fn alpha_gradient(model: &dyn Model, y: &[f64]) -> Vec<f64> {
    let mut yp = y.to_vec();
    (0..y.len())
        .map(|j| {
            let h = step(y[j]);
            yp[j] = y[j] + h;
            let p = model.libration(&yp)[0];
            yp[j] = y[j] - h;
            let m = model.libration(&yp)[0];
            yp[j] = y[j];
            (p - m) / (2.0 * h)
        })
        .collect()
}
