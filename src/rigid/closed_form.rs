//! Closed forms of thesis Ch. 4 for the rigid ribbon: libration frequency W (4.16), mass
//! ratio M̄e (4.20), the linearised climber–ribbon system (4.10) and its eigenvalues, the
//! libration due to a constant-speed transit (4.21)–(4.25), residual amplitude and phase
//! (4.23), the climbing procedures (4.32)–(4.36) and the wind response (4.42).

use super::RigidModel;
use nalgebra::Matrix4;
use serde::Serialize;
use std::f64::consts::PI;

/// Eq. (4.10)'s coefficients and the eigenvalues of the linearised system about a climber at
/// the geosynchronous altitude with a vertical ribbon (Eq. 4.9).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stability {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    /// Eigenvalues (real, imaginary) per τ, largest real part first.
    pub eigenvalues: Vec<[f64; 2]>,
}

impl RigidModel {
    /// W, Eq. (4.16): the non-dimensional libration frequency without climbers.
    pub fn libration_frequency(&self) -> f64 {
        let r = self.r_l;
        let num = r * (self.mp * self.i_hat[1] + self.mc)
            - self.lambda
                * r.powi(4)
                * (self.mp * self.ribbon_integral(|x| x / (x + r).powi(3))
                    + self.mc / (1.0 + r).powi(3))
            + self.kt;
        (num / (self.mc + self.mp * self.i_hat[2])).sqrt()
    }

    /// Libration period 2π/(WΩ) in days of 86,400 s (the thesis's "1/W days" holds for its Ω
    /// of one turn per 86,400 s).
    pub fn libration_period_days(&self) -> f64 {
        2.0 * PI / (self.libration_frequency() * self.omega) / 86_400.0
    }

    /// M̄e = 2M_e/(M_c + M_p Î3) = 2 m_e/(m_c + ρ_m L0 Î3), Eq. (4.20), for a climber of mass m_e.
    pub fn mass_ratio_bar(&self, climber_mass_kg: f64) -> f64 {
        2.0 * climber_mass_kg
            / (self.counterweight_mass_kg() + self.rho_m * self.l0 * self.i_hat[2])
    }

    /// Eq. (4.10) for a climber of mass m_e, derived again from the linearisation of
    /// (4.5)–(4.6): K_t enters C as −K_t/den (Eq. 4.10 prints it inside R_L[…], Eq. 4.6
    /// outside; the two differ by the factor R_L, and K_t is zero in every thesis case).
    pub fn stability(&self, climber_mass_kg: f64) -> Stability {
        let r = self.r_l;
        let me = climber_mass_kg / self.m_tot_kg;
        let d_eq = self.lambda.cbrt() - 1.0;
        let den = me * r * r * d_eq * d_eq + self.mc + self.mp * self.i_hat[2];
        let lam = self.lambda;
        let c = (r
            * (self.mp
                * (lam * self.ribbon_integral(|x| x / (1.0 + x / r).powi(3)) - self.i_hat[1])
                + self.mc * (lam / (1.0 + 1.0 / r).powi(3) - 1.0))
            - self.kt)
            / den;
        let d = -2.0 * me * r * r * d_eq / den;
        let (a, b) = (3.0, 2.0 * d_eq);
        // x = (δD̄e, δD̄e', δα, δα').
        #[rustfmt::skip]
        let m = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            a,   0.0, 0.0, b,
            0.0, 0.0, 0.0, 1.0,
            0.0, d,   c,   0.0,
        );
        let mut eigenvalues: Vec<[f64; 2]> = m
            .complex_eigenvalues()
            .iter()
            .map(|z| [z.re, z.im])
            .collect();
        eigenvalues.sort_by(|x, y| y[0].total_cmp(&x[0]).then(y[1].total_cmp(&x[1])));
        Stability {
            a,
            b,
            c,
            d,
            eigenvalues,
        }
    }
}

