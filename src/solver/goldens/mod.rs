//! Reference outputs of SUNDIALS's own examples, as printed in Debian libsundials-dev 6.4.1's
//! `/usr/share/doc/libsundials-dev/examples/**.out` files, and the runs that reproduce them
//! through this crate's solver layer. One copy serves the tests and `space-elevator selftest`.
//!
//! One file per SUNDIALS package (cvode, cvodes, arkode, ida, idas, kinsol); the printed-digit comparisons
//! they share are here. Built for tests and with the `selftest` feature (which `cli` enables).

mod arkode;
mod cvode;
mod cvodes;
mod cvodes_adjoint;
mod ida;
mod idas;
mod kinsol;

pub use arkode::*;
pub use cvode::*;
pub use cvodes::*;
pub use cvodes_adjoint::*;
pub use ida::*;
pub use idas::*;
pub use kinsol::*;

/// Whether `value` prints as `printed` with C's `%.{decimals}f` (fixed decimals).
pub fn prints_fixed(value: f64, printed: f64, decimals: usize) -> bool {
    format!("{value:.decimals$}") == format!("{printed:.decimals$}")
}

/// Whether `value` rounds to `printed` at `digits` significant digits (half a unit of the
/// last printed digit, with a hair of slack for the decimal conversion).
pub fn agrees_to_printed_digits(value: f64, printed: f64, digits: i32) -> bool {
    let scale = if printed == 0.0 { 1.0 } else { printed.abs() };
    let unit = 10f64.powi((scale.log10().floor() as i32) - (digits - 1));
    (value - printed).abs() <= 0.5 * unit * 1.000_001
}

/// Whether `value` prints as `printed` does with `digits` significant digits (C's `%.{digits}g`
/// rounding of the exact binary value), for numbers printed to the last bits of a double,
/// where [`agrees_to_printed_digits`]'s half unit is finer than the spacing of doubles.
pub fn prints_as(value: f64, printed: f64, digits: usize) -> bool {
    let p = digits.saturating_sub(1);
    format!("{value:.p$e}") == format!("{printed:.p$e}")
}

/// Max norm of a vector.
pub fn max_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}
