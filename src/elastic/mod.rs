//! The elastic-ribbon, fixed-base model of thesis Ch. 5 (assumed modes).
pub mod basis;
pub mod bubble;
mod model;
pub mod modes;
pub mod run;
pub use model::{ElasticModel, ModeSet};
