//! The tethered pendulum (`model = "pendulum"`): the massless-tether limit of the rigid ribbon
//! of Ch. 3, and the worked example of docs/adding-a-model.md (the template of a new model: one
//! folder and one registry row).
//!
//! A tip mass m_c (the counterweight) on a massless tether of length L from a fixed base on
//! the equator of the rotating Earth; the tether librates by α in the orbital plane; climbers
//! are point masses m_k on the prescribed profiles of [`crate::climber`]; a linear viscous
//! torque damps the libration. States [α, α'] (τ-derivative).
//!
//! # Equations (derived from the energies)
//! As Eqs. (3.1)–(3.4) for the rigid ribbon, in the frame rotating with the Earth at Ω, with
//! e_v up and e_h east at the base and the tether direction i = cos α e_v + sin α e_h,
//! j = ∂i/∂α: a point mass at tether coordinate s is at r = R e_v + s i, and
//!
//! * kinetic energy T = ½ m |ṙ + Ω×r|² with ṙ = ṡ i + s α̇ j, so
//!   T = ½ m [ṡ² + s²α̇² + 2Ω(ṡ R sin α + s α̇ (R cos α + s)) + Ω²|r|²];
//! * potential energy V = −μ m/|r|, |r|² = R² + s² + 2 R s cos α.
//!
//! Lagrange's equation for α with s prescribed, summed over the tip (s = L, ṡ = 0) and the
//! climbers, with the damping torque −c α̇:
//!
//! Σ m s [s α̈ + 2 ṡ (Ω + α̇) + R sin α (Ω² − μ/|r|³)] = −c α̇,
//!
//! the point-mass terms of the rigid ribbon's Eq. (3.8) (its ribbon integrals and base terms
//! vanish with the ribbon's mass and the base's motion).
//!
//! Non-dimensional inside: τ = Ωt, ξ = s/L, M_k = m_k/m_c, r_L = R/L, λ = μ/(Ω²R³),
//! ρ = |r|/L:
//!
//! α'' = −[Σ M_k ξ_k (2 ξ_k'(1 + α') + r_L sin α (1 − λ r_L³/ρ_k³))] / Σ M_k ξ_k² − 2 ζ W_0 α',
//!
//! with c = 2 ζ W_0 m_c L² Ω: ζ is the damping ratio of the bare tether (tip mass alone).
//!
//! # Libration frequency (closed form)
//! Linearised about α = 0 with the climbers parked at ξ_k (ρ_k = r_L + ξ_k):
//!
//! W² = Σ M_k ξ_k r_L (1 − λ r_L³/ρ_k³) / Σ M_k ξ_k²,
//!
//! for the tip alone W_0² = (R/L)(1 − (R_G/(R + L))³) with R_G the geosynchronous radius
//! (L = 100,000 km: W_0 = 0.2445, a period of 4.09 rotations 2π/Ω; the rigid ribbon's W of
//! Eq. (4.16) is 0.18331). A parked climber adds no gyroscopic term: the Coriolis force on a
//! mass that stays on the tether is along j only through ṡ.
//!
//! # Jacobi integral
//! With the climbers parked and ζ = 0 the Lagrangian does not depend on t, and the Jacobi
//! integral h = T_2 − T_0 + V is conserved (T_1, linear in α̇, drops out). Its value relative
//! to the vertical rest state with the same climber positions, written so that it has no
//! cancellation,
//!
//! E = Σ M_k [½ ξ_k² α'² + 2 r_L ξ_k sin²(α/2) (1 − 2λ r_L³/(ρ_k ρ_k0 (ρ_k + ρ_k0)))],
//!
//! ρ_k0 = r_L + ξ_k, is the run's `libration_energy_j` (× m_c L² Ω², J).

mod model;
mod params;
pub mod policy;

pub use model::PendulumModel;
pub use params::PendulumParams;
