//! The rigid-ribbon, mobile-base model of thesis Ch. 3: libration α, base displacement d_b,
//! climbers on prescribed paths d_e(t).
//!
//! # Equations (derived, not transcribed)
//! The equations are Lagrange's equations of the energies (3.1)–(3.4) with d_e prescribed,
//! written as Newton's law in the frame rotating with the Earth projected on the virtual
//! displacements ∂r/∂α = s j and ∂r/∂d_b = e_h of every mass element (ribbon, counterweight,
//! climbers, base). For an element at ribbon coordinate s with acceleration terms
//! A = r̈ + 2Ω×ṙ − Ω²r + μr/|r|³ (rotating-frame derivatives):
//!
//! * α: Σ m s (j·A) + k_t α = Q_α, with j·A = s α̈ + d̈_b cos α + 2ṡ(Ω + α̇) + 2Ω ḋ_b sin α
//!   − Ω²(d_b cos α − R sin α) + μ(d_b cos α − R sin α)/|r|³ — Eq. (3.8);
//! * d_b: Σ m (e_h·A) + k_b d_b + c_b ḋ_b = Q_db, with e_h·A = d̈_b − Ω² d_b + s̈ sin α
//!   \+ s(α̈ cos α − (Ω + α̇)² sin α) + 2ṡ(Ω + α̇) cos α + μ(d_b + s sin α)/|r|³ — Eq. (3.7),
//!   whose `I_2 + m_e L_0 + m_e d_e` must read `I_2 + m_c L_0 + m_e d_e` (the OCR of the
//!   counterweight term of Eq. (3.16) is damaged the same way);
//! * the thrust each climber needs, F_T = m_e (i·A) — Eq. (3.6)/(3.15).
//!
//! Non-dimensional as in §3.2: τ = Ωt, ξ = s/L0, D_b = d_b/h, masses over m_tot, Eq. (3.18)
//! for K_b, C_b, K_t and λ = μ/(Ω²R³). `tests/rigid_lagrange.rs` checks the coded equations
//! against Lagrange's equations of an independently written Lagrangian (3.2)–(3.4) by
//! automatic differentiation.
//!
//! # The thrust and the base
//! Table 3.1 adds F_T sin α to Q_db, treating the thrust as an external force on the climber.
//! Physically the motor pushes on the ribbon, whose reaction −F_T i acts at the same point: the
//! pair does no virtual work for δα or δd_b, so Q_db gets nothing ([`ThrustReaction::Internal`],
//! the default). [`ThrustReaction::ThesisExternal`] reproduces Table 3.1; it adds a horizontal
//! force m_e g α on the base, which changes the base displacement and, through it, α
//! by a fraction of the order of m_e/m_b (reported by the Fig. 4.2 run).

mod build;
pub mod closed_form;
mod model;
mod params;
pub mod policy;
mod release;
mod sensitivity;
pub use release::rigid_point_state;

pub use model::{RigidModel, RIGID_STATE_NAMES};
pub use params::{BaseParams, ThrustReaction, MAX_BASE_DISPLACEMENT_OVER_RADIUS};
