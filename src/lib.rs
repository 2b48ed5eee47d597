//! # space-elevator
//!
//! Dynamics of a space elevator after the thesis *Dynamics of a Space Elevator*
//! (Cohen, McGill University): design properties (Ch. 2) and the models of Chs. 3–6,
//! integrated by SUNDIALS (CVODE for stiff runs, ARKODE's explicit Runge–Kutta for baselines)
//! through the safe layer in [`solver`].
//!
//! The command line is the [`cli`] module (feature `cli`, on by default): the binary and the
//! Python package (python/) both call it.
//!
//! All `unsafe` code lives in the [`native`] module (SUNDIALS's FFI and the SIMD kernels).
#![deny(unsafe_code)]
// Outside tests nothing prints directly: a closed or full stdout or stderr makes `println!` and
// `eprintln!` panic. Commands write through `cli::emit` (stdout) and `cli::note` (stderr).
#![cfg_attr(not(test), deny(clippy::print_stdout, clippy::print_stderr))]

// The crate's own name for its own paths: src/cli/ says `space_elevator::…` as it did when it
// was the binary's.
extern crate self as space_elevator;

pub mod ad;
pub mod aero;
pub mod bench;
pub mod check;
#[cfg(feature = "cli")]
pub mod cli;
pub mod climber;
pub mod design;
pub mod earth;
pub mod elastic;
pub mod fem;
pub mod launch;
pub mod linear_modes;
pub mod model;
pub mod native;
pub mod output;
pub mod pendulum;
pub mod quadrature;
pub mod reproduce;
pub mod rigid;
pub mod run;
pub mod scenario;
pub mod solver;
pub use native::sundials;
pub mod sweep;
