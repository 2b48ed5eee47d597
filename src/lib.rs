//! # space-elevator
//!
//! Dynamics of a space elevator after the thesis *Dynamics of a Space Elevator*
//! (Cohen, McGill University): design properties (Ch. 2) and the models of Chs. 3–6,
//! integrated by SUNDIALS (CVODE for stiff runs, ARKODE's explicit Runge–Kutta for baselines)
//! through the safe layer in [`solver`].
//!
//! All `unsafe` code lives in the [`sundials`] module.
#![deny(unsafe_code)]

pub mod ad;
pub mod aero;
pub mod bench;
pub mod check;
pub mod climber;
pub mod design;
pub mod earth;
pub mod elastic;
pub mod fem;
pub mod launch;
pub mod linear_modes;
pub mod model;
pub mod output;
pub mod quadrature;
pub mod reproduce;
pub mod rigid;
pub mod run;
pub mod scenario;
pub mod solver;
pub mod sundials;
pub mod sweep;
