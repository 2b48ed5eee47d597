//! Forward-mode automatic differentiation (num-dual): model code generic over [`Real`] runs
//! on `f64` for right-hand sides and on dual numbers for exact Jacobians, with no allocation
//! (derivatives of statically sized duals live on the stack).
use num_dual::DualNum;

/// A real scalar: `f64` or a dual number over `f64`.
pub trait Real: DualNum<Primitive = f64> + Copy {}

impl<T: DualNum<Primitive = f64> + Copy> Real for T {}
