//! Every `unsafe` block of the crate lives in this module (the crate root denies
//! `unsafe_code`; only here is it allowed).
//!
//! * [`sundials`]: the FFI boundary with SUNDIALS (sessions, owners, trampolines, the return
//!   code check; its generated bindings are private to it), re-exported as
//!   [`crate::sundials`].
//! * `simd`: four dot products at once with AVX when the processor has it (the elastic
//!   Jacobian's kernel), bit for bit the portable arithmetic.
#![allow(unsafe_code)]
#![warn(unsafe_op_in_unsafe_fn)]

pub(crate) mod simd;
pub mod sundials;