/// The constant-speed transit of Eqs. (4.22)/(4.25) (T_R = 0, M_e ≪ M_c + M_p Î3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConstantSpeedTransit {
    pub w: f64,
    pub mass_ratio_bar: f64,
    /// V_c, signed (negative for descent), over L0 Ω.
    pub speed: f64,
    pub from: f64,
    pub alpha0: f64,
    pub alpha0_prime: f64,
}

impl ConstantSpeedTransit {
    /// (α, α') at τ after departure, Eq. (4.25).
    pub fn state(&self, tau: f64) -> (f64, f64) {
        let (w, k) = (self.w, self.mass_ratio_bar * self.speed / self.w.powi(2));
        let (s, c) = (w * tau).sin_cos();
        let alpha = self.alpha0 * c
            + self.alpha0_prime / w * s
            + k * (self.from * (c - 1.0) + self.speed * (s / w - tau));
        let rate = -w * self.alpha0 * s
            + self.alpha0_prime * c
            + k * (-w * self.from * s + self.speed * (c - 1.0));
        (alpha, rate)
    }

    /// Transit time τ_f = (D_f − D_i)/V_c.
    pub fn transit_time(&self, to: f64) -> f64 {
        (to - self.from) / self.speed
    }

    /// α(τ) of Eq. (4.24): Eq. (4.22) in transit, the free oscillation of (4.23) after.
    pub fn alpha(&self, to: f64, tau: f64) -> f64 {
        let tf = self.transit_time(to);
        if tau < tf {
            self.state(tau).0
        } else {
            let (af, afp) = self.state(tf);
            let (amp, psi) = residual(af, afp, self.w);
            amp * (self.w * (tau - tf) - psi).cos()
        }
    }

    /// Residual amplitude and phase on arrival at `to`, Eq. (4.23).
    pub fn residual(&self, to: f64) -> (f64, f64) {
        let (af, afp) = self.state(self.transit_time(to));
        residual(af, afp, self.w)
    }
}

/// α_res = sqrt(α_f² + (α_f'/W)²) and ψ = atan(α_f'/(W α_f)) (quadrant-aware), Eq. (4.23).
pub fn residual(alpha_f: f64, alpha_f_prime: f64, w: f64) -> (f64, f64) {
    (
        (alpha_f.powi(2) + (alpha_f_prime / w).powi(2)).sqrt(),
        alpha_f_prime.atan2(w * alpha_f),
    )
}

/// §4.3.2: the cruise speed (4.32) and climber mass (4.34) that cancel a residual libration
/// α_res with one climber from `from` to `to`, released when α = +α_res, for n = 1, 2, …
pub fn cancellation(model: &RigidModel, alpha_res: f64, from: f64, to: f64, n: u32) -> (f64, f64) {
    let w = model.libration_frequency();
    let dist = to - from;
    let speed = w * dist / (2.0 * PI * n as f64);
    let inertia = model.counterweight_mass_kg() + model.rho_m * model.l0 * model.i_hat[2];
    let mass = PI * inertia * w * n as f64 * alpha_res / (dist * dist);
    (speed, mass)
}

/// §4.3.3, Eq. (4.36): departure times τ̂_i* = 2π(i − 1)(pn + 1)/(pW) of p identical climbers.
pub fn phasing(w: f64, p: usize, n: u32) -> Vec<f64> {
    (0..p)
        .map(|i| 2.0 * PI * i as f64 * (p as f64 * n as f64 + 1.0) / (p as f64 * w))
        .collect()
}

/// The coefficient of Eq. (4.42): α(τ) = k b_eff v_w² (1 − cos Wτ), k in rad/(m·(m/s)²):
/// ½ C_D ρ0 H² / (Ω² L0² W² (m_c + ρ_m L0 Î3)) with H ≪ h_atm (Eq. 4.40).
pub fn wind_coefficient(
    model: &RigidModel,
    drag_coefficient: f64,
    rho0: f64,
    scale_height: f64,
) -> f64 {
    let w = model.libration_frequency();
    let inertia = model.counterweight_mass_kg() + model.rho_m * model.l0 * model.i_hat[2];
    0.5 * drag_coefficient * rho0 * scale_height.powi(2)
        / ((model.omega * model.l0).powi(2) * w * w * inertia)
}
